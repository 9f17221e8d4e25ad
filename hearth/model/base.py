"""The interface every relocation predictor implements (baselines, STOT, SLaTe-PRO).

A predictor sees a whole (activity-masked) day and the references to predict at, so that it can
batch; at reference r it may use only `location[0..r]`, `activity[0..r-1]` and the clock
(EVALUATION.md). tests/eval checks this by perturbing the future of a day.

Output per reference r, window w (1..6 ticks) and movable object i: the object's predicted first
destination within the window and the probability of that move. The predicted set R̂_w(r) is
`prob[r, w] >= thresholds[w]`; thresholds are chosen for F1 on validation days.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from hearth.data import Day, Household

WINDOWS = 6  # windows 1..6 ticks = 10..60 minutes


@dataclass
class Relocations:
    refs: np.ndarray  # (R,) reference ticks
    dest: np.ndarray  # (R, W, M) int: predicted first destination (node index) of movable object m
    prob: np.ndarray  # (R, W, M) float: probability that m first moves to dest within w ticks
    next_activity: np.ndarray | None = None  # (R, A) distribution over the next activity, if modelled

    def __post_init__(self):
        R = len(self.refs)
        assert self.dest.shape[:2] == (R, WINDOWS) and self.dest.shape == self.prob.shape, (
            f"dest {self.dest.shape} / prob {self.prob.shape} for {R} refs")


class Predictor(ABC):
    """Learns from training days; predicts relocations for every reference of a day.

    Optional class attributes / methods the evaluator (hearth.eval) uses when present:
    - `search_space: dict[str, list]`: constructor settings that hearth.eval.tuning chooses by
      cross-validation inside the training days (with the per-window thresholds);
    - `cv_folds: int`: folds for that (default 5; 1 = one hold-out split of the last 6 training
      days, fitted once, for models too slow to fit five times);
    - `smoke_config: dict`: small settings for the generic no-future-leak test;
    - `load(path) -> Predictor` (classmethod): used by `hearth eval --checkpoint`; the loaded
      predictor keeps its own thresholds.
    """

    name: ClassVar[str]

    def __init__(self):
        self.thresholds = np.full(WINDOWS, 0.5)  # per window; tuned on validation days

    @abstractmethod
    def fit(self, household: Household, train_days: list[Day], val_days: list[Day]) -> None:
        """Learn from training days; validation days only for early stopping / model choice."""

    @abstractmethod
    def predict_day(self, household: Household, day: Day, refs: np.ndarray) -> Relocations:
        """Predict at each reference tick of `refs` (using only what EVALUATION.md allows)."""

    def decide(self, rel: Relocations) -> np.ndarray:
        """(R, W, M) bool: which objects are in the predicted set."""
        return rel.prob >= self.thresholds[None, :, None]


_REGISTRY: dict[str, type[Predictor]] = {}


def register(cls: type[Predictor]) -> type[Predictor]:
    """Class decorator: make a predictor buildable by its `name`."""
    if cls.name in _REGISTRY and _REGISTRY[cls.name] is not cls:
        raise ValueError(f"predictor name {cls.name!r} registered twice")
    _REGISTRY[cls.name] = cls
    return cls


def build(name: str, **config) -> Predictor:
    import hearth.model  # noqa: F401  (registers every built-in predictor)

    if name not in _REGISTRY:
        raise KeyError(f"unknown model {name!r}; known: {', '.join(sorted(_REGISTRY))}")
    return _REGISTRY[name](**config)


def names() -> list[str]:
    import hearth.model  # noqa: F401

    return sorted(_REGISTRY)
