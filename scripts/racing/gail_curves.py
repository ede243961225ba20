"""The fixed GAIL discriminator over training (issue 20): one line per run, from its ``training_curve.csv``.

    .venv/bin/python scripts/racing/gail_curves.py [RUN_DIR ...] [--out docs/results/racing/gail-discriminator.png]

With no RUN_DIR it draws every GAIL run kept by ``scripts/retrain_imitation.sh``
(``results-artefacts/racing/imitation-v2/*gail*_s*``). Four panels against training
steps, each point a checkpoint of the curve (``benchmarks.learners.gail`` logs them):

- the mean of D = sigmoid(logit) on the expert's and on the policy's samples of the
  discriminator's last training batches (solid: expert, dashed: policy);
- the same on held-out samples: demonstrations never trained on, and the policy's
  newest samples before the discriminator sees them;
- the held-out accuracy (a sample counted right when D > 0.5 for the expert's, < 0.5
  for the policy's);
- the held-out logit gap: mean logit on expert samples minus mean logit on policy ones.

A discriminator at chance sits at D = 0.5, accuracy 0.5 and a gap of 0. It prints, per
run, the last checkpoint's values.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
KEPT = ROOT / "results-artefacts" / "racing" / "imitation-v2"
PANELS = (
    ("D on the training batches", ("gail_expert_d", "gail_policy_d")),
    ("D on held-out samples", ("gail_heldout_expert_d", "gail_heldout_policy_d")),
    ("held-out accuracy", ("gail_heldout_accuracy",)),
    ("held-out logit gap (expert - policy)", ("gail_heldout_logit_gap",)),
)
CHANCE = {"D on the training batches": 0.5, "D on held-out samples": 0.5, "held-out accuracy": 0.5}


def curve(run: Path) -> dict[str, list[float]]:
    """The run's training curve as columns of floats (empty cells are NaN)."""
    with (run / "training_curve.csv").open() as f:
        rows = list(csv.DictReader(f))
    if not rows or "gail_heldout_accuracy" not in rows[0]:
        raise SystemExit(f"{run}/training_curve.csv has no discriminator diagnostics: not a fixed-GAIL run")
    return {k: [float(r[k]) if r[k] not in ("", None) else math.nan for r in rows] for k in rows[0]}


def _shade(color: str, seed: int) -> tuple[float, ...]:
    """``color`` lightened towards white by seed (0 darkest), so one variant's seeds share a hue."""
    from matplotlib.colors import to_rgb

    t = (0.0, 0.4, 0.65)[seed % 3]
    return tuple(c + (1.0 - c) * t for c in to_rgb(color))


def draw(runs: list[Path], png: Path) -> list[str]:
    """Draw the panels of ``runs`` into ``png``, PPO's runs in one row and SAC's in another (their budgets
    differ tenfold); a colour per variant, its seeds from dark (0) to light (2). Returns one summary line per run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = [(algo, [r for r in runs if r.name.startswith(algo)]) for algo in ("ppo", "sac")]
    groups = [(algo, rs) for algo, rs in groups if rs] or [("", runs)]
    fig, axes = plt.subplots(len(groups), len(PANELS), figsize=(4.6 * len(PANELS), 3.6 * len(groups)), squeeze=False)
    lines = []
    for row, (algo, group) in zip(axes, groups, strict=True):
        variants = sorted({run.name.rpartition("_s")[0] for run in group})
        for run in group:
            variant, _, seed = run.name.rpartition("_s")
            c = curve(run)
            steps = [t / 1e3 for t in c["timesteps"]]
            color = _shade(f"C{variants.index(variant) % 10}", int(seed) if seed.isdigit() else 0)
            for ax, (_, keys) in zip(row, PANELS, strict=True):
                for j, key in enumerate(keys):
                    ax.plot(
                        steps,
                        c[key],
                        color=color,
                        ls="-" if j == 0 else "--",
                        lw=1.1,
                        label=run.name if j == 0 else None,
                    )
            last = {key: c[key][-1] for _, keys in PANELS for key in keys}
            lines.append(
                f"{run.name}: {int(c['timesteps'][-1])} steps, {int(c['gail_updates'][-1])} discriminator updates; "
                + ", ".join(f"{key.removeprefix('gail_')} {v:.3f}" for key, v in last.items())
            )
        for ax, (title, _) in zip(row, PANELS, strict=True):
            ax.set_title(f"{algo.upper()}: {title}" if algo else title, fontsize=10)
            ax.set_xlabel("training steps [thousands]")
            ax.grid(alpha=0.3)
            ax.axhline(CHANCE.get(title, 0.0), color="0.5", lw=0.8, ls=":")
        row[0].legend(fontsize=6.5, ncol=2 if len(group) > 8 else 1)
    fig.suptitle(
        "The fixed GAIL discriminator over training (solid: expert samples, dashed: policy samples; dotted: chance; "
        "a colour per variant, seeds 0-2 dark to light)"
    )
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=80)
    plt.close(fig)
    return lines


def main(argv: list[str] | None = None) -> None:
    """Draw the kept (or given) GAIL runs and print their last checkpoints."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="*", type=Path, help="run directories (default: every kept GAIL run)")
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "results" / "racing" / "gail-discriminator.png")
    a = p.parse_args(argv)
    runs = a.runs or sorted(d for d in KEPT.glob("*gail*_s*") if (d / "training_curve.csv").is_file())
    if not runs:
        raise SystemExit(f"no GAIL run with a training_curve.csv under {KEPT}")
    for line in draw(runs, a.out):
        print(line)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
