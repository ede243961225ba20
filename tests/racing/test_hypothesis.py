import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from matplotlib.path import Path as PolyPath

import racing
from racing.catalogue import TRACKS

EXTREME = st.sampled_from([-1.0, 0.0, 1.0])
ACTION = st.tuples(st.one_of(EXTREME, st.floats(-1, 1)), st.one_of(EXTREME, st.floats(-1, 1)))


def _crosses(p, q, segs):
    """Whether the moves p -> q (shape (N, 2)) cross any segment (shape (S, 4))."""
    a, b = segs[None, :, :2], segs[None, :, 2:]
    p, q = p[:, None, :], q[:, None, :]

    def orient(u, v, w):
        return np.sign(
            (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])
        )

    return ((orient(p, q, a) * orient(p, q, b) < 0) & (orient(a, b, p) * orient(a, b, q) < 0)).any(axis=1)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**16),
    track=st.sampled_from(TRACKS),
    plan=st.lists(st.tuples(st.lists(ACTION, min_size=5, max_size=5), st.integers(5, 40)), min_size=3, max_size=8),
)
def test_cars_never_tunnel_and_observations_stay_finite(seed, track, plan):
    env = racing.parallel_env(track=track, max_steps=400)
    obs, _ = env.reset(seed=seed)
    segs = env.track.static_segments()[0]
    outer = PolyPath(env.track.outer_border)
    buildings = [PolyPath(b.corners()) for b in env.track.buildings]
    space = env.observation_space("car_0")
    prev = env.world.state()[:, :2]
    for actions, repeat in plan:
        for _ in range(repeat):
            if not env.agents:
                return
            resets = env.resets.copy()
            obs, rew, *_ = env.step({a: np.array(actions[env._index[a]], dtype=np.float32) for a in env.agents})
            for a, o in obs.items():
                assert np.all(np.isfinite(o)) and space.contains(o), a
                assert np.isfinite(rew[a])
            cur = env.world.state()[:, :2]
            moved = env.world.active & (env.resets == resets)  # pit resets teleport: not a crossing
            assert not _crosses(prev[moved], cur[moved], segs).any(), "a car crossed a wall"
            assert outer.contains_points(cur[env.world.active]).all(), "a car left the track"
            for b in buildings:
                assert not b.contains_points(cur[env.world.active]).any(), "a car is inside a building"
            prev = cur


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6), min_radius=st.sampled_from([18.0, 25.0, 40.0]), buildings=st.integers(0, 4))
def test_every_generated_track_is_valid(seed, min_radius, buildings):
    from racing.trackgen import TrackParams, border_crossings, generate_track, track_data

    data = track_data(seed, min_radius=min_radius, buildings=buildings)
    t = generate_track(seed, min_radius=min_radius, buildings=buildings)
    p = TrackParams()
    assert sum(c[2] for c in data["recipe"] if c[0] == "A") == pytest.approx(360.0)  # closed, counter-clockwise
    assert all(c[1] >= min_radius for c in data["recipe"] if c[0] == "A")  # the curvature bound
    assert p.min_length <= t.length <= p.max_length
    assert border_crossings(t) == 0
    assert len(t.buildings) <= buildings and len(t.grid_slots) == 5 and len(t.pit_slots) == 5
    assert [c.index for c in t.checkpoints] == list(range(len(t.checkpoints)))
    assert all(a.s < b.s for a, b in zip(t.checkpoints, t.checkpoints[1:], strict=False))
    infield = PolyPath(t.infield)
    assert all(infield.contains_points(b.corners()).all() for b in t.buildings)
    pit = t.project(t.pit_slots[:, :2])
    assert np.all(pit[:, 1] < -t.half_width[0])
