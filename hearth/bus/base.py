"""The Bus protocol and the behaviour both implementations share.

A bus belongs to one home and one source (the service using it). Subclasses (ZenohBus,
InMemoryBus) supply a handful of raw primitives on bytes; everything typed lives here, so the
two behave alike: decode failures counted and dropped, handler exceptions counted and logged,
one declared publisher per key, Header.seq / source / home_id filled in on publish.
"""

from __future__ import annotations

import logging
import threading
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Callable, NamedTuple, Protocol, TypeVar

from google.protobuf.message import Message

from hearth.bus import keys
from hearth.bus.codec import BusStats, decode, guarded, schema_of

log = logging.getLogger("hearth.bus")

M = TypeVar("M", bound=Message)
R = TypeVar("R", bound=Message)


class BusError(RuntimeError):
    """Misuse of a bus (closed, wrong type on a key) or a failed request."""


class BusTimeout(BusError, TimeoutError):
    """No reply within the timeout (no queryable, or it was too slow)."""


class RemoteError(BusError):
    """The queryable answered with an error."""


class Sample(NamedTuple):  # a NamedTuple: built for every message received, so it must be cheap
    key: str
    payload: bytes
    schema: str | None  # full protobuf message name from the encoding, if any


@dataclass(frozen=True)
class RawReply:
    key: str
    payload: bytes
    schema: str | None
    error: bool  # True: payload is a UTF-8 error text from the queryable


class Handle(Protocol):
    def close(self) -> None: ...


class RawPublisher(Protocol):
    def put(self, payload: bytes) -> None: ...
    def matched(self) -> bool: ...
    def close(self) -> None: ...


class Bus(Protocol):
    """What services and tools may use. See hearth/bus/__init__.py for a summary."""

    home: str
    source: str
    stats: BusStats

    def publisher(self, key: str, msg_type: type[M], *, lossless: bool = True) -> "Publisher": ...
    def publish(self, key: str, msg: Message, *, lossless: bool = True) -> None: ...
    def publish_raw(self, key: str, payload: bytes, schema: str, *, lossless: bool = True) -> None: ...
    def subscribe(self, key_expr: str, msg_type: type[M], callback: Callable[[str, M], None]) -> Handle: ...
    def subscribe_raw(self, key_expr: str, callback: Callable[[Sample], None]) -> Handle: ...
    def serve(self, key: str, request_type: type[M], handler: Callable[[M], Message]) -> Handle: ...
    def request(self, key: str, request: Message, reply_type: type[R], *, timeout: float = 2.0) -> R: ...
    def liveliness_token(self, key: str) -> Handle: ...
    def watch_liveliness(self, key_expr: str, callback: Callable[[str, bool], None], *,
                         history: bool = True) -> Handle: ...
    def alive(self, key_expr: str, *, timeout: float = 1.0) -> set[str]: ...
    def close(self) -> None: ...
    def __enter__(self) -> "Bus": ...
    def __exit__(self, *exc) -> None: ...


class Publisher:
    """A declared publisher for one key and one message type; reuse it (bus.publisher caches it)."""

    def __init__(self, bus: "BusBase", key: str, msg_type: type[Message], raw: RawPublisher):
        self.key, self.msg_type, self._bus, self._raw = key, msg_type, bus, raw
        self._seq = 0
        self._lock = threading.Lock()
        self._has_header = "header" in msg_type.DESCRIPTOR.fields_by_name

    def put(self, msg: Message) -> None:
        """Fill the Header's seq (and source / home_id if empty), encode and send."""
        if not isinstance(msg, self.msg_type):
            raise BusError(f"{self.key} carries {schema_of(self.msg_type)}, got {schema_of(msg)}")
        with self._lock:
            self._seq += 1
            if self._has_header:
                h = msg.header
                h.seq = self._seq
                h.source = h.source or self._bus.source
                h.home_id = h.home_id or self._bus.home
            payload = msg.SerializeToString()
            self._raw.put(payload)
        self._bus.stats.add("published")

    def wait_for_subscribers(self, timeout: float = 5.0) -> bool:
        """Wait until some subscriber matches this key (True), or the timeout passes (False).

        Right after a session opens, subscriptions elsewhere may not be known yet and Zenoh sends
        nothing to nobody: publish the first messages of a test or a run after this returns."""
        deadline = time.monotonic() + timeout
        while not self._raw.matched():
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.01)
        return True

    def close(self) -> None:
        self._raw.close()


