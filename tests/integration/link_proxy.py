"""A TCP relay standing for the hub-cloud WAN link, so a test can cut it and restore it.

    with LinkProxy(target_port) as link:      # listens on link.endpoint (tcp/127.0.0.1:<port>)
        link.cut()                            # every relayed connection closed, new ones refused
        link.cut(silent=True)                 # nothing read or relayed, connections kept (a black hole)
        link.restore()

It relays bytes and nothing else, so TLS runs end to end through it.
"""

from __future__ import annotations

import select
import socket
import threading


class LinkProxy:
    def __init__(self, target_port: int, target_host: str = "127.0.0.1"):
        self.target = (target_host, target_port)
        self._server = socket.socket()
        self._server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._server.bind(("127.0.0.1", 0))
        self._server.listen(16)
        self._server.settimeout(0.1)
        self.port = self._server.getsockname()[1]
        self.endpoint = f"tcp/127.0.0.1:{self.port}"
        self._lock = threading.Lock()
        self._pairs: list[tuple[socket.socket, socket.socket]] = []
        self._up, self._silent, self._stop = True, False, threading.Event()
        self.connections = 0  # accepted while up (a reconnect shows here)
        self._threads = [threading.Thread(target=self._accept, daemon=True)]
        self._threads[0].start()

    @property
    def tls_endpoint(self) -> str:
        return f"tls/localhost:{self.port}"

    def _accept(self) -> None:
        while not self._stop.is_set():
            try:
                client, _ = self._server.accept()
            except (socket.timeout, OSError):
                continue
            if not self._up:
                client.close()
                continue
            try:
                upstream = socket.create_connection(self.target, timeout=2)
            except OSError:
                client.close()
                continue
            with self._lock:
                self._pairs.append((client, upstream))
                self.connections += 1
            t = threading.Thread(target=self._relay, args=(client, upstream), daemon=True)
            t.start()

    def _relay(self, a: socket.socket, b: socket.socket) -> None:
        peer = {a: b, b: a}
        try:
            while not self._stop.is_set():
                if self._silent:  # read nothing: buffers fill and TCP stalls the senders, as a dead WAN does
                    if not self._pair_open(a, b):
                        return
                    self._stop.wait(0.05)
                    continue
                ready, _, _ = select.select([a, b], [], [], 0.1)
                for s in ready:
                    data = s.recv(65536)
                    if not data:
                        return
                    peer[s].sendall(data)
        except (OSError, ValueError):  # closed under us by cut(): ValueError from select on fd -1
            pass
        finally:
            self._close_pair(a, b)

    def _pair_open(self, a, b) -> bool:
        with self._lock:
            return (a, b) in self._pairs

    def _close_pair(self, a, b) -> None:
        with self._lock:
            if (a, b) in self._pairs:
                self._pairs.remove((a, b))
        for s in (a, b):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            s.close()

    def cut(self, silent: bool = False) -> None:
        """Down. silent=False: connections reset (both ends notice at once). silent=True: nothing
        is relayed or even read, the sockets stay open and TCP backs up into the senders (a dead WAN
        path: noticed only when zenoh's lease runs out)."""
        self._up = False
        if silent:
            self._silent = True
            return
        with self._lock:
            pairs = list(self._pairs)
        for a, b in pairs:
            self._close_pair(a, b)

    def restore(self) -> None:
        if self._silent:  # a black-holed connection is broken for good: drop it, zenoh redials
            self._silent = False
            self.cut()
        self._up = True

    def close(self) -> None:
        self._stop.set()
        self.cut()
        self._server.close()
        for t in self._threads:
            t.join(timeout=2)

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()
