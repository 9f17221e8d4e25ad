"""Dialogue logic: render a question, get an answer from a pluggable answerer, check it, rate-limit.

Pure domain code (no bus, no protobuf): service.py wires it to the queryable and the messages.
Answerers are registered by name and called with a `Asking` (the question as the resident sees
it, and how long to wait); each returns the answer text, or None for no answer:

- `resident`: the simulated resident (sim_robot's bridge serves `hearth/<home>/resident/ask`,
  answering from the day's plan, as EVALUATION.md's oracle does);
- `terminal`: a person at a terminal running `hearth ask` (the question is published, their reply
  comes back on `hearth/<home>/dialogue/reply`);
- `timeout`: nobody answers (every question ends as "no answer").

An answer that is neither yes/no (object questions) nor an activity of the vocabulary / "none"
(activity questions) is garbled: it is logged and reported as not answered, so the predictor keeps
the prediction it had. A question over the hourly rate is refused without being asked.
"""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

from hearth.queries.questions import (ACTIVITY, NO_NEW_ACTIVITY, OBJECT, activity_text, object_text,
                                      parse_activity_answer, parse_object_answer)

log = logging.getLogger(__name__)

HOUR_NS = 3600 * 10**9


@dataclass(frozen=True)
class Asking:
    id: int
    kind: str  # ACTIVITY or OBJECT
    about: str  # object name ("" for activity questions)
    text: str
    timeout_s: float


@dataclass(frozen=True)
class Outcome:
    answered: bool
    answer: str  # normalised: "yes"/"no", an activity label or "none"; "" when not answered
    timeout: bool = False  # nobody answered in time
    reason: str = ""  # why not answered: rate_limited, timeout, garbled, unknown_kind, answerer_error
    raw: str = ""  # what the answerer said


Answerer = Callable[[Asking], "str | None"]
_ANSWERERS: dict[str, Callable[..., Answerer]] = {}


def answerer(name: str):
    """Register a factory `factory(**deps) -> Answerer` under `name`."""
    def wrap(factory):
        if name in _ANSWERERS:
            raise ValueError(f"answerer {name!r} registered twice")
        _ANSWERERS[name] = factory
        return factory
    return wrap


def answerer_names() -> list[str]:
    return sorted(_ANSWERERS)


def build_answerer(name: str, **deps) -> Answerer:
    if name not in _ANSWERERS:
        raise ValueError(f"unknown answerer {name!r}; known: {', '.join(answerer_names())}")
    return _ANSWERERS[name](**deps)


@answerer("timeout")
def _timeout(**_) -> Answerer:
    return lambda asking: None


@answerer("resident")
def _resident(ask_resident: Callable[[Asking], "str | None"] | None = None, **_) -> Answerer:
    if ask_resident is None:
        raise ValueError("the resident answerer needs the simulated resident (ask_resident)")
    return ask_resident


@answerer("terminal")
def _terminal(ask_terminal: Callable[[Asking], "str | None"] | None = None, **_) -> Answerer:
    if ask_terminal is None:
        raise ValueError("the terminal answerer needs a terminal to ask (ask_terminal)")
    return ask_terminal


class RateLimiter:
    """At most `per_hour` questions in any hour of household time (0 = no questions at all)."""

    def __init__(self, per_hour: int):
        if per_hour < 0:
            raise ValueError(f"questions per hour must be >= 0, got {per_hour}")
        self.per_hour = per_hour
        self._asked: deque[int] = deque()

    def allow(self, stamp_ns: int) -> bool:
        while self._asked and self._asked[0] <= stamp_ns - HOUR_NS:
            self._asked.popleft()
        if len(self._asked) >= self.per_hour:
            return False
        self._asked.append(stamp_ns)
        return True


def render(kind: str, about: str, text: str = "", likely: str | None = None) -> str:
    """The sentence to say: the predictor's own text if it sent one, else one from the vocabulary."""
    if text:
        return text
    return object_text(about) if kind == OBJECT else activity_text(likely)


class DialogueLogic:
    def __init__(self, answer: Answerer, activities, per_hour: int = 4, timeout_s: float = 30.0):
        self.answer, self.activities = answer, tuple(activities)
        self.limiter = RateLimiter(per_hour)
        self.timeout_s = timeout_s
        self.counts: dict[str, int] = {}

    def _count(self, what: str) -> None:
        self.counts[what] = self.counts.get(what, 0) + 1

    def ask(self, asking: Asking, stamp_ns: int, on_asked: Callable[[], None] | None = None) -> Outcome:
        """Ask (unless refused); `on_asked` runs just before the answerer is called."""
        self._count("questions")
        if asking.kind not in (ACTIVITY, OBJECT):
            return self._refused("unknown_kind", asking)
        if not self.limiter.allow(stamp_ns):
            return self._refused("rate_limited", asking)
        if on_asked is not None:
            on_asked()
        try:
            raw = self.answer(asking)
        except Exception as e:  # an answerer that breaks is no answer, never a crash
            log.warning("question %d: answerer failed: %s", asking.id, e)
            return self._refused("answerer_error", asking)
        if raw is None:
            self._count("no_answer")
            log.info("question %d (%s): no answer", asking.id, asking.text)
            return Outcome(False, "", timeout=True, reason="timeout")
        if asking.kind == OBJECT:
            yes = parse_object_answer(raw)
            answer = None if yes is None else ("yes" if yes else "no")
        else:
            answer = parse_activity_answer(raw, self.activities)
        if answer is None:
            self._count("garbled")
            log.warning("question %d (%s): garbled answer %r ignored", asking.id, asking.text, raw)
            return Outcome(False, "", reason="garbled", raw=raw)
        self._count("answered")
        return Outcome(True, answer, raw=raw)

    def _refused(self, reason: str, asking: Asking) -> Outcome:
        self._count(reason)
        log.info("question %d not asked: %s", asking.id, reason)
        return Outcome(False, "", reason=reason)


__all__ = ["ACTIVITY", "NO_NEW_ACTIVITY", "OBJECT", "Asking", "DialogueLogic", "Outcome", "RateLimiter",
           "answerer", "answerer_names", "build_answerer", "render"]
