"""scripts/retrain_imitation.sh, the resumable chain behind the imitation retrain, run against a stub
trainer: chains started at the same instant on the same seeds train every run exactly once, a run
another live process holds is skipped and trained once that holder is gone, and a kept run is not
trained again."""

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "retrain_imitation.sh"
AGENTS = 12  # the chain's ORDER

# Stands in for the venv's python: `-m racing.training` writes the files a finished run has (after a
# short sleep, so chains overlap) and logs which process trained which run; `-c` with export_inference
# copies the policy; any other `-c` runs the real interpreter.
STUB = textwrap.dedent(
    """\
    #!/usr/bin/env bash
    if [[ $1 == -m ]]; then
        out= seed=
        agent=$3
        while [[ $# -gt 0 ]]; do
            case $1 in --out) out=$2; shift;; --seed) seed=$2; shift;; esac
            shift
        done
        mkdir -p "$out"
        sleep 0.2
        for f in policy.json policy.safetensors selection.json config.yaml training_curve.csv; do echo x > "$out/$f"; done
        echo '{"learn_s": 60, "total_s": 61, "selected_timesteps": 1}' > "$out/timings.json"
        echo "${agent}_s${seed} $PPID" >> "$TRAINED_LOG"
    elif [[ $2 == *export_inference* ]]; then
        cp "$3"/policy.json "$3"/policy.safetensors "$4"/
    else
        exec "{python}" "$@"
    fi
    """
).replace("{python}", sys.executable)


@pytest.fixture
def chain_env(tmp_path):
    stub = tmp_path / "python"
    stub.write_text(STUB)
    stub.chmod(0o755)
    env = dict(
        os.environ,
        OUT=str(tmp_path / "out"),
        KEEP=str(tmp_path / "keep"),
        PY=str(stub),
        TRAINED_LOG=str(tmp_path / "trained.log"),
    )
    return tmp_path, env


def _trained(tmp_path):
    log = tmp_path / "trained.log"
    return [line.split()[0] for line in log.read_text().splitlines()] if log.exists() else []


def test_two_chains_started_together_train_each_run_once(chain_env):
    tmp_path, env = chain_env
    env["SEEDS"] = "0 1"
    chains = [subprocess.Popen(["bash", str(SCRIPT)], env=env, stdout=subprocess.PIPE, text=True) for _ in range(2)]
    logs = [c.communicate(timeout=120)[0] for c in chains]
    assert [c.returncode for c in chains] == [0, 0], logs
    trained = _trained(tmp_path)
    assert len(trained) == 2 * AGENTS and len(set(trained)) == 2 * AGENTS, logs
    assert all("another chain is on it" in log or "train" in log for log in logs)
    assert sum(log.count(" train ") for log in logs) == 2 * AGENTS
    kept = sorted(p.name for p in (tmp_path / "keep").iterdir())
    assert kept == sorted(set(trained))
    assert all((tmp_path / "keep" / run / "policy.safetensors").is_file() for run in kept)


def test_a_held_run_is_skipped_then_trained_once_its_holder_is_gone_and_kept_runs_are_not_retrained(chain_env):
    tmp_path, env = chain_env
    env["SEEDS"] = "0"
    locks = tmp_path / "out" / "locks"
    locks.mkdir(parents=True)
    holder = subprocess.Popen(["flock", "-n", "-o", str(locks / "sac-gail-0.1_s0.lock"), "sleep", "60"])
    try:
        deadline = time.monotonic() + 10
        while subprocess.run(["flock", "-n", str(locks / "sac-gail-0.1_s0.lock"), "true"]).returncode == 0:
            assert time.monotonic() < deadline, "the holder never took its lock"
            time.sleep(0.05)
        first = subprocess.run(["bash", str(SCRIPT)], env=env, capture_output=True, text=True, timeout=120)
    finally:
        holder.kill()
        holder.wait()
    assert first.returncode == 0, first.stdout + first.stderr
    assert "skip sac-gail-0.1_s0 (another chain is on it)" in first.stdout
    assert sorted(_trained(tmp_path)) == sorted(set(_trained(tmp_path)))
    assert "sac-gail-0.1_s0" not in _trained(tmp_path) and len(_trained(tmp_path)) == AGENTS - 1

    again = subprocess.run(["bash", str(SCRIPT)], env=env, capture_output=True, text=True, timeout=120)
    assert again.returncode == 0, again.stdout + again.stderr
    assert _trained(tmp_path).count("sac-gail-0.1_s0") == 1 and len(_trained(tmp_path)) == AGENTS
    assert again.stdout.count("(finished, kept in") == AGENTS - 1


def test_agents_picks_the_runs_a_chain_trains(chain_env):
    tmp_path, env = chain_env
    env.update(SEEDS="0 2", AGENTS="ppo sac")  # the baselines, retrained with the variants' code
    result = subprocess.run(["bash", str(SCRIPT)], env=env, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    assert _trained(tmp_path) == ["ppo_s0", "sac_s0", "ppo_s2", "sac_s2"]
    assert sorted(p.name for p in (tmp_path / "keep").iterdir()) == ["ppo_s0", "ppo_s2", "sac_s0", "sac_s2"]
