"""Suites: named YAML files that list envs, agents, seeds, budgets and episodes.

A suite file looks like this (adding an agent is one line under ``agents``)::

    description: what the suite is for
    budget: quick          # training budget of learned agents: smoke|quick|standard|paper
    seeds: 3               # a count (seeds 0..N-1) or an explicit list
    episodes: 50           # evaluation episodes per cell
    envs:
      nearaccident/Intersection-v0:
        seeds: 5           # optional per-env override of seeds, episodes, budget
        env_kwargs: {}     # optional, passed to gymnasium.make
        agents:
          - coast
          - full-throttle
          - {name: ppo, budget: smoke}   # optional per-agent budget
      racing/Oval-v0:
        models: docs/results/racing/models   # optional: take <agent>_s<seed>/ from here
        agents: [sac]                        # instead of training it (see Cell.models)
        train: false       # optional (suite or env level, default true): a learned agent
                           # whose model is not in `models` is an error, never trained

The built-in suites live in ``benchmarks/suites/`` and are shipped as package data.
Any other YAML file can be passed by path. Unknown keys are errors.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from benchmarks.agents import BUDGETS
from benchmarks.errors import ConfigError, DataFileError, UnknownAgentError, UnknownEnvError, brief
from benchmarks.runner.cells import Cell

_SUITE_KEYS = {"description", "budget", "seeds", "episodes", "envs", "train"}
_ENV_KEYS = {"agents", "seeds", "episodes", "budget", "env_kwargs", "models", "train"}
_AGENT_KEYS = {"name", "budget"}


@dataclass(frozen=True)
class AgentEntry:
    """One agent of a suite env: its name and optional budget override."""

    name: str
    budget: str | None = None


@dataclass(frozen=True)
class EnvEntry:
    """One env of a suite, with its agents and resolved settings."""

    env_id: str
    agents: tuple[AgentEntry, ...]
    seeds: tuple[int, ...]
    episodes: int
    budget: str
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    models: str | None = None
    train: bool = True
    """False: every learned agent's model must be in ``models``; the suite never trains."""


@dataclass(frozen=True)
class Suite:
    """A parsed suite. Build one with :func:`load_suite` or :func:`parse_suite`."""

    name: str
    description: str
    envs: tuple[EnvEntry, ...]

    def env_ids(self) -> list[str]:
        """The suite's env IDs, in file order."""
        return [e.env_id for e in self.envs]

    def cells(
        self,
        *,
        envs: Sequence[str] | None = None,
        agents: Sequence[str] | None = None,
        seeds: int | None = None,
        episodes: int | None = None,
        check_models: bool = True,
    ) -> list[Cell]:
        """The suite's cells, in a fixed order (env, agent, seed), after CLI overrides.

        Args:
            envs: keep only these env IDs; an ID not in the suite is added with the
                suite's first env's seeds/episodes/budget (it needs ``agents``).
            agents: replace each env's agents with these names, keeping only those
                registered for that env. Names from the suite keep their budget.
            seeds: use seeds ``0..seeds-1`` everywhere.
            episodes: use this many evaluation episodes everywhere.
            check_models: refuse ``train: false`` cells without a published model. Off for
                cells that are only reported, never run (``run_sweep``'s ``report_cells``).

        Raises:
            ConfigError: a requested env or agent is in no cell, an env's ``env_kwargs`` has a key
                its constructor does not take, or an env with ``train: false`` has a learned
                agent whose model is not in its ``models``.
        """
        from benchmarks import agents as registry

        entries = list(self.envs)
        if envs is not None:
            by_id = {e.env_id: e for e in entries}
            template = entries[0]
            entries = []
            for env_id in envs:
                if env_id in by_id:
                    entries.append(by_id[env_id])
                elif agents is None:
                    raise ConfigError(
                        f"env {env_id!r} is not in suite {self.name!r} (its envs: "
                        f"{', '.join(by_id)}); name its agents with --agents"
                    )
                else:
                    entries.append(EnvEntry(env_id, (), template.seeds, template.episodes, template.budget))
        out: list[Cell] = []
        used_agents: set[str] = set()
        for e in entries:
            chosen = e.agents
            if agents is not None:
                known = {a.name: a for a in e.agents}
                served = set(registry.available(e.env_id))
                chosen = tuple(known.get(n, AgentEntry(n)) for n in agents if n in served)
            seed_list = tuple(range(seeds)) if seeds is not None else e.seeds
            for a in chosen:
                used_agents.add(a.name)
                for s in seed_list:
                    out.append(
                        Cell(
                            env_id=e.env_id,
                            agent=a.name,
                            seed=s,
                            budget=a.budget or e.budget,
                            episodes=episodes if episodes is not None else e.episodes,
                            env_kwargs=dict(e.env_kwargs),
                            models=e.models,
                        )
                    )
        if agents is not None:
            missing = [n for n in agents if n not in used_agents]
            if missing:
                raise ConfigError(
                    f"agent(s) {', '.join(map(repr, missing))} are registered for none of the envs "
                    f"{', '.join(e.env_id for e in entries)}; see `drivebench list`"
                )
        if not out:
            raise ConfigError(f"suite {self.name!r} with these filters has no cells")
        check_registered(self.name, out)
        for env_id, env_kwargs in {c.env_id: c.env_kwargs for c in out}.items():
            check_env_kwargs(env_id, env_kwargs, f"suite {self.name!r}, env {env_id!r}: env_kwargs")
        if check_models:
            _check_no_training(self.name, entries, out)
        return out


