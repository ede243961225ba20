"""The hierarchy's action-to-mode plumbing, and a tiny end-to-end hrl train."""

import numpy as np
import pytest
import yaml

from benchmarks import agents, envs
from benchmarks.errors import InvalidActionError
from benchmarks.evaluation import evaluate
from benchmarks.io import read_csv
from nearaccident.experts import MODES
from nearaccident.hierarchy import HRLAgent, ModeConditionedEnv, ModeSelectionEnv, action_to_mode

ENV = "nearaccident/Intersection-v0"


class Recorder:
    """Low level that records its modes and returns a mode-specific throttle."""

    THROTTLE = {0: -0.5, 1: 0.25, 2: 1.0}

    def __init__(self):
        self.calls = []

    def __call__(self, obs, mode):
        self.calls.append(mode)
        return self.THROTTLE[mode]


@pytest.mark.parametrize("interval", [1, 5])
def test_mode_action_drives_that_mode_for_interval_steps(interval):
    low = Recorder()
    env = ModeSelectionEnv(envs.make(ENV), low, interval=interval)
    assert env.action_space.n == 3
    obs, _ = env.reset(seed=0)
    speed0 = obs[1] * 20
    obs, reward, term, trunc, info = env.step(np.int64(0))  # timid: throttle -0.5 for `interval` steps
    assert low.calls == [0] * interval and info["mode"] == "timid" and info["low_level_steps"] == interval
    assert obs[1] * 20 == pytest.approx(speed0 - 2.5 * 0.1 * interval, abs=1e-4)
    obs, *_, info = env.step(np.array([2]))
    assert low.calls[interval:] == [2] * interval and info["mode"] == "aggressive"
    for bad in (3, -1, 1.5, np.array([0, 1])):
        with pytest.raises(InvalidActionError):
            env.step(bad)


def test_mode_counts_and_summed_reward():
    low = Recorder()
    env = ModeSelectionEnv(envs.make(ENV), low, interval=5)
    env.reset(seed=1)
    total, done, info = 0.0, False, {}
    while not done:
        _, r, term, trunc, info = env.step(2)
        total, done = total + r, term or trunc
    flat = envs.make(ENV)
    flat.reset(seed=1)
    flat_total, done = 0.0, False
    while not done:
        _, r, term, trunc, _ = flat.step(np.array([1.0], dtype=np.float32))
        flat_total, done = flat_total + r, term or trunc
    assert total == pytest.approx(flat_total)
    assert info["mode_counts"].tolist() == [0, 0, len(low.calls)]


def test_hrl_agent_rechooses_every_interval():
    class Cycle:
        def __init__(self):
            self.k = -1

        def predict(self, obs, deterministic=True):
            self.k += 1
            return np.array(self.k % 3), None

    low = Recorder()
    agent = HRLAgent(Cycle(), low, interval=2)
    for _ in range(6):
        agent.predict(np.zeros(4, dtype=np.float32))
    assert low.calls == [0, 0, 1, 1, 2, 2]
    assert agent.episode_metrics() == {f"mode_share_{m}": pytest.approx(1 / 3) for m in MODES}
    assert action_to_mode(np.array([2])) == 2


def test_mode_conditioned_env_appends_the_mode():
    env = ModeConditionedEnv(envs.make(ENV))
    obs, info = env.reset(seed=3)
    assert obs.shape == (7,) and obs[4:].sum() == 1 and MODES[int(np.argmax(obs[4:]))] == info["mode"]
    assert env.observation_space.contains(obs)


def test_tiny_hrl_train_runs_end_to_end(tmp_path):
    spec = agents.get("hrl", ENV)
    calls = []
    spec.train(env_id=ENV, seed=0, budget="smoke", out_dir=tmp_path, progress=lambda d, t, p: calls.append(p))
    for f in (
        "config.yaml",
        "expert_data.npz",
        "coil.safetensors",
        "coil_loss.csv",
        "policy.safetensors",
        "training_curve.csv",
        "timings.json",
    ):
        assert (tmp_path / f).is_file(), f
    cfg = yaml.safe_load((tmp_path / "config.yaml").read_text())
    assert cfg["budget"] == "smoke" and cfg["recipe"]["ppo"]["gae_lambda"] == 0.95
    assert cfg["recipe"]["ppo"]["ent_coef"] == 0.1 and cfg["recipe"]["ppo"]["n_steps"] == 200
    curve = read_csv(tmp_path / "training_curve.csv")
    assert len(curve) == 8 and {"return", "mean_return", "outcome", "mode_share_timid"} <= set(curve[0])
    returns = [float(r["return"]) for r in curve]
    assert float(curve[-1]["mean_return"]) == pytest.approx(np.mean(returns[-20:]))
    assert {"expert data", "coil", "ppo (modes)"} <= set(calls)
    agent = agents.make("hrl", ENV, model_dir=tmp_path)
    records = evaluate(ENV, agent, 3, seed=0)
    assert all(abs(sum(r[f"mode_share_{m}"] for m in MODES) - 1) < 1e-9 for r in records)
    # coil-* read the same directory's CoIL net.
    assert len(evaluate(ENV, agents.make("coil-timid", ENV, model_dir=tmp_path), 2, seed=0)) == 2


def test_hrl_evaluates_identically_before_and_after_save(tmp_path, monkeypatch):
    from benchmarks.learners import sb3
    from nearaccident import coil, training
    from nearaccident.hierarchy import HRLAgent

    kept = {}
    real_save_policy, real_coil_save = sb3.save_policy, coil.save

    def keep_policy(out, model, *args, **kwargs):
        kept["ppo"] = model
        return real_save_policy(out, model, *args, **kwargs)

    def keep_coil(out, net, *args, **kwargs):
        kept["coil"] = net
        return real_coil_save(out, net, *args, **kwargs)

    monkeypatch.setattr(sb3, "save_policy", keep_policy)
    monkeypatch.setattr(coil, "save", keep_coil)
    training.train_agent("hrl", ENV, 0, "smoke", tmp_path)
    in_memory = HRLAgent(kept["ppo"], kept["coil"].numpy_policy(), training.recipe("hrl", "smoke").interval)
    before = evaluate(ENV, in_memory, 4, seed=5)
    after = evaluate(ENV, agents.make("hrl", ENV, model_dir=tmp_path), 4, seed=5)
    assert before == after
