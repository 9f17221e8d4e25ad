"""How answers bear on the other objects, counted on training days: a likelihood ratio per answer.

On this project's SLaTe-PRO the latent carries little of the prediction (the decoder leans on the
count priors; docs/results/queries_validation.md), so an answer encoded into the latent alone
barely moves any other object. What the training days do show is which objects move together and
with which activity. For each possible answer u (an object question's yes/no, an activity
question's next activity or none) and each object m', the ratio
    LR(u, m') = p(u | m' moves within the horizon) / p(u | m' stays)
is counted over every reference of the training days (the answers as the oracle would give them),
and the model's own move probability of m' is updated by Bayes' rule on the odds:
odds'(m') = odds(m') · LR(u, m'), destinations keeping their proportions. The asked object itself is
conditioned exactly (Beliefs.answer_object). Smoothing `alpha` counts per cell.

Which objects go together depends on the hour (the bowl with the milk at breakfast, with the pot at
dinner), so by default the ratios are counted on the training references within 30 minutes of the
reference's clock, shrunk towards the all-day ratios. On the hold-out days 054–059 (never scored)
with the context-head checkpoints this lifted the gain from free-choice questions at ≤ 18 % asked
from +0.033 to +0.058 F1 (+0.051 to +0.068 on the less consistent objects); windows of 60, 120 and
180 minutes gave less (docs/results/queries_validation.md).

An object answer is one the model already had a belief about: p(yes) is its own move probability
of the asked object. The counted ratio takes "yes" to be as surprising as it was on the training
days at that hour, so an answer the model expected moved the others as much as one it did not, and
the answers did not average back to the model's belief (the evidence counted twice). By default
(`coherent`) an object answer's ratios are instead those of the 2×2 table (asked object moves ×
other object moves) whose margins are the model's own move probabilities and whose odds ratio is
the counted one (`joint_ratio`). Over the four scored blocks (SLaTe-PRO, free choice, ≤ 18 % asked
on the hold-out days) this raised the gain on the less consistent objects from +0.068 / +0.066 /
+0.060 to +0.072 / +0.068 / +0.068 at 100 / 0 / 50 % labels. Activity answers keep the counted ratios.
"""

from __future__ import annotations

import numpy as np

from hearth.data import Day, Household
from hearth.model.base import WINDOWS

from .questions import HORIZON


