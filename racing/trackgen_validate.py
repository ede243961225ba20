"""Validate the track generator: ``python -m racing.trackgen_validate [--seeds 0 200] [--shapes basic|full]``.

For every seed of the range, this

1. times :func:`racing.generate_track` three times (after one warm-up call that
   compiles the numba kernels): the medians of the wall-clock and of the process's
   CPU time are the track's cost (on a shared machine the wall clock also counts
   the time other processes hold the cores; the CPU time does not);
2. checks, with its own numpy segment test (not the generator's numba one), that no
   border crosses itself or another: the centreline, the outer wall, the infield
   edge, each inner wall and each building;
3. races the ``heuristic`` on it with the paper's protocol settings: 5 cars, 5 laps,
   0.5 m start jitter, race seed = track seed.

``--shapes`` is the generator's shape set (:data:`racing.trackgen.SHAPES`): ``basic``
(the default, ``racing/Procedural-v1``'s tracks) or ``full`` (``racing/Procedural-v2``'s).
It writes one row per track to docs/results/racing/tracks/validation.json and the
summary (printed too) to docs/results/racing/tracks/validation.md (``--shapes full``:
validation-full.json and validation-full.md). Run it niced in the background; it takes
about 10 minutes for 200 tracks on a loaded 2-core machine.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks.io import atomic_write_json
from racing.heuristic import HeuristicDriver
from racing.protocol import run_race
from racing.trackgen import SHAPES, generate_track

OUT = Path("docs/results/racing/tracks")
"""The default ``--out``, relative to the working directory (the repository root)."""
COLUMNS = [
    "seed",
    "length_m",
    "corners",
    "min_radius_m",
    "buildings",
    "gen_ms",
    "gen_cpu_ms",
    "border_crossings",
    "cars_finished",
    "laps",
    "resets",
    "border_collisions",
    "car_collisions",
    "building_collisions",
    "race_time_s",
]


def _segments(points: np.ndarray, closed: bool) -> np.ndarray:
    end = np.roll(points, -1, axis=0) if closed else points[1:]
    return np.hstack([points if closed else points[:-1], end])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pairwise proper-or-touching intersection of segments a (K, 4) and b (L, 4), shape (K, L)."""
    p, r = a[:, None, :2], (a[:, 2:] - a[:, :2])[:, None, :]
    q, s = b[None, :, :2], (b[:, 2:] - b[:, :2])[None, :, :]

    def orient(o: np.ndarray, d: np.ndarray, x: np.ndarray) -> np.ndarray:
        return d[..., 0] * (x[..., 1] - o[..., 1]) - d[..., 1] * (x[..., 0] - o[..., 0])

    o1, o2 = orient(p, r, q), orient(p, r, q + s)
    o3, o4 = orient(q, s, p), orient(q, s, p + r)
    boxes = np.ones(o1.shape, dtype=bool)  # collinear pieces of one straight meet the orientation test
    for lo, hi in ((0, 2), (1, 3)):
        a_lo, a_hi = np.minimum(a[:, lo], a[:, hi])[:, None], np.maximum(a[:, lo], a[:, hi])[:, None]
        b_lo, b_hi = np.minimum(b[:, lo], b[:, hi])[None, :], np.maximum(b[:, lo], b[:, hi])[None, :]
        boxes &= (a_lo <= b_hi) & (b_lo <= a_hi)
    return boxes & (o1 * o2 <= 0) & (o3 * o4 <= 0)


def crossings(track) -> int:  # noqa: ANN001
    """Border crossings: each closed border with itself (neighbouring segments excepted), and every pair."""
    closed = [track.centreline, track.outer_border, track.infield]
    n = 0
    for line in closed:
        seg = _segments(line, True)
        hit = _cross(seg, seg)
        k = len(seg)
        i, j = np.triu_indices(k, 2)
        keep = (j - i) < k - 1  # the last segment meets the first at the closing vertex
        n += int(hit[i[keep], j[keep]].sum())
    walls = [_segments(track.outer_border, True), _segments(track.infield, True)]
    walls += [_segments(line, False) for line in track.inner_borders]
    walls += [_segments(b.corners(), True) for b in track.buildings]
    for x in range(len(walls)):
        for y in range(x + 1, len(walls)):
            n += int(_cross(walls[x], walls[y]).sum())
    return n


