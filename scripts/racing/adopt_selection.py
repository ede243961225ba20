"""Fill a fresh ``--models`` directory with the runs whose training checkpoint selection leaves unchanged.

``python scripts/racing/adopt_selection.py`` (from the repo root), before
``python -m racing.experiments ... --models runs/racing-selected``.

The standard budget now keeps the best checkpoint on held-out races (``select`` in
racing/configs/sac.yaml and ppo.yaml). Training itself did not change, and it is
reproducible: the sac and ppo retrains of ``scripts/racing/long.py`` are bit-identical to Table
I's models, every tensor. So a run only needs retraining when its inputs changed:

- ``sac``: the runs of ``runs/sacsel`` (``long.py SEED 300000 runs/sacsel/sac_sSEED 25000``)
  already have the standard budget's 25 k checkpoints; they are re-selected here.
- ``ppo``: the retrains of ``runs/sacsel`` (``python -m racing.training ppo --budget standard``,
  bit-identical to Table I's) have the 100 k checkpoints; Table I's final model joins them
  as a candidate, as :func:`racing.training.train_agent` does.
- ``ppo-gail*`` of a seed whose ``sac`` kept its final model (seed 1): the demonstrations
  recorded from the selected ``sac`` must be array-identical to Table I's, which this
  checks by recording them again; then training is identical too and only selection runs.
  (The ``sac-gail*`` runs checkpointed every 50 k, not 25 k, so they are retrained.)

Every adopted run must have exactly the candidate checkpoints the standard budget races,
and gets the config.yaml the standard budget writes today, after checking
that its old config differs only in ``checkpoint_every`` and ``select``; its timings.json
keeps the original training times, adds ``select_s``, and names where it came from. A
plain ``racing.experiments`` run from scratch gives the same models, only slower.
"""

from __future__ import annotations

import json
import shutil
import sys
import time
from pathlib import Path

import numpy as np
import torch
import yaml

from benchmarks.io import atomic_write_json, atomic_write_text
from benchmarks.learners.modelio import code_version
from racing import demos as demo_lib
from racing import training

ENV = "racing/Oval-v0"
TABLE1 = Path("runs/racing-standard")
SACSEL = Path("runs/sacsel")
OUT = Path("runs/racing-selected")
IGNORED = {"checkpoint_every", "select"}  # what the selection change added to the standard budget


def _check_config(old: dict, agent: str) -> dict:
    new = training.load_config(agent, "standard")
    strip = lambda c: {k: v for k, v in c.items() if k not in IGNORED}  # noqa: E731
    old_cfg = json.loads(json.dumps(old["config"]))
    if old_cfg.get("demos"):
        new["demos"]["source"] = old_cfg["demos"].pop("source")
        new_cmp = {**strip(new), "demos": {k: v for k, v in new["demos"].items() if k != "source"}}
    else:
        new_cmp = strip(new)
    if strip(old_cfg) != new_cmp:
        sys.exit(f"{agent}: the old config differs beyond {sorted(IGNORED)}; retrain it")
    return new


def _same_tensors(a: Path, b: Path) -> bool:
    """Every tensor that both files hold is equal, and only critics are missing from one."""
    from safetensors.torch import load_file

    ta, tb = load_file(str(a)), load_file(str(b))
    # snapshots keep only what inference needs; SAC's final model also has its critics
    if any(".critic" not in k for k in set(ta) ^ set(tb)):
        return False
    return all(torch.equal(ta[k], tb[k]) for k in set(ta) & set(tb))


