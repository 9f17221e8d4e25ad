"""The executor's wiring on an in-memory bus: Prediction in → RobotTask out on the robot's key,
TaskStatus FAILED → a retry, then given up (counted in health); bad input counted, not fatal."""

from __future__ import annotations

import dataclasses

import pytest

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.msgs import (ActivityObservation, DestinationProb, Header, ObjectForecast, Prediction, Relation,
                         RobotTask, SceneGraph, TaskAction, TaskState, TaskStatus, WindowPrediction)
from hearth.runtime import ConfigError, ServiceRunner, load
from services.executor import logic as L
from services.executor.service import ExecutorService

HOME = "flat"
MIN = 60_000_000_000
T0 = (20_000 * 1440 + 480) * MIN  # a household stamp, 08:00


def prediction(stamp, obj="mug", dest="table", p=0.9):
    return Prediction(header=Header(stamp_ns=stamp), model_id="test", tick=12, windows=[
        WindowPrediction(window=w, objects=[ObjectForecast(object=obj, move_prob=p, destinations=[
            DestinationProb(parent="sink", prob=p / 3), DestinationProb(parent=dest, prob=p)])])
        for w in range(1, 7)])


@pytest.fixture
def wired():
    net = InMemoryNetwork()
    cfg = load(ExecutorService.Config, "executor", env={},
               flags={"home": HOME, "max_attempts": 2, "scene_graph_source": "sim"})
    runner = ServiceRunner(ExecutorService, cfg, InMemoryBus(HOME, "executor", net))
    runner.start()
    home = InMemoryBus(HOME, "sim", net)
    tasks: list[RobotTask] = []
    home.subscribe(keys.robot_task(HOME), RobotTask, lambda k, m: tasks.append(m))
    yield runner, home, tasks
    runner.stop()


def test_prediction_to_task_retry_then_give_up(wired):
    runner, home, tasks = wired
    home.publish(keys.scene_graph(HOME, "sim"), SceneGraph(header=Header(stamp_ns=T0), relations=[
        Relation(object="mug", parent="cupboard"), Relation(object="book", parent="shelf")]))
    home.publish(keys.activity_label(HOME), ActivityObservation(header=Header(stamp_ns=T0), label="idle", tick=12))
    home.publish(keys.prediction(HOME), prediction(T0))
    [t] = tasks
    assert t.action == TaskAction.TASK_ACTION_FETCH and (t.object, t.destination) == ("mug", "table")
    assert t.header.source == "executor" and "p=0.90" in t.reason and "attempt 1" in t.reason
    assert t.deadline_ns == T0  # the move is predicted within the first window: as soon as possible
    status = keys.task_status(HOME)
    home.publish(status, TaskStatus(header=Header(stamp_ns=T0 + MIN), task_id=t.task_id,
                                    state=TaskState.TASK_STATE_RUNNING))
    home.publish(status, TaskStatus(header=Header(stamp_ns=T0 + MIN), task_id=t.task_id,
                                    state=TaskState.TASK_STATE_FAILED, reason="path blocked"))
    assert len(tasks) == 2 and tasks[1].task_id != t.task_id and "attempt 2" in tasks[1].reason
    home.publish(status, TaskStatus(header=Header(stamp_ns=T0 + 2 * MIN), task_id=tasks[1].task_id,
                                    state=TaskState.TASK_STATE_FAILED, reason="path blocked"))
    assert len(tasks) == 2
    health = runner.health()
    assert health.counters["fetch_dispatched"] == 2 and health.counters["fetch_gave_up"] == 1
    [out] = runner.service.logic.outcomes
    assert "gave up after 2 attempts: path blocked" in out.reason


def test_bad_input_is_counted_not_fatal(wired):
    runner, home, tasks = wired
    home.publish(keys.task_status(HOME), TaskStatus(task_id=99, state=TaskState.TASK_STATE_UNSPECIFIED))
    bad = prediction(T0)
    bad.windows.add(window=9)
    home.publish(keys.prediction(HOME), bad)
    home.publish_raw(keys.prediction(HOME), b"\xff\xff not protobuf", "hearth.v1.Prediction")
    health = runner.health()
    assert health.counters["bad_status"] == 1 and health.counters["bad_window"] == 1
    assert health.bad_messages == 1
    assert tasks == []  # no scene graph yet: the mug's whereabouts are unknown, nothing to fetch


def test_service_config_covers_every_logic_field():
    service_fields = {f.name for f in dataclasses.fields(ExecutorService.Config)}
    assert {f.name for f in dataclasses.fields(L.ExecutorConfig)} <= service_fields
    cfg = load(ExecutorService.Config, "executor", env={}, flags={"threshold": 0.3, "hysteresis": 0.5})
    with pytest.raises(ConfigError, match="hysteresis"):
        ExecutorService(InMemoryBus(HOME, "executor"), cfg)


def test_a_restarted_executor_keeps_its_deliveries_and_tasks(tmp_path):
    net = InMemoryNetwork()
    flags = {"home": HOME, "scene_graph_source": "sim", "state_dir": str(tmp_path), "needless_grace_ticks": 1,
             "cooldown_ticks": 0}
    cfg = load(ExecutorService.Config, "executor", env={}, flags=flags)
    home = InMemoryBus(HOME, "sim", net)
    tasks: list[RobotTask] = []
    home.subscribe(keys.robot_task(HOME), RobotTask, lambda k, m: tasks.append(m))
    first = ServiceRunner(ExecutorService, cfg, InMemoryBus(HOME, "executor", net))
    first.start()
    for k in range(3):  # the mug lives in the cupboard
        home.publish(keys.scene_graph(HOME, "sim"), SceneGraph(header=Header(stamp_ns=T0 - (3 - k) * 10 * MIN),
                                                                relations=[Relation(object="mug", parent="cupboard")]))
    home.publish(keys.prediction(HOME), prediction(T0))
    [fetch] = tasks
    first.stop()  # the executor goes away with the fetch in flight
    first.bus.close()
    second = ServiceRunner(ExecutorService, cfg, InMemoryBus(HOME, "executor", net))
    second.start()
    try:
        home.publish(keys.task_status(HOME), TaskStatus(header=Header(stamp_ns=T0 + MIN), task_id=fetch.task_id,
                                                        state=TaskState.TASK_STATE_DONE))
        assert second.health().counters["fetch_done"] == 1  # it knew the task
        home.publish(keys.scene_graph(HOME, "sim"), SceneGraph(header=Header(stamp_ns=T0 + 30 * MIN), relations=[
            Relation(object="mug", parent="table")]))
        home.publish(keys.prediction(HOME), Prediction(header=Header(stamp_ns=T0 + 30 * MIN), tick=15))
        back = tasks[-1]
        assert back.action == TaskAction.TASK_ACTION_RETURN and back.destination == "cupboard"
    finally:
        second.stop()
