"""The predictor's wiring on an in-memory bus: a day observed → a fit in a spawned process → a
Prediction per tick; a missing label is waited for, then done without; bad config is a clear error."""

from __future__ import annotations

import time

import pytest

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.data import load_days, load_household
from hearth.msgs import ActivityObservation, Header, Prediction, Relation, SceneGraph
from hearth.runtime import ConfigError, ServiceRunner, load
from services.predictor.logic import names_of, stamp_of
from services.predictor.service import PredictorService

HOMER_A = "/work/shared/homer_plus/householdA"
HOME = "flat"


def publish_tick(bus, h, day, dayno, k, label=True):
    if label and k:
        bus.publish(keys.activity_label(HOME), ActivityObservation(
            header=Header(stamp_ns=stamp_of(h, dayno, k - 1)), label=h.activities[day.activity[k - 1]], tick=k - 1))
    bus.publish(keys.scene_graph(HOME), SceneGraph(header=Header(stamp_ns=stamp_of(h, dayno, k)), relations=[
        Relation(object=o, parent=p) for o, p in names_of(h, day.location[k]).items()]))


def test_observe_fit_in_another_process_then_predict_every_tick():
    h = load_household(HOMER_A)
    days = load_days(HOMER_A, h, names=["000", "001", "002"])
    net = InMemoryNetwork()
    cfg = load(PredictorService.Config, "predictor", env={}, flags={
        "home": HOME, "household": HOMER_A, "model": "lookup", "observe_days": 2, "label_wait_s": 0.05})
    runner = ServiceRunner(PredictorService, cfg, InMemoryBus(HOME, "predictor", net))
    runner.start()
    home = InMemoryBus(HOME, "sim", net)
    got: list[Prediction] = []
    home.subscribe(keys.prediction(HOME), Prediction, lambda k, m: got.append(m))
    try:
        for n in range(2):
            for k in range(h.n_ticks):
                publish_tick(home, h, days[n], 20_000 + n, k)
        assert got == []  # observing: nothing to predict with
        deadline = time.monotonic() + 90
        while runner.service.logic.phase != "assisting" and time.monotonic() < deadline:
            time.sleep(0.1)
        assert runner.service.logic.phase == "assisting", runner.service.detail()
        for k in range(40):
            publish_tick(home, h, days[2], 20_002, k, label=(k != 30))
        deadline = time.monotonic() + 5
        while len(got) < 39 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert [p.tick for p in got] == list(range(1, 40))
        assert all(p.header.stamp_ns == stamp_of(h, 20_002, p.tick) for p in got)
        health = runner.health()
        assert health.counters["fits_done"] == 1 and health.counters["predicted_without_label"] == 1
        assert health.counters["predictions"] == 39
    finally:
        runner.stop()


def test_bad_config_is_a_clear_error():
    cfg = load(PredictorService.Config, "predictor", env={}, flags={"household": HOMER_A, "model": "oracle"})
    with pytest.raises(ConfigError, match="unknown model 'oracle'; known: .*lookup"):
        PredictorService(InMemoryBus(HOME, "predictor"), cfg)
    cfg = load(PredictorService.Config, "predictor", env={}, flags={"household": "/nonexistent"})
    with pytest.raises(ConfigError, match="not found"):
        PredictorService(InMemoryBus(HOME, "predictor"), cfg)
    cfg = load(PredictorService.Config, "predictor", env={}, flags={
        "household": HOMER_A, "model": "lookup", "checkpoint": "/nonexistent.pt"})
    with pytest.raises(ConfigError, match="does not load checkpoints"):
        PredictorService(InMemoryBus(HOME, "predictor"), cfg)
