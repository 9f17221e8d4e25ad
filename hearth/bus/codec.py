"""Protobuf on the wire: encode with the schema name, decode defensively, count what goes wrong.

A callback must never raise into the bus thread: `decode` returns None for a bad payload (and
counts and logs it), `guarded` runs a handler and counts and logs its exceptions.
"""

from __future__ import annotations

import logging
import threading
from collections import Counter
from typing import Callable, TypeVar

from google.protobuf.message import DecodeError, Message

log = logging.getLogger("hearth.bus")

M = TypeVar("M", bound=Message)

PROTOBUF = "application/protobuf"
_LOG_FIRST = 10  # log the first bad payloads per key, then every _LOG_EVERY-th (no log floods)
_LOG_EVERY = 1000


def schema_of(msg_type: type[Message] | Message) -> str:
    return msg_type.DESCRIPTOR.full_name


def schema_from_encoding(encoding: str | None) -> str | None:
    """"application/protobuf;hearth.v1.X" -> "hearth.v1.X"; None when there is no schema."""
    if not encoding or ";" not in encoding:
        return None
    return encoding.split(";", 1)[1] or None


class BusStats:
    """Thread-safe counters a bus keeps; the service runtime reports them in ServiceHealth."""

    def __init__(self):
        self._lock = threading.Lock()
        self.received = 0
        self.published = 0
        self.bad_messages = 0
        self.handler_errors = 0
        self.missed = 0  # samples a recovering subscriber knows it lost (publisher cache too small)
        self.queries = 0  # requests sent and replies given (also in `published`; not samples a subscriber sees)
        self.bad_by_key: Counter[str] = Counter()

    def add(self, field: str, n: int = 1) -> None:
        with self._lock:
            setattr(self, field, getattr(self, field) + n)

    def bad(self, key: str) -> int:
        with self._lock:
            self.bad_messages += 1
            self.bad_by_key[key] += 1
            return self.bad_by_key[key]

    def snapshot(self) -> dict[str, int]:
        with self._lock:
            return {"received": self.received, "published": self.published,
                    "bad_messages": self.bad_messages, "handler_errors": self.handler_errors,
                    "queries": self.queries,
                    "missed": self.missed}


def decode(payload: bytes, msg_type: type[M], *, key: str, schema: str | None,
           stats: BusStats) -> M | None:
    """The decoded message, or None (counted and logged) if the payload is not a `msg_type`.

    A payload whose encoding names another schema is rejected too: protobuf's wire format would
    often parse one message type as another without complaint.
    """
    expected = msg_type.DESCRIPTOR.full_name
    if schema is not None and schema != expected:
        _bad(stats, key, f"schema {schema!r}, expected {expected!r}", len(payload))
        return None
    try:
        msg = msg_type.FromString(payload)
    except (DecodeError, ValueError, RuntimeError) as e:  # upb raises DecodeError; be generous
        _bad(stats, key, f"not a {expected}: {e}", len(payload))
        return None
    stats.add("received")
    return msg


def _bad(stats: BusStats, key: str, why: str, size: int) -> None:
    n = stats.bad(key)
    if n <= _LOG_FIRST or n % _LOG_EVERY == 0:
        log.warning("dropped bad message #%d on %s (%d bytes): %s", n, key, size, why)


def guarded(stats: BusStats, what: str, fn: Callable, *args) -> object:
    """Run a user handler; an exception is logged with its traceback and counted, never raised."""
    try:
        return fn(*args)
    except Exception:
        stats.add("handler_errors")
        log.exception("handler for %s raised; message dropped", what)
        return None
