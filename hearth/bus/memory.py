"""InMemoryBus: the Bus semantics without a network, for unit tests of service logic and wiring.

Delivery is synchronous (publish returns after every matching callback ran), which makes tests
deterministic. Several buses on one InMemoryNetwork see each other, like sessions on one router.
Payloads still go through protobuf bytes, so encoding and decode failures behave as on Zenoh.
"""

from __future__ import annotations

import threading
from typing import Callable

from hearth.bus import keys
from hearth.bus.base import BusBase, RawReply, Sample


class _Entry:
    """A subscription, queryable, token or watch registered on the network; close() removes it."""

    def __init__(self, net: "InMemoryNetwork", kind: str, key: str, fn=None, on_close=None):
        self.net, self.kind, self.key, self.fn, self._on_close = net, kind, key, fn, on_close
        self.open = True

    def close(self) -> None:
        if self.open:
            self.open = False
            self.net._remove(self)
            if self._on_close:
                self._on_close()


class InMemoryNetwork:
    def __init__(self):
        self._lock = threading.RLock()
        self._entries: list[_Entry] = []

    def _add(self, e: _Entry) -> _Entry:
        with self._lock:
            self._entries.append(e)
        return e

    def _remove(self, e: _Entry) -> None:
        with self._lock:
            if e in self._entries:
                self._entries.remove(e)

    def _find(self, kind: str, match: Callable[[str], bool]) -> list[_Entry]:
        with self._lock:
            return [e for e in self._entries if e.kind == kind and match(e.key)]

    def _token_changed(self, key: str, alive: bool) -> None:
        for w in self._find("watch", lambda pattern: keys.matches(pattern, key)):
            w.fn(key, alive)


class _Publisher:
    def __init__(self, net: InMemoryNetwork, key: str, schema: str):
        self.net, self.key, self.schema = net, key, schema

    def put(self, payload: bytes) -> None:
        sample = Sample(self.key, bytes(payload), self.schema)
        for sub in self.net._find("sub", lambda pattern: keys.matches(pattern, self.key)):
            sub.fn(sample)

    def matched(self) -> bool:
        return bool(self.net._find("sub", lambda pattern: keys.matches(pattern, self.key)))

    def close(self) -> None:
        pass


class InMemoryBus(BusBase):
    def __init__(self, home: str = "test", source: str = "test", network: InMemoryNetwork | None = None):
        super().__init__(home, source)
        self.network = network or InMemoryNetwork()

    def _raw_publisher(self, key, schema, lossless):
        return _Publisher(self.network, key, schema)

    def _raw_subscribe(self, key_expr, callback):
        return self.network._add(_Entry(self.network, "sub", key_expr, callback))

    def _raw_queryable(self, key, callback):
        return self.network._add(_Entry(self.network, "queryable", key, callback))

    def _raw_get(self, key, payload, schema, timeout):
        replies = []
        sample = Sample(key, bytes(payload), schema)
        for q in self.network._find("queryable", lambda k: keys.matches(k, key) or keys.matches(key, k)):
            try:
                data, reply_schema = q.fn(sample)
                replies.append(RawReply(q.key, data, reply_schema, error=False))
            except Exception as e:
                replies.append(RawReply(q.key, str(e).encode(), None, error=True))
        return replies

    def _raw_token(self, key):
        entry = _Entry(self.network, "token", key, on_close=lambda: self.network._token_changed(key, False))
        self.network._add(entry)
        self.network._token_changed(key, True)
        return entry

    def _raw_watch(self, key_expr, callback, history):
        entry = self.network._add(_Entry(self.network, "watch", key_expr, callback))
        if history:
            for t in self.network._find("token", lambda k: keys.matches(key_expr, k)):
                callback(t.key, True)
        return entry

    def _raw_alive(self, key_expr, timeout):
        return [t.key for t in self.network._find("token", lambda k: keys.matches(key_expr, k))]

    def _close_transport(self) -> None:
        pass