class BusBase(ABC):
    def __init__(self, home: str, source: str):
        self.home = keys.segment(home, "home")
        self.source = keys.segment(source, "source")
        self.stats = BusStats()
        self._lock = threading.RLock()
        self._publishers: dict[str, Publisher] = {}
        self._raw_publishers: dict[tuple[str, str], RawPublisher] = {}
        self._handles: list[Handle] = []
        self._closed = False

    # -- raw primitives each implementation supplies (bytes in, bytes out) --
    @abstractmethod
    def _raw_publisher(self, key: str, schema: str, lossless: bool) -> RawPublisher: ...

    @abstractmethod
    def _raw_subscribe(self, key_expr: str, callback: Callable[[Sample], None]) -> Handle: ...

    @abstractmethod
    def _raw_queryable(self, key: str, callback: Callable[[Sample], tuple[bytes, str]]) -> Handle:
        """callback returns (reply payload, reply schema) or raises: the error goes back as text."""

    @abstractmethod
    def _raw_get(self, key: str, payload: bytes, schema: str, timeout: float) -> list[RawReply]: ...

    @abstractmethod
    def _raw_token(self, key: str) -> Handle: ...

    @abstractmethod
    def _raw_watch(self, key_expr: str, callback: Callable[[str, bool], None], history: bool) -> Handle: ...

    @abstractmethod
    def _raw_alive(self, key_expr: str, timeout: float) -> list[str]: ...

    @abstractmethod
    def _close_transport(self) -> None: ...

    # -- the typed API --
    def _check_open(self) -> None:
        if self._closed:
            raise BusError("bus is closed")

    def _keep(self, handle: Handle) -> Handle:
        with self._lock:
            self._handles.append(handle)
        return handle

    def publisher(self, key: str, msg_type: type[M], *, lossless: bool = True) -> Publisher:
        """The publisher for `key`, declared on first use. lossless=True blocks instead of dropping
        when the network is congested (CongestionControl.BLOCK): use False for high-rate sensor data."""
        with self._lock:
            self._check_open()
            pub = self._publishers.get(key)
            if pub is None:
                pub = Publisher(self, key, msg_type, self._raw_publisher(key, schema_of(msg_type), lossless))
                self._publishers[key] = pub
            elif pub.msg_type is not msg_type:
                raise BusError(f"{key} already publishes {schema_of(pub.msg_type)}, not {schema_of(msg_type)}")
            return pub

    def publish(self, key: str, msg: Message, *, lossless: bool = True) -> None:
        self.publisher(key, type(msg), lossless=lossless).put(msg)

    def publish_raw(self, key: str, payload: bytes, schema: str, *, lossless: bool = True) -> None:
        """Send bytes as they are, labelled with `schema` (replaying a recording, bridges, tests).
        Nothing is checked or filled in."""
        with self._lock:
            self._check_open()
            raw = self._raw_publishers.get((key, schema))
            if raw is None:
                raw = self._raw_publishers[(key, schema)] = self._raw_publisher(key, schema, lossless)
        raw.put(bytes(payload))
        self.stats.add("published")

    def subscribe(self, key_expr: str, msg_type: type[M], callback: Callable[[str, M], None]) -> Handle:
        """callback(key, message) for every sample on key_expr that decodes as msg_type; bad payloads
        are counted in stats.bad_messages and dropped. Callbacks run on the bus thread: keep them short."""
        stats = self.stats

        def on_sample(s: Sample) -> None:
            msg = decode(s.payload, msg_type, key=s.key, schema=s.schema, stats=stats)
            if msg is not None:
                guarded(stats, s.key, callback, s.key, msg)

        self._check_open()
        return self._keep(self._raw_subscribe(key_expr, on_sample))

    def subscribe_raw(self, key_expr: str, callback: Callable[[Sample], None]) -> Handle:
        """callback(Sample) with the undecoded payload (recorder, bridges)."""
        self._check_open()
        return self._keep(self._raw_subscribe(key_expr, lambda s: guarded(self.stats, s.key, callback, s)))

    def serve(self, key: str, request_type: type[M], handler: Callable[[M], Message]) -> Handle:
        """A queryable: handler(request) -> reply message. A bad request or a raising handler sends
        an error reply (the caller gets RemoteError) and is counted."""
        self._check_open()

        def on_query(s: Sample) -> tuple[bytes, str]:
            req = decode(s.payload, request_type, key=s.key, schema=s.schema, stats=self.stats)
            if req is None:
                raise ValueError(f"bad request: not a {schema_of(request_type)}")
            try:
                reply = handler(req)
            except Exception:
                self.stats.add("handler_errors")
                log.exception("queryable %s raised", key)
                raise
            if not isinstance(reply, Message):
                raise TypeError(f"queryable {key} returned {type(reply).__name__}, not a message")
            self.stats.add("published")
            self.stats.add("queries")
            return reply.SerializeToString(), schema_of(reply)

        return self._keep(self._raw_queryable(key, on_query))

    def request(self, key: str, request: Message, reply_type: type[R], *, timeout: float = 2.0) -> R:
        """Send `request` to the queryable on `key` and return its (first) reply."""
        self._check_open()
        replies = self._raw_get(key, request.SerializeToString(), schema_of(request), timeout)
        self.stats.add("published")
        self.stats.add("queries")
        if not replies:
            raise BusTimeout(f"no reply from {key} within {timeout:g} s")
        first = replies[0]
        if first.error:
            raise RemoteError(f"{key}: {first.payload.decode('utf-8', 'replace')}")
        reply = decode(first.payload, reply_type, key=first.key, schema=first.schema, stats=self.stats)
        if reply is None:
            raise BusError(f"{key} replied with something that is not a {schema_of(reply_type)}")
        return reply

    def liveliness_token(self, key: str) -> Handle:
        """Announce `key` as alive until the handle (or the bus) is closed, or the process dies."""
        self._check_open()
        return self._keep(self._raw_token(key))

    def watch_liveliness(self, key_expr: str, callback: Callable[[str, bool], None], *,
                         history: bool = True) -> Handle:
        """callback(key, alive) when a token matching key_expr appears (True) or goes (False);
        history=True also reports the tokens already alive."""
        self._check_open()
        return self._keep(self._raw_watch(
            key_expr, lambda k, a: guarded(self.stats, k, callback, k, a), history))

    def alive(self, key_expr: str, *, timeout: float = 1.0) -> set[str]:
        """Keys of the liveliness tokens alive now that match key_expr."""
        self._check_open()
        return set(self._raw_alive(key_expr, timeout))

    def close(self) -> None:
        """Undeclare everything, then close the transport. Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            handles = (list(reversed(self._handles)) + list(self._publishers.values())
                       + list(self._raw_publishers.values()))
            self._handles.clear(), self._publishers.clear(), self._raw_publishers.clear()
        for h in handles:
            try:
                h.close()
            except Exception:  # closing must go on whatever one handle does
                log.debug("closing %r failed", h, exc_info=True)
        self._close_transport()

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()
