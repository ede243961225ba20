"""Draw generated tracks as one figure: ``python -m racing.trackgen_gallery``.

Writes docs/results/racing/tracks/gallery.png (seeds 0-11 by default): the asphalt,
the outer wall, the inner walls, the pit lane, the buildings and the start line of
each track, all at the same scale.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from racing.trackgen import generate_track  # noqa: E402

OUT = Path("docs/results/racing/tracks/gallery.png")
"""The default ``--out``, relative to the working directory (the repository root)."""


def draw(ax: plt.Axes, seed: int) -> None:
    """One track on ``ax``."""
    t = generate_track(seed)
    outer = t.outer_border
    ax.add_patch(Polygon(outer, closed=True, facecolor="#969690", edgecolor="black", lw=0.8))
    ax.add_patch(Polygon(t.infield, closed=True, facecolor="#55a050", edgecolor="none"))
    asphalt_out = t.centreline + np.stack([np.sin(t.headings), -np.cos(t.headings)], axis=1) * t.half_width[:, None]
    ax.add_patch(Polygon(asphalt_out, closed=True, facecolor="none", edgecolor="#46464b", lw=0.3))
    for zone in t.pit_zone:
        ax.add_patch(Polygon(zone, closed=True, facecolor="#505a8c", edgecolor="none"))
    for line in t.inner_borders:
        ax.plot(line[:, 0], line[:, 1], color="#e63c3c", lw=1.0)
    for b in t.buildings:
        ax.add_patch(Polygon(b.corners(), closed=True, facecolor="#966e50", edgecolor="black", lw=0.4))
    ax.plot(*np.vstack([t.centreline, t.centreline[:1]]).T, color="white", lw=0.4, ls=(0, (4, 4)))
    start = t.checkpoints[0].corners()
    ax.plot(*start[[0, 3]].T, color="white", lw=2.0)
    ax.set_title(f"seed {seed}: {t.length:.0f} m, {len(t.buildings)} buildings", fontsize=8)
    ax.set_aspect("equal")
    ax.axis("off")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(12)))
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    cols = 4
    rows = -(-len(args.seeds) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.0 * rows))
    span = 0.0
    for ax, seed in zip(axes.flat, args.seeds, strict=False):
        draw(ax, seed)
        ax.autoscale_view()
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        span = max(span, x1 - x0, y1 - y0)
    for ax in axes.flat[: len(args.seeds)]:  # one scale for all: the largest track fills its panel
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        ax.set_xlim(cx - span / 2, cx + span / 2)
        ax.set_ylim(cy - span / 2, cy + span / 2)
    for ax in axes.flat[len(args.seeds) :]:
        ax.axis("off")
    fig.suptitle("racing.generate_track(seed), default parameters; start line white, inner walls red, pit lane blue")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(args.out)


if __name__ == "__main__":
    main()
