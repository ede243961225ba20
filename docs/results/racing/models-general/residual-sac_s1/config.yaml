agent: residual-sac
env_id: racing/Procedural-v2
seed: 1
budget: general
code_version: drivebench 0.1.0+gf4c7b68
config:
  scale: 0.3
  total_timesteps: 150000
  checkpoint_every: 50000
  num_races: 1
  laps: 5
  max_steps: 1000
  learning_starts: 5000
  net_arch:
  - 256
  - 256
  - 256
sac:
  gail: null
  demos: null
  bc: null
  log_every: 5000
  checkpoint_every: 25000
  select:
    from_timesteps: 150000
    races: 10
    laps: 5
    max_steps: 6000
  reward_offset: 0.0
  total_timesteps: 150000
  num_races: 1
  env:
    laps: 5
    max_steps: 1000
    start_jitter: 0.5
    rewards:
      progress_per_m: 0.1
  normalize:
    norm_obs: true
    norm_reward: false
    clip_obs: 10.0
  policy:
    net_arch:
    - 256
    - 256
    - 256
    activation: relu
  hyperparams:
    learning_rate: 0.0003
    learning_rate_schedule: linear
    gamma: 0.995
    batch_size: 128
    tau: 0.005
    ent_coef: auto_0.05
    steps_per_update: 4
    buffer_size: 1000000
    learning_starts: 5000
  algo: SAC
sb3_kwargs:
  learning_rate: linear
  seed: 1
  device: cpu
  verbose: 0
  train_freq:
  - 1
  - step
  gradient_steps: 1
  gamma: 0.995
  batch_size: 128
  tau: 0.005
  ent_coef: auto_0.05
  buffer_size: 1000000
  learning_starts: 5000
