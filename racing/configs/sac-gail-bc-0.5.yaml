# SAC + GAIL + BC (0.5): what the paper could not run in ML-Agents. BC here is an NLL
# step on SAC's squashed-Gaussian actor (benchmarks/learners/bc.py), first third of the budget.
inherit: sac-gail-0.5
defaults:
  bc: {strength: 0.5, fraction: 0.3333, every: 2000, gradient_steps: 10, batch_size: 256, learning_rate: 3.0e-4}
budgets:
  smoke:
    bc: {every: 100, gradient_steps: 2, batch_size: 32}
