"""python -m racing.fig6: the paper's Fig. 6 from published models' training curves."""

import numpy as np
import pytest

from benchmarks.errors import ConfigError
from benchmarks.io import write_csv
from racing import fig6


def test_the_mean_curve_covers_only_the_steps_every_seed_reached():
    a = [{"timesteps": "0", "mean_laps": "0"}, {"timesteps": "100", "mean_laps": "2"}]
    b = [
        {"timesteps": "0", "mean_laps": "1"},
        {"timesteps": "50", "mean_laps": "2"},
        {"timesteps": "60", "mean_laps": "nan"},
    ]
    x, y = fig6.mean_curve([a, b], "mean_laps", points=3)
    assert x.tolist() == [0.0, 25.0, 50.0]
    assert np.allclose(y, [(0 + 1) / 2, (0.5 + 1.5) / 2, (1 + 2) / 2])


def test_it_draws_three_figures_from_a_models_directory(tmp_path):
    for agent, seed in (("sac", 0), ("sac", 1), ("ppo-gail-0.1", 0)):
        rows = [{"timesteps": t, "mean_return": t / 10, "mean_episode_length": 100, "mean_laps": t / 1e3} for t in (0, 500, 1000)]  # fmt: skip
        write_csv(tmp_path / "models" / f"{agent}_s{seed}" / "training_curve.csv", rows)
    fig6.main(["--models", str(tmp_path / "models"), "--out", str(tmp_path / "out")])
    for _, name in fig6.PANELS:
        assert (tmp_path / "out" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ConfigError, match="no <agent>_s<seed>/training_curve.csv"):
        fig6.curves(tmp_path / "out")
