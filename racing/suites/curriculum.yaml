# curriculum: DAgger's training tracks drawn uniformly (dagger) against prioritised level replay
# (dagger-plr: replays the training tracks where the student left cars unfinished; racing/dagger.py,
# docs/racing.md "The curriculum"). One training seed each, trained on racing/Procedural-v2's
# training seeds at the general budget, raced with the protocol (every car the model's, 5 laps,
# 0.5 m start jitter) on the 100 held-out tracks: 100 races, each on a track drawn from them by
# its episode seed (with replacement: 67 distinct tracks for seed 0).
# dagger_s0 is the standard suite's model (published into models-general by its run); dagger-plr_s0
# is trained and published by:
#   drivebench run --suite racing/suites/curriculum.yaml --agents dagger-plr --workers 1 --publish --out runs/curriculum
# then both are raced by:
#   drivebench run --suite racing/suites/curriculum.yaml --workers 1 --out docs/results/racing/curriculum
description: DAgger's curriculum, uniform against prioritised level replay; seed 0, 100 held-out races.
budget: general
seeds: 1
episodes: 100
envs:
  racing/Procedural-v2:
    env_kwargs: {opponents: self, laps: 5, start_jitter: 0.5, track_seeds: heldout-100}
    models: docs/results/racing/models-general
    agents:
      - heuristic
      - dagger
      - dagger-plr
