"""DAgger from the scripted driver, top to bottom: config -> races -> rounds (drive, label, fit) -> selection -> files.

The student is the published racing agents' actor: SB3 SAC's ``MlpPolicy`` (3 x 256
ReLU, :mod:`racing.configs` ``sac.yaml``) behind frozen observation statistics, saved
weights-only with :func:`benchmarks.learners.sb3.save_policy`, so it loads, evaluates
and fine-tunes (``sac-dagger``) like any SAC model. The expert is
:class:`racing.heuristic.HeuristicDriver`, which reads only the observation.

Each round (Ross et al. 2011; Pan et al., RSS 2018, with an MPC expert):

1. **drive**: ``num_races`` races of 5 cars on generated *training* tracks (a new track
   at every race reset). At every step each car is driven by the expert with probability
   ``beta``, else by the student (its deterministic action);
2. **label**: the expert's action is recorded for every state visited, whoever drove;
3. **fit**: the actor's deterministic action ``tanh(mu(obs))`` is regressed (mean squared
   error) onto the labels of every round so far (the aggregated data set).

``beta`` is 1 in round 0 (pure demonstrations: behaviour cloning) and
``beta_decay ** round`` after, so the expert's share of control decays geometrically.
The observation statistics are those of round 0's states, then frozen.

**Curriculum** (:attr:`DaggerConfig.curriculum`). ``dagger`` draws each race's next
training track uniformly from the training seeds. ``dagger-plr`` (:data:`VARIANTS`)
uses prioritised level replay (Jiang et al., ICML 2021; :class:`LevelSampler`): its
races park finished cars until every car has finished or ``max_steps`` is reached
(``on_finish="park"``, :class:`ParkedRaces`), each ended race scores its track by the
share of cars left unfinished, and a race restarts, with probability ``replay_prob``,
on a buffer track drawn by score rank (and staleness), else on a new training track.
Only live cars' steps are labelled and count towards ``steps_per_round``.

After the last round, the snapshot of each of the last ``select_last`` rounds races
``select_races`` protocol races (5 copies of the student) on generated training tracks
(seed ``20000 + seed``; never a held-out track), and the best by
:func:`racing.training.selection_score` becomes ``policy.*``.

Files in the model directory:

| file | what |
|---|---|
| ``config.yaml`` | agent, env, seed, budget, code version and the resolved :class:`DaggerConfig` |
| ``policy.safetensors`` / ``.json`` | the selected student, weights-only (an SB3 SAC policy + observation statistics) |
| ``training_curve.csv`` | one row per round: ``beta``, ``expert_share`` (measured), samples, data set size, fit loss, laps and resets per car-episode; with PLR also the races ended, their ``unfinished`` share of cars, and the buffer (``buffer``, ``buffer_mean_score``, ``buffer_failed_share``, ``replay_share``) |
| ``checkpoints/<round>/`` | the student after each round |
| ``selection.json`` | every candidate's selection races and the one chosen |
| ``timings.json`` | seconds per phase, agent steps/s |

Run it with ``drivebench train racing/Procedural-v2 --agent dagger --seed 0 --budget general --out DIR``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.errors import ConfigError
from benchmarks.progress import Progress, null_progress
from racing.catalogue import PROCEDURAL_SHAPES
from racing.learners import expert as _expert
from racing.learners import race_kwargs, start_run, training_races, write_config

AGENT = "dagger"
CURRICULA: tuple[str, ...] = ("uniform", "plr")
"""How DAgger's training races pick their tracks (:attr:`DaggerConfig.curriculum`)."""
VARIANTS: dict[str, dict[str, Any]] = {
    "dagger": {},
    "dagger-plr": {"curriculum": "plr", "on_finish": "park"},
}
"""The registered DAgger agents: overrides of :class:`DaggerConfig` on top of the budget's."""


