"""Every registered predictor: perturbing a day's future (location after r, activity from r on)
leaves its predictions at r (and before) unchanged. Written over the registry, so models added
later are checked too; a model that is slow to fit may declare a small `smoke_config` dict."""

from pathlib import Path

import numpy as np
import pytest

from hearth.data import load_days, load_household
from hearth.model import build, names
from hearth.model.base import _REGISTRY
from hearth.eval.metrics import reference_ticks

ROOT = Path(__file__).resolve().parents[3].parent / "shared" / "homer_plus"
pytestmark = pytest.mark.skipif(not ROOT.exists(), reason="shared/homer_plus not present")
CUTS = (1, 17, 54, 101)


@pytest.fixture(scope="module")
def data():
    h = load_household(ROOT / "householdC")
    days = load_days(ROOT / "householdC", h, ["000", "001", "002", "003", "004", "005", "060", "061"])
    return h, days[:6], days[6], days[7]


def perturbed(day, other, r):
    """`day` up to r, then `other` day's scene graphs after r and its labels from r on."""
    loc = day.location.copy()
    loc[r + 1:] = other.location[r + 1:]
    act = day.activity.copy()
    act[r:] = (other.activity[r:] + 3) % 26  # labels that certainly differ somewhere
    loc.setflags(write=False), act.setflags(write=False)
    return type(day)(day.name, day.minutes, act, loc)


CASES = [(n, getattr(_REGISTRY[n], "smoke_config", {})) for n in names()] + [("lookup", {"label": "last_active"})]


@pytest.mark.parametrize("name,config", CASES, ids=[f"{n}{'-' + '-'.join(map(str, c.values())) if c else ''}" for n, c in CASES])
def test_predictions_ignore_the_future(name, config, data):
    household, train, day, other = data
    model = build(name, **config)
    model.fit(household, train, train[-1:])
    refs = reference_ticks(day.n_ticks)
    base = model.predict_day(household, day, refs)
    for r in CUTS:
        changed = perturbed(day, other, r)
        assert (changed.location[r + 1:] != day.location[r + 1:]).any()
        rel = model.predict_day(household, changed, refs)
        upto = refs <= r
        assert np.array_equal(rel.dest[upto], base.dest[upto]), f"{name}: destinations at r<={r} saw the future"
        assert np.allclose(rel.prob[upto], base.prob[upto]), f"{name}: probabilities at r<={r} saw the future"
        single = model.predict_day(household, changed, np.array([r]))
        j = int(np.flatnonzero(refs == r)[0])
        assert np.array_equal(single.dest[0], base.dest[j]) and np.allclose(single.prob[0], base.prob[j])


def test_leak_check_can_fail(data):
    """The perturbation does reach a model that peeks one tick ahead."""
    household, train, day, other = data
    model = build("lookup")
    model.fit(household, train, [])
    refs = reference_ticks(day.n_ticks)
    def peek(d):  # what a model that looks one tick ahead would see
        return type(d)(d.name, d.minutes, np.r_[d.activity[1:], d.activity[-1:]], np.r_[d.location[1:], d.location[-1:]])

    base = model.predict_day(household, peek(day), refs)
    rel = model.predict_day(household, peek(perturbed(day, other, 54)), refs)
    assert not np.allclose(rel.prob[refs <= 54], base.prob[refs <= 54])
