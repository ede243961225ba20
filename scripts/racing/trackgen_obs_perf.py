"""What observation v1 costs: ``python scripts/racing/trackgen_obs_perf.py``.

Steps two races on the circuit with the heuristic, one with observation v0 and one
with v1, in turns in one process, and prints the CPU time per env step of each and
the median over repeats of the per-repeat ratio v1 / v0.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import racing
from racing.heuristic import HeuristicDriver


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--track", default="circuit")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--steps", type=int, default=400, help="env steps per timing")
    args = parser.parse_args()
    races = {}
    for version in ("v0", "v1"):
        env = racing.parallel_env(track=args.track, observation=version, max_steps=10**7)
        races[version] = [env, env.reset(seed=0)[0]]
    driver = HeuristicDriver.for_track(args.track)

    def run(version: str, steps: int) -> float:
        env, obs = races[version]
        t0 = time.process_time()
        for _ in range(steps):
            live = list(env.agents)
            actions, _ = driver.predict(np.stack([obs[a] for a in live]))
            obs, *_ = env.step(dict(zip(live, actions, strict=True)))
        races[version][1] = obs
        return (time.process_time() - t0) / steps

    run("v0", 50), run("v1", 50)  # warm-up: numba kernels load
    ratios = []
    for r in range(args.repeats):
        a, b = run("v0", args.steps), run("v1", args.steps)
        ratios.append(b / a)
        print(f"repeat {r}: v0 {1e6 * a:.0f} us/step, v1 {1e6 * b:.0f} us/step, v1/v0 {b / a:.3f}")
    print(f"median v1/v0 CPU time per env step ({args.track}): {np.median(ratios):.3f}")


if __name__ == "__main__":
    main()
