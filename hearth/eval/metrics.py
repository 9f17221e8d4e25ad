"""Counting of EVALUATION.md: ground-truth first relocations, TP / FP / FN, F1.

A wrong destination is one FP and one FN; an object that moves twice in a window counts its first
destination; references are 1…102 so that r + 6 <= 108.
"""

from __future__ import annotations

import numpy as np

from hearth.data import Day, Household
from hearth.model.base import WINDOWS

NO_MOVE = -1


def reference_ticks(n_ticks: int = 109, windows: int = WINDOWS) -> np.ndarray:
    """References 1 … T-1-windows (1 … 102 for a 109-tick day)."""
    return np.arange(1, n_ticks - windows)


def ground_truth(household: Household, day: Day, refs: np.ndarray) -> np.ndarray:
    """(R, W, M) int: first new location of movable object m within r+1 … r+w, or NO_MOVE."""
    refs = np.asarray(refs, dtype=np.int64)
    loc = day.location[:, household.movable]  # (T, M)
    future = loc[refs[:, None] + np.arange(1, WINDOWS + 1)[None, :]]  # (R, W, M)
    changed = future != loc[refs][:, None, :]
    first = changed.argmax(axis=1)  # (R, M) offset of the first change (0 if none)
    dest = np.take_along_axis(future, first[:, None, :], axis=1)[:, 0]  # (R, M)
    has = changed.any(axis=1)
    within = has[:, None, :] & (first[:, None, :] < np.arange(1, WINDOWS + 1)[None, :, None])
    return np.where(within, dest[:, None, :], NO_MOVE)


def outcomes(predicted: np.ndarray, dest: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, ...]:
    """(tp, fp, fn) bool arrays of the shape of `truth`, one entry per (reference, window, object)."""
    moved = truth != NO_MOVE
    tp = predicted & moved & (dest == truth)
    return tp, predicted & ~tp, moved & ~tp


def count(predicted: np.ndarray, dest: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """(W, 3) counts [TP, FP, FN] summed over references and objects.

    predicted (R, W, M) bool: in the predicted set; dest (R, W, M) its destination;
    truth (R, W, M) ground truth from `ground_truth`.
    """
    tp, fp, fn = outcomes(predicted, dest, truth)
    return np.stack([tp.sum(axis=(0, 2)), fp.sum(axis=(0, 2)), fn.sum(axis=(0, 2))], axis=1)


def f1(counts: np.ndarray) -> np.ndarray:
    """F1 from [..., 3] counts [TP, FP, FN]; 0 where nothing was predicted nor true."""
    counts = np.asarray(counts, dtype=np.float64)
    tp, fp, fn = counts[..., 0], counts[..., 1], counts[..., 2]
    denom = 2 * tp + fp + fn
    return np.divide(2 * tp, denom, out=np.zeros_like(tp), where=denom > 0)


def precision_recall(counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    counts = np.asarray(counts, dtype=np.float64)
    tp, fp, fn = counts[..., 0], counts[..., 1], counts[..., 2]
    p = np.divide(tp, tp + fp, out=np.zeros_like(tp), where=(tp + fp) > 0)
    r = np.divide(tp, tp + fn, out=np.zeros_like(tp), where=(tp + fn) > 0)
    return p, r
