"""`markov`: a time-inhomogeneous Markov chain over each object's parent, rolled out over the window.

P(m goes l → d between ticks t and t+1) is the training frequency of that step at ticks t ± k,
with `prior` pseudo-counts of staying. Rolled out from the current parent l0 at reference r, the
first move within w ticks goes to d with probability Σ_{s≤w} S(s-1) · P(l0 → d at r+s-1), where
S is the probability of still being at l0: exactly the first-destination event that is scored.
"""

from __future__ import annotations

import numpy as np

from hearth.data import Day, Household
from hearth.model.base import WINDOWS, Predictor, Relocations, register

from .common import States, current, no_moves, window_sum


@register
class Markov(Predictor):
    name = "markov"
    search_space = {"k": [0, 1, 2, 3], "prior": [0.0, 1.0, 4.0]}

    def __init__(self, k: int = 1, prior: float = 1.0):
        super().__init__()
        self.k, self.prior = int(k), float(prior)
        self.states: States | None = None

    def fit(self, household: Household, train_days: list[Day], val_days: list[Day]) -> None:
        N, T, M = household.n_nodes, household.n_ticks, len(household.movable)
        m_all, l_all, d_all, t_all = [], [], [], []
        for day in train_days:
            loc = day.location[:, household.movable]  # (T, M)
            t, m = np.meshgrid(np.arange(T - 1), np.arange(M), indexing="ij")
            m_all.append(m.ravel()), t_all.append(t.ravel())
            l_all.append(loc[:-1].ravel()), d_all.append(loc[1:].ravel())
        m, l, d, t = (np.concatenate(x) for x in (m_all, l_all, d_all, t_all))
        moved = d != l
        st = States(N, m * N + l, ((m * N + l) * N + d)[moved])
        self.states = st
        k_idx, _ = st.state_of(m * N + l)
        total = np.bincount(k_idx * T + t, minlength=len(st.states) * T).reshape(-1, T)
        j_idx = np.searchsorted(st.moves, ((m * N + l) * N + d)[moved])
        moves = np.bincount(j_idx * T + t[moved], minlength=len(st.moves) * T).reshape(-1, T)
        total = window_sum(total.astype(np.float64), self.k, axis=1)
        moves = window_sum(moves.astype(np.float64), self.k, axis=1)
        denom = total[st.move_state] + self.prior
        self.step = np.divide(moves, denom, out=np.zeros_like(moves), where=denom > 0)  # (J, T)
        self.leave = np.zeros((len(st.states), T))
        np.add.at(self.leave, st.move_state, self.step)  # (K, T) P(leaving the state at t → t+1)

    def predict_day(self, household: Household, day: Day, refs: np.ndarray) -> Relocations:
        refs = np.asarray(refs)
        out = no_moves(household, day, refs)
        st = self.states
        if st is None or st.max_moves == 0:
            return out
        cur = current(household, day, refs)
        R, M = cur.shape
        k_idx, found = st.state_of(np.arange(M)[None, :] * st.N + cur)
        T = self.step.shape[1]
        ticks = np.minimum(refs[:, None] + np.arange(WINDOWS)[None, :], T - 1)  # step s+1 leaves at r+s
        stay = 1 - self.leave[k_idx[:, None, :], ticks[:, :, None]]  # (R, W, M)
        survive = np.concatenate([np.ones((R, 1, M)), np.cumprod(stay, axis=1)[:, :-1]], axis=1)
        best_p = np.zeros((R, WINDOWS, M))
        best_d = out.dest.copy()
        for j in range(st.max_moves):
            ok = found & (j < st.n_moves[k_idx])
            jj = np.where(ok, st.first_move[k_idx] + j, 0)
            p = np.cumsum(survive * self.step[jj[:, None, :], ticks[:, :, None]], axis=1)
            p = np.where(ok[:, None, :], p, 0.0)
            better = p > best_p
            best_p = np.where(better, p, best_p)
            best_d = np.where(better, st.move_dest[jj][:, None, :], best_d)
        return Relocations(refs, best_d, best_p)
