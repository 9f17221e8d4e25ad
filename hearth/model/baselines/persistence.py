"""`persistence`: nothing moves. Its F1 is 0 by construction; it checks the pipeline end to end."""

from __future__ import annotations

import numpy as np

from hearth.data import Day, Household
from hearth.model.base import Predictor, Relocations, register

from .common import no_moves


@register
class Persistence(Predictor):
    name = "persistence"

    def fit(self, household: Household, train_days: list[Day], val_days: list[Day]) -> None:
        pass

    def predict_day(self, household: Household, day: Day, refs: np.ndarray) -> Relocations:
        return no_moves(household, day, refs)
