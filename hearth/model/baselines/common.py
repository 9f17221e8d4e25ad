"""Shared pieces of the count-based baselines: object-state codes and tick smoothing.

A state is (movable object m, its current parent l), coded m*N + l; a move is (m, l, d), coded
(m*N + l)*N + d. Codes are kept sorted, so all moves out of one state are a contiguous range.
"""

from __future__ import annotations

import numpy as np

from hearth.data import Day, Household
from hearth.model.base import WINDOWS, Relocations

NO_MOVE = -1  # hearth.eval.metrics.NO_MOVE (imported lazily: hearth.eval imports hearth.model)


class States:
    """Sorted state codes (m, l) and move codes (m, l, d) seen in training."""

    def __init__(self, n_nodes: int, state_codes: np.ndarray, move_codes: np.ndarray):
        self.N = n_nodes
        self.states = np.unique(state_codes)
        self.moves = np.unique(move_codes)
        self.move_state = np.searchsorted(self.states, self.moves // n_nodes)
        self.move_dest = self.moves % n_nodes
        lo = np.searchsorted(self.moves, self.states * n_nodes)
        hi = np.searchsorted(self.moves, self.states * n_nodes + n_nodes)
        self.first_move, self.n_moves = lo, hi - lo
        self.max_moves = int(self.n_moves.max(initial=0))

    def state_of(self, codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(index into states, found) for state codes."""
        i = np.searchsorted(self.states, codes).clip(0, max(len(self.states) - 1, 0))
        found = (self.states[i] == codes) if len(self.states) else np.zeros(codes.shape, bool)
        return i, found

    def state_code(self, m: np.ndarray, l: np.ndarray) -> np.ndarray:
        return m * self.N + l

    def move_code(self, m, l, d) -> np.ndarray:
        return (m * self.N + l) * self.N + d


def window_sum(x: np.ndarray, k: int, axis: int) -> np.ndarray:
    """Sum of x over ticks t-k … t+k along `axis` (clipped at the day's ends)."""
    if k == 0:
        return x
    x = np.moveaxis(x, axis, 0)
    T = x.shape[0]
    c = np.concatenate([np.zeros((1,) + x.shape[1:], x.dtype), np.cumsum(x, axis=0)])
    hi = np.minimum(np.arange(T) + k + 1, T)
    lo = np.maximum(np.arange(T) - k, 0)
    return np.moveaxis(c[hi] - c[lo], 0, axis)


def context_label(household: Household, day: Day, refs: np.ndarray, mode: str = "last") -> np.ndarray:
    """(R,) label a predictor may key on at each reference: activity[r-1] ("last"), or the most recent
    observed label that is neither idle nor unknown ("last_active"; unknown if there is none)."""
    if mode == "last":
        return day.activity[refs - 1]
    if mode != "last_active":
        raise ValueError(f"unknown label mode {mode!r}")
    act = day.activity
    seen = (act != household.unknown_id) & (act != household.activity_index.get("idle", -1))
    latest = np.maximum.accumulate(np.where(seen, np.arange(len(act)), -1))[refs - 1]
    return np.where(latest >= 0, act[latest.clip(0)], household.unknown_id)


def training_samples(household: Household, days: list[Day], label: str = "last") -> dict[str, np.ndarray]:
    """Flattened (reference, object) samples of training days: m, l, tick, last label, first dest per window."""
    from hearth.eval.metrics import ground_truth, reference_ticks

    movable = household.movable
    M = len(movable)
    parts = {"m": [], "l": [], "t": [], "a": [], "dest": []}
    for day in days:
        refs = reference_ticks(day.n_ticks)
        truth = ground_truth(household, day, refs)  # (R, W, M)
        parts["m"].append(np.tile(np.arange(M), len(refs)))
        parts["l"].append(day.location[refs][:, movable].ravel())
        parts["t"].append(np.repeat(refs, M))
        parts["a"].append(np.repeat(context_label(household, day, refs, label), M))
        parts["dest"].append(truth.transpose(0, 2, 1).reshape(-1, WINDOWS))
    return {k: np.concatenate(v) for k, v in parts.items()}


def current(household: Household, day: Day, refs: np.ndarray) -> np.ndarray:
    """(R, M) current parent of every movable object at every reference."""
    return day.location[refs][:, household.movable]


def no_moves(household: Household, day: Day, refs: np.ndarray) -> Relocations:
    cur = current(household, day, refs)
    dest = np.repeat(cur[:, None, :], WINDOWS, axis=1)
    return Relocations(np.asarray(refs), dest, np.zeros(dest.shape))


__all__ = ["NO_MOVE", "States", "current", "no_moves", "training_samples", "window_sum"]
