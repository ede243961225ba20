"""Render one frame per family scenario into docs/img/family/ (300 x 300 PNG), headless.

    SDL_VIDEODRIVER=dummy .venv/bin/python scripts/family_frames.py

Each scenario is reset with the first seed whose ado is not ``absent`` and stepped with
throttle 1 until ``--time`` seconds (or the episode's end), so the frame shows the
scene at the moment that matters: the building hiding the crossing car (outlined red
while the ego cannot see it), or the car at its line.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np
from PIL import Image

import nearaccident.family as family

TIMES = {"nearaccident/CrossTraffic-v0": 1.5, "nearaccident/HiddenIntent-v0": 2.0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/img/family")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for env_id in family.FAMILY_ENV_IDS:
        env = gym.make(env_id, render_mode="rgb_array", config={"scaling": 4.0}).unwrapped
        for seed in range(50):
            _, info = env.reset(seed=seed)
            if info["ado_behaviour"] != "absent":
                break
        for _ in range(int(TIMES.get(env_id, 1.5) / env.dt)):
            _, _, terminated, truncated, _ = env.step(np.array([1.0], dtype=np.float32))
            if terminated or truncated:
                break
        frame = env.render()
        name = env_id.split("/")[-1].lower() + ".png"
        Image.fromarray(frame).resize((300, 300), Image.LANCZOS).save(out / name, optimize=True)
        print(out / name, info["ado_behaviour"], frame.shape, float(frame.std()))
        env.close()


if __name__ == "__main__":
    main()
