# quick: the default suite and what `make run` runs; about 10 minutes on 2 cores
# once the learned agents are in. Scripted agents and quickly trained ones.
# Add an agent: one line under its env's `agents`.
description: Scripted and quickly trained agents on every env; about 10 minutes on 2 cores.
budget: quick
seeds: 3
episodes: 100
envs:
  nearaccident/Intersection-v0:
    seeds: 5
    agents:
      - random
      - coast
      - full-throttle
