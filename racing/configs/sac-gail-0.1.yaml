# SAC + GAIL (0.1): the racing paper's appendix C/D. Extrinsic reward (strength 1.0) plus 0.1 x the GAIL
# reward, from demonstrations of the published sac model of the same seed (racing/demos.py).
# The replay buffer stores the extrinsic reward only; every sampled minibatch gets 0.1 x the reward of
# the *current* discriminator (GailReplayBuffer, as ML-Agents' SAC), and the discriminator trains on
# replay samples once per SAC gradient step (update_every: 1 sampled minibatch).
# The discriminator is ML-Agents' GAIL: states only (use_actions: false, ML-Agents' default), gradient
# penalty (||grad sigmoid(D)|| - 1)^2 one-centred on the sigmoid output at element-wise interpolates,
# weight 10; reward -log(1 - sigmoid(D)) (softplus; "logit" centres it).
inherit: sac
defaults:
  gail: {strength: 0.1, hidden: [128, 128], learning_rate: 3.0e-4, batch_size: 256, update_every: 1, updates_per_round: 1,
         gradient_penalty: 10.0, penalty: sigmoid-one-centred, use_actions: false, reward: softplus}
  demos: {steps: 100000, expert: "agent:sac"}   # the same seed's sac: trained first by the runner, or its published model
budgets:
  smoke:
    gail: {batch_size: 32, update_every: 5}
    demos: {steps: 400, expert: heuristic}
  quick:
    demos: {steps: 20000}
  paper:
    demos: {steps: 216000}           # 3 h of driving at 20 Hz, the paper's amount
