"""The executor's logic against recorded days, offline (no bus): the predictor's logic with a fitted
model predicts live tick by tick, the executor sends an instant robot, and the recorded resident
lives the day on top of what the robot did. Used by tests/services/executor/test_executor_homer.py
and benchmarks/bench_executor.py; scored against what the resident did.
"""

from __future__ import annotations

from services.executor.logic import DONE, FETCH, ExecutorConfig, ExecutorLogic
from services.predictor.logic import PredictorConfig, PredictorLogic, names_of


def forecast_of(pred) -> dict[str, list[tuple[str, float]]]:
    fc: dict[str, list[tuple[str, float]]] = {}
    for w, moves in enumerate(pred.windows):
        for m in moves:
            fc.setdefault(m.obj, [("", 0.0)] * 6)[w] = (m.dest, m.prob)
    return fc


def live_days(h, model, days, cfg: ExecutorConfig):
    """Replay days; the world is the recorded day where the resident moved things, else the robot's
    doing. Returns [(day index, tick, task, what the resident was using then)] and the executor."""
    pred = PredictorLogic(h, PredictorConfig(model=model.name))
    pred.install(model)
    ex = ExecutorLogic(cfg)
    log = []  # (day index, tick, task, objects the resident is using: see in_use_now)
    for n, day in enumerate(days):
        world = names_of(h, day.location[0])
        run_start = 0  # first tick of the activity run going on (by the label known at tick k)
        for k in range(day.n_ticks):
            now = n * 1440 + h.start_minute + k * h.dt_minutes
            moved = set()
            if k:
                for i in h.movable:
                    if day.location[k, i] != day.location[k - 1, i]:
                        name, dest = h.nodes[i].name, h.nodes[day.location[k, i]].name
                        if world[name] != dest:
                            moved.add(name)
                        world[name] = dest
                pred.observe_label(n, k - 1, h.activities[day.activity[k - 1]])
                if k >= 2 and day.activity[k - 1] != day.activity[k - 2]:
                    run_start = k
            using = in_use_now(h, day, k, run_start, moved)
            pred.observe_graph(n, k, dict(world))
            # as live: at tick k the activity service has published the label of tick k-1 (just ended)
            out = (ex.on_activity(now, h.activities[day.activity[k - 1]]) if k else []) + ex.on_graph(now, dict(world))
            p = pred.predict(n, k)
            if p is not None:
                out += ex.on_prediction(now, forecast_of(p))
            while out:  # the robot does each task at once
                t = out.pop(0)
                log.append((n, k, t, using))
                world[t.obj] = t.dest
                out += ex.on_status(now, t.task_id, DONE)
    return log, ex


def in_use_now(h, day, k: int, run_start: int, moved_last_tick: set[str]) -> set[str]:
    """What the resident is using at tick k, from the plan: what they moved in the last tick, and
    what they moved for the activity run going on and has gone neither back to where it was before
    the run nor to where it was at the start of the day. The run's label is known from tick
    `run_start`, so its first interval is run_start - 1, and the moves of a row belong to the row's
    activity (the bowl goes to the table in breakfast's first row)."""
    using = set(moved_last_tick)
    if k == 0 or h.activities[day.activity[k - 1]] in ("idle", "unknown"):
        return using
    first = max(run_start - 1, 1)
    before, home = day.location[first - 1], day.location[0]
    for i in h.movable:
        moved = any(day.location[j, i] != day.location[j - 1, i] for j in range(first, k + 1))
        if moved and day.location[k, i] not in (before[i], home[i]):
            using.add(h.nodes[i].name)
    return using
    before = day.location[max(run_start - 1, 0)]
    for i in h.movable:
        moves = [j for j in range(max(run_start, 1), k + 1) if day.location[j, i] != day.location[j - 1, i]]
        if moves and day.location[k, i] != before[i]:
            using.add(h.nodes[i].name)
    return using


def helped(h, days, log) -> tuple[int, int]:
    """Fetches whose object the resident next moved to that very place within an hour, and the rest."""
    good = bad = 0
    for n, k, t, _ in log:
        if t.action != FETCH:
            continue
        loc, i = days[n].location, h.node_index[t.obj]
        nxt = [j for j in range(k + 1, min(k + 7, len(loc))) if loc[j, i] != loc[j - 1, i]]
        if nxt and h.nodes[loc[nxt[0], i]].name == t.dest:
            good += 1
        else:
            bad += 1
    return good, bad
