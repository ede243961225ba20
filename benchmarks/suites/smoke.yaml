# smoke: seconds to a minute on 2 cores; CI runs it (tests/benchmarks/test_cli_run.py).
# It covers every env and one agent of each kind (scripted, learned) on tiny budgets.
# Add an agent: one line under its env's `agents`.
description: Every env and one agent of each kind, tiny budgets. CI runs it.
budget: smoke
seeds: 2
episodes: 5
envs:
  nearaccident/Intersection-v0:
    agents:
      - coast
      - expert-normal
      - oracle
      - coil-timid
      - hrl
  nearaccident/HiddenIntent-v0:
    # The scenario family (nearaccident/scenarios/): scripted agents only so far.
    seeds: 1
    episodes: 5
    agents:
      - switch-rule
      - oracle
  nearaccident/CrossTraffic-v0:
    # The scenario family (nearaccident/scenarios/): scripted agents only so far.
    seeds: 1
    episodes: 5
    agents:
      - switch-rule
      - oracle
  nearaccident/HaltingCar-v0:
    # The scenario family (nearaccident/scenarios/): scripted agents only so far.
    seeds: 1
    episodes: 5
    agents:
      - switch-rule
      - oracle
  nearaccident/WrongDirection-v0:
    # The scenario family (nearaccident/scenarios/): scripted agents only so far.
    seeds: 1
    episodes: 5
    agents:
      - switch-rule
      - oracle
  nearaccident/UnprotectedTurn-v0:
    # The scenario family (nearaccident/scenarios/): scripted agents only so far.
    seeds: 1
    episodes: 5
    agents:
      - switch-rule
      - oracle
  nearaccident/Merge-v0:
    # The scenario family (nearaccident/scenarios/): scripted agents only so far.
    seeds: 1
    episodes: 5
    agents:
      - switch-rule
      - oracle
  racing/Oval-v0:
    episodes: 2
    env_kwargs: {laps: 1, max_steps: 1200}
    agents:
      - heuristic
      - random
      - sac               # SAC (racing/configs), smoke budget: seconds
      - ppo-gail-bc-0.1   # PPO + GAIL + BC: covers PPO, the GAIL wrapper, demos and BC
  racing/Circuit-v0:
    episodes: 2
    env_kwargs: {laps: 1, max_steps: 1200}
    agents:
      - heuristic
  racing/Oval-v1:
    # observation v1 (track-agnostic); the scripted agents only
    episodes: 1
    env_kwargs: {laps: 1, max_steps: 1200}
    agents:
      - heuristic
      - random
  racing/Circuit-v1:
    episodes: 1
    env_kwargs: {laps: 1, max_steps: 1200}
    agents:
      - heuristic
  racing/Procedural-v1:
    # a new held-out generated track per episode (docs/envs/racing-procedural-v1.md)
    episodes: 2
    env_kwargs: {laps: 1, max_steps: 1200, track_seeds: heldout}
    agents:
      - heuristic
  racing/Procedural-v2:
    # the full-shape generator (hairpins to 180 deg, chicanes): a held-out track per episode
    episodes: 1
    env_kwargs: {laps: 1, max_steps: 1200, track_seeds: heldout}
    agents:
      - heuristic
