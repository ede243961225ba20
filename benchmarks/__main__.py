"""``python -m benchmarks`` is the ``drivebench`` command."""

from benchmarks.cli import main

raise SystemExit(main())
