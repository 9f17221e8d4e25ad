"""The metric of EVALUATION.md pinned on hand-made days."""

import numpy as np
import pytest

from hearth.data import Day, Household, Node
from hearth.eval.metrics import NO_MOVE, count, f1, ground_truth, reference_ticks
from hearth.eval.protocol import tally

# home(0) ← kitchen(1) ← table(2), shelf(3); cup(4), bowl(5) movable
HOUSE = Household("T", (Node("home", "home", "home", False), Node("kitchen", "kitchen", "Rooms", False),
                        Node("table", "table", "Furniture", False), Node("shelf", "shelf", "Furniture", False),
                        Node("cup", "cup", "placable_objects", True), Node("bowl", "bowl", "placable_objects", True)),
                  ("unknown", "idle", "breakfast"))
T = 109


def day_with(moves: dict[int, dict[int, int]]) -> Day:
    """A day where, from tick k on, object i sits on moves[k][i] (cup and bowl start on the shelf)."""
    loc = np.tile(np.array([0, 0, 1, 1, 3, 3]), (T, 1))
    for k in sorted(moves):
        for i, parent in moves[k].items():
            loc[k:, i] = parent
    return Day("000", np.arange(360, 1441, 10), np.ones(T, np.int64), loc)


def predict(refs, entries):
    """(predicted, dest) with entries {(ref index, window, object index): dest}."""
    R, M = len(refs), 2
    predicted = np.zeros((R, 6, M), bool)
    dest = np.zeros((R, 6, M), np.int64)
    for (j, w, m), d in entries.items():
        predicted[j, w - 1, m], dest[j, w - 1, m] = True, d
    return predicted, dest


def test_references_are_1_to_102():
    refs = reference_ticks(T)
    assert refs[0] == 1 and refs[-1] == 102 and len(refs) == 102


def test_wrong_destination_is_one_fp_and_one_fn():
    day = day_with({12: {4: 2}})  # cup shelf → table between ticks 11 and 12
    refs = np.array([10])
    truth = ground_truth(HOUSE, day, refs)
    assert truth[0, :, 0].tolist() == [NO_MOVE, 2, 2, 2, 2, 2]
    predicted, dest = predict(refs, {(0, 3, 0): 1})  # predicted: cup → kitchen (wrong place)
    tp, fp, fn = count(predicted, dest, truth)[2]
    assert (tp, fp, fn) == (0, 1, 1)
    predicted, dest = predict(refs, {(0, 3, 0): 2})
    assert count(predicted, dest, truth)[2].tolist() == [1, 0, 0]
    assert f1(count(predicted, dest, truth))[2] == 1.0


def test_object_that_moves_twice_counts_its_first_destination():
    day = day_with({21: {4: 2}, 22: {4: 1}})  # cup → table, next tick → kitchen
    refs = np.array([20])
    truth = ground_truth(HOUSE, day, refs)
    assert truth[0, :, 0].tolist() == [2] * 6
    predicted, dest = predict(refs, {(0, 3, 0): 1})  # the second destination is wrong
    assert count(predicted, dest, truth)[2].tolist() == [0, 1, 1]


def test_return_to_the_start_still_counts_the_first_move():
    day = day_with({31: {4: 2}, 33: {4: 3}})  # cup → table → back on the shelf
    truth = ground_truth(HOUSE, day, np.array([30]))
    assert truth[0, :, 0].tolist() == [2] * 6


def test_window_edges_and_staying_objects():
    day = day_with({40: {5: 2}})  # bowl moves between ticks 39 and 40
    refs = reference_ticks(T)
    truth = ground_truth(HOUSE, day, refs)
    moved_at = {int(r): [int(w) for w in np.flatnonzero(truth[j, :, 1] != NO_MOVE) + 1] for j, r in enumerate(refs)}
    assert moved_at[39] == [1, 2, 3, 4, 5, 6] and moved_at[34] == [6] and moved_at[33] == [] and moved_at[40] == []
    assert (truth[:, :, 0] == NO_MOVE).all()  # the cup never moves
    # predicting "the bowl moves to the table" at every reference and window: TP where it does, FP elsewhere
    predicted = np.zeros_like(truth, bool)
    predicted[:, :, 1] = True
    counts = count(predicted, np.full(truth.shape, 2), truth)
    assert counts[:, 0].tolist() == [1, 2, 3, 4, 5, 6]
    assert (counts[:, 1] == 102 - counts[:, 0]).all() and (counts[:, 2] == 0).all()


def test_moves_before_the_first_and_after_the_last_reference_never_count():
    day = day_with({1: {4: 2}})  # only seen from reference 0, which is not a reference
    assert (ground_truth(HOUSE, day, reference_ticks(T)) == NO_MOVE).all()
    day = day_with({108: {4: 1}})  # last tick: reached only by r = 102 at w = 6
    truth = ground_truth(HOUSE, day, reference_ticks(T))
    assert np.argwhere(truth != NO_MOVE).tolist() == [[101, 5, 0]]


def test_tally_sums_to_count_by_true_activity():
    day = day_with({12: {4: 2}, 50: {5: 1}})
    act = np.ones(T, np.int64)
    act[45:55] = 2
    day = day.with_activity(act)
    refs = reference_ticks(T)
    truth = ground_truth(HOUSE, day, refs)
    predicted = truth != NO_MOVE
    C = tally(HOUSE, day, refs, predicted, np.where(predicted, truth, 0), truth)
    assert (C.sum(axis=(0, 2)) == count(predicted, np.where(predicted, truth, 0), truth)).all()
    assert C[2, 2, 1, 0] == 3 and C[2, :, 0].sum() == 0  # bowl moves during breakfast refs 47…49 at w=3


@pytest.mark.parametrize("counts,expected", [([0, 0, 0], 0.0), ([1, 1, 0], 2 / 3), ([3, 1, 2], 6 / 9)])
def test_f1(counts, expected):
    assert f1(np.array(counts)) == pytest.approx(expected)


def _first_moves_by_loops(household, day, refs):
    """The definition read literally: for each r, w, object, scan r+1 … r+w for the first change."""
    out = np.full((len(refs), 6, len(household.movable)), NO_MOVE)
    for j, r in enumerate(refs):
        for w in range(1, 7):
            for m, i in enumerate(household.movable):
                for k in range(r + 1, r + w + 1):
                    if day.location[k, i] != day.location[r, i]:
                        out[j, w - 1, m] = day.location[k, i]
                        break
    return out


def test_vectorised_ground_truth_matches_the_definition_on_real_days():
    from pathlib import Path

    from hearth.data import load_days, load_household

    root = Path(__file__).resolve().parents[3].parent / "shared" / "homer_plus" / "householdA"
    if not root.exists():
        pytest.skip("shared/homer_plus not present")
    h = load_household(root)
    refs = reference_ticks(109)
    for day in load_days(root, h, ["007", "061"]):
        assert np.array_equal(ground_truth(h, day, refs), _first_moves_by_loops(h, day, refs))
