"""Registers the racing agents with :mod:`benchmarks.agents`.

- ``heuristic``: the scripted driver (the reference row).
- ``ppo``, ``sac``: SB3 with the racing paper's appendix configs (``racing/configs``).
- ``sac-gail-0.1``, ``sac-gail-0.5``, ``ppo-gail-0.1``, ``ppo-gail-0.5``: + GAIL reward.
- ``ppo-gail-bc-0.1``, ``ppo-gail-bc-0.5``: + BC for the first third of the budget.
- ``sac-gail-bc-0.1``, ``sac-gail-bc-0.5``: the same on SAC (the paper could not run it).
- ``dagger``: the SAC actor's network taught by DAgger from the heuristic (:mod:`racing.dagger`).
- ``dagger-plr``: the same, its training tracks drawn by prioritised level replay (``curriculum: plr``).
- ``residual-sac``: SAC learning a bounded correction to the heuristic's action (:mod:`racing.residual`).

Every learned agent trains with :func:`racing.training.trainer` on every budget
(smoke | quick | standard | paper) and loads weights-only with
:func:`racing.training.make_policy`. One policy drives every car.
"""

from __future__ import annotations

from benchmarks.agents import register
from benchmarks.errors import ConfigError
from racing import dagger, residual, training
from racing.config import RaceConfig
from racing.heuristic import HeuristicDriver


def _heuristic(env_id: str) -> HeuristicDriver:
    """Scripted driver: pure pursuit on the centreline, corner speeds from the turn ahead."""
    return HeuristicDriver.for_track(_track_of(env_id))


def _track_of(env_id: str) -> str:
    """The track an env ID races on: its registration's ``track`` keyword.

    Raises:
        ConfigError: ``env_id`` is not registered (the message says how to register a track).
    """
    import gymnasium as gym

    import racing

    if env_id not in gym.registry:
        raise ConfigError(
            f"env {env_id!r} is not registered; registered racing envs: {sorted(racing.ENV_IDS)}. "
            "Put the track's JSON into racing/tracks/, or call racing.register_tracks(DIRECTORY)"
        )
    return gym.spec(env_id).kwargs.get("track", RaceConfig.track)


def _describe(agent: str) -> str:
    cfg = training.load_config(agent, "standard")
    parts = [f"SB3 {cfg['algo']}, one policy for all cars"]
    if cfg["gail"]:
        centred = " (centred: the logit)" if cfg["gail"].get("reward") == "logit" else ""
        parts.append(f"+ GAIL {cfg['gail']['strength']}{centred}")
    if cfg["bc"]:
        parts.append(f"+ BC (lr x {cfg['bc']['strength']}, decaying to 0 over the first {cfg['bc']['fraction']:.0%})")
    if cfg.get("reward_offset"):
        parts.append(f"+ a constant {cfg['reward_offset']} per step (the GAIL-offset control)")
    return " ".join(parts) + f" (racing/configs/{agent}.yaml)"


register("heuristic", _heuristic, envs="racing/*")
for _agent in training.agents():
    register(
        _agent,
        training.make_policy,
        envs="racing/*",
        train=training.trainer(_agent),
        description=_describe(_agent),
        needs=training.needs(_agent),
    )
register(
    dagger.AGENT,
    training.make_policy,
    envs="racing/*",
    train=dagger.trainer(),
    description="the SAC actor (3 x 256) taught by DAgger from the heuristic; expert share 0.5^round (racing/dagger.py)",
)
register(
    "dagger-plr",
    training.make_policy,
    envs="racing/*",
    train=dagger.trainer("dagger-plr"),
    description="dagger whose training races replay the tracks it leaves cars unfinished on (prioritised level "
    "replay; racing/dagger.py)",
)
register(
    residual.AGENT,
    residual.make_policy,
    envs="racing/*",
    train=residual.trainer(),
    description="SAC learning a correction (at most 0.3) to the heuristic's action (racing/residual.py)",
)
