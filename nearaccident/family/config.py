"""The family's config keys, their checks, and scenario data files.

A scenario is one YAML file under ``nearaccident/scenarios/``::

    id: nearaccident/HiddenIntent-v0      # the Gymnasium env ID it registers
    description: one line
    config:                               # keys of FAMILY_DEFAULTS; missing ones take the default
      ado_behaviours: {run: 0.5, yield: 0.5}
      ...

:func:`load_scenario` reads and checks one file (``nearaccident.family`` registers
every file's ``id``). Units are SI throughout.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from benchmarks.errors import ConfigError, DataFileError, brief
from nearaccident.env import RENDER_DEFAULTS
from nearaccident.family import SCENARIO_DIR
from nearaccident.family.behaviours import BEHAVIOURS
from nearaccident.family.routes import TURNS, geometry
from nearaccident.scenario import APPROACHES

FAMILY_DEFAULTS: dict[str, Any] = {
    # ego
    "ego_approach": "south",
    "ego_turn": "straight",  # "straight", "left" or "right": the ego's fixed route through the intersection
    "ego_start_distance": 55.0,  # [m] along its route before the reference point (the crossing centre)
    "ego_start_speed": 10.0,  # [m/s]
    "ego_speed_range": (0.0, 20.0),  # [m/s], hard clamp: no reversing
    "throttle_accel": 5.0,  # [m/s^2] per unit throttle
    "success_distance": 10.0,  # [m] past the crossing centre
    # [m]: the scripted modes plan to stop (and wait) this far before the conflict zone; where the view of
    # the ado's road opens only at the zone's edge (past a truck waiting to turn), a careful driver noses closer
    "ego_stop_buffer": 2.0,
    "max_steps": 200,  # policy steps before truncation
    "simulation_frequency": 40,  # [Hz]
    "policy_frequency": 10,  # [Hz]
    # score
    "collision_cost_s": 20.0,  # [s]: lambda of score = -time_s - lambda * collision
    # ado
    "ado_approach": "west",
    "ado_behaviours": {"run": 1.0},  # behaviour -> probability, drawn each episode
    "ado_speed_range": (8.0, 12.0),  # [m/s], drawn uniformly
    "ado_arrival_speed": 18.0,  # [m/s]: the ado is timed to meet an ego cruising at this speed
    "ado_arrival_offset_s": (-0.6, 0.4),  # [s]: ado arrival minus that ego's, drawn uniformly
    "ado_stop_distance": 9.0,  # [m]: a yielding ado's centre stops this far before the crossing centre
    "ado_yield_decel": 5.0,  # [m/s^2]: deceleration at which a yielding ado starts braking
    "ado_lane_offset": 0.0,  # [m]: the ado drives this far left of its lane centre (4: a wrong-way car in the ego's)
    # True: the ado's approach has a left-turn pocket. highway-env's incoming lane beside the centreline
    # becomes a left-turn lane (where a waiting truck stands) and the ado drives a through lane added one
    # lane width (4 m) outward, straight across (routes.pocket_network); a crossing ado only
    "ado_turn_pocket": False,
    "ado_start_gap": (15.0, 25.0),  # [m]: a lead ado starts this far ahead of the ego (centre to centre), drawn
    "ado_halt_at": (-10.0, 2.0),  # [m]: where a halting ado's centre stops, past the reference point, drawn
    "ado_halt_decel": 8.0,  # [m/s^2]: a halting ado brakes at least this hard
    "ado_halt_wait_s": (1.0, 3.0),  # [s]: how long a halted ado waits before it drives on, drawn
    "ado_resume_accel": 3.0,  # [m/s^2]: a halted ado's acceleration back to its speed
    "ado_swerve_early_at": (40.0, 50.0),  # [m] past the reference point (on the ego's far side): early swerve start
    "ado_swerve_late_at": (12.0, 20.0),  # [m] past the reference point: a late swerve's start, drawn
    "ado_swerve_length": 12.0,  # [m]: the ado moves back into its lane over this distance
    # perception
    "occluders": [],  # polygons, each a list of [x, y] vertices [m, world frame]
    "sensor_range": 100.0,  # [m]: farther ados are not seen
    "noise_position_m": 0.3,  # [m]: Gaussian sigma on the observed ado position
    "noise_speed_mps": 0.3,  # [m/s]: Gaussian sigma on the observed ado velocity
    "history": 5,  # frames stacked in the observation (H-ReIL: 5)
}
"""Every scenario key, with its default (a file sets the ones that differ)."""

_RANGE_KEYS = (
    "ego_speed_range",
    "ado_speed_range",
    "ado_arrival_offset_s",
    "ado_start_gap",
    "ado_halt_at",
    "ado_halt_wait_s",
    "ado_swerve_early_at",
    "ado_swerve_late_at",
)
_INT_KEYS = ("max_steps", "simulation_frequency", "policy_frequency", "history")
_STRING_KEYS = ("ego_approach", "ado_approach")
_BOOL_KEYS = ("ado_turn_pocket",)
_NONNEG_KEYS = (
    "noise_position_m",
    "noise_speed_mps",
    "collision_cost_s",
    "ego_start_speed",
    "ego_stop_buffer",
    "ado_lane_offset",
    "ado_resume_accel",
)
_POSITIVE_KEYS = (
    "ego_start_distance",
    "throttle_accel",
    "success_distance",
    "ado_arrival_speed",
    "ado_stop_distance",
    "ado_yield_decel",
    "ado_halt_decel",
    "ado_swerve_length",
    "sensor_range",
)
_SPECIAL_KEYS = ("ado_behaviours", "occluders")
_FILE_KEYS = ("id", "description", "config")
_ENV_ID = re.compile(r"^[A-Za-z0-9_]+/[A-Za-z0-9_]+-v[0-9]+$")
# highway-env's rendering keys: which type each must have
_RENDER_TYPES: dict[str, tuple[type, ...]] = {
    "screen_width": (int,),
    "screen_height": (int,),
    "scaling": (int, float),
    "show_trajectories": (bool,),
    "render_agent": (bool,),
    "offscreen_rendering": (bool, type(None)),
    "manual_control": (bool,),
    "real_time_rendering": (bool,),
    "neighbour_vehicles_connected_lanes": (bool,),
}


def allowed_keys() -> dict[str, Any]:
    """Every config key the family env accepts: the scenario keys, then highway-env's rendering keys."""
    return {**FAMILY_DEFAULTS, **RENDER_DEFAULTS}


