"""What the demo watches on the bus while it runs: the household clock, activity labels, predictions,
robot tasks and their status, every service's health and liveliness. Only for progress and
orchestration; the report is computed afterwards from the MCAP recording.
"""

from __future__ import annotations

import threading
from collections import Counter
from dataclasses import dataclass, field

from hearth.bus import keys
from hearth.msgs import (ActivityObservation, Clock, HealthStatus, Prediction, RobotTask, ServiceHealth, TaskAction, TaskState,
                         TaskStatus)

NS_PER_MIN = 60_000_000_000


@dataclass
class Live:
    """Counters since the demo started (read under Monitor.lock)."""
    minute_ns: int = 0  # household stamp of the latest clock
    tick: int = -1
    day: str = ""
    labels: dict[int, int] = field(default_factory=dict)  # epoch day -> latest label tick
    predictions: Counter = field(default_factory=Counter)  # epoch day -> count
    tasks: Counter = field(default_factory=Counter)  # "fetch"/"return" dispatched
    states: Counter = field(default_factory=Counter)  # "fetch done", "return failed", ...
    health: dict[str, ServiceHealth] = field(default_factory=dict)  # service -> latest
    last_health: dict[tuple[str, int], ServiceHealth] = field(default_factory=dict)  # (service, pid) -> latest


class Monitor:
    def __init__(self, bus, home: str, robot: str = "robot"):
        self.bus, self.home = bus, home
        self.lock = threading.Lock()
        self.live = Live()
        self._label_cv = threading.Condition(self.lock)
        self._actions: dict[int, str] = {}
        bus.subscribe(keys.clock(home, "sim"), Clock, self._on_clock)
        bus.subscribe(keys.activity_label(home), ActivityObservation, self._on_label)
        bus.subscribe(keys.prediction(home), Prediction, self._on_prediction)
        bus.subscribe(keys.robot_task(home, robot), RobotTask, self._on_task)
        bus.subscribe(keys.task_status(home, robot), TaskStatus, self._on_status)
        bus.subscribe(keys.health_any(home), ServiceHealth, self._on_health)

    # -- callbacks (the bus thread: keep them short) ---------------------------------------------
    def _on_clock(self, key: str, m: Clock) -> None:
        with self.lock:
            self.live.minute_ns, self.live.tick, self.live.day = m.header.stamp_ns, m.tick, m.day

    def _on_label(self, key: str, m: ActivityObservation) -> None:
        day = _epoch_day(m.header.stamp_ns)
        with self._label_cv:
            self.live.labels[day] = max(self.live.labels.get(day, -1), int(m.tick))
            self._label_cv.notify_all()

    def _on_prediction(self, key: str, m: Prediction) -> None:
        with self.lock:
            self.live.predictions[_epoch_day(m.header.stamp_ns)] += 1

    def _on_task(self, key: str, m: RobotTask) -> None:
        action = "fetch" if m.action == TaskAction.TASK_ACTION_FETCH else "return"
        with self.lock:
            self._actions[m.task_id] = action
            self.live.tasks[action] += 1

    def _on_status(self, key: str, m: TaskStatus) -> None:
        if m.state not in (TaskState.TASK_STATE_DONE, TaskState.TASK_STATE_FAILED, TaskState.TASK_STATE_CANCELLED):
            return
        state = TaskState.Name(m.state).removeprefix("TASK_STATE_").lower()
        with self.lock:
            self.live.states[f"{self._actions.get(m.task_id, 'task')} {state}"] += 1

    def _on_health(self, key: str, m: ServiceHealth) -> None:
        with self.lock:
            self.live.health[m.service] = m
            self.live.last_health[(m.service, m.pid)] = m

    # -- queries (the main thread) -----------------------------------------------------------------
    def wait_label(self, epoch_day: int, tick: int, timeout: float) -> bool:
        """Until the activity service has published the label of `tick` of that day."""
        with self._label_cv:
            return self._label_cv.wait_for(lambda: self.live.labels.get(epoch_day, -1) >= tick, timeout)

    def alive(self) -> set[str]:
        """Names of the services whose liveliness token is up."""
        return {k.rsplit("/", 1)[-1] for k in self.bus.alive(keys.alive_any(self.home))}

    def phase(self, service: str) -> str:
        with self.lock:
            h = self.live.health.get(service)
            return h.detail if h is not None else ""

    def counter(self, service: str, name: str) -> int:
        with self.lock:
            h = self.live.health.get(service)
            return int(h.counters.get(name, 0)) if h is not None else 0

    def stopped_cleanly(self, service: str, pid: int) -> ServiceHealth | None:
        """The STOPPING health of one process of a service, if it sent one."""
        with self.lock:
            h = self.live.last_health.get((service, pid))
        return h if h is not None and h.status == HealthStatus.HEALTH_STATUS_STOPPING else None

    def snapshot(self) -> Live:
        with self.lock:
            return Live(self.live.minute_ns, self.live.tick, self.live.day, dict(self.live.labels),
                        Counter(self.live.predictions), Counter(self.live.tasks), Counter(self.live.states),
                        dict(self.live.health), dict(self.live.last_health))


def _epoch_day(stamp_ns: int, start_minute: int = 360) -> int:
    """The household day of a stamp: the night up to start_minute (midnight, the day's last tick)
    belongs to the day before."""
    day, minute = divmod(int(stamp_ns) // NS_PER_MIN, 1440)
    return day - 1 if minute < start_minute else day
