# quick: the default suite and what `make run` runs. No training: it evaluates the published
# models (trained at the standard budget) beside the scripted agents, so every row is a real,
# trained agent. `quick-train` runs the pipeline with training on quick budgets; `smoke` is CI's.
# Measured 2026-12-17 05:13-05:24 UTC on the 2-core development machine (AMD EPYC), side by side:
# `/usr/bin/time drivebench run --suite quick-train --out DIR --quiet`, then the same with `--suite
# quick`, back to back from one clean clone (2 workers, the default; load average 1.6-3, a niced
# racing training running beside them): quick-train 546 s wall (979 s user CPU); quick, this file
# as committed, 61 s wall (95 s user CPU), 150 cells, 0.11x quick-train (the target: at most 0.25x).
# With the family's published hrl and bc (2026-12-21, a fresh clone, after its `make test`):
# `/usr/bin/time make run` 146 s wall (143 s user CPU), 331 cells, a DAgger training beside it;
# set-up from nothing adds about 2 min.
# `train: false`: a learned (agent, seed) whose model is missing from its `models` directory is
# refused before anything runs (it would otherwise be trained at the standard budget).
# Add an agent: one line under its env's `agents`.
description: Published models of both suites and the scripted agents, evaluated only; no training.
budget: standard
train: false
seeds: [0]
episodes: 1
envs:
  nearaccident/Intersection-v0:
    # Every published model (docs/results/nearaccident/models/Intersection-v0: 8 agents x seeds 0-4), on the
    # first 20 of each seed's standard evaluation episodes (same evaluation seed, 10000 + seed).
    seeds: [0, 1, 2, 3, 4]
    episodes: 20
    models: docs/results/nearaccident/models/Intersection-v0
    agents:
      - random
      - coast
      - full-throttle
      - expert-timid
      - expert-normal
      - expert-aggressive
      - expert-switch
      - expert-switch-1
      - oracle
      - bc
      - coil-timid
      - coil-normal
      - coil-aggressive
      - hrl
      - hrl-1
      - hrl-scratch
      - ppo
  nearaccident/HiddenIntent-v0:
    # The scenario family: its scripted agents and the published hrl and bc (the strongest
    # learned baseline), seeds 0-4, on the first 10 of each seed's standard episodes.
    seeds: [0, 1, 2, 3, 4]
    episodes: 10
    models: docs/results/nearaccident/models/HiddenIntent-v0
    agents:
      - expert-timid
      - expert-aggressive
      - expert-switch
      - switch-rule
      - oracle
      - hrl
      - bc
  nearaccident/CrossTraffic-v0:
    # The scenario family: its scripted agents and the published hrl and bc (the strongest
    # learned baseline), seeds 0-4, on the first 10 of each seed's standard episodes.
    seeds: [0, 1, 2, 3, 4]
    episodes: 10
    models: docs/results/nearaccident/models/CrossTraffic-v0
    agents:
      - expert-timid
      - expert-aggressive
      - expert-switch
      - switch-rule
      - oracle
      - hrl
      - bc
  nearaccident/HaltingCar-v0:
    # The scenario family: its scripted agents and the published hrl and bc (the strongest
    # learned baseline), seeds 0-4, on the first 10 of each seed's standard episodes.
    seeds: [0, 1, 2, 3, 4]
    episodes: 10
    models: docs/results/nearaccident/models/HaltingCar-v0
    agents:
      - expert-timid
      - expert-aggressive
      - expert-switch
      - switch-rule
      - oracle
      - hrl
      - bc
  nearaccident/WrongDirection-v0:
    # The scenario family: its scripted agents and the published hrl and bc (the strongest
    # learned baseline), seeds 0-4, on the first 10 of each seed's standard episodes.
    seeds: [0, 1, 2, 3, 4]
    episodes: 10
    models: docs/results/nearaccident/models/WrongDirection-v0
    agents:
      - expert-timid
      - expert-aggressive
      - expert-switch
      - switch-rule
      - oracle
      - hrl
      - bc
  nearaccident/UnprotectedTurn-v0:
    # The scenario family: its scripted agents and the published hrl and bc (the strongest
    # learned baseline), seeds 0-4, on the first 10 of each seed's standard episodes.
    seeds: [0, 1, 2, 3, 4]
    episodes: 10
    models: docs/results/nearaccident/models/UnprotectedTurn-v0
    agents:
      - expert-timid
      - expert-aggressive
      - expert-switch
      - switch-rule
      - oracle
      - hrl
      - bc
  nearaccident/Merge-v0:
    # The scenario family: its scripted agents and the published hrl and bc (the strongest
    # learned baseline), seeds 0-4, on the first 10 of each seed's standard episodes.
    seeds: [0, 1, 2, 3, 4]
    episodes: 10
    models: docs/results/nearaccident/models/Merge-v0
    agents:
      - expert-timid
      - expert-aggressive
      - expert-switch
      - switch-rule
      - oracle
      - hrl
      - bc
  racing/Oval-v0:
    # Every published racing model (docs/results/racing/models: 10 agents x seeds 0-2), one
    # one-lap self-play race each (race 0 of the standard protocol's seed: same start jitter),
    # cut at 1,200 steps (60 s; the heuristic's lap is ~27 s) so a non-finisher stays cheap.
    # One lap, not the leaderboard's five: a five-lap race of a learned agent costs 15-20 s of
    # CPU, and 30 of them would be several times what this suite is for.
    seeds: [0, 1, 2]
    episodes: 1
    env_kwargs: {opponents: self, laps: 1, start_jitter: 0.5, max_steps: 1200}
    models: docs/results/racing/models
    agents:
      - heuristic
      - random
      - sac
      - ppo
      - sac-gail-0.1
      - sac-gail-0.5
      - ppo-gail-0.1
      - ppo-gail-0.5
      - ppo-gail-bc-0.1
      - ppo-gail-bc-0.5
      - sac-gail-bc-0.1
      - sac-gail-bc-0.5
  racing/Circuit-v0:
    seeds: [0]
    episodes: 1
    env_kwargs: {start_jitter: 0.5}
    agents:
      - heuristic
  racing/Oval-v1:
    # observation v1: only the heuristic here (the procedural models race Circuit-v1 and Procedural-v1); the heuristic
    # reads none of the values v1 changes, so its row equals its Oval-v0 row.
    seeds: [0]
    episodes: 1
    env_kwargs: {start_jitter: 0.5}
    agents:
      - heuristic
  racing/Circuit-v1:
    seeds: [0]
    episodes: 1
    env_kwargs: {start_jitter: 0.5}
    agents:
      - heuristic
  racing/Procedural-v1:
    # three held-out generated tracks (one per episode), 5 laps each
    seeds: [0]
    episodes: 3
    env_kwargs: {start_jitter: 0.5, track_seeds: heldout}
    agents:
      - heuristic
  racing/Procedural-v2:
    # the full-shape generator: three held-out tracks (one per episode), 5 laps each
    seeds: [0]
    episodes: 3
    env_kwargs: {start_jitter: 0.5, track_seeds: heldout}
    agents:
      - heuristic
