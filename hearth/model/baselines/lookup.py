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
        s = training_samples(household, train_days, self.label)
        N, T, A = household.n_nodes, household.n_ticks, len(household.activities)
        st = States(N, s["m"] * N + s["l"],
                    ((s["m"] * N + s["l"])[:, None] * N + s["dest"])[s["dest"] != NO_MOVE])
        self.states = st
        K, J = len(st.states), len(st.moves)
        k_idx, _ = st.state_of(s["m"] * N + s["l"])
        a = s["a"] if self.use_activity else np.zeros_like(s["a"])
        A = A if self.use_activity else 1
        total = np.bincount((k_idx * T + s["t"]) * A + a, minlength=K * T * A).reshape(K, T, A)
        moved = s["dest"] != NO_MOVE  # (n, W)
        n_idx, w_idx = np.nonzero(moved)
        j_idx = np.searchsorted(st.moves, (k_idx[n_idx] * 0 + st.states[k_idx[n_idx]]) * N + s["dest"][n_idx, w_idx])
        flat = ((j_idx * WINDOWS + w_idx) * T + s["t"][n_idx]) * A + a[n_idx]
        moves = np.bincount(flat, minlength=J * WINDOWS * T * A).reshape(J, WINDOWS, T, A)
        self.total = window_sum(total.astype(np.float32), self.k, axis=1)  # (K, T, A)
        self.moves = window_sum(moves.astype(np.float32), self.k, axis=2)  # (J, W, T, A)
        self.total_all = self.total.sum(axis=2)  # (K, T)
        self.moves_all = self.moves.sum(axis=3)  # (J, W, T)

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
        n_all = self.total_all[k_idx, t]  # (R, M)
        n_a = self.total[k_idx, t, a]
        best_p = np.zeros((R, WINDOWS, M))
        best_d = out.dest.copy()
        for j in range(st.max_moves):
            ok = found & (j < st.n_moves[k_idx])
            jj = np.where(ok, st.first_move[k_idx] + j, 0)
            for w in range(WINDOWS):
                c_all = self.moves_all[jj, w, t]
                p_all = np.divide(c_all, n_all + self.prior, out=np.zeros_like(c_all), where=n_all + self.prior > 0)
                if self.use_activity:
                    c_a = self.moves[jj, w, t, a]
                    p = (c_a + self.backoff * p_all) / (n_a + self.backoff + self.prior)
                else:
                    p = p_all
                p = np.where(ok, p, 0.0)
                better = p > best_p[:, w]
                best_p[:, w] = np.where(better, p, best_p[:, w])
                best_d[:, w] = np.where(better, st.move_dest[jj], best_d[:, w])
        return Relocations(refs, best_d, best_p)