@dataclass(frozen=True)
class DaggerConfig:
    """DAgger's hyperparameters (one field per setting; budgets override some, :data:`BUDGETS`).

    Attributes:
        rounds: drive-label-fit rounds.
        steps_per_round: agent steps driven (and labelled) per round, summed over cars.
        num_races: races driven side by side (5 cars each).
        beta_decay: the expert's share of control in round ``i >= 1`` is ``beta_decay ** i`` (round 0: 1).
        gradient_steps: actor updates after each round, on minibatches of the aggregated data.
        batch_size: minibatch size of an update.
        learning_rate: Adam's step size.
        net_arch: the actor's hidden layers (the published SAC agents': 3 x 256).
        activation: their activation.
        laps: laps of a training race (a race resets, on a new track, when a car finishes).
        max_steps: control steps of a training race at most.
        start_jitter: [m] grid-position jitter of the training races.
        select_last: the snapshots of this many last rounds are the selection's candidates.
        select_races: selection races per candidate (generated training tracks).
        select_laps: laps of a selection race.
        select_max_steps: control steps of a selection race at most.
        curriculum: how a training race picks its next track: ``"uniform"`` (a training
            seed drawn uniformly, by the race's own generator) or ``"plr"`` (prioritised
            level replay, :class:`LevelSampler`; needs ``on_finish="park"``).
        on_finish: ``"reset_race"`` (a race restarts when its first car finishes) or
            ``"park"`` (a finished car waits until every car of its race has finished or
            ``max_steps`` is reached, so every car's outcome is known: the PLR score's need).
        replay_prob: PLR: the chance that a race replays a track of the buffer (once it
            holds one) instead of a new training track.
        buffer_size: PLR: tracks kept with their scores; a full buffer drops its lowest score
            for a new track that scores higher.
        temperature: PLR: the rank prioritisation's temperature, ``P ~ (1 / rank) ** (1 / temperature)``.
        staleness: PLR: the staleness distribution's share of the replay distribution.
    """

    rounds: int = 10
    steps_per_round: int = 40_000
    num_races: int = 4
    beta_decay: float = 0.5
    gradient_steps: int = 2_000
    batch_size: int = 256
    learning_rate: float = 1e-3
    net_arch: tuple[int, ...] = (256, 256, 256)
    activation: str = "relu"
    laps: int = 2
    max_steps: int = 4_000
    start_jitter: float = 0.5
    select_last: int = 4
    select_races: int = 6
    select_laps: int = 3
    select_max_steps: int = 8_000
    curriculum: str = "uniform"
    on_finish: str = "reset_race"
    replay_prob: float = 0.5
    buffer_size: int = 32
    temperature: float = 0.3
    staleness: float = 0.3

    def __post_init__(self) -> None:
        if self.curriculum not in CURRICULA:
            raise ConfigError(f"DaggerConfig.curriculum must be one of {list(CURRICULA)}, got {self.curriculum!r}")
        if self.on_finish not in ("reset_race", "park"):
            raise ConfigError(f"DaggerConfig.on_finish must be 'reset_race' or 'park', got {self.on_finish!r}")
        if self.curriculum == "plr" and self.on_finish != "park":
            raise ConfigError(
                f"DaggerConfig.curriculum='plr' scores a track by the share of cars left unfinished, which needs "
                f"on_finish='park', got on_finish={self.on_finish!r}"
            )
        for name in ("replay_prob", "staleness"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not 0.0 <= value <= 1.0:
                raise ConfigError(f"DaggerConfig.{name} must be in [0, 1], got {value!r}")
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("net_arch", "activation", "curriculum", "on_finish", "replay_prob", "staleness"):
                continue
            if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value) or value <= 0:
                raise ConfigError(f"DaggerConfig.{f.name} must be a positive number, got {value!r}")
        if not 0.0 < self.beta_decay < 1.0:
            raise ConfigError(
                f"DaggerConfig.beta_decay must be in (0, 1) so the expert's share decays, got {self.beta_decay!r}"
            )
        if isinstance(self.buffer_size, bool) or not isinstance(self.buffer_size, int):
            raise ConfigError(f"DaggerConfig.buffer_size must be a positive integer, got {self.buffer_size!r}")
        if self.select_last > self.rounds:
            raise ConfigError(f"DaggerConfig.select_last ({self.select_last}) must be <= rounds ({self.rounds})")

    def beta(self, round_: int) -> float:
        """The expert's share of control in round ``round_`` (0-based): 1, then ``beta_decay ** round_``."""
        return 1.0 if round_ == 0 else float(self.beta_decay**round_)


