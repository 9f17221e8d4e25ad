"""The predictor's and executor's logic together on HOMER+ household A: a model fitted on training
days predicts live, the executor sends an (instant) robot, and the recorded resident lives the
held-out validation days on top of what the robot did. Scored against what the resident did."""

from __future__ import annotations

from collections import Counter

import pytest

from hearth.data import load_days, load_household
from hearth.model import build
from services.executor.logic import DONE, FETCH, RETURN, ExecutorConfig, ExecutorLogic
from services.predictor.logic import PredictorConfig, PredictorLogic, names_of

HOMER_A = "/work/shared/homer_plus/householdA"


def forecast_of(pred) -> dict[str, list[tuple[str, float]]]:
    fc: dict[str, list[tuple[str, float]]] = {}
    for w, moves in enumerate(pred.windows):
        for m in moves:
            fc.setdefault(m.obj, [("", 0.0)] * 6)[w] = (m.dest, m.prob)
    return fc


def live_days(h, model, days, cfg: ExecutorConfig):
    """Replay days; the world is the recorded day where the resident moved things, else the robot's doing."""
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
    what they moved during the activity run going on (from its first tick's graph) and has not gone
    back to where it was before that run."""
    using = set(moved_last_tick)
    if k == 0 or h.activities[day.activity[k - 1]] in ("idle", "unknown"):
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


@pytest.fixture(scope="module")
def homer_a():
    h = load_household(HOMER_A)
    days = load_days(HOMER_A, h)
    model = build("lookup")
    model.fit(h, days[:20], days[20:21])
    return h, model, days[57:63]  # 3 days for the executor to learn activity sets, 3 to score


def test_fetches_before_need_on_homer_a_and_the_threshold_trades_help_for_noise(homer_a):
    h, model, days = homer_a
    figures = {}
    for threshold in (0.4, 0.7):
        log, ex = live_days(h, model, days, ExecutorConfig(threshold=threshold))
        scored = [e for e in log if e[0] >= 3]
        figures[threshold] = helped(h, days, scored)
        # never touches what the resident is using
        assert all(t.obj not in using for _, _, t, using in log), [(k, t.obj) for _, k, t, u in log if t.obj in u]
        # no thrash: no object is fetched to the same place more than twice a day
        per_day = Counter((n, t.obj, t.dest) for n, _, t, _ in log if t.action == FETCH)
        assert max(per_day.values()) <= 2, per_day.most_common(3)
        assert any(t.action == RETURN for _, _, t, _ in scored), "nothing was ever returned"
        assert all(o.state == DONE for o in ex.outcomes)
    (good_lo, bad_lo), (good_hi, bad_hi) = figures[0.4], figures[0.7]
    assert good_lo >= 20 and good_lo > bad_lo, figures  # it helps, in time, more often than not
    assert good_hi + bad_hi < good_lo + bad_lo and bad_hi < bad_lo, figures  # the knob
