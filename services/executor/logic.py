"""Executor logic: turn routine predictions into robot tasks, fetch before need, return after use.

Pure domain code (no bus, no protobuf). service.py feeds it decoded scene graphs, activity labels,
predictions and task statuses and publishes the `RobotTask`s it returns. Household time is in
minutes throughout (`now`); durations in the config are in ticks of `dt_minutes`.

Rules, in the order they are checked:
- in use: what the resident is actually using now is never moved by the robot: an object they
  moved within `in_use_ticks` (the last scene graph's changes, by default), or one they took out
  for the activity still going on (moved since the tick before the activity label changed to it)
  and have put neither back where it was nor where it lives. An object merely *likely* to be used by the current activity is not in
  use: fetching it before the resident reaches for it is the point (that rule, from learnt
  activity sets, blocked most fetches once many days had been observed);
- fetch: an object is *wanted* at a destination once p(first move there within `lead_window`)
  >= `threshold` for `confirm` predictions in a row, and stays wanted until p < threshold -
  `hysteresis` (so a flickering prediction does not start and stop tasks); a wanted object not
  already there is fetched from where it is;
- return: an object the robot fetched is brought back to where it was before (its usual place, the
  parent it is seen on most; a fetch *to* the usual place needs no return) once it has been used
  (the resident moved it on) and is out of use for `return_after_ticks`, or, unused, once it has
  been neither due nor predicted for `needless_grace_ticks` (and no activity begun since it was
  delivered is going on: it may be in use where it lies); never while it is predicted to move;
- one task at a time per robot; after any task on an object, none for `cooldown_ticks`; a fetch
  undone as needless is not repeated for `refetch_hold_ticks`, doubling each time (a model that
  keeps predicting a move that never comes does not make the robot shuttle the object), and an
  object the robot delivered is not fetched elsewhere before the resident has used it;
- a failed task is retried (a new task id per attempt) up to `max_attempts`, then given up with the
  reason; a task with no final status after `task_timeout_ticks` counts as failed.
"""

from __future__ import annotations

import itertools
import logging
from collections import Counter, defaultdict
from collections.abc import Mapping
from dataclasses import dataclass, field

log = logging.getLogger(__name__)

FETCH, RETURN = "fetch", "return"
SENT, ACCEPTED, RUNNING, DONE, FAILED, CANCELLED = "sent", "accepted", "running", "done", "failed", "cancelled"
NOT_BUSY = frozenset({"", "unknown", "idle"})  # activity labels that use no objects


@dataclass
class ExecutorConfig:
    threshold: float = 0.5  # p needed to act: the precision/recall knob (higher = fewer, surer moves)
    hysteresis: float = 0.15  # a wanted move stays wanted until p < threshold - hysteresis
    lead_window: int = 2  # act on moves predicted within this many ticks (the robot needs the time)
    confirm: int = 1  # consecutive predictions over the threshold before a fetch
    cooldown_ticks: int = 3  # no new task on an object for this long after its last task ended
    in_use_ticks: int = 1  # an object the resident moved this recently is in use (1: since the last graph)
    return_after_ticks: int = 2  # out of use this long after being used: return it
    needless_grace_ticks: int = 6  # fetched, unused, and neither due nor predicted this long: return it
    refetch_hold_ticks: int = 6  # an undone needless fetch is not repeated for this long (doubling each time)
    undo_needless: bool = True  # return objects whose predicted need did not come
    return_resident_moved: bool = False  # also return objects the resident took out (not only robot fetches)
    max_attempts: int = 3  # tries per task before giving up
    task_timeout_ticks: int = 3  # no DONE/FAILED this long after dispatch: failed ("timeout")
    robots: tuple[str, ...] = ("robot",)  # robot names; one task at a time each
    dt_minutes: int = 10  # household tick

    def __post_init__(self):
        if not 0.0 < self.threshold <= 1.0:
            raise ValueError(f"threshold must be in (0, 1], got {self.threshold}")
        if not 0.0 <= self.hysteresis < self.threshold:
            raise ValueError(f"hysteresis must be in [0, threshold), got {self.hysteresis}")
        if not 1 <= self.lead_window <= 6:
            raise ValueError(f"lead_window must be 1..6 ticks, got {self.lead_window}")
        if self.max_attempts < 1 or self.confirm < 1 or not self.robots:
            raise ValueError("max_attempts and confirm must be >= 1 and robots non-empty")


