"""Render one frame per family scenario into docs/img/family/ (300 x 300 PNG), headless.

    SDL_VIDEODRIVER=dummy .venv/bin/python -m nearaccident.family.frames [--envs ID ...] [--out DIR]

Each scenario is reset with the first seed whose ado is not ``absent`` (for UnprotectedTurn:
whose car is behind the truck at the frame's time) and stepped with a constant throttle
(1, or less where full throttle would crash first) for a set time per scenario (or to the
episode's end), so the frame shows the scene at the moment that matters: the building or
truck hiding a car (outlined red while the ego cannot see it), the car at its line, the
halted lead car, the wrong-way car in the ego's lane.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np
from PIL import Image

import nearaccident.family as family

TIMES = {
    "nearaccident/CrossTraffic-v0": 1.5,
    "nearaccident/HiddenIntent-v0": 2.0,
    "nearaccident/HaltingCar-v0": 4.5,
    "nearaccident/WrongDirection-v0": 3.0,
    "nearaccident/UnprotectedTurn-v0": 2.0,
    "nearaccident/Merge-v0": 2.3,
}
THROTTLE = {"nearaccident/HaltingCar-v0": 0.4, "nearaccident/WrongDirection-v0": 0.3}
BEHAVIOUR = {"nearaccident/HaltingCar-v0": "halt", "nearaccident/WrongDirection-v0": "swerve_late"}
HIDDEN = {"nearaccident/UnprotectedTurn-v0"}  # the frame shows a car the ego cannot see
SCALING = {"nearaccident/UnprotectedTurn-v0": 7.0}  # [px/m] closer in: the pocket and the truck are small


def play(env: gym.Env, env_id: str, seed: int) -> dict | None:
    """Reset with ``seed`` and step to the frame's time; ``None`` if this seed's ado does not show the scene."""
    _, info = env.reset(seed=seed)
    if info["ado_behaviour"] == "absent" or info["ado_behaviour"] != BEHAVIOUR.get(env_id, info["ado_behaviour"]):
        return None
    throttle = np.array([THROTTLE.get(env_id, 1.0)], dtype=np.float32)
    for _ in range(int(TIMES.get(env_id, 1.5) / env.dt)):
        _, _, terminated, truncated, info = env.step(throttle)
        if terminated or truncated:
            break
    if env_id in HIDDEN and info["ado_visible"]:
        return None
    return info


def frame(env_id: str, seeds: int = 50) -> tuple[np.ndarray, dict]:
    """The scenario's frame (an RGB array) and the info of its step, from the first of ``seeds`` seeds that shows it."""
    env = gym.make(env_id, render_mode="rgb_array", config={"scaling": SCALING.get(env_id, 4.0)}).unwrapped
    try:
        info = next((i for i in (play(env, env_id, seed) for seed in range(seeds)) if i is not None), None)
        if info is None:
            raise RuntimeError(f"{env_id}: none of seeds 0-{seeds - 1} shows the scene; raise `seeds`")
        return env.render(), info
    finally:
        env.close()


def main(argv: list[str] | None = None) -> None:
    """Write one PNG per scenario and print its path, the ado's behaviour and the frame's shape."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/img/family")
    parser.add_argument("--envs", nargs="*", default=list(family.FAMILY_ENV_IDS))
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for env_id in args.envs:
        rgb, info = frame(env_id)
        name = env_id.split("/")[-1].lower() + ".png"
        Image.fromarray(rgb).resize((300, 300), Image.LANCZOS).save(out / name, optimize=True)
        print(out / name, info["ado_behaviour"], rgb.shape)


if __name__ == "__main__":
    main()