class AnswerLikelihood:
    """`window_minutes` > 0: the ratios are counted on the training references within that many
    minutes of the reference's clock (which objects go together depends on the hour: the bowl with
    the milk at breakfast, with the pot at dinner), shrunk towards the all-day ratios with
    `shrink` pseudo-references; 0: all day alike. `coherent`: object answers through the 2×2 table
    with the model's margins (`ratios`, given its move probabilities); False: the counted ratios."""

    def __init__(self, household: Household, days: list[Day], alpha: float = 1.0, max_ratio: float = 20.0,
                 window_minutes: float = 30.0, shrink: float = 20.0, coherent: bool = True):
        A = len(household.activities)
        idle = household.activity_index.get("idle", -1)
        moved_rows, act_rows, minute_rows = [], [], []
        for day in days:
            loc = day.location[:, household.movable]
            T = loc.shape[0]
            refs = np.arange(1, T - WINDOWS)
            fut = loc[refs[:, None] + np.arange(1, HORIZON + 1)[None]]  # (R, H, M)
            moved_rows.append((fut != loc[refs][:, None]).any(1))
            ans = np.full(len(refs), A)  # A: no new activity
            for i, r in enumerate(refs):
                for a in day.activity[r:r + HORIZON]:
                    if a != idle and a != day.activity[r - 1]:
                        ans[i] = a
                        break
            act_rows.append(ans)
            minute_rows.append(np.asarray(day.minutes)[refs])
        self.moved = np.concatenate(moved_rows).astype(np.float64)  # (N, M)
        self.answer = np.eye(A + 1)[np.concatenate(act_rows)]  # (N, A+1)
        self.minutes = np.concatenate(minute_rows).astype(np.float64)
        self.alpha, self.max_ratio, self.no_activity = alpha, max_ratio, A
        self.window, self.shrink, self.coherent = float(window_minutes), float(shrink), coherent
        (self.activity, self.object), self._probs = self._tables(np.ones(len(self.moved), dtype=bool), None)  # all day
        self._at: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for minute in np.unique(self.minutes // 10 * 10) if self.window > 0 else []:
            self._tables_at(minute)  # every 10 minutes of the day now, not while choosing a question

    def _tables(self, rows: np.ndarray, prior):
        """((A+1, M) activity-answer ratios, (2, M, M) [no, yes][m, m'] object-answer ratios) from
        the references `rows`, and the conditional probabilities they come from; `prior` (the
        all-day probabilities) as pseudo-counts."""
        moved, onehot, a = self.moved[rows], self.answer[rows], self.alpha
        n1 = moved.sum(0)  # references where m' moves
        n0 = len(moved) - n1
        U = onehot.shape[1]
        c1, c0 = onehot.T @ moved, onehot.T @ (1 - moved)  # (U, M)
        yes1, yes0 = moved.T @ moved, moved.T @ (1 - moved)  # (M, M)
        if prior is None:  # additive smoothing
            act1, act0 = (c1 + a) / (n1 + a * U), (c0 + a) / (n0 + a * U)
            y1, y0 = (yes1 + a) / (n1 + 2 * a), (yes0 + a) / (n0 + 2 * a)
        else:  # shrunk towards the all-day probabilities
            k = self.shrink
            act1, act0 = (c1 + k * prior[0]) / (n1 + k), (c0 + k * prior[1]) / (n0 + k)
            y1, y0 = (yes1 + k * prior[2]) / (n1 + k), (yes0 + k * prior[3]) / (n0 + k)
        r = self._ratio
        return (r(act1, act0), np.stack([r(1 - y1, 1 - y0), r(y1, y0)])), (act1, act0, y1, y0)

    def _ratio(self, p1, p0):
        return np.clip(p1 / np.maximum(p0, 1e-12), 1.0 / self.max_ratio, self.max_ratio)

    def _tables_at(self, minute: float | None):
        if self.window <= 0 or minute is None:
            return self.activity, self.object
        key = int(minute) // 10
        if key not in self._at:
            near = np.abs(self.minutes - 10 * key) <= self.window
            self._at[key] = self._tables(near, self._probs)[0]
        return self._at[key]

    def ratios(self, kind: str, obj: int = -1, moves: bool = False, activity: int = -1,
               minute: float | None = None, p_move: np.ndarray | None = None) -> np.ndarray:
        """(M,) likelihood ratio of the answer for every object (at the reference's `minute` of day).
        With `coherent` and `p_move` (M,), the model's own move probabilities at the horizon before
        the answer, an object answer's ratios are those of the 2×2 table (asked object moves ×
        other object moves) with the model's margins and the counted odds ratio: the answers then
        average back to the model's belief, and an answer the model expected moves the others less."""
        act, objs = self._tables_at(minute)
        if kind == "object":
            if self.coherent and p_move is not None:
                return joint_ratio(p_move[obj], p_move, objs[1, obj] / objs[0, obj], moves)
            return objs[int(moves), obj]
        return act[self.no_activity if activity < 0 else activity]


def update(dist: np.ndarray, cur: np.ndarray, ratio: np.ndarray) -> np.ndarray:
    """dist (W, M, S) with stay slot cur (M,): each object's move odds multiplied by ratio (M,)."""
    d = dist.astype(np.float64).copy()
    W, M, S = d.shape
    stay = d[:, np.arange(M), cur]  # (W, M)
    move = 1.0 - stay
    new_move = move * ratio[None] / (stay + move * ratio[None])
    scale = np.divide(new_move, move, out=np.ones_like(move), where=move > 1e-12)
    d *= scale[..., None]
    d[:, np.arange(M), cur] = 1.0 - new_move
    return d


def joint_ratio(a: float, b: np.ndarray, theta: np.ndarray, moves: bool) -> np.ndarray:
    """The odds ratio by which an answer about one object moves each other object's move odds, in
    the 2×2 table with margins a (the asked object moves), b (M,) (the other one moves) and odds ratio
    theta (M,) (Plackett's table: p11 the root of θ = p11 p00 / (p10 p01) within the margins)."""
    eps = 1e-6
    a, b = float(np.clip(a, eps, 1 - eps)), np.clip(np.asarray(b, np.float64), eps, 1 - eps)
    t = np.asarray(theta, np.float64)
    near = np.abs(t - 1.0) < 1e-9
    tt = np.where(near, 2.0, t)  # (any value ≠ 1: the independent case is taken from `near` below)
    s = 1.0 + (a + b) * (tt - 1.0)
    p11 = (s - np.sqrt(np.maximum(s * s - 4.0 * tt * (tt - 1.0) * a * b, 0.0))) / (2.0 * (tt - 1.0))
    p11 = np.clip(np.where(near, a * b, p11), 0.0, np.minimum(a, b))
    post = p11 / a if moves else (b - p11) / (1.0 - a)
    post = np.clip(post, eps, 1 - eps)
    return (post / (1.0 - post)) / (b / (1.0 - b))
