# PPO + GAIL (0.1): extrinsic reward (strength 1.0) plus 0.1 x the GAIL reward.
inherit: ppo
defaults:
  gail: {strength: 0.1, hidden: [128, 128], learning_rate: 3.0e-4, batch_size: 256, update_every: 50, updates_per_round: 1, gradient_penalty: 10.0}
  demos: {steps: 100000, expert: auto}   # auto: the sweep's trained sac cell, else heuristic
budgets:
  smoke:
    gail: {batch_size: 32, update_every: 5}
    demos: {steps: 400, expert: heuristic}   # deterministic whatever the cell order
  quick:
    demos: {steps: 20000}
  paper:
    demos: {steps: 216000}
