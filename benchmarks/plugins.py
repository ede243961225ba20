"""Suites announce themselves: the registry the core uses instead of naming any simulator.

A suite is a package that brings envs, agents, leaderboard metrics and a speed
benchmark. It describes them in one :class:`Suite` and registers it, either with an
entry point in the group ``drivebench.suites`` of its ``pyproject.toml``::

    [project.entry-points."drivebench.suites"]
    mysuite = "mysuite.suite:SUITE"    # the entry-point name is the suite's name

or in-process with :func:`register_suite`. ``drivebench list``, ``run``, ``eval`` and
``perf`` find every suite here (see docs/adding-a-suite.md).

Discovery is lazy: importing :mod:`benchmarks` loads no entry point, and loading one
imports only the object it names (a suite's ``suite.py`` should stay light: module
*names* of its envs, agents and perf, not the modules themselves).
"""

from __future__ import annotations

import importlib
import re
from dataclasses import dataclass
from importlib import metadata
from typing import Any

from benchmarks.errors import ConfigError, UnknownSuiteError
from benchmarks.metrics import MetricSpec

ENTRY_POINT_GROUP = "drivebench.suites"
_NAME = re.compile(r"[a-z][a-z0-9_-]*\Z")


@dataclass(frozen=True)
class Suite:
    """What one suite brings to drivebench.

    Attributes:
        name: the suite's name, as in ``drivebench perf NAME``; lower case,
            e.g. ``"nearaccident"``.
        env_prefix: the namespace of its env IDs, the part before ``/``
            (``"nearaccident"`` for ``nearaccident/Intersection-v0``). Every env
            ID with this prefix belongs to this suite.
        envs_module: module whose import registers the env IDs with Gymnasium
            (``None``: they are registered already).
        agents_module: module whose import registers the suite's agents with
            :func:`benchmarks.agents.register`; imported when an agent of one of
            its envs is looked up (``None``: the suite brings no agents).
        metrics: the leaderboard metrics of its envs (``None``: the generic ones,
            the rate of every outcome and ``mean_return``).
        perf: what ``drivebench perf NAME`` runs: the name of a module (or, for a
            suite registered in-process, any object) with ``add_arguments(parser)``
            and ``measure(args) -> benchmarks.perf.PerfResult``; the first line of its
            docstring is the subcommand's help (``None``: no perf command).
        description: one line for ``drivebench list``.
        report_module: module whose import registers the suite's ``drivebench report``
            sections with :func:`benchmarks.runner.report.section` (``None``: no sections).
    """

    name: str
    env_prefix: str
    envs_module: str | None = None
    agents_module: str | None = None
    metrics: MetricSpec | None = None
    perf: Any = None
    description: str = ""
    report_module: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ConfigError(
                f"suite name must be lower case letters, digits, '-' or '_', starting with a "
                f"letter (it names `drivebench perf NAME`); got {self.name!r}"
            )
        if not isinstance(self.env_prefix, str) or not self.env_prefix or "/" in self.env_prefix:
            raise ConfigError(
                f"suite {self.name!r}: env_prefix must be the part of its env IDs before '/', "
                f"e.g. 'mysuite' for 'mysuite/Env-v0'; got {self.env_prefix!r}"
            )
        for key in ("envs_module", "agents_module", "report_module"):
            value = getattr(self, key)
            if value is not None and (not isinstance(value, str) or not value):
                raise ConfigError(
                    f"suite {self.name!r}: {key} must be an importable module name such as "
                    f"'mysuite.agents', or None; got {value!r}"
                )
        if isinstance(self.perf, str) and not self.perf:
            raise ConfigError(f"suite {self.name!r}: perf must be a module name, an object, or None; got ''")
        if self.metrics is not None and not isinstance(self.metrics, MetricSpec):
            raise ConfigError(
                f"suite {self.name!r}: metrics must be a benchmarks.metrics.MetricSpec or None; "
                f"got {type(self.metrics).__name__}"
            )

    def owns(self, env_id: str) -> bool:
        """Whether ``env_id`` is one of this suite's envs (by its prefix)."""
        return env_id.split("/", 1)[0] == self.env_prefix

    def load_envs(self) -> None:
        """Import :attr:`envs_module`, which registers the env IDs."""
        if self.envs_module is not None:
            importlib.import_module(self.envs_module)

    def env_ids(self) -> list[str]:
        """The suite's registered env IDs, sorted."""
        import gymnasium as gym

        self.load_envs()
        return sorted(env_id for env_id in gym.registry if self.owns(env_id))

    def load_agents(self) -> None:
        """Import :attr:`agents_module`, which registers the suite's agents."""
        if self.agents_module is not None:
            importlib.import_module(self.agents_module)

    def load_report(self) -> None:
        """Import :attr:`report_module`, which registers the suite's report sections."""
        if self.report_module is not None:
            importlib.import_module(self.report_module)

    def load_perf(self) -> Any:
        """The object behind ``drivebench perf NAME`` (importing :attr:`perf` if it is a name).

        Raises:
            ConfigError: the suite has no perf command, or it lacks ``add_arguments``
                or ``measure``.
        """
        if self.perf is None:
            raise ConfigError(f"suite {self.name!r} has no perf command (its Suite.perf is None)")
        perf = importlib.import_module(self.perf) if isinstance(self.perf, str) else self.perf
        missing = [f for f in ("add_arguments", "measure") if not callable(getattr(perf, f, None))]
        if missing:
            raise ConfigError(
                f"suite {self.name!r}: its perf {self.perf!r} lacks {' and '.join(missing)}; "
                "it needs add_arguments(parser) and measure(args) -> benchmarks.perf.PerfResult"
            )
        return perf