BUDGETS: dict[str, dict[str, Any]] = {
    "smoke": {
        "rounds": 3,
        "steps_per_round": 150,
        "num_races": 1,
        "gradient_steps": 20,
        "batch_size": 32,
        "net_arch": (32, 32, 32),
        "laps": 1,
        "max_steps": 200,
        "select_last": 2,
        "select_races": 1,
        "select_laps": 1,
        "select_max_steps": 100,
    },
    "quick": {"rounds": 6, "steps_per_round": 20_000, "gradient_steps": 1_500, "select_races": 3},
    "general": {},
}
"""Overrides of :class:`DaggerConfig` per training budget; ``general`` is the generalisation
tier (train on ``racing/Procedural-v2``), at the defaults: 400 k labelled agent steps, 20 k updates."""


def load_config(budget: str, agent: str = AGENT) -> DaggerConfig:
    """``agent``'s config at ``budget`` (a key of :data:`VARIANTS`; ``dagger-plr``: the curriculum).

    Raises:
        ConfigError: a budget DAgger has no tier for, or not a DAgger agent (the message lists them).
    """
    if budget not in BUDGETS:
        raise ConfigError(f"dagger has no {budget!r} budget; use one of {list(BUDGETS)}")
    if agent not in VARIANTS:
        raise ConfigError(f"racing.dagger trains {list(VARIANTS)}, got {agent!r}")
    return replace(DaggerConfig(), **BUDGETS[budget], **VARIANTS[agent])


# ------------------------------------------------------------------ envs
def selection_tracks(env_id: str, seed: int, races: int) -> list[Any]:
    """One track per selection race: generated *training* tracks of the env's shape set, or the shipped track.

    The seeds are drawn as :func:`racing.training.selection_tracks` draws them
    (``SeedSequence((20000 + seed, 0x5E1))`` over the training range).
    """
    from racing.trackgen import TRAIN_TRACK_SEEDS, generate_track
    from racing.training import SELECT_SEED_OFFSET

    kwargs = race_kwargs(env_id)
    if "track" in kwargs:
        return [kwargs["track"]] * races
    rng = np.random.default_rng(np.random.SeedSequence((SELECT_SEED_OFFSET + seed, 0x5E1)))
    picks = rng.choice(len(TRAIN_TRACK_SEEDS), size=races, replace=False)
    return [generate_track(int(TRAIN_TRACK_SEEDS[int(i)]), kwargs["shapes"]) for i in picks]


