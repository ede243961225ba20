"""scripts/racing/protocol_kept.sh, which races the imitation retrain's kept runs with the protocol, run
against a stub racer: shards race every run exactly once between them, RUNS restricts the runs, TRACK
picks the track and the output names, a raced run is skipped, and a failed race leaves nothing behind."""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "racing" / "protocol_kept.sh"

# Stands in for the venv's python: `-m racing.protocol AGENT ...` logs its arguments, writes the per-race
# CSV it is given and prints a summary (or fails, for a run named in FAIL); `-c` runs the real interpreter.
STUB = textwrap.dedent(
    """\
    #!/usr/bin/env bash
    if [[ $1 == -m ]]; then
        echo "$*" >> "$RACED_LOG"
        agent=$3 csv=
        while [[ $# -gt 0 ]]; do
            case $1 in --csv) csv=$2; shift;; esac
            shift
        done
        [[ " ${FAIL:-} " == *" $agent "* ]] && exit 3
        echo race > "$csv"
        echo '{"races": 20}'
    else
        exec "{python}" "$@"
    fi
    """
).replace("{python}", sys.executable)
RUNS = ("ppo-gail-0.1_s0", "ppo-gail-0.1_s1", "ppo-offset-0.1_s0", "sac-gail-0.5_s2", "sac_s0")


@pytest.fixture
def keep(tmp_path):
    """Five kept runs; ``ppo-offset-0.1_s0`` never finished a selection race, so it is raced last."""
    for run in RUNS:
        d = tmp_path / "keep" / run
        d.mkdir(parents=True)
        (d / "policy.safetensors").write_text("x")
        dnf = 5.0 if "offset" in run else 0.0
        (d / "selection.json").write_text(json.dumps({"checkpoints": [{"dnf": dnf}]}))
    stub = tmp_path / "python"
    stub.write_text(STUB)
    stub.chmod(0o755)
    env = dict(os.environ, KEEP=str(tmp_path / "keep"), PY=str(stub), RACED_LOG=str(tmp_path / "raced.log"))
    return tmp_path, env


def _run(env, **extra):
    return subprocess.run(["bash", str(SCRIPT)], env={**env, **extra}, capture_output=True, text=True, timeout=60)


def _raced(tmp_path):
    log = tmp_path / "raced.log"
    return [line.split() for line in log.read_text().splitlines()] if log.exists() else []


def test_two_shards_race_every_run_once_on_the_oval(keep):
    tmp_path, env = keep
    results = [_run(env, SHARD=f"{i}/2") for i in range(2)]
    assert [r.returncode for r in results] == [0, 0], [r.stdout + r.stderr for r in results]
    raced = _raced(tmp_path)
    agents_seeds = sorted((args[2], args[args.index("--seed") + 1]) for args in raced)
    assert agents_seeds == sorted((r.rsplit("_s", 1)[0], str(10000 + int(r.rsplit("_s", 1)[1]))) for r in RUNS)
    assert all(args[args.index("--track") + 1] == "oval" for args in raced)
    for run in RUNS:
        assert (tmp_path / "keep" / run / "protocol.csv").read_text() == "race\n"
        assert json.loads((tmp_path / "keep" / run / "protocol-summary.json").read_text()) == {"races": 20}
    again = _run(env)
    assert again.returncode == 0 and again.stdout.count("skip") == len(RUNS)
    assert len(_raced(tmp_path)) == len(RUNS)


def test_track_and_runs_pick_the_track_the_outputs_and_the_runs(keep):
    tmp_path, env = keep
    result = _run(env, TRACK="circuit", RUNS="*-gail-*")
    assert result.returncode == 0, result.stdout + result.stderr
    gail = [r for r in RUNS if "-gail-" in r]
    assert sorted(args[2] for args in _raced(tmp_path)) == sorted(r.rsplit("_s", 1)[0] for r in gail)
    assert all(args[args.index("--track") + 1] == "circuit" for args in _raced(tmp_path))
    for run in RUNS:
        d = tmp_path / "keep" / run
        assert (d / "protocol-circuit-summary.json").is_file() == (run in gail)
        assert not (d / "protocol-summary.json").exists()  # the oval's outputs are another file


def test_a_failed_race_leaves_no_output_and_fails_the_script(keep):
    tmp_path, env = keep
    result = _run(env, FAIL="sac-gail-0.5")
    assert result.returncode != 0 and "FAILED sac-gail-0.5_s2" in result.stdout
    d = tmp_path / "keep" / "sac-gail-0.5_s2"
    assert sorted(p.name for p in d.iterdir()) == ["policy.safetensors", "selection.json"]
    assert (tmp_path / "keep" / "sac_s0" / "protocol-summary.json").is_file()
