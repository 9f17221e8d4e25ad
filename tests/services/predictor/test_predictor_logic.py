"""PredictorLogic: the household clock, the partial day (no future leaks), observation → fit →
prediction, models swapped by name, scene graphs mapped by node name."""

from __future__ import annotations

import numpy as np
import pytest

from hearth.data import UNKNOWN, Day, Household, Node, load_days, load_household
from hearth.model import WINDOWS
from services.predictor.logic import (DayLog, PredictorConfig, PredictorLogic, day_and_tick, names_of,
                                      stamp_of, tick_of_minute)

HOMER_A = "/work/shared/homer_plus/householdA"


@pytest.fixture(scope="module")
def homer_a() -> tuple[Household, list[Day]]:
    h = load_household(HOMER_A)
    return h, load_days(HOMER_A, h, names=[f"{i:03d}" for i in range(6)])


def tiny_household() -> Household:
    nodes = (Node("home", "home", "home", False), Node("kitchen", "kitchen", "Rooms", False),
             Node("cupboard", "cupboard", "Furniture", False), Node("table", "table", "Furniture", False),
             Node("bowl", "bowl", "placable_objects", True), Node("cup", "cup", "placable_objects", True))
    return Household("tiny", nodes, ("unknown", "idle", "breakfast"))


def test_clock_round_trips_every_tick_and_midnight_closes_the_day():
    h = tiny_household()
    for day in (0, 3, 20_000):  # day numbers from 0 or from the Unix epoch
        for k in range(h.n_ticks):
            assert day_and_tick(h, stamp_of(h, day, k)) == (day, k)
    assert tick_of_minute(h, 0) == h.n_ticks - 1 and tick_of_minute(h, 360) == 0
    assert tick_of_minute(h, 365) is None and tick_of_minute(h, 300) is None
    assert day_and_tick(h, stamp_of(h, 1, 0) + 1) is None  # not on a tick


def test_partial_day_shows_only_the_past(homer_a):
    h, days = homer_a
    day = days[0]
    logic = PredictorLogic(h, PredictorConfig(model="persistence"))
    r = 40
    for k in range(r + 1):  # what a live home has produced by tick r: graphs 0..r, labels 0..r-1
        logic.observe_graph(7, k, names_of(h, day.location[k]))
        if k < r:
            logic.observe_label(7, k, h.activities[day.activity[k]])
    part = logic.partial_day(7, r)
    assert part.n_ticks == h.n_ticks and np.array_equal(part.minutes, day.minutes)
    assert np.array_equal(part.location[: r + 1], day.location[: r + 1])
    assert (part.location[r + 1:] == day.location[r]).all()  # the future repeats now
    assert np.array_equal(part.activity[:r], day.activity[:r])
    assert (part.activity[r:] == h.unknown_id).all()


def test_partial_day_ignores_observations_of_the_future():
    """Even if later ticks were already logged (replay, clock skew), the view at r is unchanged."""
    h = tiny_household()
    rng = np.random.default_rng(0)
    prior = np.array([0, 0, 1, 1, 2, 2])
    a, b = DayLog(h, 0, prior), DayLog(h, 0, prior)
    r = 30
    for k in range(h.n_ticks):
        row = {4: int(rng.choice([2, 3])), 5: int(rng.choice([2, 3]))}
        a.add_graph(k, row)
        b.add_graph(k, row if k <= r else {4: 3 if row[4] == 2 else 2, 5: row[5]})
        lab = int(rng.integers(0, 3))
        a.add_label(k, lab)
        b.add_label(k, lab if k < r else (lab + 1) % 3)
    pa, pb = a.partial(r), b.partial(r)
    assert np.array_equal(pa.location, pb.location) and np.array_equal(pa.activity, pb.activity)
    assert not np.array_equal(a.complete().location, b.complete().location)


