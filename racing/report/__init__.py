"""The racing suite's ``drivebench report`` sections (registered on import by the suite's plug-in)."""

from racing.report import sections  # noqa: F401  (the module registers its sections)
