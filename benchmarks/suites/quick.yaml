# quick: the default suite and what `make run` runs; about 10 minutes on 2 cores.
# Scripted agents and quickly trained ones (budget quick), full 5-lap races.
# Add an agent: one line under its env's `agents`.
description: Scripted and quickly trained agents on every env; about 10 minutes on 2 cores.
budget: quick
seeds: 3
episodes: 10
envs:
  nearaccident/Intersection-v0:
    # Every scripted reference, and one learned agent of each family (quick budget).
    # The full table of learned agents (coil-*, hrl-5, hrl-scratch, ppo) is `standard`.
    seeds: 3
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
      - coil-normal
      - hrl
  racing/Oval-v0:
    # The racing paper's protocol: every car driven by the agent under test, 5-lap races,
    # cut at 4,000 steps (200 s; the heuristic needs ~134 s) so non-finishers stay cheap.
    # ppo trains 100k transitions (~1 min); sac needs far more than a quick budget, see
    # docs/results/racing.md, so it is in `standard`, not here.
    seeds: 2
    episodes: 5
    env_kwargs: {opponents: self, laps: 5, max_steps: 4000}
    agents:
      - heuristic
      - random
      - ppo
  racing/Circuit-v0:
    seeds: 2
    episodes: 5
    env_kwargs: {opponents: self, laps: 5, max_steps: 6000}
    agents:
      - heuristic
      - random
