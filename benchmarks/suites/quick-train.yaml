# quick-train: the whole pipeline, training included, on quick budgets (the default suite until
# 2026-12-16, as `quick`); 343 s (5.7 min) on 2 cores, measured 2026-12-14; 546 s wall, 979 s user CPU
# on 2026-12-17, measured side by side with quick (its header says how).
# Scripted agents and quickly trained ones (budget quick), full 5-lap races. `make run` runs
# `quick` instead, which evaluates the published models without training.
# Add an agent: one line under its env's `agents`.
description: Every near-accident agent and the racing references on quick budgets; about 6 minutes on 2 cores.
budget: quick
seeds: 3
episodes: 10
envs:
  nearaccident/Intersection-v0:
    # Every agent, quick budget (150 expert episodes, 8 CoIL epochs, 200 PPO episodes).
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
  racing/Oval-v0:
    # The racing paper's protocol: every car driven by the agent under test, 5-lap races,
    # cut at 4,000 steps (200 s; the heuristic needs ~134 s) so non-finishers stay cheap.
    # ppo trains 100k transitions, sac 50k (about a minute each); neither learns to
    # race on so little (docs/results/racing.md): they are here to exercise the pipeline.
    seeds: 2
    episodes: 5
    env_kwargs: {opponents: self, laps: 5, max_steps: 4000}
    agents:
      - heuristic
      - random
      - ppo
      - sac
  racing/Circuit-v0:
    seeds: 2
    episodes: 5
    env_kwargs: {opponents: self, laps: 5, max_steps: 6000}
    agents:
      - heuristic
      - random