# obj -> [(destination, p) for window 1..6]: p that obj first moves to destination within w ticks.
Forecast = Mapping[str, list[tuple[str, float]]]


@dataclass(frozen=True)
class RobotTask:
    task_id: int
    robot: str
    action: str  # FETCH or RETURN
    obj: str
    dest: str
    deadline: int  # household minute by which it should be there
    reason: str
    attempt: int


@dataclass
class Task:
    task: RobotTask
    origin: str  # where the object was when the task was made
    needless: bool = False  # a return that undoes a fetch whose need did not come
    state: str = SENT
    dispatched: int = 0
    reason: str = ""


@dataclass
class Want:
    dest: str
    prob: float
    due: int  # household minute the need is expected by
    streak: int = 1
    active: bool = False  # passed `confirm`, not yet dropped under the exit threshold


@dataclass
class Delivery:
    origin: str  # where to return it
    dest: str
    at: int  # minute delivered (or taken out by the resident)
    due: int
    by_robot: bool
    used_at: int | None = None


@dataclass
class Outcome:
    """A finished piece of work, for reports: done, or given up with the reason."""
    action: str
    obj: str
    dest: str
    state: str  # DONE or "gave_up"
    reason: str
    attempts: int
    at: int


@dataclass
class _Intent:
    action: str
    obj: str
    origin: str
    dest: str
    due: int
    reason: str
    attempt: int = 1
    needless: bool = False


