import numpy as np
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
