"""Activity-recognition stand-in: the true label, degraded as a real recogniser would be.

Every `period_s` of household time it may emit one raw label: with probability `availability`
it emits at all; an emitted label is the true one with probability `accuracy`, otherwise a
similar activity (same confusion group: meals with meals, dish-washing with dish-washing, resting
with resting, ...) or, for activities in no group, any other label. Confidence is drawn higher
for correct labels than for confusions, as a recogniser's softmax would be, but overlaps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hearth.data import UNKNOWN

# Activities a recogniser mixes up (by what the person looks like doing it). Labels absent from a
# household are ignored.
DEFAULT_GROUPS: tuple[tuple[str, ...], ...] = (
    ("breakfast", "lunch", "dinner", "morning_drink"),
    ("wash_dishes_breakfast", "wash_dishes_lunch", "wash_dishes_dinner", "cleaning"),
    ("sleep", "nap", "wake_up"),
    ("reading", "watching_tv", "listening_to_music", "computer_work", "socializing"),
    ("playing_music", "listening_to_music"),
    ("brushing_teeth", "showering", "going_to_the_bathroom", "getting_dressed", "taking_medication"),
    ("leave_home", "come_home", "take_out_trash", "watering_plants"),
    ("exercise", "cleaning"),
)


@dataclass
class ActivityStandInConfig:
    accuracy: float = 0.85  # probability an emitted label is the true one
    availability: float = 1.0  # probability a label is emitted at all each period
    period_s: float = 60.0  # household seconds between emissions
    groups: tuple[tuple[str, ...], ...] = field(default=DEFAULT_GROUPS)
    seed: int = 0

    def __post_init__(self):
        for name in ("accuracy", "availability"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"activity stand-in: {name} must be in [0, 1], got {v}")
        if self.period_s <= 0:
            raise ValueError(f"activity stand-in: period_s must be positive, got {self.period_s}")


@dataclass(frozen=True)
class RawLabel:
    stamp_s: float
    label: str
    confidence: float
    truth: str  # kept for scoring only; the bridge does not publish it to services


class ActivityStandIn:
    def __init__(self, labels, config: ActivityStandInConfig | None = None):
        self.config = config or ActivityStandInConfig()
        self.labels = [a for a in labels if a != UNKNOWN]
        present = set(self.labels)
        self.similar: dict[str, list[str]] = {}
        for a in self.labels:
            sim = sorted({b for g in self.config.groups if a in g for b in g if b != a and b in present})
            self.similar[a] = sim or [b for b in self.labels if b != a]
        self.rng = np.random.default_rng([self.config.seed, 0xAC7])
        self._next_s: float | None = None

    def observe(self, truth: str, now_s: float) -> RawLabel | None:
        """Called every sim step; returns a raw label when one is due and available."""
        if self._next_s is None:
            self._next_s = now_s
        if now_s + 1e-9 < self._next_s:
            return None
        self._next_s += self.config.period_s
        if self.rng.random() >= self.config.availability:
            return None
        if self.rng.random() < self.config.accuracy or truth not in self.similar:
            return RawLabel(now_s, truth, float(self.rng.uniform(0.6, 1.0)), truth)
        others = self.similar[truth]
        return RawLabel(now_s, others[int(self.rng.integers(len(others)))], float(self.rng.uniform(0.3, 0.75)), truth)
