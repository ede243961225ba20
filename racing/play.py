"""``python -m racing.play``: drive one car with the keyboard among the agents.

The paper's "user as a racer" mode. You drive ``car_0``; the other cars are driven
by ``--opponents`` (a registered agent name, default ``heuristic``). ``--track`` takes
a shipped track's name or a track file (``python -m racing.trackgen --seed 7 --out
t.json`` writes one); ``--track-seed N`` races on generated track N directly.

Keys: arrow keys or WASD. Left/right (A/D) steer, up (W) drives, down (S) brakes
and reverses, R resets the race, Esc or closing the window quits.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import agents
from racing.catalogue import PROCEDURAL_ENV_ID, TRACKS, env_id
from racing.env import RacingEnv


def keyboard_action(pygame: object) -> tuple[np.ndarray, bool, bool]:
    """The ``[steer, throttle]`` the pressed keys ask for, and whether quit / reset was asked."""
    pg = pygame
    quit_ = reset = False
    for event in pg.event.get():
        if event.type == pg.QUIT or (event.type == pg.KEYDOWN and event.key == pg.K_ESCAPE):
            quit_ = True
        if event.type == pg.KEYDOWN and event.key == pg.K_r:
            reset = True
    keys = pg.key.get_pressed()
    steer = float(keys[pg.K_LEFT] or keys[pg.K_a]) - float(keys[pg.K_RIGHT] or keys[pg.K_d])
    throttle = float(keys[pg.K_UP] or keys[pg.K_w]) - float(keys[pg.K_DOWN] or keys[pg.K_s])
    return np.array([steer, throttle], dtype=np.float32), quit_, reset


def _track(args: argparse.Namespace) -> tuple[Any, str]:
    """The track to race (a name, a path or a generated track) and the env ID its opponents are made for."""
    if args.track_seed is not None:
        from racing.trackgen import generate_track

        return generate_track(args.track_seed), PROCEDURAL_ENV_ID
    if args.track in TRACKS:
        return args.track, env_id(args.track)
    path = Path(args.track)
    if path.suffix != ".json" or not path.is_file():
        raise SystemExit(f"--track {args.track!r}: not a shipped track ({', '.join(TRACKS)}) nor a track .json file")
    import racing

    racing.register_tracks(path.parent)  # as the Gymnasium view does for a track file of another directory
    return str(path), env_id(path.stem)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the play loop; returns an exit code."""
    parser = argparse.ArgumentParser(prog="python -m racing.play", description=__doc__.splitlines()[0])
    parser.add_argument("--track", default="oval", help=f"a shipped track ({', '.join(TRACKS)}) or a track .json file")
    parser.add_argument("--track-seed", type=int, default=None, help="race on generated track N instead (trackgen)")
    parser.add_argument("--laps", type=int, default=5)
    parser.add_argument("--num-agents", type=int, default=5, help="cars, yours included")
    parser.add_argument("--opponents", default="heuristic", help="registered agent driving the other cars")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rays", action="store_true", help="draw the rays")
    parser.add_argument("--max-steps", type=int, default=10_000, help="control steps (20 Hz) before the race times out")
    args = parser.parse_args(argv)

    import pygame  # the renderer imports it lazily too; here we need its key state

    track, opponents_env = _track(args)
    env = RacingEnv(
        track=track,
        laps=args.laps,
        num_agents=args.num_agents,
        max_steps=args.max_steps,
        render_mode="human",
        render_rays=args.rays,
    )
    opponent = agents.make(args.opponents, opponents_env, seed=args.seed, action_space=env.action_space("car_0"))
    obs, _ = env.reset(seed=args.seed)
    you_done = False
    while True:
        action, quit_, reset = keyboard_action(pygame)
        if quit_:
            break
        if reset or not env.agents:
            if not env.agents and not reset:
                print(f"race over: {', '.join(f'car_{i} P{r}' for i, r in enumerate(env.finish_rank))}")
                break
            obs, _ = env.reset()
            you_done = False
        actions = {a: opponent.predict(obs[a], deterministic=True)[0] for a in env.agents if a != "car_0"}
        if "car_0" in env.agents:
            actions["car_0"] = action
        obs, _, terms, truncs, infos = env.step(actions)
        if not you_done and (terms.get("car_0") or truncs.get("car_0")):
            you_done = True
            info = infos["car_0"]
            laps = ", ".join(f"{t:.2f}" for t in info["lap_times"])
            print(
                f"you: {info['laps']} laps ({laps} s), position {info['position']}, race time {info.get('race_time', float('nan')):.2f} s"
            )
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
