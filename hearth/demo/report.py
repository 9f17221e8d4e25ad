"""The demo's report, computed from the MCAP recording (what the recorder kept) and the resident's
plan of each day (the day's `location` and `activity` rows: what they actually needed, when).

Per assistance day:
- predictions: Prediction messages (one per reference tick 1…102 when nothing was missed);
- predicted relocations: the model's predicted sets for the 30-minute window, scored against the
  plan as in EVALUATION.md (TP/FP/FN, F1);
- robot tasks: fetches and returns dispatched / done / failed;
- each fetch judged against the resident's next move of that object after the fetch was sent (at
  the moment the simulated resident makes it): *in time* = that move goes to the fetched-to place,
  and the fetch was done before it and at most `early_limit_min` earlier; *late* = done after it;
  *needless* = the resident's next move of it goes elsewhere, comes only after `early_limit_min`, or
  never comes that day; *failed* = the robot or the executor gave up, or it was unfinished at 24:00;
- questions asked (dialogue Question messages; none while no dialogue service runs);
- the recognised activity against the true one; latencies (prediction compute time, and the
  recorder's receive times of scene graph → prediction → task).
Plus: messages recorded against messages published, per process (from each process's last health).
"""

from __future__ import annotations

import re
from collections import Counter, defaultdict
from dataclasses import asdict, dataclass, field

import numpy as np

from hearth.data import Household
from hearth.eval.metrics import count, f1, ground_truth, precision_recall, reference_ticks
from hearth.model.base import WINDOWS
from hearth.msgs import TaskAction, TaskState

from .scenario import DemoDay

NS_PER_MIN = 60_000_000_000
SCORE_WINDOW = 3  # 30 minutes, the window of the README's baseline table


@dataclass
class Fetch:
    task_id: int
    obj: str
    dest: str
    sent_min: float  # household minute of day
    done_min: float | None = None
    failed: str = ""  # reason, if it failed
    attempt_ids: list[int] = field(default_factory=list)
    need_min: float | None = None  # start of the interval of the resident's next move of obj
    need_dest: str = ""
    verdict: str = ""  # in_time, late, needless, failed

    @property
    def lead_min(self) -> float | None:
        return None if self.need_min is None or self.done_min is None else self.need_min - self.done_min


@dataclass
class Return:
    task_id: int
    obj: str
    dest: str
    sent_min: float
    undo: bool  # undoing a needless fetch (else: putting away after use)
    done_min: float | None = None
    failed: str = ""


@dataclass
class DayReport:
    label: str
    date: str
    clock_ticks: int = 0
    predictions: int = 0  # ticks with a prediction
    conditioned: int = 0  # further predictions of a tick, given an answer
    predicted_relocations: int = 0
    relocations_right: int = 0
    true_relocations: int = 0
    f1_30: float = 0.0
    precision_30: float = 0.0
    recall_30: float = 0.0
    fetches: list[Fetch] = field(default_factory=list)
    returns: list[Return] = field(default_factory=list)
    questions: int = 0
    answers: int = 0
    not_answered: int = 0
    activity_ticks: int = 0
    activity_right: int = 0
    predict_ms_p50: float = 0.0
    predict_ms_p99: float = 0.0
    graph_to_prediction_ms_p99: float = 0.0
    graph_to_task_ms: list[float] = field(default_factory=list)

    def fetch_count(self, verdict: str | None = None) -> int:
        return sum(1 for f in self.fetches if verdict is None or f.verdict == verdict)

    @property
    def tasks_done(self) -> int:
        return sum(f.done_min is not None for f in self.fetches) + sum(r.done_min is not None for r in self.returns)

    @property
    def tasks_sent(self) -> int:
        return len(self.fetches) + len(self.returns)

    def summary(self) -> dict:
        d = {k: v for k, v in asdict(self).items() if k not in ("fetches", "returns", "graph_to_task_ms")}
        d.update(fetches_sent=len(self.fetches), fetches_done=sum(f.done_min is not None for f in self.fetches),
                 returns_sent=len(self.returns), returns_done=sum(r.done_min is not None for r in self.returns),
                 undo_returns=sum(r.undo for r in self.returns), tasks_done=self.tasks_done,
                 in_time=self.fetch_count("in_time"), late=self.fetch_count("late"),
                 needless=self.fetch_count("needless"), failed=self.fetch_count("failed"),
                 graph_to_task_ms_p99=_pct(self.graph_to_task_ms, 99),
                 activity_accuracy=self.activity_right / self.activity_ticks if self.activity_ticks else 0.0)
        return d


def _pct(values, q) -> float:
    return float(np.percentile(values, q)) if len(values) else 0.0


