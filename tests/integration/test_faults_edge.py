"""Edge autonomy: the predictor runs on the hub, so when the hub-cloud link drops (cleanly, or as a
silent black hole) the home still gets a prediction every tick; when the link returns the cloud
(training side) catches up on every scene graph, label and prediction it missed, from the hub
publishers' caches, and a loss would be counted (stats.missed), not silent."""

import time

import pytest

from hearth.bus import ZenohBus, keys
from hearth.data import load_days, load_household
from hearth.msgs import ActivityObservation, Header, Prediction, Relation, SceneGraph
from hearth.runtime.processes import free_port
from services.predictor.logic import names_of, stamp_of

HOMER_A = "/work/shared/homer_plus/householdA"
HOME, DAY = "edge", 40_000
CUT, RESTORE, LAST = 8, 20, 30  # ticks
pytestmark = pytest.mark.timeout(180)


def _graph(h, row, stamp) -> SceneGraph:
    return SceneGraph(header=Header(stamp_ns=stamp), relations=[
        Relation(object=o, parent=p, confidence=1.0) for o, p in names_of(h, row).items() if o != "home"])


@pytest.mark.parametrize("silent", [False, True], ids=["clean_cut", "silent_cut"])
def test_hub_keeps_predicting_through_an_outage_and_the_cloud_catches_up(silent, hearth_process, link_proxy,
                                                                          wait_until):
    h = load_household(HOMER_A)
    day = load_days(HOMER_A, h, names=["061"])[0]
    cloud_port, hub_ep = free_port(), f"tcp/127.0.0.1:{free_port()}"
    cloud_ep = f"tcp/127.0.0.1:{cloud_port}"
    hearth_process(["router", "--config", "deploy/zenoh/cloud.json5", "--listen", cloud_ep]).wait_for("router ready")
    link = link_proxy(cloud_port)
    hearth_process(["router", "--config", "deploy/zenoh/hub.json5", "--listen", hub_ep,
                    "--connect", link.endpoint]).wait_for("router ready")
    pred = hearth_process(["run", "predictor", "--router", hub_ep, "--home", HOME, "--scene-graph-source", "sim",
                           "--household", HOMER_A, "--model", "lookup", "--train-folder", HOMER_A,
                           "--train-days", "10", "--publish-cache", "500"])
    pred.wait_for("model lookup installed", timeout=60)

    with ZenohBus(HOME, "sim", router=hub_ep, cache=500) as home, \
            ZenohBus(HOME, "trainer", router=cloud_ep, recover=True) as cloud:
        on_hub, in_cloud = [], {"graph": [], "label": [], "prediction": []}
        home.subscribe(keys.prediction(HOME), Prediction, lambda k, m: on_hub.append((m.tick, time.monotonic())))
        cloud.subscribe(keys.scene_graph(HOME, "sim"), SceneGraph, lambda k, m: in_cloud["graph"].append(m.header.seq))
        cloud.subscribe(keys.activity_label(HOME), ActivityObservation, lambda k, m: in_cloud["label"].append(m.tick))
        cloud.subscribe(keys.prediction(HOME), Prediction, lambda k, m: in_cloud["prediction"].append(m.tick))
        graphs = home.publisher(keys.scene_graph(HOME, "sim"), SceneGraph)
        labels = home.publisher(keys.activity_label(HOME), ActivityObservation)
        assert graphs.wait_for_subscribers(15) and labels.wait_for_subscribers(15)
        assert wait_until(lambda: len(cloud.alive(keys.alive(HOME, "predictor"))) == 1, 15)
        time.sleep(0.3)
        for k in range(1, LAST + 1):
            if k == CUT:
                link.cut(silent=silent)
            if k == RESTORE:
                link.restore()
            labels.put(ActivityObservation(header=Header(stamp_ns=stamp_of(h, DAY, k - 1)),
                                           label=h.activities[day.activity[k - 1]], tick=k - 1))
            graphs.put(_graph(h, day.location[k], stamp_of(h, DAY, k)))
            assert wait_until(lambda: any(t == k for t, _ in on_hub), 5), \
                f"no prediction on the hub for tick {k} (link {'down' if CUT <= k < RESTORE else 'up'}):\n{pred.output[-2000:]}"
            time.sleep(0.25 if CUT <= k < RESTORE else 0.02)  # ~3 s of outage
        hub_ticks = [t for t, _ in on_hub]
        assert hub_ticks == list(range(1, LAST + 1))  # no gap at all on the hub, outage or not

        want = {"graph": list(range(1, LAST + 1)), "label": list(range(0, LAST)), "prediction": list(range(1, LAST + 1))}
        caught_up = wait_until(lambda: all(sorted(in_cloud[n]) == want[n] for n in want), 30)
        assert caught_up, ({n: sorted(set(want[n]) - set(v)) for n, v in in_cloud.items()}, cloud.stats.missed)
        assert cloud.stats.missed == 0
        for name, got in in_cloud.items():
            assert got == want[name], f"{name}: out of order or duplicated in the cloud: {got}"
