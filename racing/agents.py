"""Registers the racing agents with :mod:`benchmarks.agents` (none yet)."""
