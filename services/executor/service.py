"""Executor service: predictions, scene graphs, activity labels and task statuses in, robot tasks out.

Thin wiring over services/executor/logic.py (see README.md for the contract).
"""

from __future__ import annotations

import os
import pickle
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from hearth.bus import keys
from hearth.msgs import (ActivityObservation, Clock, Prediction, RobotTask, SceneGraph, TaskAction, TaskState,
                         TaskStatus)
from hearth.runtime import ConfigError, Service, ServiceConfig, option, resolve_path
from services.executor import logic as L

NS_PER_MIN = 60_000_000_000
_ACTION = {L.FETCH: TaskAction.TASK_ACTION_FETCH, L.RETURN: TaskAction.TASK_ACTION_RETURN}
_STATE = {TaskState.TASK_STATE_ACCEPTED: L.ACCEPTED, TaskState.TASK_STATE_RUNNING: L.RUNNING,
          TaskState.TASK_STATE_DONE: L.DONE, TaskState.TASK_STATE_FAILED: L.FAILED,
          TaskState.TASK_STATE_CANCELLED: L.CANCELLED}


@dataclass
class ExecutorServiceConfig(ServiceConfig):
    threshold: float = option(0.5, "p needed to fetch: the precision/recall knob")
    hysteresis: float = option(0.15, "a wanted move stays wanted until p < threshold - hysteresis")
    lead_window: int = option(2, "act on moves predicted within this many ticks (1..6)")
    confirm: int = option(1, "consecutive predictions over the threshold before a fetch")
    cooldown_ticks: int = option(3, "no new task on an object this long after its last task")
    in_use_ticks: int = option(1, "an object the resident moved this recently is in use (1: since the last graph)")
    return_after_ticks: int = option(2, "return a used object once out of use this long")
    needless_grace_ticks: int = option(6, "return an unused fetched object once unpredicted this long")
    refetch_hold_ticks: int = option(6, "an undone needless fetch waits this long before it is repeated (doubling)")
    undo_needless: bool = option(True, "return fetched objects whose need did not come")
    return_resident_moved: bool = option(False, "also return objects the resident took out")
    max_attempts: int = option(3, "tries per task before giving up")
    task_timeout_ticks: int = option(3, "a task with no DONE/FAILED after this long has failed")
    robots: list[str] = option(["robot"], "robot names; each takes one task at a time")
    dt_minutes: int = option(10, "household tick in minutes")
    scene_graph_source: str = option("mapping", "service whose hearth/<home>/<it>/scene_graph is the home's state")
    clock_source: str = option("sim", "service whose hearth/<home>/<it>/clock advances time (timeouts, returns)")
    state_dir: str = option("", "folder to keep deliveries, tasks in flight and learnt places in, so a restart "
                                "rejoins where it left off ('' = keep nothing)")


class ExecutorService(Service):
    name = "executor"
    Config = ExecutorServiceConfig

    def __init__(self, bus, config: ExecutorServiceConfig):
        super().__init__(bus, config)
        fields = {f: getattr(config, f) for f in L.ExecutorConfig.__dataclass_fields__ if f != "robots"}
        try:
            logic_config = L.ExecutorConfig(**fields, robots=tuple(config.robots))
        except ValueError as e:
            raise ConfigError(f"executor: {e}") from None
        # task ids stay unique across restarts: start from the wall clock in microseconds
        self.logic = L.ExecutorLogic(logic_config, first_task_id=time.time_ns() // 1000)
        self._lock = threading.Lock()
        self._state = Path(resolve_path(config.state_dir)) / "executor.pkl" if config.state_dir else None
        if self._state is not None and self._state.exists():
            try:
                with open(self._state, "rb") as f:
                    self.logic.restore(pickle.load(f))
                self.log.info("restored %d deliveries, %d tasks in flight", len(self.logic.deliveries),
                              len(self.logic.tasks))
            except Exception as e:  # an unreadable cache starts afresh rather than not at all
                self.log.warning("%s unreadable (%s): starting afresh", self._state, e)

    def start(self) -> None:
        c = self.config
        self._out = {r: self.bus.publisher(keys.robot_task(self.home, r), RobotTask) for r in c.robots}
        self._reported = 0
        self.bus.subscribe(keys.prediction(self.home), Prediction, self.on_prediction)
        self.bus.subscribe(keys.scene_graph(self.home, c.scene_graph_source), SceneGraph, self.on_graph)
        self.bus.subscribe(keys.clock(self.home, c.clock_source), Clock, self.on_clock)
        self.bus.subscribe(keys.activity_label(self.home), ActivityObservation, self.on_label)
        for r in c.robots:
            self.bus.subscribe(keys.task_status(self.home, r), TaskStatus, self.on_status)

    def detail(self) -> str:
        lg = self.logic
        return f"{len(lg.tasks)} running, {len(lg.outcomes)} finished, wanted: {sorted(o for o, w in lg.wants.items() if w.active)}"

    def on_prediction(self, key: str, msg: Prediction) -> None:
        forecast: dict[str, list[tuple[str, float]]] = {}
        for wp in msg.windows:
            if not 1 <= wp.window <= 6:
                self.counters["bad_window"] += 1
                continue
            for of in wp.objects:
                row = forecast.setdefault(of.object, [("", 0.0)] * 6)
                if of.destinations:
                    best = max(of.destinations, key=lambda d: d.prob)
                    row[wp.window - 1] = (best.parent, float(best.prob))
        self._run(self.logic.on_prediction, msg.header.stamp_ns, forecast)

    def on_graph(self, key: str, msg: SceneGraph) -> None:
        self._run(self.logic.on_graph, msg.header.stamp_ns, {r.object: r.parent for r in msg.relations})

    def on_label(self, key: str, msg: ActivityObservation) -> None:
        self._run(self.logic.on_activity, msg.header.stamp_ns, msg.label)

    def on_clock(self, key: str, msg: Clock) -> None:
        self._run(self.logic.tick, msg.header.stamp_ns)

    def on_status(self, key: str, msg: TaskStatus) -> None:
        state = _STATE.get(msg.state)
        if state is None:
            self.counters["bad_status"] += 1
            return
        self._run(self.logic.on_status, msg.header.stamp_ns, int(msg.task_id), state, msg.reason)

    def _run(self, handler, stamp_ns: int, *args) -> None:
        with self._lock:
            tasks = handler(int(stamp_ns) // NS_PER_MIN, *args)
            for t in tasks:
                self._out[t.robot].put(RobotTask(
                    header=self.header(stamp_ns), task_id=t.task_id, action=_ACTION[t.action], object=t.obj,
                    destination=t.dest, deadline_ns=t.deadline * NS_PER_MIN,
                    reason=f"{t.reason} (attempt {t.attempt})"))
                self.counters[f"{t.action}_dispatched"] += 1
            for o in self.logic.outcomes[self._reported:]:
                self.counters[f"{o.action}_{o.state}"] += 1
                self.log.info("%s %s -> %s: %s (%s)", o.action, o.obj, o.dest, o.state, o.reason)
            self._reported = len(self.logic.outcomes)
            self._save()

    def _save(self) -> None:
        """Write-and-rename the logic's state (after publishing: off the latency path)."""
        if self._state is None:
            return
        self._state.parent.mkdir(parents=True, exist_ok=True)
        tmp = self._state.with_name(self._state.name + ".tmp")
        with open(tmp, "wb") as f:
            pickle.dump(self.logic.state(), f, protocol=5)
        os.replace(tmp, self._state)


SERVICE = ExecutorService
