"""Activity labels: raw recogniser text -> the household's vocabulary -> one smoothed label per tick.

Pure code (no bus): `ActivityLogic.observe()` takes raw labels as they come (with their household
stamp), `tick(until_ns)` closes the interval that ends at `until_ns` (the next tick's clock) and
returns its label. Smoothers are registered by name and chosen in config.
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
    support: float = 0.0  # summed confidence of the raw labels that voted for it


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
    """Turns the per-tick fused labels into the published ones (removing flicker). Constructors take
    the smoother options they use and ignore the others (config passes them all)."""

    name: ClassVar[str]

    @abstractmethod
    def update(self, fused: Label) -> Label: ...

    @abstractmethod
    def reset(self) -> None:
        """Forget the past (a new day starts)."""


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

    def __init__(self, **_):
        pass

    def update(self, fused: Label) -> Label:
        return fused

    def reset(self) -> None:
        pass


@register
class MajorityWindow(Smoother):
    """The most frequent label of the last `window` ticks; a tie keeps the label already published,
    else the most recent. A one-tick blip inside a steady activity does not get through, but neither
    does a one-tick activity, and every change comes a tick late (it needs 2 of 3)."""

    name = "majority"

    def __init__(self, window: int = 3, **_):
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
        self._current = Label(winner, latest.confidence * share, latest.source, latest.support)
        return self._current

    def reset(self) -> None:
        self._recent.clear()
        self._current = None


@register
class ConfidentMajority(MajorityWindow):
    """A tick whose fused label is confidently recognised (it won at least `switch_share` of the
    tick's vote, and the raw confidence behind it sums to >= `switch_support`: by default one label
    the recogniser is more sure of than not) is published at once, so a real change shows on the
    tick it happens; a weakly supported tick (split or unsure raw labels, or none heard) falls back
    to the majority of the last `window` ticks, which holds the label through a silent tick."""

    name = "confident"

    def __init__(self, window: int = 3, switch_share: float = 0.5, switch_support: float = 0.5, **_):
        super().__init__(window)
        if not 0.0 <= switch_share <= 1.0 or switch_support < 0.0:
            raise ValueError(f"switch_share must be in [0, 1] and switch_support >= 0, got "
                             f"{switch_share}, {switch_support}")
        self.switch_share, self.switch_support = switch_share, switch_support

    def update(self, fused: Label) -> Label:
        if fused.label != UNKNOWN and fused.confidence >= self.switch_share and fused.support >= self.switch_support:
            self._recent.append(fused)
            self._current = fused
            return fused
        return super().update(fused)


@dataclass
class _Raw:
    stamp_ns: int  # household time it was recognised at (0: not given, counts for the interval it arrives in)
    label: str
    confidence: float
    source: str
    carried: bool = False  # stamped after the interval it arrived in closed: waits for the next one


class ActivityLogic:
    """Collects raw labels, and per tick interval fuses those stamped in it (a confidence-weighted
    vote), then smooths across ticks."""

    def __init__(self, mapper: VocabularyMapper, smoother: Smoother, min_confidence: float = 0.0):
        self.mapper, self.smoother, self.min_confidence = mapper, smoother, min_confidence
        self._raw: list[_Raw] = []
        self._closed_at: int | None = None  # stamp the last interval closed at
        self._interval_ns: int | None = None  # length of the last interval (from successive closes)
        self.counts: Counter[str] = Counter()

    def observe(self, text: str, confidence: float, source: str, stamp_ns: int = 0) -> str:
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
        if self._late(stamp_ns):
            self.counts["raw_late"] += 1  # its interval's label is out already: it must not vote for the next
            return label
        self._raw.append(_Raw(int(stamp_ns), label, confidence, source))
        return label

    def _late(self, stamp_ns: int) -> bool:
        """Stamped in the interval that closed last (a stamp further off is in no time base we know)."""
        if stamp_ns <= 0 or self._closed_at is None or stamp_ns >= self._closed_at:
            return False
        return self._interval_ns is None or stamp_ns >= self._closed_at - self._interval_ns

    def _due(self, r: _Raw, until_ns: int | None) -> bool:
        """Does raw label r vote in the interval closing at until_ns? Labels stamped after it (up to one
        interval ahead: the next tick's) wait once; a stamp in no known time base counts where it came."""
        if until_ns is None or r.stamp_ns <= 0 or r.stamp_ns < until_ns or r.carried:
            return True
        return self._interval_ns is not None and r.stamp_ns >= until_ns + self._interval_ns

    def tick(self, until_ns: int | None = None) -> Label:
        """Close the interval ending at household time `until_ns` (None: everything heard so far): its
        fused and smoothed label (unknown if nothing was heard)."""
        votes: dict[str, float] = {}
        sources: dict[str, set[str]] = {}
        keep = []
        for r in self._raw:
            if not self._due(r, until_ns):
                r.carried = True
                keep.append(r)
                self.counts["raw_early"] += 1
                continue
            votes[r.label] = votes.get(r.label, 0.0) + r.confidence
            sources.setdefault(r.label, set()).add(r.source)
        self._raw = keep
        if until_ns is not None:
            if self._closed_at is not None and until_ns > self._closed_at:
                self._interval_ns = until_ns - self._closed_at
            self._closed_at = until_ns
        if votes:
            total = sum(votes.values())
            label = max(sorted(votes), key=lambda k: votes[k])
            fused = Label(label, votes[label] / total if total > 0 else 0.0, "+".join(sorted(sources[label])),
                          votes[label])
        else:
            fused = Label(UNKNOWN, 0.0, "")
            self.counts["ticks_silent"] += 1
        self.counts["ticks"] += 1
        out = self.smoother.update(fused)
        if out.label == UNKNOWN:
            self.counts["ticks_unknown"] += 1
        return out

    def new_day(self, start_ns: int | None = None) -> None:
        """A day starts at household time start_ns: labels stamped before it (the night) are dropped,
        the smoother forgets yesterday."""
        keep = [r for r in self._raw if start_ns is not None and r.stamp_ns >= start_ns]
        self.counts["raw_before_day"] += len(self._raw) - len(keep)
        self._raw = keep
        self._closed_at, self._interval_ns = start_ns, None
        self.smoother.reset()
