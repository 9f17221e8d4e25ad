"""ExecutorLogic on hand-made homes: fetch before need, return after use, no thrash, hands off
what the resident is using, retries then gives up with a reason, one task per robot."""

from __future__ import annotations

import pytest

from services.executor.logic import (DONE, FAILED, FETCH, RETURN, RUNNING, ExecutorConfig,
                                     ExecutorLogic)

HOME = {"bowl": "cupboard", "cup": "cupboard", "book": "shelf"}
T0 = 480  # 08:00 in household minutes


def forecast(obj="bowl", dest="table", p=0.8, others=None):
    """Cumulative over windows: the move gets likelier the longer the window."""
    fc = {obj: [(dest, p)] * 6}
    fc.update(others or {})
    return fc


def make(**cfg) -> ExecutorLogic:
    ex = ExecutorLogic(ExecutorConfig(**cfg))
    assert ex.on_graph(T0, HOME) == []
    return ex


def test_fetches_to_where_it_will_be_needed_before_it_is_needed():
    ex = make()
    [task] = ex.on_prediction(T0, forecast(p=0.8))
    assert (task.action, task.obj, task.dest, task.attempt) == (FETCH, "bowl", "table", 1)
    assert task.deadline <= T0 + 10 * (ex.config.lead_window - 1)  # by the start of the predicted window
    assert "p=0.80" in task.reason
    assert ex.on_status(T0 + 1, task.task_id, RUNNING) == []
    assert ex.on_status(T0 + 5, task.task_id, DONE) == []
    # Delivered: the same prediction again does not fetch it again.
    assert ex.on_graph(T0 + 10, {**HOME, "bowl": "table"}) == []
    assert ex.on_prediction(T0 + 10, forecast(p=0.9)) == []
    assert [o.state for o in ex.outcomes] == [DONE]


def test_below_threshold_nothing_happens_and_the_threshold_is_the_knob():
    assert make(threshold=0.5).on_prediction(T0, forecast(p=0.45)) == []
    assert len(make(threshold=0.4).on_prediction(T0, forecast(p=0.45))) == 1
    assert make(threshold=0.9).on_prediction(T0, forecast(p=0.85)) == []


def test_returns_to_where_it_was_after_use():
    ex = make(return_after_ticks=2, in_use_ticks=2)
    [fetch] = ex.on_prediction(T0, forecast())
    ex.on_status(T0 + 5, fetch.task_id, DONE)
    ex.on_graph(T0 + 10, {**HOME, "bowl": "table"})
    ex.on_prediction(T0 + 10, {})  # it is there; nothing more predicted
    # The resident eats at the table then leaves the bowl on the counter: used.
    ex.on_activity(T0 + 10, "breakfast")
    assert ex.on_graph(T0 + 20, {**HOME, "bowl": "counter"}) == []  # just moved: in use
    ex.on_activity(T0 + 30, "idle")
    assert ex.tick(T0 + 30) == []  # out of use for 1 tick only
    [back] = ex.tick(T0 + 40)
    assert (back.action, back.obj, back.dest) == (RETURN, "bowl", "cupboard")
    ex.on_status(T0 + 45, back.task_id, DONE)
    assert ex.on_graph(T0 + 50, HOME) == []
    assert [o.action for o in ex.outcomes] == [FETCH, RETURN]


def test_no_return_when_the_resident_put_it_back_or_it_is_predicted_to_move_again():
    ex = make(return_after_ticks=1, in_use_ticks=1)
    [fetch] = ex.on_prediction(T0, forecast())
    ex.on_status(T0 + 5, fetch.task_id, DONE)
    ex.on_prediction(T0 + 10, {})
    ex.on_graph(T0 + 10, {**HOME, "bowl": "sink"})  # used
    # Predicted to move on soon (to the dish rack): the robot keeps its hands off.
    assert ex.on_prediction(T0 + 30, {"bowl": [("rack", 0.7)] * 6}) == []
    ex.on_graph(T0 + 40, HOME)  # the resident put it back themselves
    ex.on_prediction(T0 + 40, {})
    assert ex.tick(T0 + 90) == []
    assert ex.deliveries == {}


def test_undoes_a_needless_fetch_after_grace():
    ex = make(needless_grace_ticks=3)
    [fetch] = ex.on_prediction(T0, forecast())
    ex.on_status(T0 + 5, fetch.task_id, DONE)
    ex.on_graph(T0 + 10, {**HOME, "bowl": "table"})
    assert ex.on_prediction(T0 + 10, {}) == []  # the need evaporated; not yet past the grace
    assert ex.tick(T0 + 30) == []  # still in the cooldown after the fetch (until T0+35)
    [undo] = ex.tick(T0 + 40)
    assert (undo.action, undo.dest) == (RETURN, "cupboard") and "not needed" in undo.reason
    ex_keep = make(undo_needless=False)
    [fetch] = ex_keep.on_prediction(T0, forecast())
    ex_keep.on_status(T0 + 5, fetch.task_id, DONE)
    ex_keep.on_prediction(T0 + 10, {})
    assert ex_keep.tick(T0 + 200) == []