def _minute(stamp_ns: int, day: DemoDay) -> float:
    return (stamp_ns - day.epoch_day * 1440 * NS_PER_MIN) / NS_PER_MIN


# ------------------------------------------------------------------------------------------------
# One day from the recording

def day_report(messages: list, day: DemoDay, household: Household, seed: int, robot: str = "robot",
               early_limit_min: float = 60.0, graph_source: str = "sim") -> DayReport:
    """`messages`: the decoded RecordedMessages whose household stamp falls on this day."""
    rep = DayReport(day.label, day.date)
    by_key: dict[str, list] = defaultdict(list)
    for m in messages:
        by_key[m.key.split("/", 2)[2] if m.key.count("/") >= 3 else m.key].append(m)
    rep.clock_ticks = len(by_key["sim/clock"])
    _score_predictions(rep, by_key["predictor/prediction"], day, household)
    _tasks(rep, by_key[f"executor/task_{robot}"], by_key[f"{robot}/task_status"], day)
    _judge_fetches(rep, resident_moves(day, household, seed), early_limit_min)
    rep.questions = sum(1 for m in messages if m.schema_name == "hearth.v1.Question")
    answers = [m.message for m in messages if m.schema_name == "hearth.v1.Answer"]
    rep.answers = sum(a.answered for a in answers)
    rep.not_answered = len(answers) - rep.answers  # timed out, or refused by the dialogue's rate limit
    for m in by_key["activity/label"]:
        k = int(m.message.tick)
        if 0 <= k < day.day.n_ticks:
            rep.activity_ticks += 1
            rep.activity_right += m.message.label == household.activities[int(day.day.activity[k])]
    _latencies(rep, by_key, graph_source)
    return rep


def _score_predictions(rep: DayReport, preds: list, day: DemoDay, household: Household) -> None:
    """The prediction of each tick is the last one published for it (an answered question makes the
    predictor publish a second, conditioned one for the same tick)."""
    last = {}
    for m in sorted(preds, key=lambda m: m.log_time_ns):
        last[int(m.message.tick)] = m
    rep.predictions, rep.conditioned = len(last), len(preds) - len(last)
    preds = list(last.values())
    refs = reference_ticks(day.day.n_ticks)
    movable = {household.nodes[i].name: j for j, i in enumerate(household.movable)}
    index = household.node_index
    R, M = len(refs), len(household.movable)
    predicted = np.zeros((R, WINDOWS, M), dtype=bool)
    dest = np.full((R, WINDOWS, M), -1, dtype=np.int64)
    for m in preds:
        r = int(m.message.tick)
        if not 1 <= r <= refs[-1]:
            continue
        for wp in m.message.windows:
            for rel in wp.relocations:
                if rel.object in movable and rel.destination in index and 1 <= wp.window <= WINDOWS:
                    predicted[r - 1, wp.window - 1, movable[rel.object]] = True
                    dest[r - 1, wp.window - 1, movable[rel.object]] = index[rel.destination]
    counts = count(predicted, dest, ground_truth(household, day.day, refs))[SCORE_WINDOW - 1]
    rep.relocations_right, fp, fn = (int(c) for c in counts)
    rep.predicted_relocations = rep.relocations_right + fp
    rep.true_relocations = rep.relocations_right + fn
    rep.f1_30 = float(f1(counts))
    p, r = precision_recall(counts)
    rep.precision_30, rep.recall_30 = float(p), float(r)


def _tasks(rep: DayReport, tasks: list, statuses: list, day: DemoDay) -> None:
    final: dict[int, tuple[int, str, float]] = {}
    for m in statuses:
        s = m.message
        if s.state in (TaskState.TASK_STATE_DONE, TaskState.TASK_STATE_FAILED, TaskState.TASK_STATE_CANCELLED):
            final.setdefault(int(s.task_id), (s.state, s.reason or TaskState.Name(s.state).lower(),
                                              _minute(s.header.stamp_ns, day)))
    latest: dict[tuple[str, str], Fetch] = {}  # a retry (new task id, attempt > 1) continues a fetch
    for m in sorted(tasks, key=lambda m: m.message.header.stamp_ns):
        t = m.message
        sent = _minute(t.header.stamp_ns, day)
        state, reason, at = final.get(int(t.task_id), (None, "unfinished when the day ended", None))
        if t.action == TaskAction.TASK_ACTION_FETCH:
            f = latest.get((t.object, t.destination))
            if f is None or _attempt(t.reason) <= 1:
                f = latest[(t.object, t.destination)] = Fetch(int(t.task_id), t.object, t.destination, sent)
                rep.fetches.append(f)
            f.attempt_ids.append(int(t.task_id))
            f.done_min, f.failed = (at, "") if state == TaskState.TASK_STATE_DONE else (None, reason)
        else:
            r = Return(int(t.task_id), t.object, t.destination, sent, undo="not needed" in t.reason)
            r.done_min, r.failed = (at, "") if state == TaskState.TASK_STATE_DONE else (None, reason)
            rep.returns.append(r)


