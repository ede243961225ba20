"""The compiled single passes of a race step equal the calls they replaced, bit for bit.

A race step checks the actions in one call (:func:`racing.config.check_actions`), then after
the physics projects the cars, pays progress and runs the timers in one
(:meth:`racing.race.RaceState.advance`), and builds every observation in one
(:meth:`racing.observation.Observer.observe`). Each is compared here with the separate
functions that remain public (:func:`racing.config.check_action`,
:meth:`racing.track.Track.project`, the progress formula, :func:`racing.race.timers`,
:func:`racing.sensors.lidar`, :meth:`racing.observation.Observer.vector`). The recorded
rollouts of ``test_reference.py`` check the whole step.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

import racing
from benchmarks.errors import InvalidActionError
from racing.config import check_action, check_actions
from racing.race import timers
from racing.rewards import MAX_PROGRESS_SPEED, progress_term
from racing.sensors import lidar

AGENTS = [f"car_{i}" for i in range(5)]
INDEX = {a: i for i, a in enumerate(AGENTS)}


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.uint8)


def test_batched_action_check_equals_one_check_per_action():
    rng = np.random.default_rng(0)
    for k in range(600):
        live = AGENTS if k % 2 else [a for a in AGENTS if rng.random() < 0.7]
        kind = k % 4
        actions = {}
        for a in live:
            value = rng.normal(0.0, 1.5, 2)
            value[rng.random(2) < 0.1] = -0.0
            actions[a] = (
                value.astype(np.float32)
                if kind == 0
                else value
                if kind == 1
                else value.astype(np.float16)
                if kind == 2
                else value.tolist()
            )
        steer, throttle = check_actions(actions, live, INDEX, 5)
        want = np.zeros((2, 5))
        for a, value in actions.items():
            want[:, INDEX[a]] = check_action(a, value)
        assert np.array_equal(_bits(steer), _bits(want[0])) and np.array_equal(_bits(throttle), _bits(want[1]))
        assert steer.dtype == np.float64 and steer.flags.c_contiguous and throttle.flags.c_contiguous


@pytest.mark.parametrize("bad", [np.array([np.nan, 0.0], np.float32), np.array([0.0, -np.inf]), [0.1, float("nan")]])
def test_batched_action_check_still_names_a_non_finite_action(bad):
    actions = {a: np.zeros(2, np.float32) for a in AGENTS}
    actions["car_3"] = bad
    with pytest.raises(InvalidActionError, match="car_3.*finite"):
        check_actions(actions, AGENTS, INDEX, 5)


def test_progress_term_equals_its_formula():
    def formula(s_new, s_old, length, active, per_m, dt):  # the numpy expression of before 2026-12-17
        ds = (s_new - s_old + length / 2) % length - length / 2
        ds = np.where(np.abs(ds) <= MAX_PROGRESS_SPEED * dt, ds, 0.0)
        return np.where(active, ds * per_m, 0.0)

    rng = np.random.default_rng(1)
    for length in (838.0, np.array([838.0, 411.3, 838.0, 500.0, 123.4])):
        for _ in range(2000):
            s_old = rng.uniform(-50.0, 900.0, 5)
            s_new = s_old + rng.normal(0.0, 3.0, 5) * rng.choice([1.0, 40.0], 5)
            active = rng.random(5) < 0.8
            got = progress_term(s_new, s_old, length, active, 0.1, 0.05)
            assert np.array_equal(_bits(np.zeros(5) + got), _bits(np.zeros(5) + formula(s_new, s_old, length, active, 0.1, 0.05)))  # fmt: skip


def _race_in_progress(**kwargs):
    env = racing.parallel_env(max_steps=10**6, **kwargs)
    env.reset(seed=2)
    rng = np.random.default_rng(2)
    for _ in range(150):
        env.step({a: np.array([rng.uniform(-1, 1), 1.0], np.float32) for a in env.agents})
    return env


@pytest.mark.parametrize("version", ["v0", "v1"])
def test_one_call_observation_equals_lidar_and_vector(version):
    env = _race_in_progress(observation=version)
    env.world.park(4)  # a parked car: seen by nobody, sees nothing
    w, ob, cfg = env.world, env._observer, env.config
    state, proj = w.state(), env.track.project(w.state()[:, :2])
    rays = lidar(state[:, :3], ob._static_segments, env.car.length, env.car.width, w.active, cfg.obstacle_range, cfg.car_range)  # fmt: skip
    want = np.concatenate([rays, ob.vector(state, proj)], axis=1)
    got = ob.observe(w, state, proj, np.random.default_rng(0))
    assert got.dtype == np.float32 and np.array_equal(_bits(got), _bits(want))
    assert np.all(got[4, :34] == 1.0)


def test_advance_equals_projection_progress_and_timers():
    env = _race_in_progress(rewards={"progress_per_m": 0.1})
    w, race, cfg, rw = env.world, env.race_state, env.config, env.reward_config
    prev_s = env._proj[:, 0].copy()
    env.step({a: np.array([0.8, 1.0], np.float32) for a in env.agents})  # moves the cars on from prev_s
    state = w.state()
    theirs = copy.deepcopy(race)
    terms = {"progress": np.zeros(5), "infield": np.zeros(5)}
    proj, to_reset, n_reset = race.advance(state, w, prev_s, terms, env.dt)

    want_proj = env.track.project(state[:, :2])
    want_progress = progress_term(want_proj[:, 0], prev_s, env.track.length, w.active, 0.1, env.dt)
    infield = np.zeros(5)
    inside, want_reset = timers(
        state, w.active, w.infield_count, theirs._in_infield, w.contact_active, theirs._spin, theirs._stuck,
        theirs.infield_time, infield, env.dt, cfg.spin_yaw_rate, cfg.spin_time, cfg.stuck_speed, cfg.stuck_time,
        rw.infield, rw.infield_per_s,
    )  # fmt: skip
    assert np.array_equal(_bits(proj), _bits(want_proj))
    assert np.array_equal(_bits(terms["progress"]), _bits(np.zeros(5) + want_progress)) and terms["progress"].any()
    assert np.array_equal(_bits(terms["infield"]), _bits(infield))
    assert np.array_equal(to_reset, want_reset) and n_reset == int(want_reset.sum())
    assert np.array_equal(race._in_infield, inside)
    for name in ("_spin", "_stuck", "infield_time"):
        assert np.array_equal(_bits(getattr(race, name)), _bits(getattr(theirs, name)))
