"""`fremen`: a FreMEn-style periodic model (Krajník et al.) of each object-at-parent signal.

For every (object m, parent l) seen in training, the binary signal "m is at l" over the training
days' ticks is modelled as its mean plus its `order` strongest daily harmonics (periods 1440/j
minutes, j = 1 … 72, i.e. down to 20 minutes; amplitude and phase from the signal's Fourier
coefficients). The model does not know where an object is beyond its current parent l0: at each
step s of the window the presences are clipped to [0, 1] and normalised over the object's parents;
within w ticks the predicted move is taken at the step where m is least likely still at l0, to
the most likely other parent there, with probability 1 - p(l0).
"""

from __future__ import annotations

import numpy as np

from hearth.data import Day, Household
from hearth.model.base import WINDOWS, Predictor, Relocations, register

from .common import States, current, no_moves

HARMONICS = 72


@register
class FreMEn(Predictor):
    name = "fremen"
    search_space = {"order": [1, 2, 4, 8, 16, 32]}

    def __init__(self, order: int = 4):
        super().__init__()
        self.order = int(order)
        self.states: States | None = None

    def fit(self, household: Household, train_days: list[Day], val_days: list[Day]) -> None:
        N, M = household.n_nodes, len(household.movable)
        loc = np.stack([d.location[:, household.movable] for d in train_days])  # (D, T, M)
        minutes = train_days[0].minutes.astype(np.float64)
        codes = np.arange(M)[None, None, :] * N + loc
        st = States(N, codes.ravel(), np.zeros(0, np.int64))
        self.states = st
        K, T = len(st.states), loc.shape[1]
        k_idx, _ = st.state_of(codes)
        presence = np.zeros((K, T))  # mean over days of "m at l" at every tick
        np.add.at(presence, (k_idx.transpose(1, 0, 2).reshape(T, -1).T, np.arange(T)[None, :]), 1.0)
        presence /= len(train_days)
        omega = 2 * np.pi * np.arange(1, HARMONICS + 1) / 1440.0  # (J,)
        mean = presence.mean(axis=1, keepdims=True)
        basis = np.exp(-1j * omega[:, None] * minutes[None, :])  # (J, T)
        coef = (presence - mean) @ basis.T / T  # (K, J)
        strongest = np.argsort(-np.abs(coef), axis=1)[:, : self.order]
        keep = np.zeros(coef.shape, bool)
        np.put_along_axis(keep, strongest, True, axis=1)
        coef = np.where(keep, coef, 0)
        model = mean + 2 * np.real(coef @ np.conj(basis))  # (K, T) reconstruction at each tick
        self.profile = model.clip(0, 1)
        self.object_of = st.states // N  # (K,)
        self.parent_of = st.states % N

    def predict_day(self, household: Household, day: Day, refs: np.ndarray) -> Relocations:
        refs = np.asarray(refs)
        out = no_moves(household, day, refs)
        if self.states is None:
            return out
        cur = current(household, day, refs)
        R, M = cur.shape
        T = self.profile.shape[1]
        ticks = np.minimum(refs[:, None] + np.arange(1, WINDOWS + 1)[None, :], T - 1)  # (R, W)
        prob, dest = np.zeros((R, WINDOWS, M)), out.dest.copy()
        for m in range(M):
            ks = np.flatnonzero(self.object_of == m)
            if len(ks) < 2:
                continue
            q = self.profile[ks][:, ticks]  # (L, R, W)
            q = q / np.maximum(q.sum(axis=0, keepdims=True), 1e-9)
            here = self.parent_of[ks][:, None] == cur[None, :, m]  # (L, R)
            if not here.any():
                continue
            known = here.any(axis=0)  # (R,)
            stay = np.where(here[:, :, None], q, 0).sum(axis=0)  # (R, W)
            s_star = np.minimum.accumulate(stay, axis=1)
            at = np.array([np.argmin(stay[:, : w + 1], axis=1) for w in range(WINDOWS)]).T  # (R, W)
            q_at = np.take_along_axis(q, np.broadcast_to(at[None], q.shape[:1] + at.shape), axis=2)
            q_at = np.where(here[:, :, None], -1, q_at)
            best = q_at.argmax(axis=0)  # (R, W)
            prob[:, :, m] = np.where(known[:, None], 1 - s_star, 0)
            dest[:, :, m] = np.where(known[:, None], self.parent_of[ks][best], dest[:, :, m])
        return Relocations(refs, dest, prob)
