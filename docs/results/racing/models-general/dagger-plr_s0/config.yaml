agent: dagger-plr
env_id: racing/Procedural-v2
seed: 0
budget: general
code_version: drivebench 0.1.0+g74c6845-dirty
config:
  rounds: 10
  steps_per_round: 40000
  num_races: 4
  beta_decay: 0.5
  gradient_steps: 2000
  batch_size: 256
  learning_rate: 0.001
  net_arch:
  - 256
  - 256
  - 256
  activation: relu
  laps: 2
  max_steps: 4000
  start_jitter: 0.5
  select_last: 4
  select_races: 6
  select_laps: 3
  select_max_steps: 8000
  curriculum: plr
  on_finish: park
  replay_prob: 0.5
  buffer_size: 32
  temperature: 0.3
  staleness: 0.3
