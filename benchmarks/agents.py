"""The agent protocol and the agent registry.

An agent is anything with an SB3-shaped ``predict``::

    action, state = agent.predict(obs, state=None, episode_start=None, deterministic=True)

so a trained Stable-Baselines3 model is an agent as it is. Agents are registered by
name, for the env IDs they support (an ``fnmatch`` pattern such as
``"nearaccident/*"``): the same name, e.g. ``ppo``, can mean different recipes on
different suites. A suite's agents register when its ``agents_module`` is imported
(:class:`benchmarks.plugins.Suite`), which happens when an agent of one of its envs
is looked up. Third-party packages can also add agents to any suite through the
entry-point group ``drivebench.agents``; each entry point names a module or a
zero-argument callable, which calls :func:`register` when loaded.

This module knows no simulator: it registers only ``random``, which serves every env.
"""

from __future__ import annotations

import fnmatch
import inspect
import re
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from benchmarks import plugins
from benchmarks.errors import ModelFileError, UnknownAgentError
from benchmarks.scripted import RandomAgent

ENTRY_POINT_GROUP = "drivebench.agents"
BUDGETS: tuple[str, ...] = ("smoke", "quick", "standard", "paper", "general")
"""Training budget tiers, from seconds (``smoke``) to the papers' (``paper``).

``general`` is racing's generalisation tier (training on ``racing/Procedural-v1``,
docs/racing.md); a trainer without such a tier refuses it with a ``ConfigError``."""


@runtime_checkable
class Agent(Protocol):
    """What the evaluation loop needs of an agent: SB3's ``predict`` signature."""

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]:
        """Return ``(action, next_state)`` for one observation."""
        ...


Trainer = Callable[..., Any]
"""``train(env_id, seed, budget, out_dir) -> None``: writes a model into ``out_dir``;
``budget`` is one of :data:`BUDGETS`."""


def bound_trainer(recipe: Callable[..., Any], agent: str, where: str) -> Trainer:
    """The registry trainer of ``agent`` from a suite recipe ``recipe(agent, env_id, seed, budget, out_dir, progress)``.

    Args:
        recipe: a suite's ``train_agent`` function.
        agent: the agent name the trainer is bound to.
        where: the module documenting the recipe, for the trainer's docstring.
    """

    def train(env_id: str, seed: int, budget: str, out_dir: str | Path, progress: Any = None) -> Any:
        return recipe(agent, env_id, seed, budget, out_dir, progress)

    train.__name__ = "train_" + re.sub(r"\W", "_", agent)
    train.__doc__ = f"Train ``{agent}`` (see :mod:`{where}`)."
    return train


@dataclass(frozen=True)
class AgentSpec:
    """One registered agent.

    Attributes:
        name: the name users type, e.g. ``"expert-timid"``.
        factory: builds the agent. It is called with whichever of ``env_id``,
            ``model_dir``, ``seed`` and ``action_space`` it accepts as keywords.
        envs: ``fnmatch`` pattern of the env IDs this spec serves.
        train: optional trainer, ``train(env_id, seed, budget, out_dir)``. An agent
            with a trainer needs a ``model_dir`` to be built.
        description: one line shown by ``drivebench list``.
        needs: agents whose trained model the trainer reads (e.g. GAIL's demonstrations
            come from ``sac``): the runner trains the same env's and seed's cell of each
            first (or takes its published model) and passes their model directories to
            the trainer as ``inputs={name: path}``. A tuple, or ``needs(env_id, budget)``
            returning one where it depends on the budget (:meth:`needs_for`).
    """

    name: str
    factory: Callable[..., Any]
    envs: str = "*"
    train: Trainer | None = None
    description: str = ""
    needs: tuple[str, ...] | Callable[[str, str], tuple[str, ...]] = ()

    def needs_for(self, env_id: str, budget: str) -> tuple[str, ...]:
        """The agents whose models this agent's training on ``env_id`` at ``budget`` reads."""
        return tuple(self.needs(env_id, budget) if callable(self.needs) else self.needs)

    @property
    def trainable(self) -> bool:
        """Whether this agent must be trained before it can be evaluated."""
        return self.train is not None

    def supports(self, env_id: str) -> bool:
        """Whether this spec serves ``env_id``."""
        return fnmatch.fnmatchcase(env_id, self.envs)


_REGISTRY: dict[str, list[AgentSpec]] = {}
_loaded_entry_points = False


