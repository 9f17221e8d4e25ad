"""ZenohBus, the Zenoh configs and the in-process router: the only module that imports zenoh.

Pitfalls handled here (shared/docs/FACTS.md): a session left open with callbacks alive hangs the
interpreter at exit, so every session is closed (close(), `with`, and an atexit net); a session
used after os.fork() hangs, so every call checks the pid; lossless topics publish with
CongestionControl.BLOCK (the default DROP loses messages at full rate).

Callbacks: zenoh-python runs each subscriber's Python callback on that subscriber's own thread, so
samples of two subscriptions come out in any order (measured: ~90 % of raw-label/clock pairs
swapped). A ZenohBus instead hands every sample, query and liveliness change, from the network
thread, to one dispatcher thread per bus: a service's callbacks run one at a time, in arrival
order, and may call request() without blocking the network. The inbox is unbounded: a service
slower than its input grows memory instead of pushing back on the publisher, so heavy work belongs
in a thread or process of its own (FACTS.md: a CPU-bound thread also costs the bus its latency).
"""

from __future__ import annotations

import atexit
import json
import logging
import os
import queue
import threading
import weakref
from pathlib import Path
from typing import Callable

import zenoh
import zenoh.ext

from hearth.bus.base import BusBase, BusError, RawReply, Sample
from hearth.bus.codec import schema_from_encoding

log = logging.getLogger("hearth.bus")

DEFAULT_ROUTER = "tcp/127.0.0.1:7447"
CONFIG_DIR = Path(__file__).resolve().parents[2] / "deploy" / "zenoh"
_OPEN: "weakref.WeakSet[ZenohBus]" = weakref.WeakSet()


def load_config(path: str | Path | None = None, *, mode: str | None = None,
                connect: list[str] | None = None, listen: list[str] | None = None) -> zenoh.Config:
    """A zenoh.Config from a json5 file (or defaults), with multicast scouting off and the given
    endpoints replacing the file's. Endpoints look like tcp/127.0.0.1:7447."""
    if path is not None:
        path = Path(path)
        if not path.is_file():
            raise BusError(f"zenoh config {path} not found")
        try:
            conf = zenoh.Config.from_file(str(path))
        except zenoh.ZError as e:
            raise BusError(f"zenoh config {path}: {e}") from None
    else:
        conf = zenoh.Config()
    conf.insert_json5("scouting/multicast/enabled", "false")
    for key, value in (("mode", mode), ("connect/endpoints", connect), ("listen/endpoints", listen)):
        if value is not None:  # an empty list clears the file's endpoints
            value = json.dumps(value)
            try:
                conf.insert_json5(key, value)
            except zenoh.ZError as e:
                raise BusError(f"bad zenoh setting {key}={value}: {e}") from None
    return conf


def config_endpoints(conf: zenoh.Config, what: str) -> list[str]:
    """The endpoints a config lists under connect/ or listen/ (json5 may give a list or a per-mode dict)."""
    value = json.loads(conf.get_json(f"{what}/endpoints"))
    if isinstance(value, dict):
        value = value.get(json.loads(conf.get_json("mode")) or "peer", [])
    return list(value or [])


def _open_session(conf: zenoh.Config, what: str) -> zenoh.Session:
    try:
        return zenoh.open(conf)
    except zenoh.ZError as e:
        raise BusError(f"cannot open zenoh {what}: {e}") from None


def _schema(encoding) -> str | None:
    return schema_from_encoding(str(encoding)) if encoding is not None else None


class _Declared:
    """Wraps a zenoh entity (subscriber, queryable, token) so close() is idempotent."""

    def __init__(self, entity):
        self._entity = entity

    def close(self) -> None:
        entity, self._entity = self._entity, None
        if entity is not None:
            entity.undeclare()


class _RecoveringSubscriber(_Declared):
    def __init__(self, sub, listener):
        super().__init__(sub)
        self._listener = listener  # kept: an undeclared listener reports nothing

    def close(self) -> None:
        listener, self._listener = self._listener, None
        if listener is not None:
            listener.undeclare()
        super().close()


