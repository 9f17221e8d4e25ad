"""Shipped checkpoints (services/predictor/shipping.py) and the hub/cloud roles of the predictor
service on an in-memory bus: a model survives the trip bit for bit, every bad checkpoint is refused
with the old model kept, a hub polls, swaps in and keeps a cloud model across a restart, and cloud
inference falls back to the hub's own model when the cloud is gone."""

from __future__ import annotations

import time

import numpy as np
import pytest

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.data import load_days, load_household
from hearth.eval.metrics import reference_ticks
from hearth.model import build
from hearth.msgs import Prediction
from hearth.runtime import ServiceRunner, load
from services.predictor import shipping
from services.predictor.logic import TrainJob
from services.predictor.service import PredictorService

HOMER = "/work/shared/homer_plus/household"
HOME = "flat"
pytestmark = pytest.mark.timeout(120)


@pytest.fixture(scope="module")
def data():
    h = load_household(HOMER + "A")
    days = load_days(HOMER + "A", h, names=["000", "001", "002", "003", "004"])
    model = TrainJob("lookup", {}, h, days[:4], days[4:])()
    return h, days, model


def _same_predictions(a, b, h, day, every=1):
    refs = reference_ticks(h.n_ticks)[::every]
    ra, rb = a.predict_day(h, day, refs), b.predict_day(h, day, refs)
    return np.array_equal(ra.prob, rb.prob) and np.array_equal(ra.dest, rb.dest) and \
        np.array_equal(a.decide(ra), b.decide(rb))


def test_a_baseline_and_a_neural_model_arrive_unchanged(data):
    h, days, model = data
    ck = shipping.make(model, h, 1, [d.name for d in days])
    assert ck.format == shipping.ARRAYS and ck.trained_on == ["000", "001", "002", "003", "004"]
    got, _ = shipping.verify(ck, h, check_days=days[-1:])
    assert _same_predictions(model, got, h, days[4])
    neural = build("stot", train_config={"epochs": 1})  # fitted here: the shipped .pt files follow model changes
    neural.fit(h, days[:2], days[2:3])
    ck = shipping.make(neural, h, 2, [])
    assert ck.format == shipping.NEURAL
    assert _same_predictions(neural, shipping.verify(ck, h)[0], h, days[4], every=20)


def test_bad_checkpoints_are_refused_with_the_reason(data):
    h, days, model = data
    good = shipping.make(model, h, 1, [])
    cases = {
        "sha256 mismatch": shipping.Checkpoint(**{**vars(good), "payload": good.payload[:-3] + b"xyz"}),
        "envelope schema": shipping.Checkpoint(**{**vars(good), "schema": 99}),
        "another household vocabulary": shipping.Checkpoint(**{**vars(good), "vocabulary": shipping.vocabulary_id(
            load_household(HOMER + "B"))}),
        "does not load": shipping.Checkpoint(**{**vars(good), "payload": b"junk", "sha256": ""}),
        "unknown model": shipping.Checkpoint(**{**vars(good), "model": "oracle"}),
    }
    for why, ck in cases.items():
        with pytest.raises(shipping.CheckpointRefused, match=why):
            shipping.verify(ck, h, check_days=days[-1:])
    # the score gate: a model that predicts no move at all is worse than the lookup in use
    still = shipping.make(TrainJob("persistence", {}, h, days[:4], [])(), h, 1, [])
    with pytest.raises(shipping.CheckpointRefused, match="scores worse"):
        shipping.verify(still, h, check_days=days[3:], current=model, gate=True)
    assert shipping.verify(still, h, check_days=days[3:], current=model, gate=False)[0].name == "persistence"


def _runner(net, source, **flags):
    cfg = load(PredictorService.Config, "predictor", env={}, flags={
        "home": HOME, "household": HOMER + "A", "label_wait_s": 0.05, "health_period_s": 60, **flags})
    runner = ServiceRunner(PredictorService, cfg, InMemoryBus(HOME, source, net))
    runner.start()
    return runner


