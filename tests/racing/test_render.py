import gymnasium as gym
import numpy as np

import racing


def test_rgb_array_frames_are_real_images_headless():
    env = racing.parallel_env(render_mode="rgb_array", render_rays=True)
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 10.0  # not a black frame (highway-env issue #384)
    env.step({a: np.array([0.0, 1.0]) for a in env.agents})
    assert not np.array_equal(env.render(), frame)  # cars moved, rays drawn
    env.close()


def test_gym_view_renders_and_human_mode_runs_headless():
    env = gym.make("racing/Circuit-v0", render_mode="rgb_array")
    env.reset(seed=0)
    assert env.render().std() > 10.0
    human = racing.parallel_env(render_mode="human")
    human.reset(seed=0)
    assert human.render() is None
    human.close()


def test_play_mode_runs_headless():
    from racing.play import main

    assert main(["--laps", "1", "--max-steps", "5", "--num-agents", "2"]) == 0


def test_play_mode_on_a_generated_track_file_and_seed(tmp_path):
    from racing.play import main
    from racing.trackgen import main as trackgen

    path = tmp_path / "t.json"
    assert trackgen(["--seed", "7", "--out", str(path)]) == 0
    try:
        assert main(["--track", str(path), "--laps", "1", "--max-steps", "5", "--num-agents", "2"]) == 0
    finally:
        gym.registry.pop("racing/T-v0", None)  # other tests list the registered envs
        gym.registry.pop("racing/T-v1", None)
    assert main(["--track-seed", "3", "--laps", "1", "--max-steps", "5", "--num-agents", "2"]) == 0


def test_generated_track_renders():
    env = racing.parallel_env(track=racing.generate_track(11), render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.std() > 10.0
    env.close()
