# protocol: the racing paper's evaluation protocol and the generalisation table, as runner cells.
# Every car of a race is driven by the agent under test (opponents: self), 20 races of 5 laps
# per training seed, 0.5 m start jitter; episode i of training seed s resets with
# benchmarks.evaluation.episode_seed(10000 + s, i), so every agent races the same races (same
# track, grid and jitter) and the heuristic's time on the same race is the reference.
# Results: docs/results/racing/protocol/ (docs/results/racing.md says which cells were run).
#   drivebench run --suite racing/suites/protocol.yaml --out docs/results/racing/protocol --workers 1
description: The racing protocol (Table I and its extras) and the generalisation table; 3 seeds x 20 races.
budget: standard
seeds: 3
episodes: 20
envs:
  racing/Oval-v0:
    # Table I: the same cells as the standard suite's racing/Oval-v0 (benchmarks/suites/standard.yaml).
    env_kwargs: {opponents: self, laps: 5, start_jitter: 0.5}
    models: docs/results/racing/models
    train: false
    agents:
      - heuristic
      - random
      - sac
      - ppo
      - sac-gail-0.1
      - sac-gail-0.5
      - ppo-gail-0.1
      - ppo-gail-0.5
      - ppo-gail-bc-0.1
      - ppo-gail-bc-0.5
      - sac-gail-bc-0.1
      - sac-gail-bc-0.5
  racing/Circuit-v0:
    # The oval-trained models on a track they never saw.
    env_kwargs: {opponents: self, laps: 5, start_jitter: 0.5}
    models: docs/results/racing/models
    train: false
    agents:
      - heuristic
      - sac
      - ppo
  racing/Procedural-v1:
    # Generalisation: a new held-out generated track per race (racing.generalisation.RACED_ON);
    # the same cells as the standard suite's. dagger and residual-sac are the models trained on
    # racing/Procedural-v2 (published into models-general by the standard suite's run).
    env_kwargs: {opponents: self, laps: 5, start_jitter: 0.5, track_seeds: heldout}
    models: docs/results/racing/models-general
    budget: general
    train: false
    agents:
      - heuristic
      - sac
      - ppo
      - dagger
      - residual-sac
  racing/Oval-v1:
    # Generalisation: the oval, never seen by the models trained on generated tracks.
    env_kwargs: {opponents: self, laps: 5, start_jitter: 0.5}
    models: docs/results/racing/models-general
    budget: general
    train: false
    agents:
      - heuristic
      - sac
      - ppo
      - dagger
      - residual-sac
  racing/Circuit-v1:
    # Generalisation: the circuit, never trained on; the same cells as the standard suite's.
    env_kwargs: {opponents: self, laps: 5, start_jitter: 0.5}
    models: docs/results/racing/models-general
    budget: general
    train: false
    agents:
      - heuristic
      - sac
      - ppo
      - dagger
      - residual-sac
  racing/Procedural-v2:
    # Generalisation: the 100 held-out tracks of the full shape set (hairpins to 180 deg, chicanes),
    # 100 races per seed, each on one of them drawn by its episode seed, with replacement (62-67
    # distinct tracks; track_seeds: heldout-100; the same cells as the standard suite's). sac is the
    # model trained on racing/Procedural-v1; dagger and residual-sac were trained here, on the
    # training seeds. dagger-plr (one seed) is raced by racing/suites/curriculum.yaml.
    env_kwargs: {opponents: self, laps: 5, start_jitter: 0.5, track_seeds: heldout-100}
    models: docs/results/racing/models-general
    budget: general
    episodes: 100
    train: false
    agents:
      - heuristic
      - sac
      - dagger
      - residual-sac
