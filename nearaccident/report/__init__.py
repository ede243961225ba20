"""The near-accident suite's ``drivebench report`` sections (registered on import by the suite's plug-in)."""

from nearaccident.report import family, seed  # noqa: F401  (each module registers its sections)
