# paper: the seed documents' full training budgets. Hours to days; use --backend ray.
# Add an agent: one line under its env's `agents`.
description: Full training budgets of the seed report and paper; hours, use Ray.
budget: paper
seeds: 5
episodes: 500
envs:
  nearaccident/Intersection-v0:
    seeds: 10
    agents:
      - random
      - coast
      - full-throttle