def _until(cond, timeout):
    deadline = time.monotonic() + timeout
    while not cond() and time.monotonic() < deadline:
        time.sleep(0.02)
    return cond()


def test_hub_polls_swaps_in_and_keeps_the_cloud_model_across_a_restart(tmp_path):
    net = InMemoryNetwork()
    hub = _runner(net, "hub", model="lookup", observe_days=99, checkpoint_poll_s=0.1, state_dir=str(tmp_path))
    try:
        time.sleep(0.3)
        assert hub.service.logic.model is None and hub.service.counters["checkpoint_polls_empty"] == 0
        cloud = _runner(net, "cloud", model="lookup", serve_cloud=True, train_folder=HOMER + "A", train_days=3,
                        tune=False)
        try:
            assert _until(lambda: hub.service.counters["checkpoints_installed"] == 1, 60), hub.health()
            assert hub.service.logic.model_name == "lookup" and "cloud checkpoint lookup v" in hub.service.detail()
            assert hub.service._shipped.trained_on == ["000", "001", "002"]
            time.sleep(0.3)  # polls go on; the same checkpoint is not fetched again
            assert hub.service.counters["checkpoints_received"] == 1 and hub.service.counters["checkpoint_polls"] >= 2
        finally:
            cloud.stop()
    finally:
        hub.stop()
    again = _runner(InMemoryNetwork(), "hub", model="markov", observe_days=99, checkpoint_poll_s=0.1,
                    state_dir=str(tmp_path))  # no cloud now; the configured model is another one
    try:
        assert again.service.counters["checkpoints_restored"] == 1
        assert again.service.logic.model_name == "lookup"
    finally:
        again.stop()


def test_cloud_inference_falls_back_to_the_hub_without_a_gap(data):
    h, days, _ = data
    net = InMemoryNetwork()
    fit = {"model": "lookup", "train_folder": HOMER + "A", "train_days": 3, "tune": False}
    hub = _runner(net, "hub", inference="cloud", cloud_timeout_s=0.5, cloud_retry_s=0.0, **fit)
    cloud = _runner(net, "cloud", serve_cloud=True, **fit)
    home = InMemoryBus(HOME, "sim", net)
    try:
        assert _until(lambda: hub.service.logic.model and cloud.service.logic.model, 60)
        mine = []
        home.subscribe(keys.prediction(HOME), Prediction, lambda k, m: mine.append(m))
        for k in range(12):
            if k == 6:
                cloud.stop()  # the cloud predictor goes away mid-day
                cloud.bus.close()
            _publish_tick(home, h, days[4], 30_000, k)
            time.sleep(0.05)
        assert _until(lambda: hub.service.counters["predictions_local"] >= 5, 5), str(dict(hub.service.counters))
        ticks_by_model = {}
        for m in mine:
            ticks_by_model.setdefault(m.model_id, []).append(m.tick)
        # the cloud predictor published its own predictions too (same bus here): only the hub's are "cloud:"
        assert ticks_by_model["cloud:lookup"] == [1, 2, 3, 4, 5]
        assert [t for t in ticks_by_model["lookup"] if t >= 6] == [6, 7, 8, 9, 10, 11]  # the cloud is gone: the hub's
        c = hub.service.counters
        assert c["predictions_cloud"] == 5 and c["predictions_local"] == 6 and c["predictions"] == 11
        assert c["cloud_unreachable"] + c["cloud_timeouts"] + c["cloud_errors"] == 6
    finally:
        home.close()
        hub.stop()
        if not cloud.bus.closed:
            cloud.stop()
            cloud.bus.close()