def check_registered(suite: str, cells: Sequence[Cell]) -> None:
    """Refuse cells whose env ID or agent is not registered, before any of them runs.

    Raises:
        UnknownEnvError: an env ID no suite registers.
        UnknownAgentError: an agent not registered for its env.
    """
    from benchmarks import agents as registry
    from benchmarks import envs

    seen: set[tuple[str, str]] = set()
    for cell in cells:
        if (cell.env_id, cell.agent) in seen:
            continue
        seen.add((cell.env_id, cell.agent))
        if not _env_registered(cell.env_id):
            raise UnknownEnvError(
                f"suite {suite!r} names env {cell.env_id!r}, which is not registered. "
                f"Known envs: {', '.join(envs.env_ids())}; fix the env ID in the suite"
            )
        try:
            registry.get(cell.agent, cell.env_id)
        except UnknownAgentError as exc:
            raise UnknownAgentError(f"suite {suite!r}: {exc}") from exc


def _env_registered(env_id: str) -> bool:
    import gymnasium as gym

    from benchmarks import envs

    envs.ensure_registered(env_id)
    return env_id in gym.registry


def check_env_kwargs(env_id: str, env_kwargs: Mapping[str, Any], where: str) -> None:
    """Refuse keyword arguments of ``gymnasium.make(env_id, ...)`` that its env does not take, naming ``where``.

    An env whose constructor takes ``**kwargs`` checks them itself (when it is made).

    Args:
        env_id: a registered env ID.
        env_kwargs: the keyword arguments.
        where: what the message names, e.g. ``"--env-kwargs"`` or ``"suite 'quick', env 'racing/Oval-v1'"``.

    Raises:
        UnknownEnvError: ``env_id`` is not registered.
        ConfigError: a key the env's constructor and ``gymnasium.make`` do not take.
    """
    import inspect

    import gymnasium as gym
    from gymnasium.envs.registration import load_env_creator

    from benchmarks import envs

    if not _env_registered(env_id):
        raise UnknownEnvError(f"unknown env {env_id!r}. Known drivebench envs: {', '.join(envs.env_ids())}")
    spec = gym.registry[env_id]
    creator = load_env_creator(spec.entry_point) if isinstance(spec.entry_point, str) else spec.entry_point
    try:
        params = inspect.signature(creator).parameters
    except (TypeError, ValueError):
        return
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return
    make_params = set(inspect.signature(gym.make).parameters) - {"id", "kwargs"}
    allowed = sorted((set(params) | make_params) - {"self"})
    unknown = sorted(set(env_kwargs) - set(allowed), key=str)
    if unknown:
        raise ConfigError(
            f"{where}: {env_id} takes no keyword argument(s) {unknown}; it takes {allowed}"
            + ("; its env settings go in 'config'" if "config" in allowed else "")
        )


