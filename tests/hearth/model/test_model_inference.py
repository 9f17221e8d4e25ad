"""Relocation inference (METHOD.md) and the F1 threshold."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hearth.model.inference import best_threshold, decision_threshold, first_move_relocations, relocations


def test_move_taken_at_the_least_likely_to_stay_step():
    # one object, slots: 0 = here, 1 = table, 2 = sink, 3 = elsewhere
    cand = np.array([[10, 11, 12]])
    p = torch.zeros(1, 6, 1, 4)
    p[0, :, 0] = torch.tensor([[0.9, 0.05, 0.05, 0], [0.4, 0.5, 0.1, 0], [0.2, 0.1, 0.7, 0],
                               [0.6, 0.3, 0.1, 0], [0.6, 0.3, 0.1, 0], [0.1, 0.05, 0.15, 0.7]])
    rel = relocations(p, torch.tensor([[0]]), cand, np.array([5]))
    assert rel.dest[0, :, 0].tolist() == [11, 11, 12, 12, 12, 12]  # step 6: "elsewhere" is no place
    np.testing.assert_allclose(rel.prob[0, :, 0], [0.05, 0.5, 0.7, 0.7, 0.7, 0.15], rtol=1e-6)


def test_first_move_head_names_the_most_likely_new_place():
    cand = np.array([[10, 11, -1]])
    q = torch.zeros(1, 6, 1, 4)
    q[0, :, 0] = torch.tensor([0.3, 0.6, 0.0, 0.1])
    rel = first_move_relocations(q, torch.tensor([[1]]), cand, np.array([3]))
    assert (rel.dest == 10).all() and np.allclose(rel.prob, 0.3)


def test_best_threshold_maximises_f1():
    prob = np.array([0.9, 0.8, 0.7, 0.6, 0.1])
    correct = np.array([1, 1, 0, 1, 0], bool)
    t, f = best_threshold(prob, correct, n_true=4)
    kept = prob >= t
    assert f == max(2 * correct[:i].sum() / (i + 4) for i in range(1, 6))
    assert abs(2 * (correct & kept).sum() / (kept.sum() + 4) - f) < 1e-12


def test_half_best_rule_cuts_at_half_the_best_f1():
    prob = np.array([0.9, 0.8, 0.7, 0.6, 0.3, 0.1])
    correct = np.array([1, 1, 0, 1, 1, 0], bool)
    _, best = best_threshold(prob, correct, n_true=5)
    t, f = decision_threshold(prob, correct, n_true=5, rule="half_best")
    assert t == best / 2
    kept = prob >= t
    assert f == 2 * (correct & kept).sum() / (kept.sum() + 5)
    assert decision_threshold(prob, correct, 5, "best") == best_threshold(prob, correct, 5)
    with pytest.raises(ValueError, match="unknown threshold rule"):
        decision_threshold(prob, correct, 5, "median")


def test_half_best_rule_predicts_nothing_where_the_hold_out_has_nothing_right():
    prob = np.array([0.9, 0.4])
    assert decision_threshold(prob, np.zeros(2, bool), 3, "half_best") == best_threshold(prob, np.zeros(2, bool), 3)
    assert decision_threshold(prob, np.zeros(2, bool), 0, "half_best")[1] == 0.0
    t, _ = decision_threshold(prob, np.zeros(2, bool), 3, "half_best")
    assert t > 0.9  # no move is predicted