class _Publisher(_Declared):
    def put(self, payload: bytes) -> None:
        if self._entity is None:
            raise BusError("publisher is closed")
        self._entity.put(payload)

    def __init__(self, entity, matcher=None):
        super().__init__(entity)
        self._matcher = matcher or entity  # an advanced publisher reports no matching status itself

    def matched(self) -> bool:
        return self._entity is not None and bool(self._matcher.matching_status.matching)

    def close(self) -> None:
        if self._matcher is not self._entity and self._entity is not None:
            self._matcher.undeclare()
        super().close()


class ZenohBus(BusBase):
    """A Hearth bus on a Zenoh client session connected to a router.

        with ZenohBus("home1", "activity", router="tcp/127.0.0.1:7447") as bus: ...
    """

    def __init__(self, home: str, source: str, *, router: str | list[str] | None = DEFAULT_ROUTER,
                 config_file: str | Path | None = None, mode: str = "client", cache: int = 0,
                 recover: bool = False):
        """cache > 0: every publisher is an advanced publisher keeping its last `cache` samples
        (with heartbeat miss detection), so a recovering subscriber cut off for a while (a hub-cloud
        link outage) gets what it missed afterwards. recover=True: every subscription is an advanced
        subscriber that fetches such gaps from the publishers' caches; what it cannot get back
        (cache too small, publisher gone) is counted in stats.missed and logged, never silent."""
        super().__init__(home, source)
        self.cache, self.recover = int(cache), bool(recover)
        connect = [router] if isinstance(router, str) else router
        conf = load_config(config_file, mode=mode, connect=connect)
        self.endpoints = config_endpoints(conf, "connect")
        self._session = _open_session(conf, f"session to {', '.join(self.endpoints) or '(no endpoint)'}")
        self._pid = os.getpid()
        self._inbox: queue.SimpleQueue = queue.SimpleQueue()
        self._dispatcher = threading.Thread(target=self._dispatch, name=f"hearth-bus-{source}", daemon=True)
        self._dispatcher.start()
        _OPEN.add(self)

    def _dispatch(self) -> None:
        while True:
            item = self._inbox.get()
            if item is None:
                return
            fn, arg = item
            try:
                fn(arg)
            except Exception:  # the typed layer already guards user code; this is a last resort
                log.exception("bus callback failed")

    def _handler(self, fn: Callable) -> "zenoh.handlers.Callback":
        """A zenoh callback that only enqueues (on the network thread) for the dispatcher."""
        put = self._inbox.put
        return zenoh.handlers.Callback(lambda x: put((fn, x)), indirect=False)

    def _check_open(self) -> None:
        if os.getpid() != self._pid:
            raise BusError("ZenohBus opened before os.fork() cannot be used in the child (hangs): "
                           "open the bus in the child, or use the 'spawn' start method")
        super()._check_open()

    def _raw_publisher(self, key, schema, lossless):
        cc = zenoh.CongestionControl.BLOCK if lossless else zenoh.CongestionControl.DROP
        encoding = zenoh.Encoding.APPLICATION_PROTOBUF.with_schema(schema)
        if self.cache > 0:
            return _Publisher(zenoh.ext.declare_advanced_publisher(
                self._session, key, encoding=encoding, congestion_control=cc,
                cache=zenoh.ext.CacheConfig(self.cache),
                sample_miss_detection=zenoh.ext.MissDetectionConfig(heartbeat=0.5),
                publisher_detection=True), matcher=self._session.declare_publisher(key))
        return _Publisher(self._session.declare_publisher(key, encoding=encoding, congestion_control=cc))

    def _raw_subscribe(self, key_expr, callback):
        def on_sample(s: zenoh.Sample) -> None:
            callback(Sample(str(s.key_expr), s.payload.to_bytes(), _schema(s.encoding)))

        if not self.recover:
            return _Declared(self._session.declare_subscriber(key_expr, self._handler(on_sample)))
        sub = zenoh.ext.declare_advanced_subscriber(
            self._session, key_expr, self._handler(on_sample),
            recovery=zenoh.ext.RecoveryConfig(heartbeat=True), subscriber_detection=True)

        def on_miss(miss) -> None:
            self.stats.add("missed", miss.nb)
            log.warning("lost %d message(s) on %s from %s: not in the publisher's cache any more",
                        miss.nb, key_expr, miss.source)

        listener = sub.sample_miss_listener(self._handler(on_miss))
        return _RecoveringSubscriber(sub, listener)

    def _raw_queryable(self, key, callback):
        def on_query(q: zenoh.Query) -> None:
            try:
                payload = q.payload.to_bytes() if q.payload is not None else b""
                try:
                    data, schema = callback(Sample(str(q.key_expr), payload, _schema(q.encoding)))
                except Exception as e:
                    q.reply_err(f"{type(e).__name__}: {e}".encode())
                    return
                q.reply(q.key_expr, data, encoding=zenoh.Encoding.APPLICATION_PROTOBUF.with_schema(schema))
            finally:
                q.drop()  # finalises the query so the caller's get() ends without waiting for its timeout

        return _Declared(self._session.declare_queryable(key, self._handler(on_query)))

    def _raw_get(self, key, payload, schema, timeout):
        replies = self._session.get(key, payload=payload, timeout=timeout,
                                    encoding=zenoh.Encoding.APPLICATION_PROTOBUF.with_schema(schema))
        for reply in replies:  # ends at the timeout or when every queryable answered
            if reply.ok is not None:
                s = reply.ok
                return [RawReply(str(s.key_expr), s.payload.to_bytes(), _schema(s.encoding), error=False)]
            return [RawReply(key, reply.err.payload.to_bytes(), None, error=True)]
        return []

    def _raw_token(self, key):
        return _Declared(self._session.liveliness().declare_token(key))

    def _raw_watch(self, key_expr, callback: Callable[[str, bool], None], history):
        def on_sample(s: zenoh.Sample) -> None:
            callback(str(s.key_expr), s.kind == zenoh.SampleKind.PUT)

        return _Declared(self._session.liveliness().declare_subscriber(key_expr, self._handler(on_sample),
                                                                      history=history))

    def _raw_alive(self, key_expr, timeout):
        return [str(r.ok.key_expr) for r in self._session.liveliness().get(key_expr, timeout=timeout)
                if r.ok is not None]

    def _close_transport(self) -> None:
        _OPEN.discard(self)
        if os.getpid() == self._pid:  # a forked child must not touch the parent's session
            # everything is undeclared, so nothing new arrives: let the dispatcher finish what it holds
            # (a query handler's reply is sent after the handler returns) before the session goes
            self._inbox.put(None)
            if threading.current_thread() is not self._dispatcher:
                self._dispatcher.join(timeout=5.0)
            self._session.close()


class Router:
    """A Zenoh router running in this process (mode "router"; no zenohd binary needed)."""

    def __init__(self, config_file: str | Path | None = None, listen: list[str] | None = None,
                 connect: list[str] | None = None):
        conf = load_config(config_file, mode="router", listen=listen, connect=connect)
        self.listen = config_endpoints(conf, "listen")
        self.connect = config_endpoints(conf, "connect")
        self._session = _open_session(conf, f"router on {', '.join(self.listen) or '(no endpoint)'}")
        self._pid = os.getpid()
        self.zid = str(self._session.zid())

    def links(self) -> list[str]:
        """Zenoh ids of the routers this one is linked to (e.g. the cloud)."""
        return [str(z) for z in self._session.info.routers_zid()]

    def close(self) -> None:
        if self._session is not None and os.getpid() == self._pid:
            self._session.close()
        self._session = None

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@atexit.register
def _close_forgotten_sessions() -> None:
    """Safety net against the exit hang: close any ZenohBus the program forgot to close."""
    for bus in list(_OPEN):
        log.warning("closing a ZenohBus left open at exit (home %s, source %s)", bus.home, bus.source)
        try:
            bus.close()
        except Exception:
            pass
