"""Activity labels: raw recogniser text -> the household's vocabulary -> one smoothed label per tick.

Pure code (no bus): `ActivityLogic.observe()` takes raw labels as they come, `tick()` closes the
current tick and returns its label. Smoothers are registered by name and chosen in config.
"""

from __future__ import annotations

import re
from abc import ABC, abstractmethod
from collections import Counter, deque
from dataclasses import dataclass
from typing import ClassVar

UNKNOWN = "unknown"


@dataclass(frozen=True)
class Label:
    label: str  # a vocabulary label or "unknown"
    confidence: float
    source: str  # recogniser(s) behind it, "+"-joined; "" when nothing was heard


def normalise(text: str) -> str:
    """"Watching TV " -> "watching_tv": lower case, runs of other characters -> one underscore."""
    return re.sub(r"[^a-z0-9]+", "_", text.strip().lower()).strip("_")


class VocabularyMapper:
    """Maps free recogniser text onto the household's activity labels; anything else is unknown."""

    def __init__(self, vocabulary: list[str] | tuple[str, ...], aliases: dict[str, str] | None = None):
        self.vocabulary = tuple(vocabulary)
        if not self.vocabulary:
            raise ValueError("empty activity vocabulary")
        self._by_norm = {normalise(a): a for a in self.vocabulary}
        for alias, target in (aliases or {}).items():
            if target not in self.vocabulary and target != UNKNOWN:
                raise ValueError(f"alias {alias!r} -> {target!r}: not in the vocabulary")
            self._by_norm[normalise(alias)] = target

    def map(self, text: str) -> str:
        return self._by_norm.get(normalise(text), UNKNOWN)


class Smoother(ABC):
    """Turns the per-tick fused labels into the published ones (removing flicker)."""

    name: ClassVar[str]

    @abstractmethod
    def update(self, fused: Label) -> Label: ...


SMOOTHERS: dict[str, type[Smoother]] = {}


def register(cls: type[Smoother]) -> type[Smoother]:
    if cls.name in SMOOTHERS:
        raise ValueError(f"smoother {cls.name!r} registered twice")
    SMOOTHERS[cls.name] = cls
    return cls


def build_smoother(name: str, **params) -> Smoother:
    if name not in SMOOTHERS:
        raise ValueError(f"unknown smoother {name!r}; known: {', '.join(sorted(SMOOTHERS))}")
    return SMOOTHERS[name](**params)


@register
class Passthrough(Smoother):
    """Publishes each tick's fused label as is."""

    name = "passthrough"

    def __init__(self, window: int = 1):
        pass

    def update(self, fused: Label) -> Label:
        return fused


@register
class MajorityWindow(Smoother):
    """The most frequent label of the last `window` ticks; a tie keeps the label already published,
    else the most recent. A one-tick blip inside a steady activity does not get through."""

    name = "majority"

    def __init__(self, window: int = 3):
        if window < 1:
            raise ValueError(f"majority window must be >= 1, got {window}")
        self._recent: deque[Label] = deque(maxlen=window)
        self._current: Label | None = None

    def update(self, fused: Label) -> Label:
        self._recent.append(fused)
        votes = Counter(x.label for x in self._recent)
        top = max(votes.values())
        tied = {lab for lab, n in votes.items() if n == top}
        if self._current is not None and self._current.label in tied:
            winner = self._current.label
        else:
            winner = next(x.label for x in reversed(self._recent) if x.label in tied)
        latest = next(x for x in reversed(self._recent) if x.label == winner)
        share = top / len(self._recent)
        self._current = Label(winner, latest.confidence * share, latest.source)
        return self._current


class ActivityLogic:
    """Collects raw labels during a tick, fuses them (confidence-weighted vote), smooths per tick."""

    def __init__(self, mapper: VocabularyMapper, smoother: Smoother, min_confidence: float = 0.0):
        self.mapper, self.smoother, self.min_confidence = mapper, smoother, min_confidence
        self._votes: dict[str, float] = {}
        self._sources: dict[str, set[str]] = {}
        self.counts: Counter[str] = Counter()

    def observe(self, text: str, confidence: float, source: str) -> str:
        """Take one raw label; returns the vocabulary label it mapped to."""
        label = self.mapper.map(text)
        self.counts["raw_received"] += 1
        if label == UNKNOWN:
            self.counts["raw_unmapped"] += 1
        if not 0.0 <= confidence <= 1.0 or confidence != confidence:  # NaN too
            self.counts["raw_bad_confidence"] += 1
            return label
        if confidence < self.min_confidence:
            self.counts["raw_low_confidence"] += 1
            return label
        self._votes[label] = self._votes.get(label, 0.0) + confidence
        self._sources.setdefault(label, set()).add(source)
        return label

    def tick(self) -> Label:
        """Close the current tick: its fused and smoothed label (unknown if nothing was heard)."""
        if self._votes:
            total = sum(self._votes.values())
            label = max(sorted(self._votes), key=lambda k: self._votes[k])
            fused = Label(label, self._votes[label] / total if total > 0 else 0.0,
                          "+".join(sorted(self._sources[label])))
        else:
            fused = Label(UNKNOWN, 0.0, "")
            self.counts["ticks_silent"] += 1
        self._votes, self._sources = {}, {}
        self.counts["ticks"] += 1
        out = self.smoother.update(fused)
        if out.label == UNKNOWN:
            self.counts["ticks_unknown"] += 1
        return out
