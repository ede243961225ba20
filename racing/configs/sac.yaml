# SAC, the racing paper's appendix B in spirit (rl-baselines3-zoo style: defaults, then per-budget overrides).
# One policy drives every car: racing.vec_env gives one VecEnv slot per car, num_races x 5 slots.
# The paper: lr 3e-4 linear, gamma 0.995, batch 128, tau 0.005, init_entcoef 0.5,
# steps_per_update 20 (one gradient step per 20 agent steps), 3 x 512 units, normalize: true.
# Here, measured on this machine (docs/results/racing.md, "Budgets"):
# - initial entropy coefficient 0.05, not 0.5: our per-step rewards are ~0.1, and at 0.5 the
#   entropy bonus drowns them (1 M transitions at 0.5: the cars learned to stand still; the
#   paper itself notes SAC's sensitivity to reward scale);
# - one gradient step per 4 agent steps, not 20 (at 1 per 20, 300 k transitions gave no lap);
# - 3 x 256 units (3 x 512 runs ~4x fewer gradient steps/s here), a 1e6 replay buffer;
# - training races of 1000 steps (50 s) and dense progress shaping 0.1 per metre; wall
#   penalties at the env's defaults (3x penalties made sac timid: 0 laps after 300 k).
algo: SAC
defaults:
  total_timesteps: 300000           # agent steps (transitions), summed over cars
  checkpoint_every: 50000           # weights-only snapshots (checkpoints/<t>/) to evaluate long runs early
  num_races: 1                      # 1 race x 5 cars = 5 slots (4 races learn no faster per gradient step)
  env:                              # racing.vec_env / RaceConfig keywords for training
    laps: 5
    max_steps: 1000                 # 50 s races: frequent fresh starts from the grid
    start_jitter: 0.5
    rewards: {progress_per_m: 0.1}   # the paper's other terms at their defaults (racing/rewards.py)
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
    ent_coef: auto_0.05             # learned entropy coefficient, initial 0.05 (paper: 0.5; see above)
    steps_per_update: 4             # agent steps per gradient step (paper: 20); scaled to the slots
    buffer_size: 1000000
    learning_starts: 5000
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
    total_timesteps: 300000         # ~17 min on one core of this machine
    checkpoint_every: 25000         # the selection's candidates: 150 k, 175 k, ..., 300 k
    select: {from_timesteps: 150000, races: 10, laps: 5, max_steps: 6000}   # keep the best checkpoint on held-out races (docs/results/racing.md)
  paper:
    total_timesteps: 15000000
    policy: {net_arch: [512, 512, 512]}
    hyperparams: {buffer_size: 4000000}
  general:                          # the generalisation tier: train on racing/Procedural-v1 (a new track every race)
    total_timesteps: 400000         # target: training + selection <= 60 min on the 2-core machine
    checkpoint_every: 50000         # candidates 250 k, 300 k, 350 k, 400 k
    select: {from_timesteps: 250000, races: 6, laps: 3, max_steps: 8000}   # 6 generated *training* tracks, one race each
