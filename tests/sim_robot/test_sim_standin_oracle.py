"""Activity stand-in statistics and the resident's plan oracle (EVALUATION.md's query rules)."""

import numpy as np
import pytest

from hearth.data import Day, Household, Node
from sim_robot import oracle
from sim_robot.activity_standin import ActivityStandIn, ActivityStandInConfig

LABELS = ("unknown", "idle", "breakfast", "lunch", "dinner", "reading", "sleep")


def test_standin_hits_its_accuracy_and_availability_and_confuses_similar_activities():
    s = ActivityStandIn(LABELS, ActivityStandInConfig(accuracy=0.7, availability=0.6, period_s=60, seed=4))
    out = [s.observe("breakfast", t * 60.0) for t in range(5000)]
    got = [o for o in out if o is not None]
    assert len(got) / len(out) == pytest.approx(0.6, abs=0.03)
    right = [o for o in got if o.label == "breakfast"]
    assert len(right) / len(got) == pytest.approx(0.7, abs=0.03)
    assert {o.label for o in got} - {"breakfast"} <= {"lunch", "dinner"}  # meals with meals
    assert np.mean([o.confidence for o in right]) > np.mean([o.confidence for o in got if o.label != "breakfast"])


def test_standin_emits_on_its_period_and_rejects_bad_config():
    s = ActivityStandIn(LABELS, ActivityStandInConfig(period_s=60))
    emitted = [t for t in range(0, 600, 1) if s.observe("reading", float(t)) is not None]
    assert emitted == list(range(0, 600, 60))
    with pytest.raises(ValueError, match="accuracy"):
        ActivityStandInConfig(accuracy=1.5)


def _day(labels, locations):
    h = Household("t", (Node("home", "home", "home", False), Node("cup", "cup", "placable_objects", True),
                        Node("table", "table", "Furniture", False)), LABELS)
    act = np.array([h.activity_index[a] for a in labels])
    loc = np.array(locations)
    return h, Day("000", np.arange(360, 360 + 10 * len(labels), 10), act, loc)


def test_oracle_answers_as_the_evaluation_protocol_says():
    labels = ["sleep", "breakfast", "breakfast", "idle", "idle", "lunch", "idle", "idle", "idle", "idle"]
    rows = [[0, 0, 0]] * 4 + [[0, 2, 0]] * 6  # the cup goes onto the table at tick 4
    h, day = _day(labels, rows)
    assert oracle.next_activity(day, h, 1) == "breakfast"  # r-1 is sleep
    assert oracle.next_activity(day, h, 2) is None  # breakfast continues, then idle
    assert oracle.next_activity(day, h, 3) == "lunch"  # activity[3..5]: idle, idle, lunch
    assert oracle.next_activity(day, h, 6) is None
    assert oracle.will_use(day, 1, 1) and oracle.will_use(day, 1, 3)
    assert not oracle.will_use(day, 1, 0)  # the move at tick 4 is 4 ticks away
    assert not oracle.will_use(day, 1, 4)  # already moved
