# PPO + GAIL (0.5) with the centred GAIL reward: ppo-gail-0.5, but the reward is the discriminator's
# logit D = log sigma(D) - log(1 - sigma(D)), zero at chance, instead of softplus(D) = -log(1 - sigma(D)),
# which is positive at every step (about ln 2 at chance) and so acts partly as a constant offset, the
# offset the ppo-offset-* controls show stops PPO from learning to race (docs/results/racing.md).
inherit: ppo-gail-0.5
defaults:
  gail: {reward: logit}
