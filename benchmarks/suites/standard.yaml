# standard: the published leaderboard (docs/results/standard/). At least 5 seeds
# for near-accident and 3 for racing (tests/benchmarks/test_suites.py checks it).
# Racing: 20 races of 5 laps per seed, as in the racing paper's evaluation.
# Add an agent: one line under its env's `agents`.
description: The published leaderboard; 10 seeds near-accident, 5 racing.
budget: standard
seeds: 5
episodes: 20
envs:
  nearaccident/Intersection-v0:
    seeds: 10
    episodes: 200
    agents:
      - random
      - coast
      - full-throttle
      - expert-timid
      - expert-normal
      - expert-aggressive
      - expert-switch
      - oracle
      - bc
      - coil-timid
      - coil-normal
      - coil-aggressive
      - hrl
      - hrl-5
      - hrl-scratch
      - ppo
  racing/Oval-v0:
    agents:
      - heuristic
      - random
  racing/Circuit-v0:
    agents:
      - heuristic
      - random
