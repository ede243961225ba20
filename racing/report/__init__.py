"""The racing suite's ``drivebench report`` sections (registered on import by the suite's plug-in).

Each module places one kind of result; what they compute lives in :mod:`racing.analysis`:

- :mod:`racing.report.table_i`: Table I, the SAC/PPO ratio and the protocol's extras;
- :mod:`racing.report.training`: the published models' training times, curves and BC losses;
- :mod:`racing.report.generalisation`: the generalisation table and its targets;
- :mod:`racing.report.perf`: before/after a speed change;
- :mod:`racing.report.reproducibility`: the same cells raced by two sweeps.
"""

from racing.report import generalisation, perf, reproducibility, table_i, training  # noqa: F401  (they register their sections)
