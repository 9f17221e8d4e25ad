"""hearth.queries on real (one-epoch) SLaTe-PRO and STOT networks: the beliefs are the model's own
prediction, a zero-weight answer changes nothing (the rollout mirrors the model's), an answer
moves the asked object as it says, the valued questions use no future, and choosing is timed."""

from __future__ import annotations

import time

import numpy as np
import pytest
import torch

from hearth.data import Day, load_days, load_household
from hearth.model import build
from hearth.queries import Asked, Asker, QueryConfig, QueryPolicy, query_model, to_relocations

HOMER_A = "/work/shared/homer_plus/householdA"
REFS = np.array([20, 45, 70])


@pytest.fixture(scope="module")
def fitted():
    torch.manual_seed(0)
    h = load_household(HOMER_A)
    days = load_days(HOMER_A, h, names=["000", "001", "002", "060", "061"])
    models = {}
    for name in ("slatepro", "stot"):
        m = build(name, train_config={"epochs": 1, "threads": 1})
        m.fit(h, days[:2], days[2:3])
        models[name] = m
    return h, days, models


@pytest.mark.parametrize("name", ["slatepro", "stot"])
def test_beliefs_are_the_prediction_and_zero_weight_changes_nothing(fitted, name):
    h, days, models = fitted
    p, day = models[name], days[3]
    rel = p.predict_day(h, day, REFS)
    qm = query_model(p)
    ctx = qm.prepare(h, day)
    base = qm.beliefs(ctx, REFS)
    mine = to_relocations(base)
    assert np.allclose(mine.prob, rel.prob, atol=1e-5)
    assert (mine.dest == rel.dest)[rel.prob > 0].all()
    assert qm.kinds == (("activity", "object") if name == "slatepro" else ("object",))
    qm0 = query_model(p, alpha=0.0)
    m = int(np.argmax(base[0].p_move[2]))
    asked = [Asked(20, "activity", activity=h.activity_index["breakfast"])] if name == "slatepro" else []
    asked.append(Asked(20, "object", m, True))
    post = qm0.conditioned(ctx, {b.ref: b for b in base}, asked)
    if name == "slatepro":
        assert np.allclose(post[0].dist, base[0].dist, atol=1e-5)
    others = np.arange(base[0].dist.shape[1]) != m
    assert np.allclose(post[-1].dist[:, others], base[0].dist[:, others], atol=1e-5)
    assert post[-1].p_move[2, m] == pytest.approx(1.0)


def test_answers_move_the_latent_and_no_future_is_read(fitted):
    h, days, models = fitted
    p, a, b = models["slatepro"], days[3], days[4]
    policy = QueryPolicy(query_model(p), h, QueryConfig(threshold=0.0))
    r = 45
    mixed = Day(a.name, a.minutes, np.concatenate([a.activity[:r], b.activity[r:]]),
                np.concatenate([a.location[:r + 1], b.location[r + 1:]]))
    gains = []
    for day in (a, mixed):
        ctx = policy.model.prepare(h, day)
        base = policy.model.beliefs(ctx, np.array([r]))
        cands = policy.value(ctx, base)[0]
        gains.append({(c.question.kind, c.question.about): c.question.gain for c in cands})
    assert gains[0] == gains[1] and gains[0]  # the same questions, valued the same, whatever comes next
    ctx = policy.model.prepare(h, a)
    base = policy.model.beliefs(ctx, np.array([r]))[0]
    acts = [h.activity_index[x] for x in ("breakfast", "dinner")]
    post = policy.model.conditioned(ctx, {r: base}, [Asked(r, "activity", activity=x) for x in acts])
    assert not np.allclose(post[0].dist, post[1].dist)  # different answers, different predictions


def test_asker_choose_and_condition_with_budget_and_garbled_answers(fitted):
    h, days, models = fitted
    p, day = models["slatepro"], days[3]
    asker = Asker(QueryPolicy(query_model(p), h, QueryConfig(threshold=0.0, daily_budget=2)))
    torch.set_num_threads(1)
    asked, start = [], time.perf_counter()
    for r in (30, 40, 50):
        asked.append(asker.choose(p, h, day, r, None))
    per = (time.perf_counter() - start) / 3
    assert asked[0] is not None and asked[1] is not None and asked[2] is None  # the budget of 2
    assert per < 5.0  # generous: a loaded CI box; benchmarks/bench_queries.py measures it properly
    q = asked[1]
    assert asker.condition(p, h, day, 40, q, "perhaps") is None  # garbled: keep the prediction
    good = "yes" if q.kind == "object" else "none"
    rel = asker.condition(p, h, day, 40, q, good)
    assert rel.prob.shape == (1, 6, len(h.movable))
