# smoke: seconds to a minute on 2 cores; CI runs it (tests/benchmarks/test_cli_run.py).
# It should cover every env and one agent of each kind (scripted, learned) on tiny budgets.
# Add an agent: one line under its env's `agents`.
description: Every env and one agent of each kind, tiny budgets. CI runs it.
budget: smoke
seeds: 2
episodes: 5
envs:
  nearaccident/Intersection-v0:
    agents:
      - random
      - coast
      - full-throttle
