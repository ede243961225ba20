"""The family's learned agents: registered for every scenario, trained end to end, saved and replayed, seeded apart."""

import numpy as np
import pytest
import torch

from benchmarks import agents
from benchmarks.evaluation import episode_seed as eval_episode_seed
from benchmarks.evaluation import evaluate
from benchmarks.runner.cells import EVAL_SEED_OFFSET
from nearaccident import FAMILY_ENV_IDS, coil, data
from nearaccident import training as learned
from nearaccident.data import FamilyDataConfig, collect
from nearaccident.family.experts import MODES
from nearaccident.training import ppo_seed

FAMILY_AGENTS = learned.agents_for("family")


def test_every_family_scenario_has_every_learned_agent():
    import nearaccident.agents  # noqa: F401

    for env_id in FAMILY_ENV_IDS:
        for name in FAMILY_AGENTS:
            spec = agents.get(name, env_id)
            assert spec.trainable, (name, env_id)
    # The seed scenario has the same names from the same recipe table (hrl every 0.5 s, hrl-1 every step), and no hrl-5.
    for name, interval in (("hrl", 5), ("hrl-1", 1)):
        assert agents.get(name, "nearaccident/Intersection-v0").trainable
        assert learned.recipe(name, "standard").interval == interval
    from benchmarks.errors import UnknownAgentError

    with pytest.raises(UnknownAgentError):
        agents.get("hrl-5", "nearaccident/Intersection-v0")


def test_recipes_follow_the_module_table():
    env_id = FAMILY_ENV_IDS[0]
    hrl, hrl1, ppo = (learned.recipe(a, "standard", env_id) for a in ("hrl", "hrl-1", "ppo"))
    assert hrl.interval == 5 and hrl1.interval == 1  # 0.5 s and 0.1 s at 10 Hz
    assert ppo.ppo.episodes == hrl.data.episodes + hrl.ppo.episodes  # the same total budget
    assert ppo.data.episodes == 0
    from benchmarks.errors import ConfigError

    with pytest.raises(ConfigError, match="hrl-5"):
        learned.recipe("hrl-5", "standard", env_id)
    with pytest.raises(ConfigError, match="budget"):
        learned.recipe("hrl", "huge", env_id)
    with pytest.raises(ConfigError, match="hrl-scratch"):
        learned.recipe("hrl-scratch", "standard", env_id)
    # One recipe table: where the seed's budget differs from the family's, it is a budget entry.
    assert learned.recipe("hrl", "standard").data.episodes == 600 and hrl.data.episodes == 200


@pytest.mark.parametrize("env_id", FAMILY_ENV_IDS)
def test_tiny_pipeline_trains_saves_loads_and_replays_on_every_scenario(env_id, tmp_path):
    """Every learned agent trains at the smoke budget; a reloaded model gives the same records twice."""
    cache = tmp_path / "cache"
    for name in FAMILY_AGENTS:
        out = tmp_path / name
        timings = learned.train_agent(name, env_id, 0, "smoke", out, cache_dir=cache)
        assert timings["total_s"] >= 0
        assert not list(out.glob("*.pkl")) and not list(out.glob("*.zip"))  # weights-only files
        runs = [evaluate(env_id, agents.make(name, env_id, model_dir=out, seed=0), 3, 10_000) for _ in range(2)]
        assert runs[0] == runs[1], name
        if name.startswith("hrl"):
            shares = [r["mode_share_timid"] + r["mode_share_aggressive"] for r in runs[0]]
            assert np.allclose(shares, 1.0)
    # The hierarchies, coil-* and bc share one dataset, and coil-* and hrl* one CoIL net.
    assert len([p for p in (cache / "expert_data").iterdir() if (p / "done").is_file()]) == 1
    assert len([p for p in (cache / "coil").iterdir() if (p / "done").is_file()]) == 1
    loaded = coil.load(tmp_path / "hrl")
    assert loaded.modes == MODES and loaded.obs_dim == 35


def test_coil_branches_differ_where_the_experts_disagree():
    env_id = "nearaccident/HiddenIntent-v0"
    dataset = collect(env_id, 5, FamilyDataConfig(episodes=16))
    net, _ = coil.train(dataset, coil.CoILConfig(max_epochs=12, patience=12), 5, n_modes=len(MODES))
    labels = dataset.arrays["actions_all"]
    gap = labels[:, 1] - labels[:, 0]  # aggressive - timid
    disagree = gap > 1.0  # e.g. timid brakes where aggressive drives on
    assert disagree.sum() >= 20
    with torch.no_grad():
        out = net.all_modes(torch.as_tensor(dataset.arrays["obs"][disagree])).numpy()
    assert np.mean(out[:, 1] - out[:, 0]) > 0.5


def test_training_and_evaluation_seeds_never_overlap():
    budget = learned.recipe("ppo", "paper", FAMILY_ENV_IDS[0])
    train_seeds = {data.episode_seed(s, i) for s in range(5) for i in range(budget.ppo.episodes)}
    train_seeds |= {ppo_seed(s, 0) for s in range(5)}
    train_seeds |= {learned.select_seed(s, i) for s in range(5) for i in range(budget.select_episodes)}
    eval_seeds = {eval_episode_seed(s + EVAL_SEED_OFFSET, j) for s in range(5) for j in range(200)}
    assert len(train_seeds) == 5 * budget.ppo.episodes + 5 + 5 * budget.select_episodes
    assert len(eval_seeds) == 5 * 200
    assert not train_seeds & eval_seeds
    # Data episodes do reset with these seeds.
    ds = collect(FAMILY_ENV_IDS[0], 3, FamilyDataConfig(episodes=2))
    assert ds.arrays["episode_seed"].tolist() == [data.episode_seed(3, i) for i in range(2)]
