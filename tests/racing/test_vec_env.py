import numpy as np
import pytest

import racing
from benchmarks.errors import ConfigError, InvalidActionError
from racing.heuristic import HeuristicDriver
from tests.racing.helpers import launch


@pytest.fixture(params=[True, False], ids=["shared-space", "per-race"])
def vec_env(request):
    """racing.vec_env with the races in one shared space, and with one world per race: the same contract."""

    def make(**kwargs):
        return racing.vec_env(shared_space=request.param, **kwargs)

    return make


def test_one_slot_per_car_over_independent_races(vec_env):
    venv = vec_env(num_races=2, max_steps=50)
    assert venv.num_envs == 10
    obs = venv.reset()
    assert obs.shape == (10, 44) and obs.dtype == np.float32
    assert venv.observation_space.shape == (44,) and venv.action_space.shape == (2,)
    obs, rew, done, infos = venv.step(np.zeros((10, 2), dtype=np.float32))
    assert rew.shape == (10,) and done.shape == (10,)
    assert [i["race"] for i in infos] == [0] * 5 + [1] * 5 and [i["car"] for i in infos] == list(range(5)) * 2


def test_time_limit_is_a_truncation_for_sb3(vec_env):
    venv = vec_env(num_races=1, max_steps=3)
    venv.reset()
    throttle = np.tile([0.0, 1.0], (5, 1))  # the cars move, so a terminal observation is never a fresh start's
    for _ in range(2):
        _, _, done, _ = venv.step(throttle)
        assert not done.any()
    obs, _, done, infos = venv.step(throttle)
    assert done.all()
    assert all(i["TimeLimit.truncated"] for i in infos)
    assert all(i["terminal_observation"].shape == (44,) for i in infos)
    terminal = np.stack([i["terminal_observation"] for i in infos])
    assert (terminal[:, 34] > 0).all() and (obs[:, 34] == 0).all()  # moving at the limit; at rest on the new grid


def _finish_car0(venv):
    race = venv.races[0]
    cps = race.track.checkpoints
    launch(race, 0, -4.0)
    for _ in range(3):
        venv.step(np.zeros((venv.num_envs, 2)))
    for k in range(1, len(cps)):
        launch(race, 0, cps[k].s - 4.0)
        for _ in range(3):
            venv.step(np.zeros((venv.num_envs, 2)))
    launch(race, 0, -4.0)
    for _ in range(3):
        out = venv.step(np.zeros((venv.num_envs, 2)))
        if out[2][0]:
            return out
    raise AssertionError("car 0 did not finish")


def test_reset_race_ends_the_race_when_one_car_finishes(vec_env):
    venv = vec_env(num_races=1, laps=1)
    venv.reset()
    obs, rew, done, infos = _finish_car0(venv)
    assert done.all()
    assert infos[0]["TimeLimit.truncated"] is False  # the finisher: a true termination
    assert all(i["TimeLimit.truncated"] for i in infos[1:])  # the others: cut, bootstrapped
    assert not any(i["parked"] for i in infos)
    assert venv.races[0].agents == venv.races[0].possible_agents  # a new race is on


def test_park_mode_flags_parked_slots_with_zero_reward(vec_env):
    venv = vec_env(num_races=1, laps=1, on_finish="park", max_steps=400)
    venv.reset()
    obs, rew, done, infos = _finish_car0(venv)
    assert done[0] and not done[1:].any()
    frozen = obs[0].copy()
    obs, rew, done, infos = venv.step(np.ones((5, 2)))
    assert infos[0]["parked"] and rew[0] == 0.0 and not done[0]
    assert np.array_equal(obs[0], frozen)
    assert not any(i["parked"] for i in infos[1:])


def test_bad_vec_actions_and_config(vec_env):
    venv = vec_env(num_races=1)
    venv.reset()
    bad = np.zeros((5, 2))
    bad[3, 1] = np.nan
    with pytest.raises(InvalidActionError, match="slot 3"):
        venv.step(bad)
    with pytest.raises(InvalidActionError, match="shape"):
        venv.step(np.zeros((4, 2)))
    with pytest.raises(ConfigError, match="on_finish"):
        vec_env(num_races=1, on_finish="respawn")
    with pytest.raises(ConfigError, match="infos must be one of.*'at_ends'.*got 'sometimes'"):
        vec_env(num_races=1, infos="sometimes")


@pytest.mark.parametrize("on_finish", ["reset_race", "park"])
def test_infos_at_ends_only_drops_the_race_infos_of_slots_that_are_not_done(vec_env, on_finish):
    driver = HeuristicDriver()
    full, lean = (vec_env(num_races=2, laps=1, max_steps=560, on_finish=on_finish, infos=i) for i in ("every_step", "at_ends"))  # fmt: skip
    for venv in (full, lean):
        venv.seed(3)
    obs_f, obs_l = full.reset(), lean.reset()
    ends = 0
    for _ in range(620):
        actions = driver.predict(obs_f)[0]
        obs_f, rew_f, done_f, info_f = full.step(actions)
        obs_l, rew_l, done_l, info_l = lean.step(actions)
        assert np.array_equal(obs_f, obs_l) and np.array_equal(rew_f, rew_l) and np.array_equal(done_f, done_l)
        for k, (a, b) in enumerate(zip(info_f, info_l, strict=True)):
            if done_f[k] or a["parked"]:
                assert a.keys() == b.keys() and all(np.array_equal(a[key], b[key]) for key in a)
            else:
                assert b == {"parked": False, "race": k // 5, "car": k % 5} and "laps" in a
        ends += int(done_f.sum())
    assert ends >= 10  # finishes and time limits both happened


def test_seeded_vec_env_is_reproducible_and_heuristic_scores(vec_env):
    def run():
        venv = vec_env(num_races=2, max_steps=400)
        venv.seed(5)
        obs = venv.reset()
        driver = HeuristicDriver()
        total = np.zeros(10)
        for _ in range(300):
            obs, rew, _, _ = venv.step(driver.predict(obs)[0])
            total += rew
        return obs, total

    (o1, t1), (o2, t2) = run(), run()
    assert np.array_equal(o1, o2) and np.array_equal(t1, t2)
    assert (t1 > 2.0).all()  # 15 s in, every car has collected checkpoint rewards


def test_sb3_ppo_trains_on_it(vec_env):
    from stable_baselines3 import PPO

    venv = vec_env(num_races=1, max_steps=100)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=80, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=320)
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (5, 2)
