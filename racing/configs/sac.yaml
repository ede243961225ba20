# SAC, the racing paper's appendix B in spirit (rl-baselines3-zoo style: defaults, then per-budget overrides).
# One policy drives every car: racing.vec_env gives one VecEnv slot per car, num_races x 5 slots.
# The paper: lr 3e-4 linear, gamma 0.995, batch 128, tau 0.005, init_entcoef 0.5,
# steps_per_update 20 (one gradient step per 20 agent steps), 3 x 512 units, normalize: true.
# Here: the same, with 3 x 256 units (3 x 512 runs ~4x fewer gradient steps/s on this
# machine; see docs/results/racing.md, "Budgets"), and a 1e6 replay buffer.
algo: SAC
defaults:
  total_timesteps: 1000000          # agent steps (transitions), summed over cars
  checkpoint_every: 100000          # weights-only snapshots (checkpoints/<t>/) to evaluate long runs early
  num_races: 4                      # 4 races x 5 cars = 20 slots, as the paper's 4 envs
  env:                              # racing.vec_env / RaceConfig keywords for training
    laps: 5
    max_steps: 3000                 # 150 s: a 5-lap race on the oval takes ~75 s
    rewards: {progress_per_m: 0.01} # small dense shaping on top of the paper's terms
  normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
  policy:
    net_arch: [256, 256, 256]
    activation: relu
  hyperparams:
    learning_rate: 3.0e-4
    learning_rate_schedule: linear
    gamma: 0.995
    batch_size: 128
    tau: 0.005
    ent_coef: auto_0.5              # learned entropy coefficient, initial 0.5
    steps_per_update: 20            # agent steps per gradient step; scaled to the slots below
    buffer_size: 1000000
    learning_starts: 10000
budgets:
  smoke:
    total_timesteps: 400
    num_races: 1
    env: {laps: 1, max_steps: 200}
    policy: {net_arch: [32, 32, 32]}
    hyperparams: {learning_starts: 100, batch_size: 32, buffer_size: 10000}
  quick:
    total_timesteps: 50000
  standard:
    total_timesteps: 1000000
  paper:
    total_timesteps: 15000000
    policy: {net_arch: [512, 512, 512]}
    hyperparams: {buffer_size: 4000000}
