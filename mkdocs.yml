site_name: drivebench
site_description: A physics-simulation benchmark for driving agents, with leaderboards you can trust.
docs_dir: docs
strict: true
hooks:
  - docs/hooks/envspec.py
exclude_docs: |
  hooks/
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
nav:
  - Getting started: index.md
  - Environments:
      - Racing overview: racing.md
      - nearaccident/Intersection-v0: envs/nearaccident-intersection-v0.md
      - Near-accident scenario family: nearaccident-family.md
      - nearaccident/HiddenIntent-v0: envs/nearaccident-hiddenintent-v0.md
      - nearaccident/CrossTraffic-v0: envs/nearaccident-crosstraffic-v0.md
      - nearaccident/HaltingCar-v0: envs/nearaccident-haltingcar-v0.md
      - nearaccident/WrongDirection-v0: envs/nearaccident-wrongdirection-v0.md
      - nearaccident/UnprotectedTurn-v0: envs/nearaccident-unprotectedturn-v0.md
      - nearaccident/Merge-v0: envs/nearaccident-merge-v0.md
      - racing/Oval-v0: envs/racing-oval-v0.md
      - racing/Circuit-v0: envs/racing-circuit-v0.md
      - racing/Oval-v1: envs/racing-oval-v1.md
      - racing/Circuit-v1: envs/racing-circuit-v1.md
      - racing/Procedural-v1: envs/racing-procedural-v1.md
      - racing/Procedural-v2: envs/racing-procedural-v2.md
      - Near-accident agents: nearaccident-agents.md
  - Running benchmarks: running.md
  - Adding an agent: adding-an-agent.md
  - Adding a suite: adding-a-suite.md
  - CSV schemas: csv-schemas.md
  - Statistics: statistics.md
  - Running on Ray: ray.md
  - Performance: performance.md
  - Provenance: provenance.md
  - Results:
      - Standard leaderboard: results/standard.md
      - Near-accident: results/nearaccident.md
      - Near-accident family, scripted: results/family/summary.md
      - Near-accident family, learned: results/family-learned.md
      - Racing: results/racing.md
      - "Racing history: the defective GAIL and BC": results/racing-imitation-v1.md
      - Racing reproducibility: results/racing-reproducibility.md
      - Racing speed profile: results/racing-perf-profile.md
      - History of the methods: results/history.md
