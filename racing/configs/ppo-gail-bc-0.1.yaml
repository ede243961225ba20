# PPO + GAIL + BC (0.1): GAIL as ppo-gail-0.1, plus behavioural cloning on the same
# demonstrations at strength 0.1 for the first third of the budget (the paper: 5 M of 15 M).
inherit: ppo-gail-0.1
defaults:
  bc: {strength: 0.1, fraction: 0.3333, every: 2000, gradient_steps: 10, batch_size: 256, learning_rate: 3.0e-4}
budgets:
  smoke:
    bc: {every: 100, gradient_steps: 2, batch_size: 32}
