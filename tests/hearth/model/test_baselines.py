"""The baselines: valid output, and the quality they reach on real HOMER+ validation days."""

from pathlib import Path

import numpy as np
import pytest

from hearth.data import load_days, load_household
from hearth.eval.metrics import f1, reference_ticks
from hearth.eval.protocol import evaluate
from hearth.eval.tuning import fit_tuned
from hearth.model import build

ROOT = Path(__file__).resolve().parents[3].parent / "shared" / "homer_plus"
pytestmark = pytest.mark.skipif(not ROOT.exists(), reason="shared/homer_plus not present")
BASELINES = ["persistence", "lookup", "markov", "fremen"]


@pytest.fixture(scope="module")
def household_a():
    h = load_household(ROOT / "householdA")
    days = load_days(ROOT / "householdA", h)
    return h, days[:60], days[60:]


@pytest.mark.parametrize("name", BASELINES)
def test_output_is_well_formed(name, household_a):
    h, train, test = household_a
    model = build(name)
    model.fit(h, train[:10], [])
    refs = reference_ticks(109)
    rel = model.predict_day(h, test[0], refs)
    M = len(h.movable)
    assert rel.dest.shape == rel.prob.shape == (102, 6, M)
    assert ((rel.prob >= 0) & (rel.prob <= 1 + 1e-9)).all()
    assert ((rel.dest >= 0) & (rel.dest < h.n_nodes)).all()
    current = test[0].location[refs][:, h.movable]
    assert (rel.dest[rel.prob > 0] != np.broadcast_to(current[:, None], rel.dest.shape)[rel.prob > 0]).all()
    if name != "persistence":
        assert (rel.prob > 0).any()


def _score(name, household_a, availability=100, **fixed):
    h, train, test = household_a
    tuned = fit_tuned(name, h, train, availability, folds=3, fixed=fixed)
    return f1(evaluate(tuned.predictor, h, test, availability, keep=False).counts)


def test_persistence_scores_zero(household_a):
    assert (_score("persistence", household_a) == 0).all()


def test_lookup_reaches_the_published_level(household_a):
    # SLaTe-PRO's published 30-minute F1 with labels is 0.57 (test days); lookup must not be weaker
    at_100 = _score("lookup", household_a, 100, k=2, backoff=2.0, prior=0.0, label="last")
    at_0 = _score("lookup", household_a, 0, k=2, backoff=2.0, prior=0.0, label="last")
    assert at_100[2] > 0.6 and at_0[2] > 0.5
    assert at_100[2] > at_0[2]  # labels help


def test_markov_and_fremen_are_real_baselines(household_a):
    assert _score("markov", household_a, k=1, prior=1.0)[2] > 0.5
    assert _score("fremen", household_a, order=16)[2] > 0.25


def test_context_label_uses_only_the_past(household_a):
    from hearth.model.baselines.common import context_label

    h, train, _ = household_a
    idle, unk, b = h.activity_index["idle"], h.unknown_id, h.activity_index["breakfast"]
    act = np.full(109, idle)
    act[10:13] = b
    act[14] = unk
    day = train[0].with_activity(act)
    refs = np.array([10, 11, 13, 16, 60])
    assert context_label(h, day, refs, "last").tolist() == [idle, b, b, idle, idle]
    assert context_label(h, day, refs, "last_active").tolist() == [unk, b, b, b, b]
    with pytest.raises(ValueError):
        context_label(h, day, refs, "next")
