"""scripts/racing/publish_imitation.py: publishing the imitation retrain refuses an incomplete retrain
without touching anything, moves each old model to the history and puts the kept run in its place
(its published files only), and is idempotent."""

import importlib.util
import json
from pathlib import Path

import pytest

from benchmarks.io import read_csv

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("publish_imitation", ROOT / "scripts/racing/publish_imitation.py")
pub = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(pub)

AGENTS, SEEDS = ("sac-gail-0.1", "ppo-gail-bc-0.5"), (0, 1)


def _run(d: Path, tag: str, protocol: bool = True) -> None:
    d.mkdir(parents=True)
    for f in pub.PUBLISHED_FILES:
        (d / f).write_text(f"{tag} {f}\n")
    if protocol:
        (d / "protocol-summary.json").write_text("{}\n")
        (d / "protocol.csv").write_text("race\n")


@pytest.fixture
def dirs(tmp_path):
    from benchmarks.io import write_csv

    kept, published, history = tmp_path / "kept", tmp_path / "models", tmp_path / "history"
    rows = [{"env": env, "agent": a, "seed": s, "race_time_s": 100 + s} for env in (pub.ENV, "racing/Circuit-v0") for a in (*AGENTS, "sac") for s in SEEDS]  # fmt: skip  # noqa: E501
    write_csv(tmp_path / "runs.csv", rows)
    for a in AGENTS:
        for s in SEEDS:
            _run(kept / f"{a}_s{s}", "new")
            _run(published / f"{a}_s{s}", "old", protocol=False)
            (published / f"{a}_s{s}" / "policy.safetensors").write_text(f"old weights {a} {s}\n")
    _run(published / "sac_s0", "expert", protocol=False)  # not an imitation model: never touched
    return kept, published, history, tmp_path / "runs.csv"


def test_an_incomplete_retrain_is_refused_and_nothing_moves(dirs):
    kept, published, history, standard = dirs
    (kept / "ppo-gail-bc-0.5_s1" / "protocol-summary.json").unlink()  # trained, not raced yet
    with pytest.raises(pub.PublishError, match=r"1 of 4 runs .*ppo-gail-bc-0.5_s1\. Finish them"):
        pub.publish(kept, published, history, standard, AGENTS, SEEDS)
    assert not history.exists()
    assert (published / "sac-gail-0.1_s0" / "config.yaml").read_text() == "old config.yaml\n"


def test_publish_moves_the_old_models_to_history_copies_the_kept_runs_and_is_idempotent(dirs):
    kept, published, history, standard = dirs
    done = pub.publish(kept, published, history, standard, AGENTS, SEEDS)
    assert sum("old model moved" in line for line in done) == 4 and sum("published from" in line for line in done) == 4
    frozen = read_csv(history / "runs.csv")  # the old models' Oval rows only, before a merge replaces them
    assert sorted((r["agent"], r["seed"]) for r in frozen) == sorted((a, str(s)) for a in AGENTS for s in SEEDS)
    assert {r["env"] for r in frozen} == {pub.ENV}
    source = json.loads((history / "source.json").read_text())
    assert source["rows"] == len(frozen) and source["copied_from"].endswith("runs.csv") and "commit" in source["git"]
    for a in AGENTS:
        for s in SEEDS:
            run = f"{a}_s{s}"
            assert (history / "models" / run / "policy.safetensors").read_text() == f"old weights {a} {s}\n"
            assert sorted(p.name for p in (published / run).iterdir()) == sorted(pub.PUBLISHED_FILES)
            assert (published / run / "policy.safetensors").read_text() == "new policy.safetensors\n"
    assert (published / "sac_s0" / "config.yaml").read_text() == "expert config.yaml\n"
    assert not list(published.glob(".*.partial"))
    again = pub.publish(kept, published, history, standard, AGENTS, SEEDS)
    assert again == [f"{a}_s{s}: already published" for a in AGENTS for s in SEEDS]  # and runs.csv stays frozen
    assert read_csv(history / "runs.csv") == frozen
    assert (history / "models" / "sac-gail-0.1_s0" / "policy.safetensors").read_text() == "old weights sac-gail-0.1 0\n"


def test_freezing_refuses_a_standard_run_without_the_old_rows(dirs):
    kept, published, history, standard = dirs
    with pytest.raises(pub.PublishError, match=r"lacks racing/Oval-v0 rows of \['ppo-gail-9'\]"):
        pub.freeze_history(standard, history, (*AGENTS, "ppo-gail-9"))
    assert not history.exists()
    assert pub.freeze_history(standard, history, AGENTS).startswith("4 standard-run rows")
    assert pub.freeze_history(standard, history, AGENTS) is None  # frozen once: a later merge cannot refreeze it
