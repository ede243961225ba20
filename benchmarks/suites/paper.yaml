# paper: the seed documents' full training budgets. Hours; use --backend ray.
# Add an agent: one line under its env's `agents`.
description: Full training budgets of the seed report and paper; hours, use Ray.
budget: paper
seeds: 5
episodes: 20
envs:
  nearaccident/Intersection-v0:
    seeds: 10
    episodes: 500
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
    # The racing paper's 15 M-step budget; protocol as in standard.
    seeds: 3
    env_kwargs: {opponents: self, laps: 5}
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
    agents:
      - heuristic
      - random