def _attempt(reason: str) -> int:
    """The executor ends every task's reason with "(attempt N)"."""
    m = re.search(r"\(attempt (\d+)\)\s*$", reason)
    return int(m.group(1)) if m else 1


def resident_moves(day: DemoDay, household: Household, seed: int) -> dict[str, list[tuple[float, str]]]:
    """obj -> [(household minute, destination)] of the resident's moves, in order, at the moments the
    simulated resident makes them (sim_robot.resident's schedule for this day and seed: ground
    truth, used only to score)."""
    from types import SimpleNamespace

    from sim_robot.resident import Resident

    names = household.nodes
    out: dict[str, list[tuple[float, str]]] = defaultdict(list)
    for seconds, _, targets in Resident(SimpleNamespace(h=household), day.day, seed=seed).schedule:
        for obj, dest in targets.items():
            out[names[obj].name].append((seconds / 60.0, names[dest].name))
    return out


def _judge_fetches(rep: DayReport, moves: dict[str, list[tuple[float, str]]], early_limit_min: float) -> None:
    for f in rep.fetches:
        nxt = next(((t, dst) for t, dst in moves.get(f.obj, []) if t > f.sent_min), None)
        if nxt is not None:
            f.need_min, f.need_dest = nxt
        if f.done_min is None:
            f.verdict = "failed"
        elif nxt is None or nxt[1] != f.dest or nxt[0] - f.done_min > early_limit_min:
            f.verdict = "needless"
        elif f.done_min <= nxt[0]:
            f.verdict = "in_time"
        else:
            f.verdict = "late"


def _latencies(rep: DayReport, by_key: dict[str, list], graph_source: str) -> None:
    first: dict[int, object] = {}  # the plain prediction of each tick (a conditioned one waits for an answer)
    for m in sorted(by_key["predictor/prediction"], key=lambda m: m.log_time_ns):
        first.setdefault(m.publish_time_ns, m)
    preds = list(first.values())
    ms = [m.message.latency_ns / 1e6 for m in preds]
    rep.predict_ms_p50, rep.predict_ms_p99 = _pct(ms, 50), _pct(ms, 99)
    graph_at = {m.publish_time_ns: m.log_time_ns for m in by_key[f"{graph_source}/scene_graph"]}
    g2p = [(m.log_time_ns - graph_at[m.publish_time_ns]) / 1e6 for m in preds if m.publish_time_ns in graph_at]
    rep.graph_to_prediction_ms_p99 = _pct(g2p, 99)
    pred_at = {m.publish_time_ns for m in preds}
    for key, ms_list in by_key.items():
        if not key.startswith("executor/task_"):
            continue
        for m in ms_list:  # tasks made on a tick's prediction carry that tick's stamp
            if m.publish_time_ns in graph_at and m.publish_time_ns in pred_at:
                rep.graph_to_task_ms.append((m.log_time_ns - graph_at[m.publish_time_ns]) / 1e6)


# ------------------------------------------------------------------------------------------------
# Messages kept vs published

@dataclass
class ProcessCount:
    name: str  # service name = Header.source of what it publishes
    pid: int
    how: str  # how it ended: "stopped", "exit -9", ...
    published: int | None  # from its STOPPING health (None: it did not stop cleanly)
    recorded: int
    by_key: dict[str, int] = field(default_factory=dict)

    @property
    def lost(self) -> int | None:
        return None if self.published is None else self.published - self.recorded


def count_by_process(messages: list, instances: list[tuple[str, int, float, float | None, str, float | None]],
                     published: dict[tuple[str, int], int]) -> list[ProcessCount]:
    """Recorded messages per process instance (name, pid, start, end, how it ended, start of the
    next process of that name): Header.source == its name, received (recorder's log time) between
    its start and its end + 2 s, or the next one's start if sooner. `published[(name, pid)]` counts
    every sample it published, its last (STOPPING) health included."""
    out = []
    for name, pid, t0, t1, how, next_start in instances:
        end = (t1 or 1e12) + 2.0
        lo, hi = int(t0 * 1e9), int(min(end, next_start or end) * 1e9)
        keys: Counter[str] = Counter()
        for m in messages:
            hdr = getattr(m.message, "header", None)
            if hdr is not None and hdr.source == name and lo <= m.log_time_ns <= hi:
                keys[m.key] += 1
        out.append(ProcessCount(name, pid, how, published.get((name, pid)), sum(keys.values()), dict(keys)))
    return out
