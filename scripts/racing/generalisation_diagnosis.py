"""Why the generalising racers finish no race on the circuit: its corners, where the cars fail, tighter tracks.

``python scripts/racing/generalisation_diagnosis.py [--model DIR] [--tracks 10]`` (from the repo root)
prints three things, for docs/results/racing.md ("Racers that generalise"):

1. The circuit's corners (centreline arc-length span, turn angle, tightest radius) beside the
   generator's bounds (:class:`racing.trackgen.TrackParams`: ``min_radius``, ``max_turn_deg``).
2. Where the model's five cars are, every 100 steps, in the protocol's race 0 on the circuit
   (one lap, observation v1): distance along the track, so a car reset to its pit slot after
   a spin-out or being stuck shows as a drop to the start.
3. The share of races every car finishes and the DNF cars per race, for the model and for the
   heuristic, on the first ``--tracks`` held-out track seeds generated with corners as tight as
   the circuit's allow (``min_radius`` 15 m, the generator's lowest; ``max_turn_deg`` 170, its
   highest), raced with the generalisation table's settings (5 laps, protocol seed 10000).
"""

from __future__ import annotations

import argparse

import numpy as np


def corners(track, curved: float = 1 / 80) -> list[tuple[float, float, float, float]]:  # noqa: ANN001
    """``(start s, end s, turn [deg], tightest radius [m])`` of every stretch curving tighter than ``1 / curved`` m."""
    s = np.asarray(track.s)
    h = np.unwrap(np.asarray(track.headings))
    k = np.gradient(h) / np.maximum(np.gradient(s), 1e-9)
    bent = np.abs(k) > curved
    edges = np.flatnonzero(np.diff(bent.astype(int))) + 1
    if bent[0]:
        edges = np.r_[0, edges]
    if len(edges) % 2:
        edges = np.r_[edges, len(s) - 1]
    return [
        (float(s[a]), float(s[b]), float(np.degrees(h[b] - h[a])), float(1 / np.abs(k[a:b]).max()))
        for a, b in zip(edges[::2], edges[1::2], strict=True)
    ]


def where_cars_fail(model: str, steps: int) -> tuple[float, list[tuple[int, list[float]]], list[list[int]]]:
    """Race 0 of the protocol on the circuit, one lap: (track length, distances every 100 steps, contact begins)."""
    import racing
    from racing import protocol
    from racing.catalogue import PROCEDURAL_ENV_ID
    from racing.training import make_policy

    policy = make_policy(model, PROCEDURAL_ENV_ID)
    env = racing.parallel_env(
        track="circuit", laps=1, max_steps=steps, num_agents=5, start_jitter=protocol.START_JITTER, observation="v1"
    )
    obs, _ = env.reset(seed=protocol._seed(protocol.EVAL_SEED_OFFSET, 0))
    trace, n = [], 0
    while env.agents:
        live = env.agents
        actions, _ = policy.predict(np.stack([obs[a] for a in live]), deterministic=True)
        obs, *_ = env.step(dict(zip(live, np.asarray(actions, np.float32).reshape(len(live), 2), strict=True)))
        n += 1
        if n % 100 == 0:
            trace.append((n, env.race_state.dist.round(0).tolist()))
    return float(env.track.length), trace, env.world.contact_begins.tolist()


def tight_tracks(model: str, count: int) -> dict[str, tuple[float, float]]:
    """(share of races every car finished, DNF cars per race) on tight held-out tracks, model and heuristic."""
    from racing import protocol
    from racing.catalogue import PROCEDURAL_ENV_ID
    from racing.generalisation import MAX_STEPS
    from racing.heuristic import HeuristicDriver
    from racing.trackgen import HELDOUT_TRACK_SEEDS, generate_track
    from racing.training import make_policy, observation_of

    tracks = [generate_track(s, min_radius=15.0, max_turn_deg=170.0) for s in HELDOUT_TRACK_SEEDS[:count]]
    kw = {"laps": protocol.LAPS, "seed": protocol.EVAL_SEED_OFFSET, "max_steps": MAX_STEPS}
    policy = make_policy(model, PROCEDURAL_ENV_ID)
    rows = {
        "model": protocol.evaluate_tracks(policy, tracks, observation=observation_of(PROCEDURAL_ENV_ID), **kw),
        "heuristic": protocol.evaluate_tracks(None, tracks, agent_for_track=HeuristicDriver.for_track, **kw),
    }
    return {
        k: (float(np.mean([r["dnf"] == 0 for r in v])), float(np.mean([r["dnf"] for r in v]))) for k, v in rows.items()
    }


def main() -> None:
    import torch

    from racing.track import load_track
    from racing.trackgen import TrackParams

    torch.set_num_threads(1)
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", default="docs/results/racing/models-general/sac_s0")
    p.add_argument("--tracks", type=int, default=10)
    p.add_argument("--steps", type=int, default=1500, help="control steps of the circuit race (1,500 = 75 s)")
    a = p.parse_args()
    params = TrackParams()
    print(f"generator: min_radius {params.min_radius} m, max_turn_deg {params.max_turn_deg}")
    print("circuit corners (from s [m], to s [m], turn [deg], tightest radius [m]):")
    for c in corners(load_track("circuit")):
        print("  " + ", ".join(f"{x:.0f}" for x in c))
    length, trace, contacts = where_cars_fail(a.model, a.steps)
    print(f"{a.model} on the circuit (length {length:.0f} m), race 0, distance along the track per car:")
    for n, dist in trace:
        print(f"  step {n:5d}: {[round(d) for d in dist]}")
    print(f"  contact begins per car (car, outer, inner, building): {contacts}")
    for who, (finished, dnf) in tight_tracks(a.model, a.tracks).items():
        print(
            f"tight held-out tracks x {a.tracks} ({who}): every car finished in {finished:.2f} of races, {dnf:.2f} DNF cars/race"
        )


if __name__ == "__main__":
    main()