# ------------------------------------------------------------------ the curriculum
class LevelSampler:
    """Prioritised level replay over training track seeds (Jiang et al., ICML 2021), as :class:`DaggerConfig` sets it.

    The buffer holds up to ``buffer_size`` tracks, each with its latest score (the share
    of cars left unfinished on it) and the draw count at which it was last drawn. A draw
    replays a buffer track with probability ``replay_prob`` (when the buffer is not
    empty), else it is a new track drawn uniformly from ``seeds``. A replayed track is
    drawn from ``(1 - staleness) * P_score + staleness * P_stale``: ``P_score ~ (1 /
    rank) ** (1 / temperature)``, rank 1 the highest score (tied scores share the best
    rank), and ``P_stale ~ draws since the track was last drawn``.

    Args:
        seeds: the training track seeds (:data:`racing.trackgen.TRAIN_TRACK_SEEDS`).
        cfg: the PLR fields of :class:`DaggerConfig`.
        rng: its own generator (the races' and the fit's draws stay as without it).
    """

    def __init__(self, seeds: range, cfg: DaggerConfig, rng: np.random.Generator) -> None:
        self.seeds, self.cfg, self.rng = seeds, cfg, rng
        self.scores: dict[int, float] = {}
        self.last_drawn: dict[int, int] = {}
        self.draws = self.replays = 0

    def replay_distribution(self) -> dict[int, float]:
        """Each buffer track's probability of being the replayed one (empty buffer: empty)."""
        if not self.scores:
            return {}
        seeds = list(self.scores)
        scores = np.array([self.scores[k] for k in seeds])
        rank = 1 + np.array([(scores > v).sum() for v in scores])
        by_score = (1.0 / rank) ** (1.0 / self.cfg.temperature)
        by_score /= by_score.sum()
        stale = np.array([self.draws - self.last_drawn[k] for k in seeds], dtype=float)
        by_stale = stale / stale.sum() if stale.sum() > 0 else np.full(len(seeds), 1.0 / len(seeds))
        p = (1.0 - self.cfg.staleness) * by_score + self.cfg.staleness * by_stale
        return dict(zip(seeds, (p / p.sum()).tolist(), strict=True))

    def sample(self) -> int:
        """The next race's track seed (a replay or a new training track)."""
        self.draws += 1
        if self.scores and self.rng.uniform() < self.cfg.replay_prob:
            p = self.replay_distribution()
            seed = int(list(p)[int(self.rng.choice(len(p), p=list(p.values())))])
            self.replays += 1
        else:
            seed = int(self.seeds[int(self.rng.integers(len(self.seeds)))])
        if seed in self.scores:
            self.last_drawn[seed] = self.draws
        return seed

    def update(self, seed: int, score: float) -> None:
        """Record a finished race's score on track ``seed`` (its latest replaces an earlier one)."""
        if seed not in self.scores and len(self.scores) >= self.cfg.buffer_size:
            lowest = min(self.scores, key=lambda k: (self.scores[k], self.last_drawn[k]))
            if self.scores[lowest] >= score:
                return
            del self.scores[lowest], self.last_drawn[lowest]
        self.scores[seed] = float(score)
        self.last_drawn.setdefault(seed, self.draws)

    def stats(self) -> dict[str, float]:
        """The buffer's size, mean score and share of tracks with a car left unfinished, and the draws' replay share."""
        scores = list(self.scores.values())
        return {
            "buffer": float(len(scores)),
            "buffer_mean_score": float(np.mean(scores)) if scores else 0.0,
            "buffer_failed_share": float(np.mean([v > 0 for v in scores])) if scores else 0.0,
            "replay_share": self.replays / max(self.draws, 1),
        }


class ParkedRaces:
    """The bookkeeping of ``on_finish="park"`` races: which slots drive, and each race's score when it ends.

    A slot is live from its race's start until it is done (finished or cut at
    ``max_steps``); a race ends when all of its cars are done, and restarts (on the
    sampler's next track, with PLR). Its score is the share of its cars that did not finish.

    Args:
        venv: the :class:`racing.sb3_vec_env.RacingVecEnv` (``on_finish="park"``, one env per race).
        sampler: the curriculum's :class:`LevelSampler`, set as every race's ``track_sampler``; or None.
    """

    def __init__(self, venv: Any, sampler: LevelSampler | None = None) -> None:
        if venv.on_finish != "park" or venv.shared is not None:
            raise ConfigError("ParkedRaces needs a RacingVecEnv with on_finish='park' and shared_space=False")
        self.venv, self.sampler, self.cars = venv, sampler, venv.cars
        if sampler is not None:
            for race in venv.races:
                race.track_sampler = sampler.sample
        self.live = np.ones(venv.num_envs, dtype=bool)
        self.finished = np.zeros(venv.num_envs, dtype=bool)
        self.track: list[int] = []
        self.ended: list[tuple[int, float]] = []

    def started(self) -> None:
        """Every race has just been reset (``venv.reset()``)."""
        self.live[:] = True
        self.finished[:] = False
        self.track = [int(race.track_seed) for race in self.venv.races]

    def step(self, dones: np.ndarray, infos: list[dict[str, Any]]) -> None:
        """After a ``venv.step``: park the done slots; score, and restart the bookkeeping of, every race that ended."""
        for k in np.flatnonzero(dones & self.live):
            self.live[k] = False
            self.finished[k] = not infos[k].get("TimeLimit.truncated", False)
        for r in range(len(self.venv.races)):
            cars = slice(r * self.cars, (r + 1) * self.cars)
            if not self.live[cars].any():
                score = 1.0 - float(self.finished[cars].mean())
                self.ended.append((self.track[r], score))
                if self.sampler is not None:
                    self.sampler.update(self.track[r], score)
                self.live[cars], self.finished[cars] = True, False
                self.track[r] = int(self.venv.races[r].track_seed)


