# PPO + a constant bonus of 0.066 per live car-step, no discriminator: the control for ppo-gail-0.1.
# The old GAIL's discriminator stayed at chance and paid a nearly constant bonus: mean_gail_reward 0.660
# over every row of the published ppo-gail-0.1 runs' training_curve.csv (3 seeds), times the strength 0.1.
# This separates "imitation hurts" from "a constant offset hurts" (with norm_reward: false it shifts
# the value targets by about 0.066 / (1 - 0.995)).
inherit: ppo
defaults:
  reward_offset: 0.066
