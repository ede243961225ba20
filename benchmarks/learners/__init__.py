"""Learners shared by both suites: SB3 glue, GAIL, BC and weights-only model files."""