def min_radius(track, window: float = 3.0, step: float = 0.5) -> float:  # noqa: ANN001
    """Tightest turn of the centreline [m]: the least ``window`` / heading change over ``window`` metres, every ``step`` m.

    The heading is :meth:`racing.track.Track.smooth_heading` (linear between segment midpoints), so a stored
    point's 0.1 mm rounding on a 0.1 m piece of a tiny arc does not read as a kink.
    """
    s = np.arange(0.0, track.length, step)
    turn = np.abs(track.smooth_heading(s + window / 2) - track.smooth_heading(s - window / 2))
    return float(window / max(turn.max(), 1e-12))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs=2, default=[0, 200], metavar=("FIRST", "STOP"))
    parser.add_argument("--shapes", choices=SHAPES, default="basic", help="the generator's shape set")
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    generate_track(0)  # warm-up: the numba kernels compile (or load from their cache)
    rows = []
    for seed in range(*args.seeds):
        wall, cpu = [], []
        for _ in range(3):
            t0, c0 = time.perf_counter(), time.process_time()
            track = generate_track(seed, args.shapes)
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        race = run_race(HeuristicDriver.for_track(track), track, seed=seed, laps=5)
        row = {
            "seed": seed,
            "length_m": round(track.length, 1),
            "corners": sum(1 for c in _recipe_of(track, args.shapes) if c[0] == "A"),
            "min_radius_m": round(min_radius(track), 2),
            "buildings": len(track.buildings),
            "gen_ms": round(1000 * statistics.median(wall), 2),
            "gen_cpu_ms": round(1000 * statistics.median(cpu), 2),
            "border_crossings": crossings(track),
            **{k: race[k] for k in COLUMNS[COLUMNS.index("cars_finished") :]},
        }
        rows.append(row)
        print(" ".join(f"{k}={row[k]}" for k in COLUMNS), flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    name = "validation" if args.shapes == "basic" else f"validation-{args.shapes}"
    atomic_write_json(args.out / f"{name}.json", {"columns": list(COLUMNS), "rows": rows})
    summary = _summary(rows, args.seeds, args.shapes)
    (args.out / f"{name}.md").write_text(summary)
    print(summary)
    ok = all(r["cars_finished"] == 5 and r["border_crossings"] == 0 for r in rows)
    return 0 if ok else 1


def _recipe_of(track, shapes: str = "basic"):  # noqa: ANN001, ANN202
    from racing.trackgen import track_data

    return track_data(int(track.name.split("-")[1]), shapes)["recipe"]


def _summary(rows: list[dict], seeds: list[int], shapes: str = "basic") -> str:
    gen = np.array([r["gen_ms"] for r in rows])
    cpu = np.array([r["gen_cpu_ms"] for r in rows])
    length = np.array([r["length_m"] for r in rows])
    all_finish = sum(r["cars_finished"] == 5 for r in rows)
    lines = [
        f"# Generated tracks {seeds[0]}-{seeds[1] - 1}{'' if shapes == 'basic' else f' (shapes={shapes})'}: validation",
        "",
        f"Made by `nice -n 10 python -m racing.trackgen_validate --seeds {seeds[0]} {seeds[1]}"
        f"{'' if shapes == 'basic' else f' --shapes {shapes}'}` (per-track rows: "
        f"{'validation' if shapes == 'basic' else f'validation-{shapes}'}.json). The heuristic races 5 cars for 5 laps on each track "
        "(start jitter 0.5 m, race seed = track seed).",
        "",
        "| measure | value |",
        "|---|---|",
        f"| tracks | {len(rows)} |",
        f"| tracks where every car finished 5 laps | {all_finish} |",
        f"| cars that did not finish | {sum(5 - r['cars_finished'] for r in rows):.0f} |",
        f"| tracks with a border crossing | {sum(r['border_crossings'] > 0 for r in rows)} |",
        f"| pit resets, all cars | {sum(r['resets'] * 5 for r in rows):.0f} |",
        f"| border contacts per car, mean (max) | {np.mean([r['border_collisions'] for r in rows]):.3f} "
        f"({max(r['border_collisions'] for r in rows):.1f}) |",
        f"| car contacts per car, mean | {np.mean([r['car_collisions'] for r in rows]):.3f} |",
        f"| lap length, min / median / max [m] | {length.min():.0f} / {np.median(length):.0f} / {length.max():.0f} |",
        f"| tightest centreline radius, over 3 m [m] | {min(r['min_radius_m'] for r in rows):.2f} |",
        f"| generation CPU time per track, median / max [ms] | {np.median(cpu):.1f} / {cpu.max():.1f} |",
        f"| generation wall-clock time per track, median / max [ms] | {np.median(gen):.1f} / {gen.max():.1f} |",
        "",
        "Times are medians of 3 calls per track, measured on the shared 2-core machine while other jobs ran "
        "(two trainings in the background, and tests): the wall clock includes waiting for a core, the CPU "
        "time does not. Both are upper bounds of an idle machine's.",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
