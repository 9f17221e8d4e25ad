"""Through a real router: `hearth run predictor` and `hearth run executor` as their own processes;
scene graphs + labels of a HOMER+ day in → a Prediction per tick → robot tasks out, answered by
this test acting as the robot; the on-demand queryable answers with the latest prediction."""

from __future__ import annotations

import threading
import time

from hearth.bus import RemoteError, ZenohBus, keys
from hearth.data import load_days, load_household
from hearth.msgs import (ActivityObservation, Header, Prediction, PredictionRequest, Relation, RobotTask,
                         SceneGraph, TaskAction, TaskState, TaskStatus)
from services.predictor.logic import names_of, stamp_of

HOMER_A = "/work/shared/homer_plus/householdA"
DAY = 40_000  # household day number (days since the epoch)


def graph_msg(h, row, stamp):
    names = names_of(h, row)
    return SceneGraph(header=Header(stamp_ns=stamp),
                      relations=[Relation(object=o, parent=p, confidence=1.0) for o, p in names.items() if o != "home"])


def test_scene_graph_and_label_in_prediction_and_task_out(zenoh_router, hearth_process):
    h = load_household(HOMER_A)
    day = load_days(HOMER_A, h, names=["061"])[0]
    home, ep = "pipe", zenoh_router.endpoint
    common = ["--router", ep, "--home", home, "--scene-graph-source", "sim"]
    pred = hearth_process(["run", "predictor", *common, "--household", HOMER_A, "--model", "lookup",
                           "--train-folder", HOMER_A, "--train-days", "20", "--tune", "false"])
    ex = hearth_process(["run", "executor", *common, "--threshold", "0.4"])
    pred.wait_for("model lookup installed", timeout=60)
    ex.wait_for("executor ready")

    predictions: list[Prediction] = []
    tasks: list[RobotTask] = []
    got_task = threading.Event()
    with ZenohBus(home, "sim", router=ep) as bus:
        bus.subscribe(keys.prediction(home), Prediction, lambda k, m: predictions.append(m))

        def on_task(k, m: RobotTask):
            tasks.append(m)
            got_task.set()

        bus.subscribe(keys.robot_task(home), RobotTask, on_task)
        graphs = bus.publisher(keys.scene_graph(home, "sim"), SceneGraph)
        labels = bus.publisher(keys.activity_label(home), ActivityObservation)
        status = bus.publisher(keys.task_status(home), TaskStatus)
        assert graphs.wait_for_subscribers(10) and labels.wait_for_subscribers(10)
        time.sleep(0.3)
        world = day.location.copy()
        answered = 0
        for k in range(60):
            stamp = stamp_of(h, DAY, k)
            if k:  # the label of the interval that just ended, as the activity service would
                labels.put(ActivityObservation(header=Header(stamp_ns=stamp_of(h, DAY, k - 1)),
                                               label=h.activities[day.activity[k - 1]], tick=k - 1))
            graphs.put(graph_msg(h, world[k], stamp))
            deadline = time.monotonic() + 5
            while k >= 1 and not any(p.tick == k for p in predictions) and time.monotonic() < deadline:
                time.sleep(0.005)
            time.sleep(0.02)
            for t in tasks[answered:]:  # the robot: done at once; the world follows
                status.put(TaskStatus(header=Header(stamp_ns=stamp + 1), task_id=t.task_id,
                                      state=TaskState.TASK_STATE_DONE, attempt=1))
                world[k + 1:, h.node_index[t.object]] = h.node_index[t.destination]
            answered = len(tasks)
        reply = bus.request(keys.predict(home), PredictionRequest(windows=[3]), Prediction, timeout=5)
        got_task.wait(2)

    ticks = [p.tick for p in predictions]
    assert ticks == list(range(1, 60)), ticks  # one per tick, in order
    p = next(p for p in predictions if p.tick == 30)
    assert p.model_id == "lookup" and [w.window for w in p.windows] == [1, 2, 3, 4, 5, 6]
    assert p.header.source == "predictor" and p.header.stamp_ns == stamp_of(h, DAY, 30)
    assert all(o.object in h.node_index for w in p.windows for o in w.objects)
    assert reply.tick == 59 and [w.window for w in reply.windows] == [3]
    assert tasks, f"no task in 60 ticks; executor said:\n{ex.output[-2000:]}"
    t = tasks[0]
    assert t.action == TaskAction.TASK_ACTION_FETCH and t.object in h.node_index and "p=" in t.reason
    fetched = {(t.object, t.destination) for t in tasks if t.action == TaskAction.TASK_ACTION_FETCH}
    predicted = {(o.object, o.destinations[0].parent) for p in predictions for w in p.windows for o in w.objects}
    assert fetched <= predicted  # every fetch goes where a prediction said
    assert pred.stop() == 0 and ex.stop() == 0


def test_queryable_says_why_before_any_model(zenoh_router, hearth_process):
    home = "nomodel"
    pred = hearth_process(["run", "predictor", "--router", zenoh_router.endpoint, "--home", home,
                           "--household", HOMER_A, "--observe-days", "2"])
    pred.wait_for("predictor ready")
    with ZenohBus(home, "tool", router=zenoh_router.endpoint) as bus:
        try:
            bus.request(keys.predict(home), PredictionRequest(), Prediction, timeout=5)
        except RemoteError as e:
            assert "observing (0/2 days observed)" in str(e)
        else:
            raise AssertionError("a prediction before any model")


def test_killed_predictor_rejoins_from_its_state(zenoh_router, hearth_process, tmp_path):
    h = load_household(HOMER_A)
    day = load_days(HOMER_A, h, names=["062"])[0]
    home, ep = "restart", zenoh_router.endpoint
    args = ["run", "predictor", "--router", ep, "--home", home, "--scene-graph-source", "sim", "--household",
            HOMER_A, "--model", "lookup", "--train-folder", HOMER_A, "--train-days", "10", "--tune", "false",
            "--state-dir", str(tmp_path)]
    first = hearth_process(args)
    first.wait_for("model lookup installed", timeout=60)
    got: list[int] = []
    with ZenohBus(home, "sim", router=ep) as bus:
        bus.subscribe(keys.prediction(home), Prediction, lambda k, m: got.append(m.tick))
        graphs = bus.publisher(keys.scene_graph(home, "sim"), SceneGraph)
        labels = bus.publisher(keys.activity_label(home), ActivityObservation)

        def ticks(ks):
            assert graphs.wait_for_subscribers(20) and labels.wait_for_subscribers(20)
            time.sleep(0.3)
            for k in ks:
                labels.put(ActivityObservation(header=Header(stamp_ns=stamp_of(h, DAY, k - 1)),
                                               label=h.activities[day.activity[k - 1]], tick=k - 1))
                graphs.put(graph_msg(h, day.location[k], stamp_of(h, DAY, k)))
                deadline = time.monotonic() + 5
                while k not in got and time.monotonic() < deadline:
                    time.sleep(0.005)

        ticks(range(1, 21))
        first.kill()  # SIGKILL: nothing is closed or saved on the way out
        second = hearth_process(args)
        second.wait_for("predictor ready", timeout=30)
        ticks(range(21, 41))
    assert got == list(range(1, 41))
    assert "restored 0 days, model lookup, day in progress: 40000" in second.output
    assert "fitting lookup" not in second.output  # no refit after the restart
