"""The predictor's and executor's logic together on HOMER+ household A (services/executor/offline.py):
a model fitted on training days predicts live, the executor sends an (instant) robot, and the
recorded resident lives the held-out validation days on top of what the robot did. Scored against
what the resident did."""

from __future__ import annotations

from collections import Counter

import pytest

from hearth.data import load_days, load_household
from hearth.model import build
from services.executor.logic import DONE, FETCH, RETURN, ExecutorConfig
from services.executor.offline import helped, live_days

HOMER_A = "/work/shared/homer_plus/householdA"


@pytest.fixture(scope="module")
def homer_a():
    h = load_household(HOMER_A)
    days = load_days(HOMER_A, h)
    model = build("lookup")
    model.fit(h, days[:20], days[20:21])
    return h, model, days[57:63]  # 3 days for the executor to learn where things live, 3 to score


def test_fetches_before_need_on_homer_a_and_the_threshold_trades_help_for_noise(homer_a):
    h, model, days = homer_a
    figures = {}
    for threshold in (0.4, 0.7):
        log, ex = live_days(h, model, days, ExecutorConfig(threshold=threshold))
        scored = [e for e in log if e[0] >= 3]
        figures[threshold] = helped(h, days, scored)
        # never touches what the resident is using
        assert all(t.obj not in using for _, _, t, using in log), [(k, t.obj) for _, k, t, u in log if t.obj in u]
        # no thrash: no object is fetched to the same place more than twice a day
        per_day = Counter((n, t.obj, t.dest) for n, _, t, _ in log if t.action == FETCH)
        assert max(per_day.values()) <= 2, per_day.most_common(3)
        assert any(t.action == RETURN for _, _, t, _ in scored), "nothing was ever returned"
        assert all(o.state == DONE for o in ex.outcomes)
    (good_lo, bad_lo), (good_hi, bad_hi) = figures[0.4], figures[0.7]
    assert good_lo >= 20 and good_lo > bad_lo, figures  # it helps, in time, more often than not
    assert good_hi + bad_hi < good_lo + bad_lo and bad_hi < bad_lo, figures  # the knob
