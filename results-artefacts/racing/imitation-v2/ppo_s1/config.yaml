agent: ppo
env_id: racing/Oval-v0
seed: 1
budget: standard
code_version: drivebench 0.1.0+g0cd00ab
sb3_kwargs:
  learning_rate: linear
  seed: 1
  device: cpu
  verbose: 0
  n_steps: 1024
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  n_epochs: 3
  ent_coef: 0.005
  batch_size: 2048
config:
  gail: null
  demos: null
  bc: null
  log_every: 5000
  checkpoint_every: 100000
  select:
    from_timesteps: 1500000
    races: 10
    laps: 5
    max_steps: 6000
  reward_offset: 0.0
  total_timesteps: 2000000
  num_races: 4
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
    activation: tanh
  hyperparams:
    learning_rate: 0.0003
    learning_rate_schedule: linear
    gamma: 0.995
    gae_lambda: 0.95
    clip_range: 0.2
    n_epochs: 3
    ent_coef: 0.005
    batch_size: 2048
    buffer_size: 20480
  algo: PPO
