"""`lookup`: a table per object of (current parent × time of day ± k ticks [× last label]) →
first destination within the window.

For object m at parent l at reference r with last observed label a = activity[r-1] (or, with
label="last_active", the latest label that is neither idle nor unknown, which survives masking
better), the training
samples with the same (m, l), reference within r ± k and (optionally) the same label are counted
by their first destination within w ticks (or "stays"). The predicted destination is the most
frequent one; its probability is its share, with the label-specific counts backed off towards the
label-free ones with weight `backoff` (a label seen rarely in this state borrows from all labels)
and `prior` pseudo-samples of "stays" in the denominator. Masked labels are just the label
`unknown`, learned from training days masked the same way.
"""

from __future__ import annotations

import numpy as np

from hearth.data import Day, Household
from hearth.model.base import WINDOWS, Predictor, Relocations, register

from .common import NO_MOVE, States, context_label, current, no_moves, training_samples, window_sum


@register
class Lookup(Predictor):
    name = "lookup"
    search_space = {"k": [1, 2, 3], "backoff": [0.5, 2.0], "prior": [0.0, 1.0], "label": ["last", "last_active"]}

    def __init__(self, k: int = 1, use_activity: bool = True, backoff: float = 2.0, prior: float = 0.0,
                 label: str = "last"):
        super().__init__()
        self.label = label
        self.k, self.use_activity, self.backoff, self.prior = int(k), bool(use_activity), float(backoff), float(prior)
        self.states: States | None = None

    def fit(self, household: Household, train_days: list[Day], val_days: list[Day]) -> None:
        key = (household, self.label, self.use_activity, self.k)
        cached = _CACHE.get(key, train_days)
        if cached is None:
            cached = _CACHE.put(key, train_days, self._tables(household, train_days))
        self.states, self.total, self.moves, self.total_all, self.moves_all = cached

    def _tables(self, household: Household, train_days: list[Day]):
        s = training_samples(household, train_days, self.label)
        N, T, A = household.n_nodes, household.n_ticks, len(household.activities)
        st = States(N, s["m"] * N + s["l"],
                    ((s["m"] * N + s["l"])[:, None] * N + s["dest"])[s["dest"] != NO_MOVE])
        K, J = len(st.states), len(st.moves)
        k_idx, _ = st.state_of(s["m"] * N + s["l"])
        a = s["a"] if self.use_activity else np.zeros_like(s["a"])
        A = A if self.use_activity else 1
        total = np.bincount((k_idx * T + s["t"]) * A + a, minlength=K * T * A).reshape(K, T, A)
        n_idx, w_idx = np.nonzero(s["dest"] != NO_MOVE)  # (sample, window) pairs with a move
        j_idx = np.searchsorted(st.moves, st.states[k_idx[n_idx]] * N + s["dest"][n_idx, w_idx])
        flat = ((j_idx * WINDOWS + w_idx) * T + s["t"][n_idx]) * A + a[n_idx]
        moves = np.bincount(flat, minlength=J * WINDOWS * T * A).reshape(J, WINDOWS, T, A)
        total = window_sum(total.astype(np.float32), self.k, axis=1)  # (K, T, A)
        moves = window_sum(moves.astype(np.float32), self.k, axis=2)  # (J, W, T, A)
        return st, total, moves, total.sum(axis=2), moves.sum(axis=3)

    def predict_day(self, household: Household, day: Day, refs: np.ndarray) -> Relocations:
        refs = np.asarray(refs)
        out = no_moves(household, day, refs)
        st = self.states
        if st is None or st.max_moves == 0:
            return out
        cur = current(household, day, refs)  # (R, M)
        R, M = cur.shape
        m = np.broadcast_to(np.arange(M), (R, M))
        k_idx, found = st.state_of(m * st.N + cur)
        t = np.broadcast_to(refs[:, None], (R, M))
        a = np.broadcast_to(context_label(household, day, refs, self.label)[:, None], (R, M)) if self.use_activity else np.zeros((R, M), int)
        q = np.flatnonzero((found & (st.n_moves[k_idx] > 0)).ravel())  # queries with any known move
        kq, tq, aq = k_idx.ravel()[q], t.ravel()[q], a.ravel()[q]
        n_all = self.total_all[kq, tq][:, None] + self.prior  # (Q, 1)
        n_a = self.total[kq, tq, aq][:, None] + self.backoff + self.prior
        best_p, best_d = np.zeros((len(q), WINDOWS)), np.zeros((len(q), WINDOWS), np.int64)
        for j in range(st.max_moves):
            ok = j < st.n_moves[kq]
            jj = np.where(ok, st.first_move[kq] + j, 0)
            c_all = self.moves_all[jj, :, tq]  # (Q, W)
            p = np.divide(c_all, n_all, out=np.zeros_like(c_all), where=n_all > 0)
            if self.use_activity:
                p = (self.moves[jj, :, tq, aq] + self.backoff * p) / n_a
            p = np.where(ok[:, None], p, 0.0)
            better = p > best_p
            best_p = np.where(better, p, best_p)
            best_d = np.where(better, st.move_dest[jj][:, None], best_d)
        prob = np.zeros((R * M, WINDOWS))
        dest = out.dest.transpose(0, 2, 1).reshape(R * M, WINDOWS).copy()
        prob[q] = best_p
        dest[q] = np.where(best_p > 0, best_d, dest[q])
        best_p = prob.reshape(R, M, WINDOWS).transpose(0, 2, 1)
        best_d = dest.reshape(R, M, WINDOWS).transpose(0, 2, 1)
        return Relocations(refs, best_d, best_p)


class _TableCache:
    """The last few count tables, so that cross-validation over backoff / prior (which only act at
    prediction time) does not recount the same fold. A hit needs the very same day objects."""

    def __init__(self, size: int = 10):
        self.size, self.entries = size, []

    def get(self, key, days):
        for k, d, value in self.entries:
            if k == key and len(d) == len(days) and all(a is b for a, b in zip(d, days)):
                return value
        return None

    def put(self, key, days, value):
        self.entries = [(key, list(days), value)] + self.entries[: self.size - 1]
        return value


_CACHE = _TableCache()