def test_predictions_identical_when_the_future_is_perturbed(homer_a):
    h, days = homer_a
    cfg = PredictorConfig(model="lookup", observe_days=4, val_days=1, tune=False)
    logic = PredictorLogic(h, cfg)
    for i, d in enumerate(days[:4]):
        logic.observe_day(i, d)
    assert logic.fit_now() and logic.phase == "assisting"
    test, other = days[4], days[5]
    r = 30
    out = []
    for future in (test, other):  # same past, another day's future
        live = PredictorLogic(h, cfg)
        live.install(logic.model)
        for k in range(h.n_ticks):
            src = test if k <= r else future
            live.observe_graph(10, k, names_of(h, src.location[k]))
            live.observe_label(10, k, h.activities[(test if k < r else future).activity[k]])
            if k == r + 3:  # later ticks are logged before predicting at r
                break
        out.append(live.predict(10, r))
    assert out[0] == out[1]
    assert any(m.prob > 0 for w in out[0].windows for m in w), "lookup predicted nothing at all"


def test_graphs_are_mapped_by_name_unknowns_dropped_gaps_carried(homer_a):
    h, days = homer_a
    prior = days[0].location[0]
    logic = PredictorLogic(h, PredictorConfig(model="persistence"), prior=prior)
    # tick 0: only the bowl is reported (on the sink), plus names the household does not have
    logic.observe_graph(0, 0, {"bowl": "sink", "flux_capacitor": "table_1", "cup": "narnia"})
    logic.observe_label(0, 0, "juggling")  # not in the vocabulary
    logic.observe_graph(0, 1, {})  # a tick with nothing seen
    part = logic.partial_day(0, 1)
    bowl, sink = h.node_index["bowl"], h.node_index["sink"]
    assert part.location[0, bowl] == sink and part.location[1, bowl] == sink
    others = np.arange(h.n_nodes) != bowl
    assert np.array_equal(part.location[0, others], prior[others])  # not seen: from the prior
    assert part.activity[0] == h.activity_index[UNKNOWN]
    logic.observe_label(0, h.n_ticks, "sleep")  # no such tick
    logic.observe_label(0, -1, "sleep")
    assert logic.dropped == {"unknown_node": 2, "unknown_label": 1, "bad_tick": 2, "late": 0}


def test_observation_then_fit_then_prediction_every_tick(homer_a):
    h, days = homer_a
    logic = PredictorLogic(h, PredictorConfig(model="lookup", observe_days=3, val_days=1))
    for i, d in enumerate(days[:2]):
        logic.observe_day(i, d)
    assert logic.phase == "observing" and logic.train_job() is None
    logic.observe_day(2, days[2])
    assert len(logic.days) == 3
    job = logic.train_job()
    assert job is not None and logic.phase == "training"
    assert [d.name for d in job.train_days] == ["000", "001"] and [d.name for d in job.val_days] == ["002"]
    assert logic.train_job() is None  # one at a time
    assert job.tune  # settings and thresholds by cross-validation over the 3 days, as the evaluator does
    logic.install(job())
    assert logic.phase == "assisting" and logic.model_name == "lookup"
    assert not np.allclose(logic.model.thresholds, 0.5)  # tuned, not the interface's default
    day = days[3]
    preds = []
    for k in range(h.n_ticks):
        logic.observe_label(3, k - 1, h.activities[day.activity[k - 1]]) if k else None
        logic.observe_graph(3, k, names_of(h, day.location[k]))
        p = logic.predict(3, k)
        if p is not None:
            preds.append(p)
    assert [p.tick for p in preds] == list(range(1, h.n_ticks - WINDOWS))
    p = preds[10]
    assert len(p.windows) == WINDOWS and p.minute == h.start_minute + 10 * p.tick
    movable = set(h.names(h.movable))
    for w in p.windows:
        assert all(m.obj in movable and m.dest in h.node_index for m in w)
        assert [m.prob for m in w] == sorted((m.prob for m in w), reverse=True)
    assert sum(len(p.chosen(3)) for p in preds) > 0, "no relocation chosen all day"
    assert logic.days[-1].name == "003"  # the finished assistance day is kept for retraining


def test_models_are_swapped_by_name(homer_a):
    h, days = homer_a
    made = {}
    for name in ("persistence", "lookup"):
        logic = PredictorLogic(h, PredictorConfig(model=name, observe_days=3, tune=False))
        for i, d in enumerate(days[:3]):
            logic.observe_day(i, d)
        logic.fit_now()
        for k in range(21):
            logic.observe_graph(3, k, names_of(h, days[3].location[k]))
        made[name] = logic.predict(3, 20)
    assert made["persistence"].model == "persistence" and made["lookup"].model == "lookup"
    assert all(not w for w in made["persistence"].windows)  # persistence: nothing moves
    assert any(made["lookup"].windows)
    bad = PredictorLogic(h, PredictorConfig(model="no_such_model", observe_days=1))
    bad.observe_day(0, days[0])
    bad.observe_day(1, days[1])
    with pytest.raises(KeyError, match="unknown model 'no_such_model'; known: .*lookup"):
        bad.fit_now()
    assert bad.phase == "observing"