def test_flickering_predictions_do_not_thrash():
    # Around the threshold every tick: confirm=2 never starts anything.
    ex = make(threshold=0.5, hysteresis=0.15, confirm=2)
    tasks = []
    for k in range(12):
        tasks += ex.on_prediction(T0 + 10 * k, forecast(p=0.55 if k % 2 else 0.3))
    assert tasks == []
    # Once over for two ticks it starts; dips above the exit level (0.35) keep it wanted and dips
    # below, between confirmations, do not cause a fetch / return / fetch ping-pong.
    ex = make(threshold=0.5, hysteresis=0.15, confirm=2, needless_grace_ticks=3, cooldown_ticks=3)
    tasks = []
    for k, p in enumerate([0.6, 0.6, 0.4, 0.6, 0.2, 0.6, 0.6, 0.2, 0.6, 0.2, 0.6, 0.6, 0.2, 0.2]):
        now = T0 + 10 * k
        for t in ex.on_prediction(now, forecast(p=p)):
            tasks.append(t)
            ex.on_status(now + 1, t.task_id, DONE)
            ex.on_graph(now + 1, {**HOME, "bowl": t.dest})
    assert [(t.action, t.dest) for t in tasks] == [(FETCH, "table")]


def test_want_is_kept_through_dips_above_the_exit_level():
    ex = make(threshold=0.5, hysteresis=0.15)
    ex.cooldown_until["bowl"] = T0 + 25  # hold the fetch back to watch the want itself
    ex.on_prediction(T0, forecast(p=0.6))
    ex.on_prediction(T0 + 10, forecast(p=0.4))
    assert ex.wants["bowl"].active
    ex.on_prediction(T0 + 20, forecast(p=0.3))
    assert "bowl" not in ex.wants
    ex.on_prediction(T0 + 30, forecast(p=0.4))  # below the entry level again
    assert "bowl" not in ex.wants


def test_never_moves_an_object_the_resident_is_using():
    ex = make(in_use_ticks=2)
    ex.on_graph(T0, {**HOME, "cup": "table"})  # the resident just took the cup
    assert ex.on_prediction(T0, forecast("cup", "sink", 0.9)) == []
    assert ex.on_prediction(T0 + 10, forecast("cup", "sink", 0.9)) == []
    assert len(ex.on_prediction(T0 + 20, forecast("cup", "sink", 0.9))) == 1  # out of use now
    # Taken out for the activity going on: in use while it lasts, however long, unless put back.
    ex = make(in_use_ticks=1)
    b = T0 + 300
    for t in range(T0 + 10, b, 10):  # where things live (the demo observes days of this first)
        ex.on_activity(t, "idle")
        ex.on_graph(t, HOME)
    # tea time starts: the resident gets cup and book out in its first tick (seen in that tick's
    # graph, at b); the activity service labels the tick "tea_time" when it is over (b+10)
    ex.on_activity(b, "idle")
    ex.on_graph(b, {**HOME, "cup": "table", "book": "sofa"})
    for t in range(b + 10, b + 80, 10):
        ex.on_activity(t, "tea_time")
        graph = {**HOME, "cup": "table", "book": "sofa" if t < b + 30 else "shelf"}
        assert ex.on_graph(t, graph) == []
        assert ex.on_prediction(t, forecast("cup", "sink", 0.9)) == [], t
        assert ex.in_use("cup") and ex.in_use("book") == (t <= b + 30)  # back on its shelf at b+30: moved just now, then free
    assert ex.on_activity(b + 80, "idle") == []  # a new tick's label: wait for its scene graph
    [t] = ex.on_graph(b + 80, {**HOME, "cup": "table"})
    assert (t.obj, t.dest) == ("cup", "sink")
    # The label of a new tick comes before its graph, in which the resident has taken the bowl:
    # nothing may be sent on the old picture of the home.
    ex = make(in_use_ticks=1)
    ex.on_activity(T0, "idle")
    ex.cooldown_until["bowl"] = T0 + 10
    assert ex.on_prediction(T0, forecast("bowl", "table", 0.9)) == []
    assert ex.on_activity(T0 + 10, "breakfast") == []
    assert ex.on_graph(T0 + 10, {**HOME, "bowl": "counter"}) == []