def check_keys(config: dict[str, Any], where: str) -> None:
    """Raise :class:`ConfigError` naming any key of ``config`` that does not exist."""
    allowed = allowed_keys()
    unknown = sorted(set(config) - set(allowed), key=str)
    if unknown:
        near = {k: difflib.get_close_matches(str(k), list(allowed), n=1) for k in unknown}
        hint = "; ".join(f"did you mean {m[0]!r} for {k!r}?" for k, m in near.items() if m)
        raise ConfigError(
            f"unknown config key(s) {unknown} for {where}. {hint + ' ' if hint else ''}Allowed keys: {sorted(allowed)}"
        )


def _finite(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def validate(cfg: dict[str, Any]) -> None:
    """Type and range checks of a complete config; raise :class:`ConfigError` naming the key."""
    for key in _STRING_KEYS:
        if not isinstance(cfg[key], str) or cfg[key] not in APPROACHES:
            raise ConfigError(f"config {key}={cfg[key]!r} is not an approach; use one of {sorted(APPROACHES)}")
    if not isinstance(cfg["ego_turn"], str) or cfg["ego_turn"] not in TURNS:
        raise ConfigError(f"config ego_turn={cfg['ego_turn']!r} is not a turn; use one of {list(TURNS)}")
    for key in _RANGE_KEYS:
        value = cfg[key]
        if not (
            isinstance(value, list | tuple) and len(value) == 2 and all(map(_finite, value)) and value[0] <= value[1]
        ):
            raise ConfigError(
                f"config {key}={brief(value)} must be a (low, high) pair of finite numbers with low <= high"
            )
    for key, what in (("ado_halt_wait_s", "a wait [s]"), ("ado_start_gap", "a gap ahead of the ego [m]")):
        if cfg[key][0] < 0:
            raise ConfigError(f"config {key}={brief(cfg[key])} must start at >= 0: it is {what}")
    for key in _BOOL_KEYS:
        if not isinstance(cfg[key], bool):
            raise ConfigError(f"config {key}={cfg[key]!r} must be true or false")
    for key in _INT_KEYS:
        if not isinstance(cfg[key], int) or isinstance(cfg[key], bool) or cfg[key] < 1:
            raise ConfigError(f"config {key}={cfg[key]!r} must be a positive integer")
    if cfg["simulation_frequency"] % cfg["policy_frequency"]:
        raise ConfigError(
            f"simulation_frequency={cfg['simulation_frequency']} must be a multiple of "
            f"policy_frequency={cfg['policy_frequency']}"
        )
    for key in _NONNEG_KEYS:
        if not _finite(cfg[key]) or cfg[key] < 0:
            raise ConfigError(f"config {key}={cfg[key]!r} must be a finite number >= 0")
    for key in _POSITIVE_KEYS:
        if not _finite(cfg[key]) or cfg[key] <= 0:
            raise ConfigError(f"config {key}={cfg[key]!r} must be a finite number > 0")
    if cfg["ego_speed_range"][0] < 0 or cfg["ado_speed_range"][0] <= 0:
        raise ConfigError(
            f"config ego_speed_range={cfg['ego_speed_range']!r} must start at >= 0 (no reversing) and "
            f"ado_speed_range={cfg['ado_speed_range']!r} at > 0"
        )
    for key, types in _RENDER_TYPES.items():
        value = cfg.get(key)
        if key not in cfg or (isinstance(value, bool) and bool not in types) or not isinstance(value, types):
            names = " or ".join("null" if t is type(None) else t.__name__ for t in types)
            raise ConfigError(f"config {key}={brief(value)} must be of type {names} (a highway-env rendering key)")
    for key in ("screen_width", "screen_height", "scaling"):
        if not (_finite(cfg[key]) and cfg[key] > 0):
            raise ConfigError(f"config {key}={brief(cfg[key])} must be > 0")
    position = cfg.get("centering_position")
    if not (isinstance(position, list | tuple) and len(position) == 2 and all(map(_finite, position))):
        raise ConfigError(f"config centering_position={brief(position)} must be an [x, y] pair of finite numbers")
    behaviours = cfg["ado_behaviours"]
    if not isinstance(behaviours, dict) or not behaviours:
        raise ConfigError(f"config ado_behaviours={behaviours!r} must be a mapping behaviour -> probability")
    bad = sorted(set(behaviours) - set(BEHAVIOURS))
    if bad:
        raise ConfigError(f"config ado_behaviours has unknown behaviour(s) {bad}; use some of {list(BEHAVIOURS)}")
    probs = list(behaviours.values())
    if not all(_finite(p) and p >= 0 for p in probs) or abs(sum(probs) - 1.0) > 1e-9:
        raise ConfigError(f"config ado_behaviours={behaviours!r}: probabilities must be >= 0 and sum to 1")
    occluders = cfg["occluders"]
    if not isinstance(occluders, list | tuple):
        raise ConfigError(f"config occluders={occluders!r} must be a list of polygons ([[x, y], ...])")
    for i, poly in enumerate(occluders):
        ok = (
            isinstance(poly, list | tuple)
            and len(poly) >= 3
            and all(isinstance(v, list | tuple) and len(v) == 2 and all(map(_finite, v)) for v in poly)
        )
        if not ok:
            raise ConfigError(f"config occluders[{i}]={poly!r} must be a polygon: a list of >= 3 [x, y] vertices [m]")
    try:
        geometry(cfg)
    except ValueError as exc:
        raise ConfigError(f"config ado_approach={cfg['ado_approach']!r}: {exc}") from exc


@dataclass(frozen=True)
class Scenario:
    """One scenario file.

    Attributes:
        env_id: the Gymnasium ID it registers, e.g. ``"nearaccident/HiddenIntent-v0"``.
        description: one line.
        config: its config keys (the others take :data:`FAMILY_DEFAULTS`).
        path: the file.
    """

    env_id: str
    description: str
    config: dict[str, Any]
    path: Path


def load_scenario(path: str | Path) -> Scenario:
    """Read and check one scenario file.

    Raises:
        DataFileError: (a :class:`ConfigError`) missing or unparsable file, unknown
            top-level or config key, or a bad value; one line naming the file and the key.
    """
    path = Path(path)
    where = f"scenario file {path}"
    data = read_scenario_file(path)
    unknown = sorted(set(data) - set(_FILE_KEYS), key=str)
    if unknown:
        raise DataFileError(
            f"{where}: unknown top-level key(s) {unknown}; allowed: {list(_FILE_KEYS)} (env settings go under config:)"
        )
    env_id = data.get("id")
    if not isinstance(env_id, str) or not _ENV_ID.match(env_id):
        raise DataFileError(
            f"{where}: id = {brief(env_id)}; expected a Gymnasium env ID 'namespace/Name-v0', "
            "e.g. 'nearaccident/Merge-v0'; set the file's id: line"
        )
    description = data.get("description", "")
    if not isinstance(description, str):
        raise DataFileError(f"{where}: description = {brief(description)}; expected one line of text")
    config = data.get("config") or {}
    if not isinstance(config, dict):
        raise DataFileError(
            f"{where}: config = {brief(config)}; expected a mapping of config keys (e.g. ego_turn: left)"
        )
    try:
        check_keys(config, where)
        validate({**allowed_keys(), **config})
    except DataFileError:
        raise
    except ConfigError as exc:
        raise DataFileError(f"{where}: {exc}") from exc
    return Scenario(env_id, description, dict(config), path)


def read_scenario_file(path: str | Path) -> dict[str, Any]:
    """The parsed mapping of scenario file ``path``, unchecked beyond that.

    Raises:
        DataFileError: the file is missing, is not YAML, or does not hold a mapping.
    """
    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"scenario file {str(path)!r} does not exist; scenarios live in {SCENARIO_DIR}")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, yaml.YAMLError) as exc:
        problem = " ".join(str(exc).split())
        raise DataFileError(f"scenario file {path} is not valid YAML ({problem}); fix the file") from exc
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise DataFileError(
            f"scenario file {path} holds {brief(data)}; expected a mapping with keys {list(_FILE_KEYS)} "
            "(see nearaccident/scenarios/merge.yaml)"
        )
    return data


def env_config(env_id: str, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """The complete config of a registered family env ID (what its scripted agents read).

    Args:
        env_id: e.g. ``"nearaccident/HiddenIntent-v0"``.
        overrides: config keys passed to ``gymnasium.make`` on top of the scenario's.

    Raises:
        ConfigError: ``env_id`` is not a registered family scenario, or a key is unknown.
    """
    import gymnasium as gym

    spec = gym.registry.get(env_id)
    scenario = (spec.kwargs or {}).get("scenario") if spec is not None else None
    if scenario is None:
        raise ConfigError(
            f"{env_id!r} is not a registered near-accident family scenario; import nearaccident.family first"
        )
    overrides = dict(overrides or {})
    check_keys(overrides, env_id)
    cfg = {**allowed_keys(), **load_scenario(scenario).config, **overrides}
    validate(cfg)
    return cfg
