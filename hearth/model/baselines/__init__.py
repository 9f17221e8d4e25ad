"""Honest baselines, registered by name: persistence, lookup, markov, fremen (numpy only)."""

from . import fremen, lookup, markov, persistence  # noqa: F401  (registers them)