def adopt(agent: str, seed: int, src: Path, *, timings_from: Path, demos_source: str | None = None) -> None:
    dst = OUT / f"{agent}_s{seed}"
    if (dst / "selection.json").is_file() and json.loads((dst / "timings.json").read_text()).get("adopted_from"):
        print(f"{dst}: already adopted", flush=True)
        return
    if src.resolve() != dst.resolve():
        if dst.exists():
            shutil.rmtree(dst)
        shutil.copytree(src, dst)
    old = yaml.safe_load((timings_from / "config.yaml").read_text())
    cfg = _check_config(old, agent)
    if demos_source is not None:
        cfg["demos"]["source"] = demos_source
        meta = json.loads((dst / "demos.json").read_text())
        atomic_write_json(dst / "demos.json", {**meta, "source": demos_source})
    final = int(json.loads((timings_from / "timings.json").read_text())["timesteps"])
    ck = dst / "checkpoints" / f"{final:09d}"
    if not ck.is_dir():  # the final model is a candidate too (train_agent does the same)
        ck.mkdir(parents=True)
        for f in ("policy.safetensors", "policy.json"):
            shutil.copy2(timings_from / f, ck / f)
    if not _same_tensors(ck / "policy.safetensors", timings_from / "policy.safetensors"):
        sys.exit(f"{ck}: not Table I's final model")
    every, start = int(cfg["checkpoint_every"]), int(cfg["select"]["from_timesteps"])
    expected = {t for t in range(every, final + 1, every) if t >= start} | {final}  # what train_agent would race
    have = {int(c.name) for c in (dst / "checkpoints").iterdir() if c.is_dir() and int(c.name) >= start}
    if have != expected:
        sys.exit(f"{dst}: candidates {sorted(have)}, but the standard budget races {sorted(expected)}; retrain it")
    t0 = time.perf_counter()
    chosen = training.select_checkpoint(ENV, seed, dst, cfg["select"])
    select_s = time.perf_counter() - t0
    doc = {**old, "code_version": code_version(), "config": cfg}
    atomic_write_text(dst / "config.yaml", yaml.safe_dump(doc, sort_keys=False))
    timings = json.loads((timings_from / "timings.json").read_text())
    timings.update(
        {
            "select_s": select_s,
            "selected_timesteps": chosen["selected_timesteps"],
            "total_s": timings["total_s"] + select_s,
            "adopted_from": {"run": str(src), "training_timings": str(timings_from / "timings.json")},
        }
    )
    atomic_write_json(dst / "timings.json", timings)
    print(f"{dst}: selected {chosen['selected_timesteps']} in {select_s:.0f} s", flush=True)


def main() -> None:
    torch.set_num_threads(1)
    OUT.mkdir(parents=True, exist_ok=True)
    for seed in (0, 1, 2):
        src = OUT / f"sac_s{seed}" if (OUT / f"sac_s{seed}").is_dir() else SACSEL / f"sac_s{seed}"
        if not _same_tensors(
            src / "checkpoints" / "000300000" / "policy.safetensors", TABLE1 / f"sac_s{seed}" / "policy.safetensors"
        ):
            sys.exit(f"{src}: its 300 k checkpoint is not Table I's sac model")
        adopt("sac", seed, src, timings_from=TABLE1 / f"sac_s{seed}")
    for seed in (0, 1, 2):  # runs/sacsel's retrains have the checkpoints; Table I's ppo runs kept none
        adopt("ppo", seed, SACSEL / f"ppo_s{seed}", timings_from=TABLE1 / f"ppo_s{seed}")
    for seed in (0, 1, 2):
        sac = OUT / f"sac_s{seed}"
        if json.loads((sac / "selection.json").read_text())["selected_timesteps"] != 300_000:
            continue  # a different sac expert: its imitation runs are retrained
        recorded: dict[int, demo_lib.Demos] = {}
        for agent in ("ppo-gail-0.1", "ppo-gail-0.5", "ppo-gail-bc-0.1", "ppo-gail-bc-0.5"):
            old = demo_lib.load(TABLE1 / f"{agent}_s{seed}" / "demos")
            steps = int(training.load_config(agent, "standard")["demos"]["steps"])
            if steps not in recorded:
                recorded[steps] = demo_lib.record(ENV, steps, seed=seed, model_dir=sac)
            new = recorded[steps]
            if not (np.array_equal(old.observations, new.observations) and np.array_equal(old.actions, new.actions)):
                print(f"{agent}_s{seed}: demonstrations differ; left for the pipeline to retrain", flush=True)
                continue
            adopt(
                agent,
                seed,
                TABLE1 / f"{agent}_s{seed}",
                timings_from=TABLE1 / f"{agent}_s{seed}",
                demos_source=str(sac),
            )


if __name__ == "__main__":
    main()