_SUITES: dict[str, Suite] = {}
_discovered = False


def register_suite(suite: Suite, *, overwrite: bool = False) -> Suite:
    """Register ``suite``. Registering an equal suite again is a no-op.

    Args:
        suite: what the suite brings.
        overwrite: replace a different suite of the same name.

    Returns:
        The registered suite.

    Raises:
        ConfigError: ``suite`` is not a :class:`Suite`; or another suite has its name
            (and ``overwrite`` is false) or its env prefix.
    """
    if not isinstance(suite, Suite):
        raise ConfigError(f"register_suite needs a benchmarks.plugins.Suite, got {type(suite).__name__}: {suite!r}")
    old = _SUITES.get(suite.name)
    if old == suite:
        return old
    if old is not None and not overwrite:
        raise ConfigError(
            f"a different suite {suite.name!r} is already registered ({old!r}); "
            "pass overwrite=True to replace it, or pick another name"
        )
    for other in _SUITES.values():
        if other.name != suite.name and other.env_prefix == suite.env_prefix:
            raise ConfigError(
                f"suites {other.name!r} and {suite.name!r} both claim the env prefix "
                f"{suite.env_prefix!r}; each suite needs its own"
            )
    _SUITES[suite.name] = suite
    return suite


def unregister_suite(name: str) -> None:
    """Forget the suite ``name`` (for tests and notebooks); unknown names are ignored."""
    _SUITES.pop(name, None)


def _discover() -> None:
    """Register every suite named in the ``drivebench.suites`` entry points, once."""
    global _discovered
    if _discovered:
        return
    _discovered = True
    for entry_point in metadata.entry_points(group=ENTRY_POINT_GROUP):
        where = f"entry point {entry_point.name} = {entry_point.value!r} (group {ENTRY_POINT_GROUP})"
        try:
            suite = entry_point.load()
        except Exception as exc:
            raise ConfigError(
                f"{where} failed to load: {type(exc).__name__}: {exc}. "
                "Reinstall or uninstall the package that declares it."
            ) from exc
        if not isinstance(suite, Suite):
            raise ConfigError(f"{where} must name a benchmarks.plugins.Suite, got {type(suite).__name__}")
        if suite.name != entry_point.name:
            raise ConfigError(f"{where} names suite {suite.name!r}; the entry-point name must be the suite's name")
        register_suite(suite)


def suites() -> list[Suite]:
    """Every registered suite (entry points and :func:`register_suite`), by name."""
    _discover()
    return [_SUITES[name] for name in sorted(_SUITES)]


def get_suite(name: str) -> Suite:
    """The suite called ``name``.

    Raises:
        UnknownSuiteError: no suite has that name; the message lists those that do.
    """
    _discover()
    if name not in _SUITES:
        known = ", ".join(sorted(_SUITES)) or "(none: is drivebench installed with `pip install -e .`?)"
        raise UnknownSuiteError(f"unknown suite {name!r}. Registered suites: {known}")
    return _SUITES[name]


def suite_for(env_id: str) -> Suite | None:
    """The suite owning ``env_id`` (by its prefix), or ``None``."""
    _discover()
    for suite in _SUITES.values():
        if suite.owns(env_id):
            return suite
    return None


def metrics_for(env_id: str) -> MetricSpec | None:
    """The leaderboard metric spec of ``env_id``'s suite, or ``None`` for the generic metrics."""
    suite = suite_for(env_id)
    return suite.metrics if suite is not None else None