def test_what_an_activity_usually_uses_is_not_in_use_before_the_resident_takes_it():
    """Many observed days of breakfast with the bowl: during breakfast the bowl, still in its
    cupboard, is fetched to the table (the over-broad rule of learnt activity sets blocked that)."""
    ex = make(in_use_ticks=1)
    for day in range(30):
        base = T0 + 1440 * day
        ex.on_activity(base, "breakfast")
        ex.on_graph(base + 10, {**HOME, "bowl": "table"})
        ex.on_activity(base + 20, "idle")
        ex.on_graph(base + 30, HOME)
    later = T0 + 1440 * 30
    ex.on_activity(later, "breakfast")
    ex.on_graph(later, HOME)
    assert not ex.in_use("bowl")
    [t] = ex.on_prediction(later, forecast("bowl", "table", 0.9))
    assert (t.action, t.obj, t.dest) == (FETCH, "bowl", "table")


def test_a_delivered_object_is_not_undone_while_an_activity_begun_since_goes_on():
    """The resident may use it where the robot left it (the pot on the stove): no scene-graph change."""
    ex = make(needless_grace_ticks=2, in_use_ticks=1)
    ex.on_activity(T0, "idle")
    [fetch] = ex.on_prediction(T0, forecast("bowl", "table", 0.9))
    ex.on_status(T0 + 5, fetch.task_id, DONE)
    ex.on_graph(T0 + 10, {**HOME, "bowl": "table"})
    ex.on_prediction(T0 + 10, {})
    ex.on_activity(T0 + 20, "breakfast")
    for t in (T0 + 20, T0 + 30, T0 + 40, T0 + 50):
        ex.on_activity(t, "breakfast")
        assert ex.on_graph(t, {**HOME, "bowl": "table"}) == [], t
    ex.on_activity(T0 + 60, "idle")
    [back] = ex.on_graph(T0 + 60, {**HOME, "bowl": "table"})
    assert (back.action, back.obj, back.dest) == (RETURN, "bowl", "cupboard") and "not needed" in back.reason


def test_retries_then_gives_up_with_the_reason():
    ex = make(max_attempts=3)
    [t] = ex.on_prediction(T0, forecast())
    attempts = [t.attempt]
    for k in range(3):
        nxt = ex.on_status(T0 + k + 1, t.task_id, FAILED, "object out of reach")
        if nxt:
            [t] = nxt
            attempts.append(t.attempt)
    assert attempts == [1, 2, 3]
    [gave_up] = ex.outcomes
    assert gave_up.state == "gave_up" and gave_up.attempts == 3
    assert "3 attempts" in gave_up.reason and "object out of reach" in gave_up.reason
    assert ex.tasks == {}
    # The same prediction does not start it all over again; once it lapses and comes back, it may.
    assert ex.on_prediction(T0 + 10, forecast()) == []
    ex.on_prediction(T0 + 20, {})
    [again] = ex.on_prediction(T0 + 60, forecast())
    assert again.attempt == 1


def test_silent_robot_times_out_as_failure():
    ex = make(task_timeout_ticks=2, max_attempts=2)
    [t] = ex.on_prediction(T0, forecast())
    assert ex.tick(T0 + 10) == []
    [retry] = ex.tick(T0 + 20)
    assert retry.attempt == 2 and retry.task_id != t.task_id
    assert ex.tick(T0 + 40) == []
    assert "timeout" in ex.outcomes[-1].reason


def test_retry_is_dropped_when_no_longer_predicted():
    ex = make()
    [t] = ex.on_prediction(T0, forecast())
    ex.on_prediction(T0 + 1, {})
    assert ex.on_status(T0 + 2, t.task_id, FAILED, "gripper slipped") == []
    assert "no longer predicted" in ex.outcomes[-1].reason


def test_one_task_at_a_time_per_robot():
    ex = make()
    fc = forecast("bowl", "table", 0.9, others={"cup": [("table", 0.7)] * 6})
    [first] = ex.on_prediction(T0, fc)
    assert first.obj == "bowl"
    assert ex.on_prediction(T0 + 1, fc) == []  # the robot is busy
    [second] = ex.on_status(T0 + 2, first.task_id, DONE)
    assert second.obj == "cup" and second.robot == first.robot
    two = make(robots=("r1", "r2"))
    tasks = two.on_prediction(T0, fc)
    assert sorted(t.robot for t in tasks) == ["r1", "r2"] and {t.obj for t in tasks} == {"bowl", "cup"}


@pytest.mark.parametrize("bad", [dict(threshold=0.0), dict(threshold=0.5, hysteresis=0.6),
                                 dict(lead_window=7), dict(max_attempts=0), dict(robots=())])
def test_bad_config_is_refused(bad):
    with pytest.raises(ValueError):
        ExecutorConfig(**bad)
