run: nearaccident-Intersection-v0__hrl__s4
env_id: nearaccident/Intersection-v0
seed: 4
budget: standard
code_version: drivebench 0.1.0+g60f89e3
recipe:
  agent: hrl
  data:
    episodes: 600
    action_noise: 0.2
    switch_prob: 0.1
    synthetic_states: 20000
    val_fraction: 0.2
    rule: ttc
  coil:
    hidden: 128
    branch_hidden: 64
    lr: 0.001
    batch_size: 256
    max_epochs: 15
    patience: 3
    relabel_all_modes: true
  ppo:
    episodes: 500
    learning_rate: 0.0001
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.1
    vf_coef: 0.5
    max_grad_norm: 0.5
    n_steps: 200
    batch_size: 50
    n_epochs: 10
    backbone:
    - 64
    - 64
    activation: tanh
  interval: 5
  low_level_ppo: null
  margin_penalty: 0.5
