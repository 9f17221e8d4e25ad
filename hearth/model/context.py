"""The day so far at each tick, as features (beyond the paper).

A count table sees one object's place and the clock; the routine also shows in the rest of the day:
which objects have already been moved and are still away, what moved in the last half hour, which
activities have happened and in what order, how long the current one has lasted. SLaTe-PRO's
latent history could in principle carry this; learned from ~50 days it does not, and given as
inputs these features are what lifts the model above the lookup table (docs/results/models_validation.md).

Everything at tick t reads only location[0 … t] and the observed labels activity[0 … t-1], as
EVALUATION.md allows at a reference t. Two parts, so that re-masking the labels (every training
epoch) only recomputes the label part:
- `place_features` (T, M·3) global and (T, M, 2 + S) per object, from the locations;
- `label_features` (T, 5A + 2) global, from the observed labels (0 = unknown).
"""

from __future__ import annotations

import numpy as np

RECENT_TICKS = 3  # "moved in the last half hour"
CAP_TICKS = 12  # ages and durations saturate at 2 hours
MAX_MOVES = 5


def place_features(slot: np.ndarray, n_slots: int) -> tuple[np.ndarray, np.ndarray]:
    """slot (T, M) candidate slot of every movable object -> global (T, 3M) [away from its slot at
    the day's start, moved in the last RECENT_TICKS ticks, moved at the last tick] and per object
    (T, M, 2 + S) [moves so far today / MAX_MOVES, moved recently, slots visited today]."""
    T, M = slot.shape
    moved = np.zeros((T, M), np.float32)
    moved[1:] = slot[1:] != slot[:-1]
    cum = np.cumsum(moved, 0)
    recent = cum - np.concatenate([np.zeros((RECENT_TICKS, M), np.float32), cum[:-RECENT_TICKS]])[:T]
    away = (slot != slot[:1]).astype(np.float32)
    visited = np.maximum.accumulate(np.eye(n_slots, dtype=np.float32)[slot], axis=0)  # (T, M, S)
    glob = np.concatenate([away, np.minimum(recent, 1.0), moved], 1)
    per = np.concatenate([np.minimum(cum, MAX_MOVES)[..., None] / MAX_MOVES, np.minimum(recent, 1.0)[..., None],
                          visited], -1)
    return glob, per


def label_features(observed: np.ndarray, n_activities: int) -> np.ndarray:
    """observed (T,) labels, 0 where unknown -> (T, 5A + 2) at each tick t, from labels 0 … t-1:
    the last label, the last known one, the two known before it (distinct), every label seen today,
    ticks since a label was last seen and since the current one began (both / CAP_TICKS)."""
    T, A = len(observed), n_activities
    last = np.concatenate([[0], np.asarray(observed)[:-1]])
    onehot = np.eye(A, dtype=np.float32)
    seen = np.maximum.accumulate(onehot[last] * (last != 0)[:, None], axis=0)
    known = np.zeros((T, 3), np.int64)  # last three distinct known labels, newest first
    age, dur = np.zeros(T, np.float32), np.zeros(T, np.float32)
    history: list[int] = []
    seen_at = began = 0
    for t in range(T):
        a = int(last[t])
        if a:
            seen_at = t
            if not history or history[-1] != a:
                history.append(a)
                began = t
        recent = history[-3:][::-1]
        known[t, :len(recent)] = recent
        age[t], dur[t] = t - seen_at, t - began
    scalars = np.minimum(np.stack([age, dur], 1), CAP_TICKS) / CAP_TICKS
    return np.concatenate([onehot[last], onehot[known[:, 0]], onehot[known[:, 1]], onehot[known[:, 2]], seen,
                           scalars], 1)


def sizes(n_movable: int, n_slots: int, n_activities: int) -> tuple[int, int]:
    """(global width, per-object width) of the features above."""
    return 3 * n_movable + 5 * n_activities + 2, 2 + n_slots