def _check_no_training(suite: str, entries: Sequence[EnvEntry], cells: Sequence[Cell]) -> None:
    """Refuse the cells of ``train: false`` envs that would train: a learned agent with no published model."""
    from benchmarks import agents as registry

    no_train = {e.env_id for e in entries if not e.train}
    missing = [
        c
        for c in cells
        if c.env_id in no_train
        and registry.get(c.agent, c.env_id).trainable
        and not (c.models is not None and (Path(c.models) / f"{c.agent}_s{c.seed}").is_dir())
    ]
    if missing:
        where = missing[0].models or "(no models directory)"
        names = ", ".join(f"{c.env_id} {c.agent}_s{c.seed}" for c in missing[:6])
        more = f" and {len(missing) - 6} more" if len(missing) > 6 else ""
        raise ConfigError(
            f"suite {suite!r} has train: false, but {len(missing)} learned cell(s) have no model in {where}: "
            f"{names}{more}; publish those models there, drop the agents or seeds, or set train: true to train them"
        )


def suite_names() -> list[str]:
    """Names of the built-in suites."""
    root = resources.files("benchmarks") / "suites"
    return sorted(p.name[: -len(".yaml")] for p in root.iterdir() if p.name.endswith(".yaml"))


def suite_path(name: str) -> Path:
    """Path of a built-in suite by name, or of a YAML file given by path."""
    candidate = Path(name)
    if candidate.suffix in (".yaml", ".yml"):
        if candidate.is_file():
            return candidate
        raise DataFileError(
            f"suite file {name!r} does not exist; pass a built-in suite ({', '.join(suite_names())}) "
            "or the path of a suite .yaml file"
        )
    path = Path(str(resources.files("benchmarks") / "suites" / f"{name}.yaml"))
    if not path.exists():
        raise ConfigError(
            f"unknown suite {name!r}: built-in suites are {', '.join(suite_names())}, or pass the path of a .yaml file"
        )
    return path


def load_suite(name: str) -> Suite:
    """Load a built-in suite by name (``smoke``, ``quick``...) or a suite YAML by path.

    Raises:
        ConfigError: an unknown suite name; :class:`benchmarks.errors.DataFileError` for
            a file that is not YAML or holds a bad field (the message names the file).
    """
    path = suite_path(name)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, yaml.YAMLError) as exc:
        problem = " ".join(str(exc).split())
        raise DataFileError(f"suite file {path} is not valid YAML ({problem}); fix the file") from exc
    try:
        return parse_suite(data, name=path.stem)
    except ConfigError as exc:
        raise DataFileError(f"suite file {path}: {exc}") from exc


def _seeds(value: Any, where: str) -> tuple[int, ...]:
    if isinstance(value, bool):
        raise ConfigError(f"{where}: seeds must be a count or a list of ints, got {value!r}")
    if isinstance(value, int):
        if value < 1:
            raise ConfigError(f"{where}: seeds must be >= 1, got {value!r}")
        return tuple(range(value))
    if isinstance(value, list) and value and all(isinstance(s, int) and not isinstance(s, bool) for s in value):
        if min(value) < 0:
            raise ConfigError(f"{where}: seeds must be >= 0 (numpy seeds), got {value!r}; drop the negative ones")
        if len(set(value)) != len(value):
            raise ConfigError(f"{where}: seeds has duplicates: {value!r}")
        return tuple(value)
    raise ConfigError(f"{where}: seeds must be a count or a non-empty list of ints, got {brief(value)}")


def _budget(value: Any, where: str) -> str:
    if value not in BUDGETS:
        raise ConfigError(f"{where}: budget must be one of {', '.join(BUDGETS)}, got {brief(value)}")
    return str(value)