class ExecutorLogic:
    def __init__(self, config: ExecutorConfig | None = None, first_task_id: int = 1):
        self.config = config or ExecutorConfig()
        self.loc: dict[str, str] = {}
        self.activity = ""
        self.activity_since: int | None = None  # minute the current activity label was first seen
        self.resident_moved: dict[str, int] = {}  # obj -> minute of the resident's last move
        self.resident_moves: dict[str, list[tuple[int, str]]] = {}  # obj -> its last moves: (minute, from where)
        self.place_counts: dict[str, Counter[str]] = defaultdict(Counter)  # obj -> parent -> graphs seen there
        self.wants: dict[str, Want] = {}
        self.forecast: Forecast = {}
        self.deliveries: dict[str, Delivery] = {}
        self.tasks: dict[int, Task] = {}  # active (dispatched, not finished)
        self.retries: list[_Intent] = []
        self.cooldown_until: dict[str, int] = {}
        self.last_wanted: dict[str, int] = {}  # obj -> last minute it was predicted over the exit level
        self.outcomes: list[Outcome] = []
        self.abandoned: set[tuple[str, str]] = set()  # fetches given up on, until their prediction lapses
        self.undone: dict[tuple[str, str], tuple[int, int]] = {}  # (obj, dest) -> (times undone, hold until)
        self._ids = itertools.count(first_task_id)
        self.now = 0
        self.graph_at: int | None = None  # minute of the latest scene graph

    # -- saving and restoring (a restarted executor keeps its deliveries and tasks in flight) ------
    _STATE = ("loc", "activity", "activity_since", "resident_moved", "resident_moves", "wants", "forecast", "deliveries", "tasks",
              "retries", "cooldown_until", "last_wanted", "abandoned", "undone", "now", "graph_at")

    def state(self) -> dict:
        """Everything a restart needs, as plain containers (picklable)."""
        out = {k: getattr(self, k) for k in self._STATE}
        out["place_counts"] = {o: dict(c) for o, c in self.place_counts.items()}
        return out

    def restore(self, state: dict) -> None:
        for k in self._STATE:
            if k in state:  # a field a newer executor added starts from its default
                setattr(self, k, state[k])
        for o, counts in state["place_counts"].items():
            self.place_counts[o].update(counts)

    # -- what the resident is doing --------------------------------------------------------------
    def _ticks(self, n: int) -> int:
        return n * self.config.dt_minutes

    def in_use(self, obj: str) -> bool:
        """The resident is using it now: they just moved it, or took it out for the activity still
        going on and have put it neither back where it was nor where it lives. A tick's moves are seen
        in the scene graph at its end but its label only a tick later (the label of a tick comes when
        it is over), and the resident gets things out as an activity starts: so the moves seen one
        tick before the activity's first label count as the activity's."""
        moved = self.resident_moved.get(obj)
        if moved is None:
            return False
        if self.now - moved < self._ticks(self.config.in_use_ticks):
            return True
        if self.activity in NOT_BUSY or self.activity_since is None:
            return False
        start = self.activity_since - self._ticks(1)
        during = [src for t, src in self.resident_moves.get(obj, ()) if t >= start]
        return bool(during) and self.loc.get(obj) not in (during[0], self.usual_place(obj))

    def usual_place(self, obj: str) -> str | None:
        """Where the object has been seen most: where it lives when not in use."""
        counts = self.place_counts.get(obj)
        return counts.most_common(1)[0][0] if counts else None

    def _return_target(self, obj: str, before: str) -> str:
        """Its usual place: where it was before the fetch, unless that was only a stopover (e.g. the
        table it was left on); `before` while no usual place is known yet."""
        usual = self.usual_place(obj)
        return before if usual is None else usual

    def _task_on(self, obj: str) -> Task | None:
        return next((t for t in self.tasks.values() if t.task.obj == obj), None)

    # -- inputs ----------------------------------------------------------------------------------
    def on_graph(self, now: int, parents: Mapping[str, str]) -> list[RobotTask]:
        """A scene graph {object: parent}; a change no robot task explains is the resident's."""
        self.now = max(self.now, now)
        self.graph_at = now if self.graph_at is None else max(self.graph_at, now)
        for obj, parent in parents.items():
            old = self.loc.get(obj)
            self.loc[obj] = parent
            self.place_counts[obj][parent] += 1
            if old is None or old == parent:
                continue
            task = self._task_on(obj)
            if task is not None or parent in self.config.robots:
                continue  # the robot is carrying or placing it
            self._resident_move(obj, old, parent)
        return self._step()

    def _resident_move(self, obj: str, old: str, new: str) -> None:
        self.resident_moved[obj] = self.now
        self.resident_moves[obj] = [*self.resident_moves.get(obj, [])[-7:], (self.now, old)]
        d = self.deliveries.get(obj)
        if d is not None:
            if new == d.origin:  # put back by the resident: nothing left to return
                del self.deliveries[obj]
            elif d.used_at is None:
                d.used_at = self.now
        elif self.config.return_resident_moved and new != self._return_target(obj, old):
            self.deliveries[obj] = Delivery(self._return_target(obj, old), new, self.now, self.now,
                                            by_robot=False, used_at=self.now)

    def on_activity(self, now: int, label: str) -> list[RobotTask]:
        """The activity going on now. A label for a tick whose scene graph is not in yet only updates
        the state: planning waits for that graph (the resident may just have picked something up)."""
        self.now = max(self.now, now)
        if label != self.activity or self.activity_since is None:
            self.activity, self.activity_since = label, now
        if self.graph_at is None or now // self.config.dt_minutes > self.graph_at // self.config.dt_minutes:
            return []
        return self._step()

    def on_prediction(self, now: int, forecast: Forecast) -> list[RobotTask]:
        """Update what is wanted where, with hysteresis, from the prediction made at `now`."""
        cfg = self.config
        self.now = max(self.now, now)
        self.forecast = forecast
        exit_p = cfg.threshold - cfg.hysteresis
        for obj, per_window in forecast.items():
            dest, p = per_window[cfg.lead_window - 1]
            if p >= exit_p:
                self.last_wanted[obj] = now
            first = next((w for w in range(1, cfg.lead_window + 1)
                          if per_window[w - 1][0] == dest and per_window[w - 1][1] >= cfg.threshold), cfg.lead_window)
            due = now + self._ticks(first - 1)
            want = self.wants.get(obj)
            if want is not None and want.dest == dest and (p >= cfg.threshold or (want.active and p >= exit_p)):
                want.streak += 1
                want.prob, want.due = p, min(want.due, due) if want.active else due
                want.active = want.active or want.streak >= cfg.confirm
            elif p >= cfg.threshold:
                self.wants[obj] = Want(dest, p, due, 1, active=cfg.confirm <= 1)
            else:
                self.wants.pop(obj, None)
        for obj in set(self.wants) - set(forecast):
            del self.wants[obj]
        self.abandoned = {(o, d) for o, d in self.abandoned if o in self.wants and self.wants[o].dest == d}
        return self._step()

    def on_status(self, now: int, task_id: int, state: str, reason: str = "") -> list[RobotTask]:
        self.now = max(self.now, now)
        task = self.tasks.get(task_id)
        if task is None:
            log.debug("status %s for unknown or finished task %d", state, task_id)
            return []
        if state in (ACCEPTED, RUNNING):
            task.state = state
        elif state == DONE:
            self._done(task)
        elif state == FAILED:
            self._failed(task, reason or "no reason given")
        elif state == CANCELLED:
            self._give_up(task, f"cancelled by the robot: {reason or 'no reason given'}", task.task.attempt)
        else:
            log.warning("task %d: unknown state %r", task_id, state)
            return []
        return self._step()

    def tick(self, now: int) -> list[RobotTask]:
        """Time passed with no other input (timeouts, returns fall due)."""
        self.now = max(self.now, now)
        return self._step()

    # -- task outcomes -----------------------------------------------------------------------------
    def _end(self, task: Task) -> None:
        del self.tasks[task.task.task_id]
        self.cooldown_until[task.task.obj] = self.now + self._ticks(self.config.cooldown_ticks)

    def _done(self, task: Task) -> None:
        t = task.task
        self._end(task)
        self.loc[t.obj] = t.dest
        if t.action == FETCH:  # a second fetch of the same object still returns it to the first origin
            prev = self.deliveries.pop(t.obj, None)
            origin = prev.origin if prev is not None else self._return_target(t.obj, task.origin)
            if origin != t.dest:  # a fetch to its usual place puts it away: nothing to return later
                self.deliveries[t.obj] = Delivery(origin, t.dest, self.now, t.deadline, by_robot=True)
        else:
            d = self.deliveries.pop(t.obj, None)
            if task.needless and d is not None:  # back off: the same fetch waits longer each time
                n = self.undone.get((t.obj, d.dest), (0, 0))[0] + 1
                hold = self._ticks(self.config.refetch_hold_ticks) * 2 ** (n - 1)
                self.undone[(t.obj, d.dest)] = (n, self.now + hold)
        self.outcomes.append(Outcome(t.action, t.obj, t.dest, DONE, t.reason, t.attempt, self.now))

    def _failed(self, task: Task, reason: str) -> None:
        t = task.task
        if t.attempt >= self.config.max_attempts:
            self._give_up(task, f"gave up after {t.attempt} attempts: {reason}", t.attempt)
            return
        self._end(task)
        self.cooldown_until.pop(t.obj, None)  # a retry may go at once
        log.info("%s %s -> %s failed (%s); retrying", t.action, t.obj, t.dest, reason)
        self.retries.append(_Intent(t.action, t.obj, task.origin, t.dest, t.deadline, t.reason, t.attempt + 1,
                                    task.needless))

    def _give_up(self, task: Task | _Intent, reason: str, attempts: int) -> None:
        t = task.task if isinstance(task, Task) else task
        if isinstance(task, Task):
            self._end(task)
        if t.action == FETCH:
            self.abandoned.add((t.obj, t.dest))
        else:
            self.deliveries.pop(t.obj, None)  # stop trying to bring it back
        self.outcomes.append(Outcome(t.action, t.obj, t.dest, "gave_up", reason, attempts, self.now))
        log.warning("%s %s -> %s: %s", t.action, t.obj, t.dest, reason)

    # -- planning ----------------------------------------------------------------------------------
    def _step(self) -> list[RobotTask]:
        cfg = self.config
        for task in list(self.tasks.values()):
            if self.now - task.dispatched >= self._ticks(cfg.task_timeout_ticks):
                self._failed(task, f"timeout: no result {cfg.task_timeout_ticks} ticks after dispatch")
        busy = {t.task.robot for t in self.tasks.values()}
        free = [r for r in cfg.robots if r not in busy]
        out = []
        for robot in free:
            intent = self._next_intent({t.task.obj for t in self.tasks.values()})
            if intent is None:
                break
            out.append(self._dispatch(robot, intent))
        return out

    def _next_intent(self, taken: set[str]) -> _Intent | None:
        """The most urgent thing worth doing now (retries first, then fetches by due time, then returns)."""
        chosen, keep = None, []
        for intent in self.retries:  # revalidate: the world may have changed since the failure
            why = None if chosen is not None else self._blocked(intent, taken, retry=True)
            if chosen is None and why is None:
                chosen = intent
            elif chosen is not None or why in ("taken", "cooldown"):
                keep.append(intent)
            else:
                self._give_up(intent, f"retry dropped: {why}", intent.attempt - 1)
        self.retries = keep
        if chosen is not None:
            return chosen
        candidates = self._fetches() + self._returns()
        candidates.sort(key=lambda i: (i.action != FETCH, i.due))
        return next((i for i in candidates if self._blocked(i, taken) is None), None)

    def _fetches(self) -> list[_Intent]:
        out = []
        for obj, want in self.wants.items():
            if not want.active or self.loc.get(obj) in (None, want.dest) or (obj, want.dest) in self.abandoned:
                continue
            if self.now < self.undone.get((obj, want.dest), (0, -1))[1]:
                continue
            d = self.deliveries.get(obj)
            if d is not None and d.by_robot and d.used_at is None:
                continue  # the robot's last delivery still awaits its use: no chasing a changing prediction
            reason = f"predicted first move to {want.dest} within {self.config.lead_window} ticks, p={want.prob:.2f}"
            out.append(_Intent(FETCH, obj, self.loc[obj], want.dest, want.due, reason))
        return out

    def _moves_again(self, obj: str) -> bool:
        exit_p = self.config.threshold - self.config.hysteresis
        return any(p >= exit_p for _, p in self.forecast.get(obj, ()))

    def _returns(self) -> list[_Intent]:
        cfg, out = self.config, []
        for obj, d in list(self.deliveries.items()):
            here = self.loc.get(obj)
            if here == d.origin:
                del self.deliveries[obj]
                continue
            if self.in_use(obj) or self._moves_again(obj) or obj in self.wants:
                continue
            if d.used_at is not None:
                last_use = max(d.used_at, self.resident_moved.get(obj, d.used_at))
                if self.now - last_use >= self._ticks(cfg.return_after_ticks):
                    out.append(_Intent(RETURN, obj, here, d.origin, self.now, "used; back to where it was before"))
            elif d.by_robot and cfg.undo_needless and not self._maybe_used_in_place(d) and (
                    self.now - max(d.due, self.last_wanted.get(obj, d.due)) >= self._ticks(cfg.needless_grace_ticks)):
                out.append(_Intent(RETURN, obj, here, d.origin, self.now, "not needed after all; undoing the fetch",
                                   needless=True))
        return out

    def _maybe_used_in_place(self, d: Delivery) -> bool:
        """A delivered object can be used where it lies (the pot on the stove) and the scene graph
        shows nothing: no undo while an activity that began after the delivery goes on."""
        return self.activity not in NOT_BUSY and self.activity_since is not None and self.activity_since >= d.at

    def _blocked(self, intent: _Intent, taken: set[str], retry: bool = False) -> str | None:
        obj = intent.obj
        if obj in taken:
            return "taken"
        if self.now < self.cooldown_until.get(obj, -1):
            return "cooldown"
        if self.in_use(obj):
            return "the resident is using it"
        if self.loc.get(obj) == intent.dest:
            return "already there"
        if retry and intent.action == FETCH and (obj not in self.wants or self.wants[obj].dest != intent.dest):
            return "no longer predicted"
        return None

    def _dispatch(self, robot: str, intent: _Intent) -> RobotTask:
        task = RobotTask(next(self._ids), robot, intent.action, intent.obj, intent.dest, intent.due,
                         intent.reason, intent.attempt)
        self.tasks[task.task_id] = Task(task, intent.origin, intent.needless, SENT, self.now)
        log.info("task %d (%s, attempt %d): %s %s -> %s: %s", task.task_id, robot, task.attempt,
                 task.action, task.obj, task.dest, task.reason)
        return task
