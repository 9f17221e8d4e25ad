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
"""

from __future__ import annotations

import numpy as np

from hearth.data import Day, Household
from hearth.model.base import WINDOWS

from .questions import HORIZON


class AnswerLikelihood:
    def __init__(self, household: Household, days: list[Day], alpha: float = 1.0, max_ratio: float = 20.0):
        mv, A = household.movable, len(household.activities)
        idle = household.activity_index.get("idle", -1)
        moved_rows, act_rows = [], []
        for day in days:
            loc = day.location[:, mv]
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
        moved = np.concatenate(moved_rows).astype(np.float64)  # (N, M)
        act = np.concatenate(act_rows)
        n1 = moved.sum(0)  # references where m' moves
        n0 = len(moved) - n1
        onehot = np.eye(A + 1)[act]  # (N, A+1)
        # activity answers: p(u | m' moves) / p(u | m' stays), (A+1, M)
        c1 = onehot.T @ moved
        c0 = onehot.T @ (1 - moved)
        U = A + 1
        self.activity = self._ratio((c1 + alpha) / (n1 + alpha * U), (c0 + alpha) / (n0 + alpha * U), max_ratio)
        # object answers: yes/no about m given m' moves or stays, (2, M, M) [no, yes][m, m']
        yes1, yes0 = moved.T @ moved, moved.T @ (1 - moved)
        no1, no0 = n1[None, :] - yes1, n0[None, :] - yes0
        self.object = np.stack([
            self._ratio((no1 + alpha) / (n1 + 2 * alpha), (no0 + alpha) / (n0 + 2 * alpha), max_ratio),
            self._ratio((yes1 + alpha) / (n1 + 2 * alpha), (yes0 + alpha) / (n0 + 2 * alpha), max_ratio)])
        self.no_activity = A

    @staticmethod
    def _ratio(p1, p0, max_ratio):
        return np.clip(p1 / p0, 1.0 / max_ratio, max_ratio)

    def ratios(self, kind: str, obj: int = -1, moves: bool = False, activity: int = -1) -> np.ndarray:
        """(M,) likelihood ratio of the answer for every object."""
        if kind == "object":
            return self.object[int(moves), obj]
        return self.activity[self.no_activity if activity < 0 else activity]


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
