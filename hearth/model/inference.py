"""From rolled-out location distributions to relocations, next activity and F1 thresholds.

METHOD.md: an object's predicted move within a window of w ticks is taken at the step where it is
least likely to still be where it is; the destination is the most likely other place at that
step, and its probability there is the move's probability. A move is predicted when that
probability clears the window's threshold, chosen for F1 on validation days.
"""

from __future__ import annotations

import numpy as np
import torch

from hearth.model.base import WINDOWS, Relocations

NO_MOVE = -1  # as hearth.eval.metrics.NO_MOVE (not imported: hearth.eval imports the models)


def relocations(marginals: torch.Tensor, current: torch.Tensor, cand: np.ndarray, refs: np.ndarray,
                next_activity: np.ndarray | None = None) -> Relocations:
    """marginals (R, W, M, S): p(object m in slot s at r+k); current (R, M) slot at r."""
    R, W, M, S = marginals.shape
    assert W == WINDOWS and current.shape == (R, M), (marginals.shape, current.shape)
    p = marginals.detach().double()
    stay = p.gather(3, current[:, None, :, None].expand(R, W, M, 1))[..., 0]  # (R, W, M)
    away = p.scatter(3, current[:, None, :, None].expand(R, W, M, 1), -1.0)
    away[..., S - 1] = -1.0  # "elsewhere" names no place: never a predicted destination
    best_p, best_slot = away.max(-1)  # (R, W, M) most likely other place at each step
    # window w: the step k <= w where staying is least likely (earliest on ties)
    run_min = torch.cummin(stay, dim=1)
    step = run_min.indices  # (R, W, M)
    prob = best_p.gather(1, step).clamp(min=0.0)
    slot = best_slot.gather(1, step)
    return _named(prob, slot, cand, refs, next_activity)


def first_move_relocations(first: torch.Tensor, current: torch.Tensor, cand: np.ndarray, refs: np.ndarray,
                           next_activity: np.ndarray | None = None) -> Relocations:
    """first (R, W, M, S): p(first new slot of m within r+1 … r+w), the current slot meaning "stays".
    The destination is the most likely new slot, its probability the move's (beyond the paper:
    the decoder's second head predicts exactly what EVALUATION.md counts)."""
    R, W, M, S = first.shape
    assert W == WINDOWS and current.shape == (R, M), (first.shape, current.shape)
    away = first.detach().double().scatter(3, current[:, None, :, None].expand(R, W, M, 1), -1.0)
    away[..., S - 1] = -1.0
    prob, slot = away.max(-1)
    return _named(prob.clamp(min=0.0), slot, cand, refs, next_activity)


def _named(prob: torch.Tensor, slot: torch.Tensor, cand: np.ndarray, refs: np.ndarray,
           next_activity: np.ndarray | None) -> Relocations:
    """Slots to node indices; "elsewhere" becomes no prediction."""
    R, W, M = slot.shape
    cand_t = torch.as_tensor(np.concatenate([cand, np.full((M, 1), -1)], 1))  # (M, S)
    dest = cand_t[torch.arange(M)[None, None, :].expand(R, W, M), slot]
    prob = torch.where(dest < 0, torch.zeros_like(prob), prob)
    dest = torch.where(dest < 0, torch.full_like(dest, NO_MOVE), dest)
    return Relocations(np.asarray(refs), dest.numpy(), prob.numpy().astype(np.float32), next_activity)


def next_activity(act_probs: torch.Tensor, last_label: torch.Tensor, idle: int) -> np.ndarray:
    """act_probs (R, W, A): p(activity[r+k-1]); the distribution of the next new activity, taken at
    the step where a label other than the last one and idle is most likely."""
    R, W, A = act_probs.shape
    p = act_probs.detach().clone()
    p[..., idle] = 0.0
    p.scatter_(2, last_label[:, None, None].expand(R, W, 1), 0.0)
    k = p.sum(-1).argmax(1)  # (R,)
    q = p[torch.arange(R), k]
    return (q / q.sum(-1, keepdim=True).clamp(min=1e-12)).numpy()


def best_threshold(prob: np.ndarray, correct: np.ndarray, n_true: int) -> tuple[float, float]:
    """Threshold on `prob` maximising F1 when predictions with prob >= threshold are kept.

    prob, correct: flat arrays over candidate predictions (one per reference and object);
    n_true: number of ground-truth relocations. Returns (threshold, F1).
    """
    if n_true == 0 or len(prob) == 0:
        return 0.5, 0.0
    order = np.argsort(-prob, kind="stable")
    p, c = prob[order], correct[order].astype(np.float64)
    tp = np.cumsum(c)
    n_pred = np.arange(1, len(p) + 1)
    f1 = 2 * tp / (n_pred + n_true)
    # only cut between distinct probabilities
    last = np.r_[p[1:] != p[:-1], True]
    f1 = np.where(last, f1, -1)
    i = int(np.argmax(f1))
    if f1[i] <= 0:
        return 1.0 + 1e-6, 0.0
    nxt = p[i + 1] if i + 1 < len(p) else 0.0
    return float((p[i] + nxt) / 2), float(f1[i])


THRESHOLD_RULES = ("best", "half_best")


def decision_threshold(prob: np.ndarray, correct: np.ndarray, n_true: int, rule: str = "best") -> tuple[float, float]:
    """(threshold, F1 there) by `rule`: "best", the cut maximising F1 on these predictions; or
    "half_best", half that best F1 — for calibrated probabilities the F1-optimal cut is half the
    optimal F1 (Lipton, Elkan, Narayanaswamy 2014), and on six hold-out days this is far less noisy
    than the arg max, which lands wherever the last few predictions fall
    (docs/results/models_validation.md)."""
    if rule not in THRESHOLD_RULES:
        raise ValueError(f"unknown threshold rule {rule!r}; known: {', '.join(THRESHOLD_RULES)}")
    th, f = best_threshold(prob, correct, n_true)
    if rule == "best" or f <= 0:  # nothing right (or nothing to find): F*/2 = 0 would predict every move
        return th, f
    th = f / 2
    kept = prob >= th
    return th, float(2 * (correct & kept).sum() / (kept.sum() + n_true)) if n_true else 0.0


def tune_thresholds(rels: list[Relocations], truths: list[np.ndarray], rule: str = "best") -> tuple[np.ndarray, np.ndarray]:
    """Per-window thresholds by `rule` (decision_threshold) over the given days; returns
    (thresholds (W,), F1 (W,))."""
    th, f = np.zeros(WINDOWS), np.zeros(WINDOWS)
    for w in range(WINDOWS):
        prob = np.concatenate([r.prob[:, w].ravel() for r in rels])
        ok = np.concatenate([(r.dest[:, w] == t[:, w]).ravel() & (t[:, w] != NO_MOVE).ravel()
                             for r, t in zip(rels, truths)])
        n_true = int(sum((t[:, w] != NO_MOVE).sum() for t in truths))
        th[w], f[w] = decision_threshold(prob, ok, n_true, rule)
    return th, f
