# family: the seed report's and H-ReIL's learned agents on the near-accident scenario family
# (docs/results/family-learned.md), beside the family's scripted agents.
# 5 training seeds x 200 evaluation episodes per scenario, at the family's standard budget
# (nearaccident/training.py). Run it niced, in the background; rerunning resumes:
#   DRIVEBENCH_CACHE_DIR=runs/family-learned/cache nice -n 10 drivebench run \
#     --suite nearaccident/suites/family.yaml --out runs/family-learned --workers 2 --quiet
# hrl-1 (a mode every step) runs last. The committed rows (every agent, 5 seeds, all six
# scenarios) were run in pieces: docs/results/family-learned.md, "How it was run".
# Every scenario of the family is listed; the committed sweeps (what docs/results/family-learned.md says)
# are merged into the standard leaderboard (docs/results/standard/), whose suite lists the same cells.
# Cells run agent by agent in this order (hrl's five seeds before the baselines that train).
# A scenario added to nearaccident/scenarios/ gets the learned agents by registration;
# list it here to measure it.
description: Learned (coil-*, bc, hrl, hrl-1, ppo) and scripted agents on the scenario family; 5 seeds x 200 episodes.
budget: standard
seeds: 5
episodes: 200
envs:
  nearaccident/HiddenIntent-v0:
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
    agents: *family_agents
  nearaccident/HaltingCar-v0:
    agents: *family_agents
  nearaccident/WrongDirection-v0:
    agents: *family_agents
  nearaccident/UnprotectedTurn-v0:
    agents: *family_agents
  nearaccident/Merge-v0:
    agents: *family_agents
