"""Shared fixtures: a real Zenoh router on 127.0.0.1 and `hearth ...` child processes, started the
way a user starts them (`python -m hearth.cli ...`), always stopped at the end.

    def test_a(zenoh_router):                  # one router per test module
        with ZenohBus("t", "me", router=zenoh_router.endpoint) as bus: ...

    def test_b(zenoh_router, hearth_process):  # children killed/stopped after the test
        svc = hearth_process(["run", "activity", "--router", zenoh_router.endpoint, "--home", "t"])
        svc.wait_for("ready")                  # AssertionError with its output after a timeout
        svc.kill(); svc.stop()

    def test_d(wait_until):                    # wait_until(lambda: ..., timeout=5) -> bool
        assert wait_until(lambda: len(got) == 10, 5)

    def test_c(router_factory):                # a router of your own (e.g. to stop it mid-test)
        r = router_factory(); ...; r.stop()
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class HearthProcess:
    """A `python -m hearth.cli <args>` child; its merged output is collected on a thread."""

    def __init__(self, args: list[str], env: dict | None = None):
        self.args = args
        self.proc = subprocess.Popen([sys.executable, "-m", "hearth.cli", *args], stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, env={**os.environ, **(env or {})})
        self.lines: list[str] = []
        self._cond = threading.Condition()
        self._pump = threading.Thread(target=self._read, daemon=True)
        self._pump.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            with self._cond:
                self.lines.append(line)
                self._cond.notify_all()
        with self._cond:
            self._cond.notify_all()

    @property
    def output(self) -> str:
        with self._cond:
            return "".join(self.lines)

    def wait_for(self, text: str, timeout: float = 20.0) -> None:
        deadline = time.monotonic() + timeout
        with self._cond:
            while not any(text in line for line in self.lines):
                left = deadline - time.monotonic()
                if left <= 0 or (self.proc.poll() is not None and not self._pump.is_alive()):
                    raise AssertionError(f"hearth {' '.join(self.args)} did not print {text!r} within "
                                         f"{timeout} s (exit {self.proc.poll()}):\n{''.join(self.lines)[-3000:]}")
                self._cond.wait(min(left, 0.2))

    def stop(self, timeout: float = 15.0) -> int:
        """SIGTERM and wait (SIGKILL after the timeout); the exit status, negative for a signal."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=timeout)
        self._pump.join(timeout=5)
        return self.proc.returncode

    def kill(self) -> None:
        """SIGKILL: the process dies without closing anything (as in a crash)."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=15)


class RouterProcess(HearthProcess):
    def __init__(self, extra: list[str] | None = None):
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        super().__init__(["router", "--config", "deploy/zenoh/hub.json5", "--listen", self.endpoint,
                          "--no-connect", *(extra or [])])
        try:
            self.wait_for("router ready")
        except BaseException:
            self.stop()
            raise


def _wait_until(cond, timeout: float = 10.0, poll: float = 0.01) -> bool:
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            return False
        time.sleep(poll)
    return True


@pytest.fixture
def wait_until():
    """wait_until(cond, timeout=10.0) -> bool: poll cond() until true or the timeout passes."""
    return _wait_until


@pytest.fixture
def hearth_process():
    """Factory: hearth_process(args) -> HearthProcess; every one is stopped after the test."""
    started: list[HearthProcess] = []

    def spawn(args: list[str], env: dict | None = None) -> HearthProcess:
        p = HearthProcess(args, env)
        started.append(p)
        return p

    yield spawn
    for p in reversed(started):
        p.stop()


@pytest.fixture
def router_factory():
    """Factory: router_factory() -> RouterProcess on a free loopback port; stopped after the test."""
    started: list[RouterProcess] = []

    def start(extra: list[str] | None = None) -> RouterProcess:
        r = RouterProcess(extra)
        started.append(r)
        return r

    yield start
    for r in started:
        r.stop()


@pytest.fixture(scope="module")
def zenoh_router():
    """A real router shared by the tests of one module; .endpoint is tcp/127.0.0.1:<port>."""
    r = RouterProcess()
    try:
        yield r
    finally:
        r.stop()
