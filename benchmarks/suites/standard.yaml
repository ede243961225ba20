# standard: the published leaderboard (docs/results/standard/). At least 5 seeds
# for near-accident and 3 for racing (tests/benchmarks/test_suites.py checks it).
# Add an agent: one line under its env's `agents`.
description: The published leaderboard; >= 5 seeds near-accident, >= 3 racing.
budget: standard
seeds: 3
episodes: 200
envs:
  nearaccident/Intersection-v0:
    seeds: 10
    agents:
      - random
      - coast
      - full-throttle
