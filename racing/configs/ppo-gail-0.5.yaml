# PPO + GAIL (0.5): extrinsic reward (strength 1.0) plus 0.5 x the GAIL reward, added at collection.
# The discriminator (benchmarks/learners/gail.py) is ML-Agents' GAIL: states only (use_actions: false,
# ML-Agents' default), gradient penalty (||grad sigmoid(D)|| - 1)^2 one-centred on the sigmoid output
# at element-wise interpolates, weight 10; reward -log(1 - sigmoid(D)) (softplus; "logit" centres it).
# update_every: vector steps (20 cars each) between discriminator minibatches.
inherit: ppo
defaults:
  gail: {strength: 0.5, hidden: [128, 128], learning_rate: 3.0e-4, batch_size: 256, update_every: 50, updates_per_round: 1,
         gradient_penalty: 10.0, penalty: sigmoid-one-centred, use_actions: false, reward: softplus}
  demos: {steps: 100000, expert: "agent:sac"}   # the same seed's sac: trained first by the runner, or its published model
budgets:
  smoke:
    gail: {batch_size: 32, update_every: 5}
    demos: {steps: 400, expert: heuristic}
  quick:
    demos: {steps: 20000}
  paper:
    demos: {steps: 216000}