def test_late_messages_of_a_finished_day_are_dropped(homer_a):
    h, days = homer_a
    logic = PredictorLogic(h, PredictorConfig(model="persistence"))
    logic.observe_day(0, days[0])
    assert len(logic.days) == 1 and logic.log is None
    logic.observe_label(0, h.n_ticks - 1, "sleep")
    logic.observe_graph(0, 50, {})
    assert logic.log is None and logic.dropped["late"] == 2
    logic.observe_graph(1, 0, {})
    logic.observe_graph(2, 0, {})  # day 1 never finished: a new day closes it
    assert [d.name for d in logic.days] == ["000", "001"]


def test_a_restart_rejoins_with_its_days_model_and_the_day_in_progress(homer_a, tmp_path):
    from services.predictor.state import StateStore

    h, days = homer_a
    cfg = PredictorConfig(model="lookup", observe_days=2, tune=False)
    first = PredictorLogic(h, cfg, store=StateStore(tmp_path))
    for i, d in enumerate(days[:2]):
        first.observe_day(100 + i, d)
    assert first.fit_now()
    for k in range(31):
        first.observe_label(102, k, h.activities[days[2].activity[k]])
        first.observe_graph(102, k, names_of(h, days[2].location[k]))
    first.persist()
    before = first.predict(102, 30)

    again = PredictorLogic(h, cfg, store=StateStore(tmp_path))  # the process was killed and restarted
    assert [d.name for d in again.days] == ["100", "101"] and again.phase == "assisting"
    assert again.train_job() is None  # nothing to refit
    assert again.predict(102, 30) == before
    again.observe_graph(101, 5, {})  # the finished days stay finished
    assert again.dropped["late"] == 1

    swapped = PredictorLogic(h, PredictorConfig(model="markov", observe_days=2), store=StateStore(tmp_path))
    assert swapped.phase == "observing"  # the saved lookup is not the configured model: refit on the saved days
    job = swapped.train_job()
    assert job is not None and job.model == "markov" and len(job.train_days) + len(job.val_days) == 2


def test_even_a_model_that_reads_the_future_sees_none(homer_a):
    """A cheating model predicts exactly the next tick's moves; fed by the predictor it finds only
    padding after r, so it predicts nothing, while on the raw day it would be perfect."""
    from hearth.model import Predictor, Relocations, register

    @register
    class Peeker(Predictor):
        name = "test_peeker"

        def fit(self, household, train_days, val_days):
            pass

        def predict_day(self, household, day, refs):
            m = household.movable
            nxt, now = day.location[refs + 1][:, m], day.location[refs][:, m]
            dest = np.repeat(nxt[:, None, :], WINDOWS, axis=1)
            prob = np.repeat((nxt != now)[:, None, :].astype(float), WINDOWS, axis=1)
            return Relocations(np.asarray(refs), dest, prob)

    try:
        check_no_leak(homer_a, Peeker)
    finally:  # keep the registry as other tests expect it
        from hearth.model import base
        base._REGISTRY.pop(Peeker.name, None)


def check_no_leak(homer_a, Peeker):
    h, days = homer_a
    day = days[0]
    moving = [r for r in range(1, 100) if (day.location[r + 1] != day.location[r]).any()]
    assert Peeker().predict_day(h, day, np.array(moving)).prob.sum() > 0  # it does cheat on a raw day
    logic = PredictorLogic(h, PredictorConfig(model="test_peeker", observe_days=1))
    logic.observe_day(0, days[1])
    assert logic.fit_now()
    for k in range(h.n_ticks - WINDOWS):  # the whole day is logged before each prediction is asked
        logic.observe_graph(1, k, names_of(h, day.location[k]))
        logic.observe_label(1, k, h.activities[day.activity[k]])
    for r in moving:
        assert all(not w for w in logic.predict(1, r).windows), f"the future of tick {r} leaked"
