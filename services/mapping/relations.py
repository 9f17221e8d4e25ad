"""Object–place relations: what each detection rests on, and the object memory over time.

Support: a detection's bottom (its top minus its known height) is compared with the support
surfaces of the map (shelf boards, table tops, room floors) whose rectangle holds its centre, and
with the tops of other objects (stacking: the spoon on the bowl). An exact match (within
`support_tol`) wins, the highest first; with none (the top edge hidden, so the bottom estimate is
too low), the highest surface below the lowest visible point is taken, flagged inexact.

Memory: one belief per object, so an object is never in two places. A new parent replaces the old
one after `switch_votes` agreeing observations (one for an exact match from a trusted camera). An object that a camera
should have seen but did not ("missed") keeps its last place, with lower confidence; so does one
not seen for long (confidence halves every `half_life_s`), or one in the robot's gripper.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .detection import Detection
from .homemap import HomeMap


@dataclass
class RelationsConfig:
    support_tol: float = 0.04  # |bottom - surface| for an exact support (the simulator's own tolerance)
    place_margin: float = 0.06  # a detection's centre may lie this far outside a surface's rectangle
    stack_margin: float = 0.0  # ... and this far outside the footprint of an object it rests on
    fuse_window_s: float = 30.0  # sightings this close in time are one look: the one with most pixels wins
    switch_votes: int = 2  # inexact observations of a new parent needed before the memory moves
    half_life_s: float = 3600.0  # confidence halves every this long without a sighting
    miss_factor: float = 0.6  # confidence factor per sighting that should have happened and did not
    exact_confidence: float = 0.95
    inexact_confidence: float = 0.7
    held_confidence: float = 0.5


@dataclass
class Belief:
    parent: str
    x: float
    y: float
    top: float
    hx: float
    hy: float
    last_seen_s: float
    confidence: float  # at the last sighting
    pixels: int = 0  # size of the sighting the place and geometry come from
    misses: int = 0
    candidate: str = ""  # a different parent seen recently, and how often in a row
    votes: int = 0
    held: bool = False


@dataclass(frozen=True)
class Support:
    parent: str
    exact: bool


class Surfaces:
    """The map's support surfaces as arrays (x0, y0, x1, y1, z) with their node names."""

    def __init__(self, home: HomeMap):
        self.table = np.asarray([(p.x0, p.y0, p.x1, p.y1, p.z) for p in home.places], dtype=np.float64).reshape(-1, 5)
        self.nodes = [p.node for p in home.places]

    def under(self, x: float, y: float, margin: float) -> tuple[np.ndarray, np.ndarray]:
        """Indices and heights of the surfaces whose rectangle (grown by margin) holds (x, y)."""
        S = self.table
        k = np.flatnonzero((S[:, 0] - margin <= x) & (x <= S[:, 2] + margin) & (S[:, 1] - margin <= y) & (y <= S[:, 3] + margin))
        return k, S[k, 4]


