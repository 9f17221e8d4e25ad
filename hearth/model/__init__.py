"""Routine prediction models: baselines, STOT, SLaTe-PRO. PyTorch and numpy only, no bus.

Importing this package registers every built-in predictor; build one with `build(name)`.
"""

from .base import WINDOWS, Predictor, Relocations, build, names, register

__all__ = ["WINDOWS", "Predictor", "Relocations", "build", "names", "register"]

from . import baselines  # noqa: E402,F401  (registers persistence, lookup, markov, fremen)
from . import neural  # noqa: E402,F401  (registers stot, slatepro)
