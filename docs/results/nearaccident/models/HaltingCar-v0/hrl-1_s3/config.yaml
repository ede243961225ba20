run: nearaccident-HaltingCar-v0__hrl-1__s3
env_id: nearaccident/HaltingCar-v0
seed: 3
budget: standard
code_version: drivebench 0.1.0+g95a0d93
recipe:
  agent: hrl-1
  data:
    episodes: 200
    action_noise: 0.2
    switch_prob: 0.1
    val_fraction: 0.2
  coil:
    hidden: 128
    branch_hidden: 64
    lr: 0.001
    batch_size: 256
    max_epochs: 20
    patience: 3
    relabel_all_modes: true
  ppo:
    episodes: 600
    learning_rate: 0.001
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.01
    vf_coef: 0.5
    max_grad_norm: 0.5
    n_steps: 100
    batch_size: 50
    n_epochs: 20
    backbone:
    - 64
    - 64
    activation: tanh
  interval: 1
  normalize_obs: true
  select_every: 60
  select_episodes: 40
