"""Availability masking and the cross-validated threshold choice."""

from pathlib import Path

import numpy as np
import pytest

from hearth.data import load_days, load_household
from hearth.eval.masking import mask_day
from hearth.eval.protocol import evaluate
from hearth.eval.tuning import best_threshold, fit_tuned, folds_of, grid
from hearth.model.base import Predictor, register
from hearth.model.baselines.common import no_moves
from hearth.model.baselines.lookup import Lookup

ROOT = Path(__file__).resolve().parents[3].parent / "shared" / "homer_plus"
pytestmark = pytest.mark.skipif(not ROOT.exists(), reason="shared/homer_plus not present")


@pytest.fixture(scope="module")
def household_c():
    h = load_household(ROOT / "householdC")
    return h, load_days(ROOT / "householdC", h, [f"{i:03d}" for i in list(range(8)) + [60, 61]])


def test_masking_rates_seed_and_nesting(household_c):
    h, days = household_c
    day = days[0]
    assert (mask_day(h, day, 100).activity == day.activity).all()
    assert (mask_day(h, day, 0).activity == h.unknown_id).all()
    assert (mask_day(h, day, 0).location == day.location).all()
    a50, again = mask_day(h, day, 50, seed=3).activity, mask_day(h, day, 50, seed=3).activity
    assert (a50 == again).all() and not (a50 == mask_day(h, day, 50, seed=4).activity).all()
    hidden = {p: mask_day(h, day, p, seed=3).activity == h.unknown_id for p in (25, 50, 75)}
    assert (hidden[75] <= hidden[50]).all() and (hidden[50] <= hidden[25]).all()  # nested masks
    rate = np.mean([(mask_day(h, d, 25, seed=s).activity == h.unknown_id).mean() for d in days for s in range(5)])
    assert 0.65 < rate < 0.85
    with pytest.raises(ValueError):
        mask_day(h, day, 120)


def test_best_threshold_maximises_f1():
    prob = np.array([0.9, 0.8, 0.8, 0.4, 0.2])
    correct = np.array([True, True, False, True, False])
    t, f = best_threshold(prob, correct, n_true=4)
    # top-3 cut: TP 2 of 3 predicted, 4 true → F1 4/7; top-4: TP 3 of 4 → 6/8 (best); top-5: 6/9
    assert f == pytest.approx(6 / 8) and 0.2 < t < 0.4
    assert best_threshold(prob, np.zeros(5, bool), 4) == (float("inf"), 0.0)


def test_grid_and_folds():
    assert len(grid(Lookup)) == 24 and grid(Lookup, {"k": 5, "backoff": 1.0, "prior": 0.0, "label": "last"}) == [
        {"k": 5, "backoff": 1.0, "prior": 0.0, "label": "last"}]
    assert [len(f) for f in folds_of(60, 5)] == [12] * 5


SEEN: dict[str, set] = {"fit": set(), "predict": set()}


@register
class _Spy(Predictor):
    """Records which days it is shown; predicts nothing."""

    name = "_spy_tuning"

    def fit(self, household, train_days, val_days):
        SEEN["fit"].update(d.name for d in train_days + val_days)

    def predict_day(self, household, day, refs):
        SEEN["predict"].add(day.name)
        return no_moves(household, day, refs)


def test_tuning_sees_only_training_days(household_c):
    h, days = household_c
    train, test = days[:8], days[8:]
    tuned = fit_tuned("_spy_tuning", h, train, folds=4)
    assert SEEN["fit"] <= {d.name for d in train} and SEEN["predict"] <= {d.name for d in train}
    evaluate(tuned.predictor, h, test)
    assert SEEN["fit"].isdisjoint(d.name for d in test)


def test_tuned_lookup_chooses_finite_thresholds(household_c):
    h, days = household_c
    tuned = fit_tuned("lookup", h, days[:8], folds=4, fixed={"k": 2, "backoff": 2.0, "prior": 0.0, "label": "last"})
    assert np.isfinite(tuned.thresholds).all() and (tuned.cv_f1 > 0.2).all()
    assert (tuned.predictor.thresholds == tuned.thresholds).all()
