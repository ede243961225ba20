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


def draw(runs: list[Path], png: Path) -> list[str]:
    """Draw the panels of ``runs`` into ``png``; returns one summary line per run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(PANELS), figsize=(4.6 * len(PANELS), 3.8))
    lines = []
    for k, run in enumerate(runs):
        c = curve(run)
        steps = [t / 1e3 for t in c["timesteps"]]
        color = f"C{k % 10}"
        for ax, (_, keys) in zip(axes, PANELS, strict=True):
            for j, key in enumerate(keys):
                ax.plot(
                    steps, c[key], color=color, ls="-" if j == 0 else "--", lw=1.2, label=run.name if j == 0 else None
                )
        last = {key: c[key][-1] for _, keys in PANELS for key in keys}
        lines.append(
            f"{run.name}: {int(c['timesteps'][-1])} steps, {int(c['gail_updates'][-1])} discriminator updates; "
            + ", ".join(f"{key.removeprefix('gail_')} {v:.3f}" for key, v in last.items())
        )
    for ax, (title, _) in zip(axes, PANELS, strict=True):
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("training steps [thousands]")
        ax.grid(alpha=0.3)
        if title in CHANCE:
            ax.axhline(CHANCE[title], color="0.5", lw=0.8, ls=":")
        else:
            ax.axhline(0.0, color="0.5", lw=0.8, ls=":")
    axes[0].legend(fontsize=7)
    fig.suptitle(
        "The fixed GAIL discriminator over training (solid: expert samples, dashed: policy samples; dotted: chance)"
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