def register(
    name: str,
    factory: Callable[..., Any],
    *,
    envs: str = "*",
    train: Trainer | None = None,
    description: str = "",
    overwrite: bool = False,
    needs: tuple[str, ...] | Callable[[str, str], tuple[str, ...]] = (),
) -> AgentSpec:
    """Register an agent under ``name`` for the env IDs matching ``envs``.

    If ``factory`` is a class with a ``train`` attribute and ``train`` is not given,
    that attribute is the trainer. Registering the same spec twice is a no-op, so
    registration can live in a package ``__init__``.

    Args:
        name: agent name, unique per env pattern.
        factory: a class or callable that builds the agent (see :class:`AgentSpec`).
        envs: ``fnmatch`` pattern of supported env IDs, e.g. ``"racing/*"``.
        train: ``train(env_id, seed, budget, out_dir)``, for learned agents.
        description: one line for ``drivebench list``.
        overwrite: replace an existing, different spec of the same name and pattern.
        needs: agents whose trained models the trainer reads (see :class:`AgentSpec`).

    Returns:
        The registered spec.

    Raises:
        ValueError: a different agent is already registered under that name and
            pattern, and ``overwrite`` is false.
    """
    if train is None and inspect.isclass(factory) and callable(getattr(factory, "train", None)):
        train = factory.train
    if not description:
        doc = inspect.getdoc(factory) or ""
        description = doc.splitlines()[0] if doc else ""
    if needs and train is None:
        raise ValueError(f"agent {name!r} needs {needs!r} but has no trainer: only training reads other models")
    spec = AgentSpec(
        name=name,
        factory=factory,
        envs=envs,
        train=train,
        description=description,
        needs=needs if callable(needs) else tuple(needs),
    )
    specs = _REGISTRY.setdefault(name, [])
    for i, old in enumerate(specs):
        if old.envs != envs:
            continue
        if old.factory is factory and old.train is train and old.needs == spec.needs:
            return old
        if not overwrite:
            raise ValueError(
                f"agent {name!r} is already registered for envs {envs!r} "
                f"(factory {old.factory!r}); pass overwrite=True to replace it, or pick another name"
            )
        specs[i] = spec
        return spec
    specs.append(spec)
    return spec


def _load_entry_points() -> None:
    """Load the ``drivebench.agents`` entry points, once."""
    global _loaded_entry_points
    if _loaded_entry_points:
        return
    _loaded_entry_points = True
    for entry_point in metadata.entry_points(group=ENTRY_POINT_GROUP):
        loaded = entry_point.load()
        if callable(loaded) and not inspect.ismodule(loaded):
            loaded()


def load_plugins() -> None:
    """Import every suite's agents module and the ``drivebench.agents`` entry points."""
    for suite in plugins.suites():
        suite.load_agents()
    _load_entry_points()


def _load_for(env_id: str | None) -> None:
    """Import only what is needed to resolve agents for ``env_id``."""
    if env_id is None:
        load_plugins()
        return
    suite = plugins.suite_for(env_id)
    if suite is not None:
        suite.load_agents()
    _load_entry_points()


def available(env_id: str | None = None) -> list[str]:
    """Names of the registered agents, optionally only those serving ``env_id``."""
    _load_for(env_id)
    if env_id is None:
        return sorted(_REGISTRY)
    return sorted(n for n, specs in _REGISTRY.items() if any(s.supports(env_id) for s in specs))


def specs() -> list[AgentSpec]:
    """Every registered spec, for listings."""
    load_plugins()
    return [s for name in sorted(_REGISTRY) for s in _REGISTRY[name]]


def get(name: str, env_id: str) -> AgentSpec:
    """The spec of agent ``name`` on ``env_id``.

    Raises:
        UnknownAgentError: no agent of that name serves that env; the message lists
            the agents that do.
    """
    _load_for(env_id)
    for spec in _REGISTRY.get(name, []):
        if spec.supports(env_id):
            return spec
    known = ", ".join(available(env_id)) or "(none)"
    raise UnknownAgentError(
        f"no agent {name!r} is registered for env {env_id!r}. Agents for this env: {known}. "
        "Run `drivebench list` to see all agents, or register yours with benchmarks.agents.register()."
    )


def make(
    name: str,
    env_id: str,
    *,
    model_dir: str | Path | None = None,
    seed: int = 0,
    action_space: Any = None,
) -> Agent:
    """Build agent ``name`` for ``env_id``.

    Args:
        name: registered agent name.
        env_id: the env it will act in.
        model_dir: directory written by the agent's trainer; required for learned agents.
        seed: seed for any randomness inside the agent.
        action_space: the env's action space, for agents that need it (``random``).

    Raises:
        UnknownAgentError: no agent ``name`` serves ``env_id``.
        ModelFileError: a learned agent without ``model_dir``, or one that is not a
            directory or is empty (its factory refuses a directory without its model files).
    """
    spec = get(name, env_id)
    train_it = f"`drivebench train {env_id} --agent {name} --out DIR`"
    if spec.trainable and model_dir is None:
        raise ModelFileError(
            f"agent {name!r} is learned and needs a trained model: pass model_dir (CLI: --model DIR), made by {train_it}"
        )
    if spec.trainable:
        directory = Path(model_dir)
        if not directory.is_dir():
            what = "is a file, not a directory" if directory.exists() else "does not exist"
            raise ModelFileError(
                f"model directory {str(directory)!r} of agent {name!r} {what}; pass the DIR of {train_it}"
            )
        if not any(directory.iterdir()):
            raise ModelFileError(
                f"model directory {str(directory)!r} of agent {name!r} is empty: it holds no model; "
                f"train one into it with {train_it}"
            )
    offered: dict[str, Any] = {
        "env_id": env_id,
        "model_dir": Path(model_dir) if model_dir is not None else None,
        "seed": seed,
        "action_space": action_space,
    }
    return spec.factory(**accepted_kwargs(spec.factory, offered))


def accepted_kwargs(fn: Callable[..., Any], offered: dict[str, Any]) -> dict[str, Any]:
    """The subset of ``offered`` that ``fn`` accepts as keyword arguments.

    Args:
        fn: a callable (factory or trainer).
        offered: every keyword the caller can provide.

    Returns:
        ``offered`` restricted to ``fn``'s parameters (all of it if ``fn`` takes ``**kwargs``).
    """
    try:
        params = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return {}
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return offered
    return {k: v for k, v in offered.items() if k in params}


register("random", RandomAgent, envs="*", description="Uniform random actions (seeded).")