@dataclass
class ObjectMemory:
    home: HomeMap
    config: RelationsConfig = field(default_factory=RelationsConfig)

    def __post_init__(self):
        self.surfaces = Surfaces(self.home)
        self.beliefs: dict[str, Belief] = {}
        self.counts: dict[str, int] = {}

    def _count(self, what: str, n: int = 1) -> None:
        self.counts[what] = self.counts.get(what, 0) + n

    # ------------------------------------------------------------------ support
    def _rests_on(self, obj: str, other: str) -> bool:
        """Whether `other` is (transitively) on `obj` in memory (stacking it under would be a cycle)."""
        node, n = other, 0
        while node in self.beliefs and n < 10:
            node, n = self.beliefs[node].parent, n + 1
            if node == obj:
                return True
        return False

    def support(self, d: Detection) -> Support | None:
        c = self.config
        best: tuple[float, str] | None = None
        for name, b in self.beliefs.items():  # stacking: the top of another object
            if name == d.name or b.held or abs(d.bottom - b.top) > c.support_tol:
                continue
            if abs(d.x - b.x) <= b.hx + c.stack_margin and abs(d.y - b.y) <= b.hy + c.stack_margin \
                    and not self._rests_on(d.name, name) and (best is None or b.top > best[0]):
                best = (b.top, name)
        k, z = self.surfaces.under(d.x, d.y, c.place_margin)
        exact = np.abs(d.bottom - z) <= c.support_tol
        if exact.any():
            j = int(np.argmax(np.where(exact, z, -np.inf)))
            if best is None or z[j] > best[0]:
                best = (float(z[j]), self.surfaces.nodes[k[j]])
        if best is not None:
            return Support(best[1], True)
        below = z <= d.low + c.support_tol
        if not below.any():
            return None
        j = int(np.argmax(np.where(below, z, -np.inf)))
        return Support(self.surfaces.nodes[k[j]], False)

    # ------------------------------------------------------------------ updates
    def observe(self, detections: list[Detection], stamp_s: float, weight: float = 1.0, trusted: bool = True) -> list[str]:
        """Fold one frame's detections in (lowest first, so a stack's base is placed before its top);
        returns the objects whose parent changed. `weight` scales confidence (pose quality); an
        untrusted frame (lossy image, estimated pose) never moves an object on its own."""
        c = self.config
        changed = []
        for d in sorted(detections, key=lambda d: d.bottom):
            b = self.beliefs.get(d.name)
            if b is not None and b.held:  # on the robot's deck: not resting on any place
                self._count("detections_held")
                continue
            s = self.support(d)
            if s is None:
                self._count("detections_unsupported")
                continue
            conf = (c.exact_confidence if s.exact else c.inexact_confidence) * weight
            if b is None:
                self.beliefs[d.name] = Belief(s.parent, d.x, d.y, d.top, d.hx, d.hy, stamp_s, conf, d.pixels)
                changed.append(d.name)
                continue
            if stamp_s - b.last_seen_s <= c.fuse_window_s and d.pixels < b.pixels:
                b.last_seen_s, b.misses = stamp_s, 0  # a poorer view of the same moment: seen, nothing more
                self._count("sightings_fused")
                continue
            b.x, b.y, b.top, b.hx, b.hy, b.held, b.pixels = d.x, d.y, d.top, d.hx, d.hy, False, d.pixels
            b.last_seen_s, b.misses = stamp_s, 0
            if s.parent == b.parent:
                b.candidate, b.votes = "", 0
                b.confidence = conf
                continue
            b.votes = b.votes + 1 if b.candidate == s.parent else 1
            b.candidate = s.parent
            if (s.exact and trusted) or b.votes >= c.switch_votes:
                b.parent, b.candidate, b.votes, b.confidence = s.parent, "", 0, conf
                changed.append(d.name)
                self._count("parent_changes")
            else:
                b.confidence = min(b.confidence, 0.5)  # seen elsewhere once: doubt the old place
                self._count("parent_changes_pending")
        return changed

    def missed(self, names, stamp_s: float) -> None:
        """Objects a frame should have shown (in view, not occluded) but did not."""
        for n in names:
            b = self.beliefs.get(n)
            if b is not None and not b.held:
                b.misses += 1
                self._count("misses")

    def set_held(self, holding: str, stamp_s: float) -> None:
        """The robot reports what is in its gripper ("" for nothing)."""
        for n, b in self.beliefs.items():
            if b.held and n != holding:
                b.held = False  # put down: its new place comes with the next sighting
        if holding and holding in self.beliefs:
            self.beliefs[holding].held = True

    # ------------------------------------------------------------------ reading
    def confidence(self, b: Belief, now_s: float) -> float:
        c = self.config
        if b.held:
            return c.held_confidence
        age = max(0.0, now_s - b.last_seen_s)
        return float(b.confidence * 0.5 ** (age / c.half_life_s) * c.miss_factor ** b.misses)

    def relations(self, now_s: float) -> dict[str, tuple[str, float, float]]:
        """{object: (parent, confidence, last_seen_s)} for every object ever seen."""
        return {n: (b.parent, self.confidence(b, now_s), b.last_seen_s) for n, b in self.beliefs.items()}
