"""The consistency split of EVALUATION.md on a hand-made household."""

import numpy as np
import pytest

from hearth.data import Day, Household, Node
from hearth.eval.breakdown import GROUPS, by_group, object_consistency

NODES = (Node("home", "home", "home", False), Node("table", "table", "Furniture", False),
         Node("shelf", "shelf", "Furniture", False), Node("cup", "cup", "p", True), Node("bowl", "bowl", "p", True),
         Node("spoon", "spoon", "p", True), Node("plate", "plate", "p", True), Node("vase", "vase", "p", True))
HOUSE = Household("T", NODES, ("unknown", "idle", "breakfast", "reading", "socializing"),
                  activity_stdev_hours={"breakfast": 0.3, "reading": 0.7, "socializing": 1.2})
BREAKFAST, READING, SOCIAL, IDLE = 2, 3, 4, 1


def day(moves):
    """moves: [(tick k, object index, activity during the move)]: the object toggles shelf/table at k."""
    loc = np.tile(np.array([0, 0, 0, 2, 2, 2, 2, 2]), (109, 1))
    act = np.full(109, IDLE)
    for k, i, a in moves:
        loc[k:, i] = 1 if loc[k - 1, i] == 2 else 2
        act[k - 1] = a  # a move between ticks k-1 and k happens during activity[k-1]
    return Day("000", np.arange(360, 1441, 10), act, loc)


TRAIN = [day([(10, 3, BREAKFAST), (12, 3, BREAKFAST), (14, 3, BREAKFAST), (60, 3, SOCIAL),  # cup
              (11, 4, BREAKFAST),  # bowl
              (40, 5, READING), (41, 5, BREAKFAST),  # spoon
              (80, 6, IDLE)])]  # plate: only during idle; vase never moves


def test_object_takes_its_least_consistent_activity():
    group, sigma = object_consistency(HOUSE, TRAIN)
    assert [GROUPS[g] for g in group] == ["inconsistent", "consistent", "moderate", "never_moved", "never_moved"]
    assert sigma[:3].tolist() == [1.2, 0.3, 0.7] and np.isnan(sigma[3:]).all()


def test_most_frequent_rule():
    group, _ = object_consistency(HOUSE, TRAIN, rule="most_frequent")
    assert GROUPS[group[0]] == "consistent"  # the cup moves 3× during breakfast, once socializing
    with pytest.raises(ValueError):
        object_consistency(HOUSE, TRAIN, rule="median")


def test_group_counts_partition_the_total():
    group, _ = object_consistency(HOUSE, TRAIN)
    C = np.random.default_rng(0).integers(0, 5, size=(5, 6, 5, 3))
    parts = by_group(C, group)
    assert np.array_equal(sum(parts.values()), C.sum(axis=(0, 2)))
    assert np.array_equal(parts["consistent"], C[:, :, 1].sum(axis=0))
