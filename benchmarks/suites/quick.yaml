# quick: the default suite and what `make run` runs; about 10 minutes on 2 cores.
# Scripted agents and quickly trained ones (budget quick), full 5-lap races.
# Add an agent: one line under its env's `agents`.
description: Scripted and quickly trained agents on every env; about 10 minutes on 2 cores.
budget: quick
seeds: 3
episodes: 10
envs:
  nearaccident/Intersection-v0:
    seeds: 5
    episodes: 100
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
    # The racing paper's protocol: every car driven by the agent under test, 5-lap races.
    env_kwargs: {opponents: self, laps: 5}
    agents:
      - heuristic
      - random
      - sac
      - ppo
  racing/Circuit-v0:
    agents:
      - heuristic
      - random