def _episodes(value: Any, where: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 1:
        raise ConfigError(f"{where}: episodes must be an int >= 1, got {brief(value)}")
    return value


def _flag(value: Any, where: str) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(f"{where} must be true or false, got {brief(value)}")
    return value


def _check_keys(data: Mapping[str, Any], allowed: Iterable[str], where: str) -> None:
    unknown = sorted(set(data) - set(allowed), key=str)
    if unknown:
        raise ConfigError(
            f"{where}: unknown key(s) {', '.join(map(repr, unknown))}; allowed keys: {', '.join(sorted(allowed))}"
        )


def parse_suite(data: Any, name: str = "custom") -> Suite:
    """Validate a suite mapping (as loaded from YAML) into a :class:`Suite`.

    Raises:
        ConfigError: a key is unknown or a value has the wrong type; the message
            names the key and what is allowed.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(
            f"suite {name!r} must be a mapping with keys budget, seeds, episodes, envs; got {type(data).__name__}"
        )
    _check_keys(data, _SUITE_KEYS, f"suite {name!r}")
    for key in ("budget", "seeds", "episodes", "envs"):
        if key not in data:
            raise ConfigError(f"suite {name!r} is missing the key {key!r}")
    if not isinstance(data.get("description", ""), str):
        raise ConfigError(f"suite {name!r}: description must be a string, got {brief(data['description'])}")
    budget = _budget(data["budget"], f"suite {name!r}")
    train = _flag(data.get("train", True), f"suite {name!r}: train")
    seeds = _seeds(data["seeds"], f"suite {name!r}")
    episodes = _episodes(data["episodes"], f"suite {name!r}")
    if not isinstance(data["envs"], Mapping) or not data["envs"]:
        raise ConfigError(f"suite {name!r}: envs must be a non-empty mapping of env ID -> settings")
    entries = []
    for env_id, env_data in data["envs"].items():
        where = f"suite {name!r}, env {env_id!r}"
        if not isinstance(env_id, str):
            raise ConfigError(f"{where}: an env ID is a string such as 'nearaccident/Merge-v0'; see `drivebench list`")
        if not isinstance(env_data, Mapping):
            raise ConfigError(f"{where}: settings must be a mapping with at least 'agents'")
        _check_keys(env_data, _ENV_KEYS, where)
        raw_agents = env_data.get("agents")
        if not isinstance(raw_agents, list) or not raw_agents:
            raise ConfigError(f"{where}: agents must be a non-empty list of names")
        agent_entries = []
        for raw in raw_agents:
            if isinstance(raw, str) and raw:
                agent_entries.append(AgentEntry(raw))
            elif isinstance(raw, Mapping) and isinstance(raw.get("name"), str) and raw["name"]:
                _check_keys(raw, _AGENT_KEYS, f"{where}, agent {raw.get('name')!r}")
                agent_budget = _budget(raw["budget"], where) if "budget" in raw else None
                agent_entries.append(AgentEntry(str(raw["name"]), agent_budget))
            else:
                raise ConfigError(f"{where}: an agent must be a name or {{name: ..., budget: ...}}, got {brief(raw)}")
        names = [a.name for a in agent_entries]
        if len(set(names)) != len(names):
            raise ConfigError(f"{where}: duplicate agents in {names!r}")
        env_kwargs = env_data.get("env_kwargs", {})
        env_kwargs = {} if env_kwargs is None else env_kwargs
        if not isinstance(env_kwargs, Mapping):
            raise ConfigError(f"{where}: env_kwargs must be a mapping, got {brief(env_kwargs)}")
        models = env_data.get("models")
        if models is not None and not isinstance(models, str):
            raise ConfigError(f"{where}: models must be a directory path, got {brief(models)}")
        if models is not None:
            models = str(Path(models).resolve())  # relative to where the run starts, as --out is
        entries.append(
            EnvEntry(
                env_id=str(env_id),
                agents=tuple(agent_entries),
                seeds=_seeds(env_data["seeds"], where) if "seeds" in env_data else seeds,
                episodes=_episodes(env_data["episodes"], where) if "episodes" in env_data else episodes,
                budget=_budget(env_data["budget"], where) if "budget" in env_data else budget,
                env_kwargs=dict(env_kwargs),
                models=models,
                train=_flag(env_data["train"], f"{where}: train") if "train" in env_data else train,
            )
        )
    return Suite(name=name, description=str(data.get("description", "")), envs=tuple(entries))
