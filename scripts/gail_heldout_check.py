"""The discriminator's held-out check of issue 20: does it tell demonstrations from an untrained policy?

Records ``--demo-steps`` car-steps of demonstrations from ``--expert`` (default the
published ``sac_s0``), collects as many car-steps of a fresh (untrained) PPO policy on
the training races of ``ppo.yaml``, then trains one discriminator per penalty variant
for ``--updates`` minibatches (the rest of ``gail`` as the production config) and
reports, on the held-out tenth of each side: the final training loss, the mean GAIL
reward ``-log(1 - sigma(D))`` on expert and on policy samples, the accuracy and the
logit gap. Run::

    nice -n 10 .venv/bin/python scripts/gail_heldout_check.py --out runs/gail-check.json
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from benchmarks.learners.gail import GailConfig, GailTrainer
from racing import demos, training

ENV = "racing/Oval-v0"
VARIANTS = {  # name: gail overrides on the production config
    "old: zero-centred on the logit, weight 10, with actions": {
        "penalty": "logit-zero-centred",
        "gradient_penalty": 10.0,
        "use_actions": True,
    },
    "zero-centred on the logit, weight 0.1, with actions": {
        "penalty": "logit-zero-centred",
        "gradient_penalty": 0.1,
        "use_actions": True,
    },
    "new: one-centred on sigma(D), weight 10, states only (production)": {},
    "one-centred on sigma(D), weight 10, with actions": {"use_actions": True},
}


def policy_samples(steps: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``steps`` car-steps of a fresh PPO policy (stochastic actions) on ppo.yaml's training races: raw obs, actions."""
    run = training.build(training.load_config("ppo", "standard"), ENV, seed)
    norm, model = run.norm, run.model
    obs = norm.reset()
    rows_o, rows_a, n = [], [], 0
    while n < steps:
        raw = norm.get_original_obs()
        act, _ = model.predict(obs, deterministic=False)
        rows_o.append(raw.copy())
        rows_a.append(np.clip(act, -1, 1).astype(np.float32))
        n += len(raw)
        obs, *_ = norm.step(act)
    norm.close()
    return np.concatenate(rows_o)[:steps], np.concatenate(rows_a)[:steps]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--expert", default="docs/results/racing/models/sac_s{seed}")
    p.add_argument("--demo-steps", type=int, default=20_000)
    p.add_argument("--updates", type=int, default=1500)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=None, help="write the table as JSON here too")
    a = p.parse_args()
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    d = demos.record(ENV, a.demo_steps, seed=a.seed, model_dir=demos.expert_source(a.expert, a.seed))
    po, pa = policy_samples(a.demo_steps, a.seed)
    cut = len(po) - len(po) // 10  # the policy's held-out tenth
    print(
        f"data: {len(d.observations)} demo and {len(po)} policy car-steps in {time.perf_counter() - t0:.0f} s",
        flush=True,
    )
    prod = training.load_config("ppo-gail-0.1", "standard")["gail"]
    results = []
    for name, over in VARIANTS.items():
        cfg = GailConfig.from_dict({**prod, **over})
        trainer = GailTrainer(d.observations, d.actions, cfg, seed=a.seed)
        t1 = time.perf_counter()
        losses = [trainer.update(po[:cut], pa[:cut], rounds=1) for _ in range(a.updates)]
        held = trainer.heldout(po[cut:], pa[cut:])
        row = {"variant": name, "final_loss": float(np.mean(losses[-50:])), **held, "seconds": time.perf_counter() - t1}
        results.append(row)
        print(json.dumps(row), flush=True)
    print("\n| variant | final loss (mean of last 50) | reward on expert | reward on policy | accuracy | logit gap |")
    print("|---|---|---|---|---|---|")
    for r in results:
        print(
            f"| {r['variant']} | {r['final_loss']:.3f} | {r['heldout_expert_reward']:.3f} | {r['heldout_policy_reward']:.3f} "
            f"| {r['heldout_accuracy']:.3f} | {r['heldout_logit_gap']:.2f} |"
        )
    if a.out:
        with open(a.out, "w") as f:
            json.dump({"args": vars(a), "results": results}, f, indent=1)


if __name__ == "__main__":
    main()