def _publish_tick(bus, h, day, dayno, k):
    from hearth.msgs import ActivityObservation, Header, Relation, SceneGraph
    from services.predictor.logic import names_of, stamp_of

    if k:
        bus.publish(keys.activity_label(HOME), ActivityObservation(
            header=Header(stamp_ns=stamp_of(h, dayno, k - 1)), label=h.activities[day.activity[k - 1]], tick=k - 1))
    bus.publish(keys.scene_graph(HOME), SceneGraph(header=Header(stamp_ns=stamp_of(h, dayno, k)), relations=[
        Relation(object=o, parent=p) for o, p in names_of(h, day.location[k]).items()]))


def test_a_cloud_prediction_naming_what_the_home_does_not_have_is_not_published(data):
    from hearth.msgs import ObjectForecast, PredictionRequest, Relocation, WindowPrediction
    from services.predictor.cloud import predict_key

    h, days, _ = data
    net = InMemoryNetwork()
    hub = _runner(net, "hub", inference="cloud", cloud_timeout_s=0.5, cloud_retry_s=0.0, model="lookup",
                  train_folder=HOMER + "A", train_days=3, tune=False)
    cloud, home = InMemoryBus(HOME, "cloud", net), InMemoryBus(HOME, "sim", net)
    mug = h.nodes[int(h.movable[0])].name
    shelf = next(n.name for n in h.nodes if not n.movable and n.name != "home")
    forged = {"unknown": WindowPrediction(window=1, relocations=[Relocation(object="front_door_key", destination=shelf)]),
              "prob": WindowPrediction(window=1, objects=[ObjectForecast(object=mug, move_prob=7.0)]),
              "fine": WindowPrediction(window=1, relocations=[Relocation(object=mug, destination=shelf, prob=0.9)])}
    order = ["unknown", "prob", "fine"]
    cloud.serve(predict_key(HOME), PredictionRequest, lambda req: Prediction(
        header=req.header, tick=len(got) + 1, model_id="cloud-model", windows=[forged[order[len(got)]]]))
    got: list[Prediction] = []
    home.subscribe(keys.prediction(HOME), Prediction, lambda k, m: got.append(m))
    try:
        assert _until(lambda: hub.service.logic.model is not None, 60)
        for k in range(4):
            _publish_tick(home, h, days[4], 31_000, k)
            assert _until(lambda: len(got) == k, 3), got
        assert [m.model_id for m in got] == ["lookup", "lookup", "cloud:cloud-model"]
        assert hub.service.counters["cloud_invalid"] == 2
    finally:
        hub.stop()
        cloud.close()
        home.close()


def test_the_cloud_fits_on_what_it_hears_and_the_hub_gets_that_model(data):
    """The deployed path: the cloud predictor observes the home's days over the bus, fits, offers
    the model; the hub (never fitting itself) fetches it and predicts with it."""
    h, days, _ = data
    net = InMemoryNetwork()
    cloud = _runner(net, "cloud", model="lookup", serve_cloud=True, observe_days=2, val_days=0, tune=False)
    hub = _runner(net, "hub", model="lookup", observe_days=99, checkpoint_poll_s=0.1)
    home = InMemoryBus(HOME, "sim", net)
    got: list[Prediction] = []
    try:
        for n in range(2):
            for k in range(h.n_ticks):
                _publish_tick(home, h, days[n], 32_000 + n, k)
        assert _until(lambda: hub.service.counters["checkpoints_installed"] == 1, 60), dict(hub.service.counters)
        assert hub.service._shipped.trained_on == ["32000", "32001"]
        assert cloud.service.counters["fits_done"] == 1 and hub.service.counters.get("fits_started", 0) == 0
        home.subscribe(keys.prediction(HOME), Prediction, lambda k, m: got.append(m))
        cloud.stop()
        cloud.bus.close()
        for k in range(4):
            _publish_tick(home, h, days[2], 32_002, k)
        assert _until(lambda: [m.tick for m in got] == [1, 2, 3], 3), [m.tick for m in got]
    finally:
        hub.stop()
        home.close()
        if not cloud.bus.closed:
            cloud.stop()
            cloud.bus.close()
