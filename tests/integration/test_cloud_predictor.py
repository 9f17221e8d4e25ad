"""The predictor split between hub and cloud through real routers with the secured configs of
deploy/new_home.py (mutual TLS link, passwords, access control on both routers):

- a checkpoint the cloud predictor fits is fetched by the hub predictor, swapped in, and kept on
  disk across a restart with the link down;
- with `inference: cloud` the hub publishes the cloud's prediction while the link is up and its own
  while the link is cut, every tick, no gap;
- a corrupt or mismatched checkpoint is refused (the old model keeps predicting), a good one is
  swapped in; a prediction the cloud publishes itself never reaches the home.
"""

import importlib.util
import time
from pathlib import Path

import pytest

from hearth.bus import ZenohBus, keys
from hearth.data import load_days, load_household
from hearth.msgs import ActivityObservation, Header, Prediction, Relation, SceneGraph, ServiceHealth
from hearth.msgs.v1.prediction_pb2 import ModelCheckpoint
from hearth.runtime.processes import free_port
from services.predictor import cloud as cloud_link
from services.predictor import shipping
from services.predictor.logic import TrainJob, names_of, stamp_of

REPO = Path(__file__).resolve().parents[2]
HOMER = "/work/shared/homer_plus/household"
HOME, DAY = "cl", 41_000
pytestmark = pytest.mark.timeout(240)

_spec = importlib.util.spec_from_file_location("hearth_new_home_cl", REPO / "deploy" / "new_home.py")
new_home = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(new_home)


@pytest.fixture(scope="module")
def secrets(tmp_path_factory):
    root = tmp_path_factory.mktemp("secrets")
    new_home.new_home(HOME, root)
    return root


@pytest.fixture
def deployment(secrets, hearth_process, link_proxy):
    d = type("D", (), {})()
    cloud_port, d.root = free_port(), secrets
    d.cloud_ep, d.hub_ep = f"tls/localhost:{cloud_port}", f"tcp/127.0.0.1:{free_port()}"
    hearth_process(["router", "--config", str(secrets / "cloud" / "cloud.json5"),
                    "--listen", f"tls/127.0.0.1:{cloud_port}"]).wait_for("router ready")
    d.link = link_proxy(cloud_port)
    hearth_process(["router", "--config", str(secrets / HOME / "hub.json5"), "--listen", d.hub_ep,
                    "--connect", d.link.tls_endpoint]).wait_for("router ready")
    return d


def _hub_bus(d, user: str) -> ZenohBus:
    return ZenohBus(HOME, user, router=d.hub_ep, config_file=d.root / HOME / "clients" / f"{user}.json5")


def _predictor(d, hearth_process, where: str, *flags: str):
    conf = (d.root / "cloud" / "clients" / f"{HOME}-predictor.json5" if where == "cloud"
            else d.root / HOME / "clients" / "predictor.json5")
    return hearth_process(["run", "predictor", "--router", d.cloud_ep if where == "cloud" else d.hub_ep,
                           "--zenoh-config", str(conf), "--home", HOME, "--household", HOMER + "A",
                           "--scene-graph-source", "sim", "--label-wait-s", "0.1", "--health-period-s", "0.3", *flags])


class Home:
    """The sim and activity services of the home (their own logins) and a monitor hearing everything."""

    def __init__(self, d):
        self.h = load_household(HOMER + "A")
        self.day = load_days(HOMER + "A", self.h, names=["061"])[0]
        self.sim, self.activity, self.monitor = _hub_bus(d, "sim"), _hub_bus(d, "activity"), _hub_bus(d, "monitor")
        self.predictions: list[Prediction] = []
        self.health: dict = {}
        self.monitor.subscribe(keys.prediction(HOME), Prediction, lambda k, m: self.predictions.append(m))
        self.monitor.subscribe(keys.health(HOME, "predictor"), ServiceHealth,
                               lambda k, m: self.health.update(m.counters))
        self.graphs = self.sim.publisher(keys.scene_graph(HOME, "sim"), SceneGraph)
        self.labels = self.activity.publisher(keys.activity_label(HOME), ActivityObservation)

    def tick(self, k: int) -> None:
        h = self.h
        self.labels.put(ActivityObservation(header=Header(stamp_ns=stamp_of(h, DAY, k - 1)),
                                            label=h.activities[self.day.activity[k - 1]], tick=k - 1))
        self.graphs.put(SceneGraph(header=Header(stamp_ns=stamp_of(h, DAY, k)), relations=[
            Relation(object=o, parent=p, confidence=1.0) for o, p in names_of(h, self.day.location[k]).items()
            if o != "home"]))

    def ticks(self) -> list[int]:
        return [p.tick for p in self.predictions]

    def close(self) -> None:
        for b in (self.sim, self.activity, self.monitor):
            b.close()


