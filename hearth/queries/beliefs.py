"""What a model believes at one reference, in the form questions are asked and answered about.

`Beliefs.dist[w, m]` is object m's categorical over slots for window w+1 (the slot `cur[m]` meaning
"stays"; `slot_node[w, m, s]` names the place, -1 for a slot that names none): for SLaTe-PRO the
first-move head, for least-stay models the location marginal at the step where staying is least
likely, for count baselines {stay, predicted destination}. `relocations()` turns it back into the
model's own Relocations (the same decision rule as hearth.model.inference), and `answer_object`
applies what an object answer says about that object itself, exactly under these beliefs:
"yes, within 30 minutes" removes the stay mass at the horizon; "no" removes every move up to it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from hearth.model.base import WINDOWS, Relocations

from .questions import HORIZON

NO_MOVE = -1


@dataclass
class Beliefs:
    ref: int
    dist: np.ndarray  # (W, M, S) float
    cur: np.ndarray  # (M,) slot index of "stays"
    slot_node: np.ndarray  # (W, M, S) node index of each slot, -1: no place
    next_activity: np.ndarray | None = None  # (A,) next new activity, given that one comes
    p_new_activity: float = 0.0  # probability that some new activity starts within the horizon
    activity_step: np.ndarray | None = None  # (A,) rollout step (1..HORIZON) where each is most likely
    marg: np.ndarray | None = None  # (W, M, S) location marginals, where the model has them

    @property
    def p_move(self) -> np.ndarray:
        """(W, M) probability of leaving the current slot within each window."""
        stay = np.take_along_axis(self.dist, self.cur[None, :, None].repeat(WINDOWS, 0), 2)[..., 0]
        return 1.0 - stay

    def at_horizon(self) -> np.ndarray:
        return self.dist[HORIZON - 1]

    def relocations(self) -> tuple[np.ndarray, np.ndarray]:
        """(dest (W, M), prob (W, M)) as the model's Relocations would have them."""
        away = self.dist.astype(np.float64).copy()
        W, M, S = away.shape
        np.put_along_axis(away, self.cur[None, :, None].repeat(W, 0), -1.0, 2)
        away[..., S - 1] = np.where(self.slot_node[..., S - 1] < 0, -1.0, away[..., S - 1])  # "elsewhere"
        slot = away.argmax(-1)
        best = np.take_along_axis(away, slot[..., None], 2)[..., 0]
        dest = np.take_along_axis(self.slot_node, slot[..., None], 2)[..., 0]
        dest = np.where(best < 0, -1, dest)  # no other place at all
        prob = np.where(dest < 0, 0.0, best.clip(min=0.0))
        return np.where(dest < 0, NO_MOVE, dest), prob

    def answer_object(self, m: int, moves: bool) -> "Beliefs":
        """Beliefs once the resident said object m will (not) be used within the horizon."""
        d = self.dist.astype(np.float64).copy()
        c, H = self.cur[m], HORIZON - 1
        pm = 1.0 - d[H, m, c]
        other = np.ones(d.shape[-1], dtype=bool)
        other[c] = False
        if moves:
            at_h = d[H, m] * other
            at_h = at_h / at_h.sum() if at_h.sum() > 0 else np.where(other, 1.0 / other.sum(), 0.0)
            for w in range(WINDOWS):
                if w >= H:
                    d[w, m] = at_h
                else:  # within a shorter window: scaled up by 1 / p(move within the horizon)
                    part = d[w, m] * other / max(pm, 1e-6)
                    part *= min(1.0, 1.0 / max(part.sum(), 1e-12))
                    d[w, m] = part
                    d[w, m, c] = 1.0 - part.sum()
        else:
            for w in range(WINDOWS):
                if w <= H:
                    d[w, m] = 0.0
                else:  # a later first move is still possible
                    part = np.clip(d[w, m] - d[H, m], 0.0, None) * other / max(1.0 - pm, 1e-6)
                    part *= min(1.0, 1.0 / max(part.sum(), 1e-12))
                    d[w, m] = part
                d[w, m, c] = 1.0 - d[w, m].sum() + d[w, m, c]
        return replace(self, dist=d)


def to_relocations(beliefs: list[Beliefs]) -> Relocations:
    """Relocations over several references (one Beliefs each)."""
    parts = [b.relocations() for b in beliefs]
    dest = np.stack([p[0] for p in parts])
    prob = np.stack([p[1] for p in parts]).astype(np.float32)
    nxt = None
    if beliefs and beliefs[0].next_activity is not None:
        nxt = np.stack([b.next_activity for b in beliefs])
    return Relocations(np.array([b.ref for b in beliefs]), dest, prob, nxt)


def from_relocations(rel: Relocations, i: int, current: np.ndarray) -> Beliefs:
    """Beliefs of a model that gives only Relocations (count baselines): per object and window,
    {stay: 1 - prob, predicted destination: prob}. `current` (M,) node of each object at the
    reference. Slot 0 is "stays", slot 1 the destination."""
    prob = np.clip(rel.prob[i].astype(np.float64), 0.0, 1.0)  # (W, M)
    dest = rel.dest[i]
    dist = np.stack([1.0 - prob, prob], -1)
    slot_node = np.stack([np.broadcast_to(current, dest.shape), np.where(dest < 0, -1, dest)], -1)
    return Beliefs(int(rel.refs[i]), dist, np.zeros(dist.shape[1], dtype=np.int64), slot_node.astype(np.int64))
