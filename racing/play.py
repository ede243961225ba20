"""``python -m racing.play``: drive one car with the keyboard among the agents.

The paper's "user as a racer" mode. You drive ``car_0``; the other cars are driven
by ``--opponents`` (a registered agent name, default ``heuristic``).

Keys: arrow keys or WASD. Left/right (A/D) steer, up (W) drives, down (S) brakes
and reverses, R resets the race, Esc or closing the window quits.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np

from benchmarks import agents
from racing.catalogue import TRACKS, env_id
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


def main(argv: Sequence[str] | None = None) -> int:
    """Run the play loop; returns an exit code."""
    parser = argparse.ArgumentParser(prog="python -m racing.play", description=__doc__.splitlines()[0])
    parser.add_argument("--track", default="oval", choices=TRACKS)
    parser.add_argument("--laps", type=int, default=5)
    parser.add_argument("--num-agents", type=int, default=5, help="cars, yours included")
    parser.add_argument("--opponents", default="heuristic", help="registered agent driving the other cars")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rays", action="store_true", help="draw the rays")
    parser.add_argument("--max-steps", type=int, default=10_000, help="control steps (20 Hz) before the race times out")
    args = parser.parse_args(argv)

    import pygame  # the renderer imports it lazily too; here we need its key state

    env = RacingEnv(
        track=args.track,
        laps=args.laps,
        num_agents=args.num_agents,
        max_steps=args.max_steps,
        render_mode="human",
        render_rays=args.rays,
    )
    opponent = agents.make(args.opponents, env_id(args.track), seed=args.seed, action_space=env.action_space("car_0"))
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