@pytest.mark.parametrize("silent", [False, True], ids=["clean_cut", "silent_cut"])
def test_checkpoint_shipped_then_cloud_inference_with_local_fallback_through_a_cut(silent, deployment, hearth_process,
                                                                                   wait_until, tmp_path):
    d = deployment
    cloud = _predictor(d, hearth_process, "cloud", "--model", "lookup", "--train-folder", HOMER + "A",
                       "--train-days", "4", "--tune", "false", "--serve-cloud", "true")
    hub = _predictor(d, hearth_process, "hub", "--model", "lookup", "--observe-days", "99",  # never fits itself
                     "--checkpoint-poll-s", "0.5", "--inference", "cloud", "--cloud-timeout-s", "0.5",
                     "--cloud-retry-s", "1", "--state-dir", str(tmp_path / "hub"))
    hub.wait_for("cloud checkpoint lookup v", timeout=90)  # fitted in the cloud, fetched through the link
    cloud.wait_for("predictor ready")
    home = Home(d)
    try:
        assert home.graphs.wait_for_subscribers(15) and home.labels.wait_for_subscribers(15)
        # the cloud predictor hears the home over the link (and then answers for each tick)
        assert wait_until(lambda: home.health.get("checkpoints_installed") == 1, 10), home.health
        time.sleep(1.0)
        CUT, RESTORE, LAST = 6, 12, 24
        for k in range(1, LAST + 1):
            if k == CUT:
                d.link.cut(silent=silent)
            if k == RESTORE:
                d.link.restore()
            home.tick(k)
            assert wait_until(lambda: k in home.ticks(), 3), \
                f"no prediction for tick {k}:\n{hub.output[-2000:]}\n{home.ticks()}"
            time.sleep(0.3)
        by_tick = {p.tick: p.model_id for p in home.predictions}
        assert home.ticks() == list(range(1, LAST + 1)), home.ticks()  # each tick once, in order
        assert all(by_tick[k] == "cloud:lookup" for k in range(1, CUT)), by_tick
        assert all(by_tick[k] == "lookup" for k in range(CUT, RESTORE)), by_tick  # the hub's own (shipped) model
        back = [k for k in range(RESTORE, LAST + 1) if by_tick[k] == "cloud:lookup"]
        assert back and back == list(range(back[0], LAST + 1)), by_tick  # the cloud again once relinked
        assert wait_until(lambda: home.health.get("predictions_local", 0) >= RESTORE - CUT, 3), home.health
        assert home.health["predictions_cloud"] + home.health["predictions_local"] == LAST
        print(f"cloud back at tick {back[0]} (link restored at {RESTORE}); health {dict(home.health)}")

        # a restart with the link down: the shipped model comes back from the state folder
        hub.stop()
        d.link.cut()
        again = _predictor(d, hearth_process, "hub", "--model", "lookup", "--observe-days", "99",
                           "--checkpoint-poll-s", "0.5", "--state-dir", str(tmp_path / "hub"))
        again.wait_for("predictor ready", timeout=60)
        assert "cloud checkpoint lookup v" in again.output
        assert home.graphs.wait_for_subscribers(15)
        time.sleep(0.5)
        home.tick(LAST + 1)
        assert wait_until(lambda: LAST + 1 in home.ticks(), 5), again.output[-2000:]
        assert home.predictions[-1].model_id == "lookup"
    finally:
        home.close()


def _good_checkpoint(h, model: str) -> ModelCheckpoint:
    days = load_days(HOMER + "A", h, names=["000", "001", "002", "003"])
    fitted = TrainJob(model, {}, h, days[:3], days[3:])()
    return cloud_link.to_message(shipping.make(fitted, h, time.time_ns(), [x.name for x in days], time.time_ns()))


def test_bad_checkpoints_are_refused_and_the_old_model_kept(deployment, hearth_process, wait_until):
    d = deployment
    hub = _predictor(d, hearth_process, "hub", "--model", "lookup", "--train-folder", HOMER + "A",
                     "--train-days", "4", "--tune", "false", "--checkpoint-poll-s", "0.3")
    hub.wait_for("model lookup installed", timeout=90)
    h = load_household(HOMER + "A")
    good = _good_checkpoint(h, "markov")
    corrupt = ModelCheckpoint()
    corrupt.CopyFrom(good)
    corrupt.payload = good.payload[:-5] + b"xxxxx"
    other = cloud_link.to_message(shipping.make(TrainJob("lookup", {}, load_household(HOMER + "B"), load_days(
        HOMER + "B", names=["000", "001"]), [])(), load_household(HOMER + "B"), 1, ["000", "001"]))
    serving = {"now": corrupt}
    # the cloud-side service, with its own certificate through the cloud router
    fake = ZenohBus(HOME, "cloud-predictor", router=d.cloud_ep,
                    config_file=d.root / "cloud" / "clients" / f"{HOME}-predictor.json5")
    home = Home(d)
    try:
        fake.serve(cloud_link.checkpoint_key(HOME), ModelCheckpoint, lambda req: serving["now"])
        assert home.graphs.wait_for_subscribers(15)
        assert wait_until(lambda: home.health.get("checkpoints_refused") == 1, 20), (home.health, hub.output[-1500:])
        assert "sha256 mismatch" in hub.output
        serving["now"] = other
        assert wait_until(lambda: home.health.get("checkpoints_refused") == 2, 10), home.health
        assert "another household vocabulary" in hub.output
        home.tick(1)
        assert wait_until(lambda: 1 in home.ticks(), 5)
        assert home.predictions[-1].model_id == "lookup"  # the old model goes on
        # the cloud publishing a prediction into the home itself: dropped by the hub router
        fake.publish(keys.prediction(HOME), Prediction(model_id="forged", tick=99))
        serving["now"] = good
        assert wait_until(lambda: home.health.get("checkpoints_installed") == 1, 10), home.health
        home.tick(2)
        assert wait_until(lambda: 2 in home.ticks(), 5)
        assert home.predictions[-1].model_id == "markov"  # swapped in between two ticks
        assert home.health["checkpoints_received"] == 3 and "forged" not in {p.model_id for p in home.predictions}
    finally:
        home.close()
        fake.close()