# ------------------------------------------------------------------ the student
class Student:
    """The SAC actor being taught, behind frozen observation statistics.

    Attributes:
        model: an SB3 ``SAC`` (replay buffer of 1: only its policy is used, and saved).
        norm: the ``VecNormalize`` holding the observation statistics (not stepped).
    """

    def __init__(self, venv: Any, cfg: DaggerConfig, seed: int) -> None:
        import torch
        from stable_baselines3.common.vec_env import VecNormalize

        from benchmarks.learners.sb3 import make_model

        self.policy_config = {"net_arch": list(cfg.net_arch), "activation": cfg.activation}
        self.norm = VecNormalize(venv, norm_obs=True, norm_reward=False, clip_obs=10.0, training=False)
        self.model = make_model(
            "SAC", self.norm, self.policy_config, buffer_size=1, learning_starts=0, seed=seed, device="cpu"
        )
        self.actor = self.model.policy.actor
        self.optimizer = torch.optim.Adam(self.actor.parameters(), lr=cfg.learning_rate)

    def fit_statistics(self, observations: np.ndarray) -> None:
        """Set the observation statistics to those of ``observations`` (then they stay)."""
        rms = self.norm.obs_rms
        rms.mean = observations.mean(axis=0).astype(np.float64)
        rms.var = observations.var(axis=0).astype(np.float64)
        rms.count = float(len(observations))

    def _mean_action(self, normalized: Any) -> Any:
        actor = self.actor
        return actor.mu(actor.latent_pi(actor.extract_features(normalized, actor.features_extractor))).tanh()

    def act(self, observations: np.ndarray) -> np.ndarray:
        """The deterministic action of each observation (N, 44): what the saved policy does."""
        import torch

        with torch.no_grad():
            obs = torch.as_tensor(self.norm.normalize_obs(observations).astype(np.float32))
            return self._mean_action(obs).numpy()

    def fit(
        self, observations: np.ndarray, labels: np.ndarray, steps: int, batch_size: int, rng: np.random.Generator
    ) -> float:
        """``steps`` Adam updates of the squared error to ``labels`` on random minibatches; the last 10 % mean loss."""
        import torch

        obs = torch.as_tensor(self.norm.normalize_obs(observations).astype(np.float32))
        target = torch.as_tensor(np.clip(labels, -1.0, 1.0).astype(np.float32))
        self.actor.train()
        losses = []
        for _ in range(steps):
            idx = torch.as_tensor(rng.integers(len(obs), size=batch_size))
            loss = torch.nn.functional.mse_loss(self._mean_action(obs[idx]), target[idx])
            self.optimizer.zero_grad()
            loss.backward()
            self.optimizer.step()
            losses.append(float(loss.detach()))
        self.actor.eval()
        tail = losses[-max(1, steps // 10) :]
        return float(np.mean(tail))

    def save(self, directory: Path, extra: dict[str, Any]) -> None:
        """Weights-only, as every SAC racing model (:func:`benchmarks.learners.sb3.save_policy`)."""
        from benchmarks.learners.sb3 import save_policy

        save_policy(directory, self.model, self.policy_config, vec_normalize=self.norm, extra=extra)


# ------------------------------------------------------------------ rounds
def drive_round(
    venv: Any,
    obs: np.ndarray,
    expert: Any,
    student: Student | None,
    beta: float,
    steps: int,
    rng: np.random.Generator,
    parked: ParkedRaces | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, float]]:
    """Drive ``steps`` agent steps with the expert in control of each car-step with probability ``beta``.

    Args:
        parked: with ``on_finish="park"`` races, their bookkeeping: only live slots'
            steps are recorded (and counted towards ``steps``), and the races that end
            are scored. None (``reset_race``): every slot drives at every step.

    Returns:
        The last observations (the races go on), the visited observations, the
        expert's labels of them, and the round's statistics: ``expert_share``
        (measured), ``laps`` and ``resets`` per ended car-episode, ``episodes``
        (and with ``parked``: ``races`` ended and their ``unfinished`` share of cars).
    """
    n = venv.num_envs
    seen, labels = [], []
    expert_steps = laps = resets = episodes = recorded = 0
    if parked is not None:
        parked.ended.clear()
    iterations, i = max(1, steps // n), 0
    while i < iterations if parked is None else recorded < steps:
        i += 1
        label = expert.predict(obs)[0]
        in_control = rng.uniform(size=n) < beta if student is not None else np.ones(n, dtype=bool)
        action = label.copy()
        if student is not None and not in_control.all():
            action[~in_control] = student.act(obs[~in_control])
        if parked is None:
            seen.append(obs)
            labels.append(label)
            expert_steps += int(in_control.sum())
            recorded += n
        else:
            live = parked.live.copy()
            seen.append(obs[live])
            labels.append(label[live])
            expert_steps += int((in_control & live).sum())
            recorded += int(live.sum())
        obs, _, dones, infos = venv.step(action)
        for k in np.flatnonzero(dones):
            episodes += 1
            laps += int(infos[k].get("laps", 0))
            resets += int(infos[k].get("resets", 0))
        if parked is not None:
            parked.step(dones, infos)
    stats = {
        "expert_share": expert_steps / max(recorded, 1),
        "laps_per_episode": laps / max(episodes, 1),
        "resets_per_episode": resets / max(episodes, 1),
        "episodes": float(episodes),
    }
    if parked is not None:
        stats["races"] = float(len(parked.ended))
        stats["unfinished"] = float(np.mean([v for _, v in parked.ended])) if parked.ended else 0.0
    return obs, np.concatenate(seen), np.concatenate(labels), stats


def select(env_id: str, seed: int, out: Path, cfg: DaggerConfig, candidates: list[Path]) -> dict[str, Any]:
    """Race every candidate snapshot on the selection tracks; copy the best over ``out/policy.*``."""
    import shutil

    from benchmarks.io import atomic_write_json
    from racing import protocol
    from racing.training import SELECT_SEED_OFFSET, make_policy, selection_score

    tracks = selection_tracks(env_id, seed, cfg.select_races)
    observation = race_kwargs(env_id).get("observation", "v0")
    rows = []
    for ck in candidates:
        s = protocol.summarize(
            protocol.evaluate_tracks(
                make_policy(ck),
                tracks,
                laps=cfg.select_laps,
                seed=SELECT_SEED_OFFSET + seed,
                max_steps=cfg.select_max_steps,
                observation=observation,
            )
        )
        keys = ("races_not_finished", "border_collisions_per_lap", "race_time_s", "car_collisions", "dnf")
        rows.append({"round": int(ck.name), "score": list(selection_score(s)), **{k: s[k] for k in keys}})
    best = min(range(len(rows)), key=lambda i: tuple(rows[i]["score"]))
    for f in ("policy.safetensors", "policy.json"):
        shutil.copy2(candidates[best] / f, out / f)
    doc = {
        "eval_seed": SELECT_SEED_OFFSET + seed,
        "races": cfg.select_races,
        "laps": cfg.select_laps,
        "max_steps": cfg.select_max_steps,
        "selected_round": rows[best]["round"],
        "candidates": rows,
    }
    atomic_write_json(out / "selection.json", doc)
    return doc


def train_agent(
    agent: str,
    env_id: str,
    seed: int,
    budget: str,
    out_dir: str | Path,
    progress: Progress | None = None,
    *,
    threads: int = 1,
) -> dict[str, Any]:
    """Train the ``dagger`` (or ``dagger-plr``) student on ``env_id`` at ``budget`` into ``out_dir`` (the module's table).

    Args:
        agent: a key of :data:`VARIANTS` (the registry binds it): ``"dagger"`` or ``"dagger-plr"``.
        env_id: one of :func:`racing.learners.trainable_envs` (``racing/Procedural-v2`` for the general tier).
        seed: seeds the races, the expert's share draws, torch and the minibatches.
        budget: a key of :data:`BUDGETS`.
        out_dir: model directory.
        progress: optional ``progress(done, total, phase)``.
        threads: torch threads (1 when trainings share the cores).

    Returns:
        Timings and throughput (also written to ``timings.json``).
    """
    from benchmarks.io import atomic_write_json, write_csv

    kwargs = race_kwargs(env_id)
    cfg = load_config(budget, agent)
    if cfg.curriculum == "plr" and "track_seeds" not in kwargs:
        raise ConfigError(
            f"{agent} (curriculum 'plr') replays generated training tracks; {env_id} races one shipped track: "
            f"train it on {sorted(PROCEDURAL_SHAPES)}"
        )
    progress = progress or null_progress

    # --- seeding, config.yaml
    out = start_run(out_dir, seed, threads)
    rng = np.random.default_rng(np.random.SeedSequence((seed, 0xDA66E5)))
    write_config(out, agent, env_id, seed, budget, cfg)

    # --- races (one env per race), the curriculum, the expert, the student
    venv = training_races(
        env_id,
        cfg.num_races,
        seed,
        laps=cfg.laps,
        max_steps=cfg.max_steps,
        start_jitter=cfg.start_jitter,
        on_finish=cfg.on_finish,
    )
    sampler = None
    if cfg.curriculum == "plr":
        sampler = LevelSampler(
            venv.races[0].track_seeds, cfg, np.random.default_rng(np.random.SeedSequence((seed, 0x91A)))
        )
    parked = ParkedRaces(venv, sampler) if cfg.on_finish == "park" else None
    obs = venv.reset()
    if parked is not None:
        parked.started()
    expert = _expert(env_id)
    student = Student(venv, cfg, seed)

    # --- rounds
    t_start = time.perf_counter()
    drive_s = fit_s = 0.0
    data_obs: list[np.ndarray] = []
    data_act: list[np.ndarray] = []
    rows = []
    total = cfg.rounds * cfg.steps_per_round
    for r in range(cfg.rounds):
        beta = cfg.beta(r)
        t0 = time.perf_counter()
        obs, seen, labels, stats = drive_round(
            venv, obs, expert, None if r == 0 else student, beta, cfg.steps_per_round, rng, parked
        )
        drive_s += time.perf_counter() - t0
        if r == 0:
            student.fit_statistics(seen)
        data_obs.append(seen.astype(np.float32))
        data_act.append(labels.astype(np.float32))
        t0 = time.perf_counter()
        loss = student.fit(np.concatenate(data_obs), np.concatenate(data_act), cfg.gradient_steps, cfg.batch_size, rng)
        fit_s += time.perf_counter() - t0
        student.save(out / "checkpoints" / f"{r:03d}", {"agent": agent, "env_id": env_id, "round": r})
        rows.append(
            {
                "round": r,
                "beta": beta,
                **stats,
                **(sampler.stats() if sampler is not None else {}),
                "samples": len(seen),
                "dataset": sum(len(d) for d in data_obs),
                "fit_loss": loss,
                "wall_time_s": time.perf_counter() - t_start,
            }
        )
        write_csv(out / "training_curve.csv", rows)
        progress((r + 1) * cfg.steps_per_round, total, "dagger")
    venv.close()
    student.save(out, {"agent": agent, "env_id": env_id, "budget": budget, "round": cfg.rounds - 1})
    learn_s = time.perf_counter() - t_start

    # --- selection
    t0 = time.perf_counter()
    candidates = [out / "checkpoints" / f"{r:03d}" for r in range(cfg.rounds - cfg.select_last, cfg.rounds)]
    chosen = select(env_id, seed, out, cfg, candidates)
    timings = {
        "torch_threads": threads,
        "learn_s": learn_s,
        "drive_s": drive_s,
        "fit_s": fit_s,
        "timesteps": int(sum(r["samples"] for r in rows)),
        "transitions_per_s": sum(r["samples"] for r in rows) / max(drive_s, 1e-9),
        "gradient_steps": cfg.rounds * cfg.gradient_steps,
        "select_s": time.perf_counter() - t0,
        "selected_round": chosen["selected_round"],
        "total_s": time.perf_counter() - t_start,
    }
    atomic_write_json(out / "timings.json", timings)
    return timings


def trainer(agent: str = AGENT) -> Any:
    """The registry trainer ``train(env_id, seed, budget, out_dir, progress=None)`` of ``agent`` (a :data:`VARIANTS` key)."""
    from benchmarks.agents import bound_trainer

    return bound_trainer(train_agent, agent, "racing.dagger")
