"""The oracle plans over the env's exact model, never collides, and no scripted agent is faster."""

import numpy as np
import pytest

from benchmarks import agents
from benchmarks.evaluation import evaluate
from nearaccident.oracle import Oracle, PlannerConfig, rollout

ENV = "nearaccident/Intersection-v0"


def _env_outcome(seed, throttle):
    from benchmarks import envs

    env = envs.make(ENV)
    obs, info = env.reset(seed=seed)
    done, steps = False, 0
    while not done:
        obs, _, term, trunc, info = env.step(np.array([throttle], dtype=np.float32))
        done, steps = term or trunc, steps + 1
    start = env.unwrapped
    env.close()
    return info["outcome"], steps, start


@pytest.mark.parametrize("throttle", [1.0, 0.0, 0.4, -0.1])
def test_model_reproduces_the_env_collision_test(throttle):
    """The planner's rollout (no safety margin) predicts the env's outcome, and the step of a success, exactly.

    Independent of the planner: the truth is the env's own run of the same throttle.
    Over 1,200 such episodes (6 throttles x 200 seeds) they never disagreed, so any
    disagreement fails (a collision predicted where highway-env's round pre-check saw
    none would be a conservative error, but it is still an error of the model).
    """
    cfg = PlannerConfig.from_config(None, safety_margin=0.0)
    from benchmarks import envs

    env = envs.make(ENV)
    predicted, actual = [], []
    for s in range(40):
        obs, info = env.reset(seed=1000 + s)
        ego_pos, ego_speed, ado_pos, ado_speed = info["ego_pos"], info["ego_speed"], info["ado_pos"], info["ado_speed"]
        done, steps = False, 0
        while not done:
            obs, _, term, trunc, info = env.step(np.array([throttle], dtype=np.float32))
            done, steps = term or trunc, steps + 1
        success, collided, _ = rollout(np.full((1, 200), throttle), ego_pos, ego_speed, ado_pos, ado_speed, cfg)
        if collided[0]:
            predicted.append(("collision", None))
        elif success[0]:
            predicted.append(("success", int(success[0])))
        else:
            predicted.append(("timeout", None))
        actual.append((info["outcome"], steps if info["outcome"] == "success" else None))
    env.close()
    assert predicted == actual
    if throttle in (1.0, 0.0):  # these throttles collide in some of the 40 episodes: the check is not vacuous
        assert ("collision", None) in actual


def test_oracle_never_collides_and_no_scripted_agent_is_faster():
    episodes = 150
    oracle = evaluate(ENV, Oracle(), episodes, seed=11)
    assert all(r["outcome"] == "success" for r in oracle)
    t_oracle = np.array([r["time_s"] for r in oracle])
    for name in ("full-throttle", "coast", "expert-timid", "expert-normal", "expert-aggressive", "expert-switch"):
        recs = evaluate(ENV, agents.make(name, ENV, seed=0), episodes, seed=11)
        t = np.array([r["time_s"] for r in recs])
        ok = np.array([r["outcome"] == "success" for r in recs])
        # Per episode: whenever the agent succeeds, the oracle was at least as fast.
        assert np.all(t_oracle[ok] <= t[ok] + 1e-9), name
        # And on average over all episodes, failures counted at their end time or the 20 s limit.
        assert t_oracle.mean() <= np.where(ok, t, 20.0).mean() + 1e-9, name


def test_oracle_replans_when_started_off_its_plan():
    from benchmarks import envs

    env = envs.make(ENV)
    obs, _ = env.reset(seed=5)
    for _ in range(8):  # drive somewhere the oracle did not plan
        obs, *_ = env.step(np.array([-1.0], dtype=np.float32))
    oracle = Oracle()
    done, info = False, {}
    while not done:
        action, _ = oracle.predict(obs)
        obs, _, term, trunc, info = env.step(action)
        done = term or trunc
    env.close()
    assert info["outcome"] == "success"
