# standard: the published leaderboard (docs/results/standard/). At least 5 seeds
# for near-accident and 3 for racing (tests/benchmarks/test_suites.py checks it).
# Racing: 20 races of 5 laps per seed, as in the racing paper's evaluation.
# Add an agent: one line under its env's `agents`.
description: The published leaderboard; 5 seeds x 200 episodes near-accident, 3 seeds racing.
budget: standard
seeds: 5
episodes: 20
envs:
  nearaccident/Intersection-v0:
    seeds: 5
    episodes: 200
    # Published models (drivebench publish; docs/results/nearaccident/models/README.md)
    # are evaluated instead of retrained; an agent without one there is trained at the standard
    # budget (a few minutes per seed; the expert data and CoIL net of a seed are built once).
    models: docs/results/nearaccident/models/Intersection-v0
    agents:
      - random
      - coast
      - full-throttle
      - expert-timid
      - expert-normal
      - expert-aggressive
      - expert-switch
      - expert-switch-1
      - oracle
      - bc
      - coil-timid
      - coil-normal
      - coil-aggressive
      - hrl
      - hrl-1
      - hrl-scratch
      - ppo
  nearaccident/HiddenIntent-v0:
    # The scenario family (docs/nearaccident-family.md), 5 seeds x 200 episodes: its scripted
    # agents and the learned ones of docs/results/family-learned.md (CoIL, BC, hrl, hrl-1, flat
    # ppo), trained at the standard budget (nearaccident/training.py). hrl, bc and coil-*
    # are published per scenario (models:), so they are evaluated, not retrained; hrl-1 and ppo
    # are not published yet (a rerun trains them).
    models: docs/results/nearaccident/models/HiddenIntent-v0   # hrl, bc, coil-*: published (drivebench run --publish)
    seeds: 5
    episodes: 200
    agents: &family_agents
      - expert-timid
      - expert-aggressive
      - expert-switch
      - switch-rule
      - oracle
      - hrl
      - bc
      - ppo
      - coil-timid
      - coil-aggressive
      - hrl-1
  nearaccident/CrossTraffic-v0:
    # The scenario family: as HiddenIntent-v0.
    models: docs/results/nearaccident/models/CrossTraffic-v0   # hrl, bc, coil-*: published (drivebench run --publish)
    seeds: 5
    episodes: 200
    agents: *family_agents
  nearaccident/HaltingCar-v0:
    # The scenario family: as HiddenIntent-v0.
    models: docs/results/nearaccident/models/HaltingCar-v0   # hrl, bc, coil-*: published (drivebench run --publish)
    seeds: 5
    episodes: 200
    agents: *family_agents
  nearaccident/WrongDirection-v0:
    # The scenario family: as HiddenIntent-v0.
    models: docs/results/nearaccident/models/WrongDirection-v0   # hrl, bc, coil-*: published (drivebench run --publish)
    seeds: 5
    episodes: 200
    agents: *family_agents
  nearaccident/UnprotectedTurn-v0:
    # The scenario family: as HiddenIntent-v0.
    models: docs/results/nearaccident/models/UnprotectedTurn-v0   # hrl, bc, coil-*: published (drivebench run --publish)
    seeds: 5
    episodes: 200
    agents: *family_agents
  nearaccident/Merge-v0:
    # The scenario family: as HiddenIntent-v0.
    models: docs/results/nearaccident/models/Merge-v0   # hrl, bc, coil-*: published (drivebench run --publish)
    seeds: 5
    episodes: 200
    agents: *family_agents
  racing/Oval-v0:
    # The racing paper's Table I (docs/results/racing.md): 3 training seeds, 20 races of
    # 5 laps per seed, every car driven by the agent under test (opponents: self).
    seeds: 3
    env_kwargs: {opponents: self, laps: 5, start_jitter: 0.5}   # the protocol's jitter
    # Published models (drivebench publish) are evaluated instead of retrained;
    # an agent without one there is trained at the standard budget (~6-20 min per seed).
    models: docs/results/racing/models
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
    env_kwargs: {start_jitter: 0.5}
    agents:
      - heuristic
      - random
  racing/Oval-v1:
    # observation v1 (track-agnostic, docs/racing.md); no learned model is published for it yet
    env_kwargs: {start_jitter: 0.5}
    agents:
      - heuristic
      - random
  racing/Circuit-v1:
    # Generalisation (docs/results/racing.md, "Racers that generalise"): the circuit is never
    # trained on. The protocol (every car driven by the agent under test, 5 laps, 0.5 m jitter);
    # sac and ppo are the published models trained on racing/Procedural-v1 at the general
    # budget (docs/results/racing/models-general/README.md), evaluated, never retrained here.
    seeds: 3
    env_kwargs: {opponents: self, laps: 5, start_jitter: 0.5}
    models: docs/results/racing/models-general
    budget: general
    train: false
    agents:
      - heuristic
      - random
      - sac
      - ppo
      - dagger
      - residual-sac
  racing/Procedural-v1:
    # held-out generated tracks, a new one per race (docs/envs/racing-procedural-v1.md); the
    # same protocol and models as racing/Circuit-v1
    seeds: 3
    env_kwargs: {opponents: self, laps: 5, start_jitter: 0.5, track_seeds: heldout}
    models: docs/results/racing/models-general
    budget: general
    train: false
    agents:
      - heuristic
      - random
      - sac
      - ppo
  racing/Procedural-v2:
    # the full-shape generator (hairpins to 180 deg, chicanes, docs/envs/racing-procedural-v2.md):
    # the 100 held-out tracks (heldout-100), 5 laps, every car the agent's. dagger and
    # residual-sac are trained here (on the generator's training seeds, never on a held-out
    # track) at the general budget and published into models-general (drivebench run
    # --publish); sac is the one trained on racing/Procedural-v1, evaluated, never retrained.
    seeds: 3
    episodes: 100
    env_kwargs: {opponents: self, laps: 5, start_jitter: 0.5, track_seeds: heldout-100}
    models: docs/results/racing/models-general
    budget: general
    agents:
      - heuristic
      - random
      - sac
      - dagger
      - residual-sac
