# SAC + GAIL + BC (0.1): what the paper could not run in ML-Agents; BC is an NLL step on SAC's squashed-Gaussian actor.
# BC as ML-Agents: its own Adam at learning rate = the policy's (3e-4) x strength (0.1), decaying linearly
# to 0 over the first third of the budget (the paper: BC during 5 M of 15 M steps); the loss is unscaled
# (benchmarks/learners/bc.py). every / gradient_steps: agent steps between BC rounds, minibatches per round.
inherit: sac-gail-0.1
defaults:
  bc: {strength: 0.1, fraction: 0.3333, every: 2000, gradient_steps: 10, batch_size: 256}
budgets:
  smoke:
    bc: {every: 100, gradient_steps: 2, batch_size: 32}
