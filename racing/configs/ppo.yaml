# PPO, the racing paper's appendix A in spirit (rl-baselines3-zoo style: defaults, then per-budget overrides).
# The paper (ML-Agents): lr 3e-4 linear, gamma 0.995, lambd 0.95, epsilon 0.2, num_epoch 3,
# beta 0.005, batch_size 2048, buffer_size 20480, 3 x 512 units, normalize: true.
# In SB3 terms: n_steps x slots = 20480 (the buffer), batch_size 2048, n_epochs 3.
algo: PPO
defaults:
  total_timesteps: 2000000
  checkpoint_every: 100000          # weights-only snapshots (checkpoints/<t>/) to evaluate long runs early
  num_races: 4                      # 20 slots; n_steps 1024 x 20 = 20480 = the paper's buffer
  env:                              # the same training races as sac.yaml
    laps: 5
    max_steps: 1000
    start_jitter: 0.5
    rewards: {progress_per_m: 0.1}   # the paper's other terms at their defaults (racing/rewards.py)
  normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
  policy:
    net_arch: [256, 256, 256]
    activation: tanh
  hyperparams:
    learning_rate: 3.0e-4
    learning_rate_schedule: linear
    gamma: 0.995
    gae_lambda: 0.95
    clip_range: 0.2
    n_epochs: 3
    ent_coef: 0.005
    batch_size: 2048
    buffer_size: 20480              # n_steps = buffer_size / slots
budgets:
  smoke:
    total_timesteps: 400
    num_races: 1
    env: {laps: 1, max_steps: 200}
    policy: {net_arch: [32, 32, 32]}
    hyperparams: {batch_size: 50, buffer_size: 200}
  quick:
    total_timesteps: 200000
  standard:
    total_timesteps: 2000000        # ~6 min on one core of this machine
    select: {from_timesteps: 1500000, races: 10, laps: 5, max_steps: 6000}   # candidates 1.5 M, 1.6 M, ..., 2 M and the final model
  paper:
    total_timesteps: 15000000
    policy: {net_arch: [512, 512, 512]}
  general:                          # the generalisation tier: train on racing/Procedural-v1 (a new track every race)
    total_timesteps: 3000000
    checkpoint_every: 250000        # candidates 2 M, 2.25 M, ..., 3 M
    select: {from_timesteps: 2000000, races: 6, laps: 3, max_steps: 8000}   # 6 generated *training* tracks, one race each
