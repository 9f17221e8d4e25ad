"""The demo's child processes: the router and every service, each a `hearth ...` process of its own.

- Children run in their own session, so a Ctrl-C in the terminal reaches only the demo, which then
  stops them in order (the recorder last, so that it records everyone's last messages); and each
  child gets SIGTERM from the kernel if the demo itself dies (Linux PR_SET_PDEATHSIG), so a killed
  demo leaves no orphans.
- A child that exits while it should be running is restarted (at most `max_restarts` times), with
  the same arguments: the predictor and executor keep their state in a state folder and rejoin where
  they left off. Every start, exit and restart is logged as an event for the report.
- Each child's output goes to `<log_dir>/<name>.log` (appended across restarts).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

log = logging.getLogger("hearth.demo")

PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:  # runs in the child between fork and exec
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


@dataclass
class Event:
    wall: float  # time.time()
    name: str
    what: str  # "started", "exited", "killed", "restarted", "stopped"
    detail: str = ""
    pid: int = 0


@dataclass
class Child:
    name: str
    args: list[str]
    restart: bool
    proc: subprocess.Popen | None = None
    started_wall: float = 0.0
    restarts: int = 0
    log_offset: int = 0
    instances: list[tuple[int, float, float | None, str]] = field(default_factory=list)  # pid, start, end, how

    @property
    def pid(self) -> int:
        return self.proc.pid if self.proc else 0

    def running(self) -> bool:
        return self.proc is not None and self.proc.poll() is None


class Supervisor:
    def __init__(self, log_dir: Path, max_restarts: int = 3, env: dict | None = None):
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.max_restarts = max_restarts
        self.env = {**os.environ, **(env or {})}
        self.children: dict[str, Child] = {}
        self.events: list[Event] = []
        self._stopping = False

    def log_path(self, name: str) -> Path:
        return self.log_dir / f"{name}.log"

    def _event(self, child: Child, what: str, detail: str = "") -> None:
        e = Event(time.time(), child.name, what, detail, child.pid)
        self.events.append(e)
        log.info("%s %s (pid %d) %s", child.name, what, child.pid, detail)

    def _spawn(self, child: Child) -> None:
        with open(self.log_path(child.name), "a") as out:
            child.log_offset = out.tell()  # the log is appended across restarts: this run's output starts here
            child.proc = subprocess.Popen([sys.executable, "-m", "hearth.cli", *child.args], stdout=out,
                                          stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=self.env,
                                          start_new_session=True, preexec_fn=_die_with_parent)
        child.started_wall = time.time()
        child.instances.append((child.proc.pid, child.started_wall, None, ""))

    def start(self, name: str, args: list[str], restart: bool = True) -> Child:
        """Start `hearth <args>` as child `name` (a name already used is replaced once it has stopped)."""
        old = self.children.get(name)
        if old is not None and old.running():
            raise RuntimeError(f"{name} is already running (pid {old.pid})")
        child = Child(name, list(args), restart)
        if old is not None:  # same name again (the simulator, day after day): keep its history
            child.instances, child.restarts = old.instances, old.restarts
        self.children[name] = child
        self._spawn(child)
        self._event(child, "started")
        return child

    def wait_for_log(self, name: str, text: str, timeout: float) -> None:
        """Until the child's log (since its latest start) contains `text`; RuntimeError on exit or timeout."""
        child = self.children[name]
        path, deadline = self.log_path(name), time.monotonic() + timeout
        start = child.log_offset
        while time.monotonic() < deadline:
            with open(path, errors="replace") as f:
                f.seek(start)
                if text in f.read():
                    return
            if not child.running():
                raise RuntimeError(f"{name} exited with {child.proc.returncode} before printing {text!r}; "
                                   f"see {path}:\n{self.tail(name)}")
            time.sleep(0.05)
        raise RuntimeError(f"{name} did not print {text!r} within {timeout:g} s; see {path}")

    def tail(self, name: str, lines: int = 15) -> str:
        try:
            return "".join(self.log_path(name).read_text(errors="replace").splitlines(True)[-lines:])
        except OSError:
            return ""

    def kill(self, name: str) -> None:
        """SIGKILL a child (fault injection): it dies as in a crash; poll() restarts it."""
        child = self.children[name]
        if child.running():
            self._event(child, "killed", "SIGKILL")
            child.proc.kill()

    def poll(self) -> list[str]:
        """Restart children that died while they should run; returns the names restarted."""
        restarted = []
        if self._stopping:
            return restarted
        for child in self.children.values():
            if child.proc is None or child.proc.poll() is None:
                continue
            if child.instances and child.instances[-1][2] is None:
                self._close_instance(child, f"exit {child.proc.returncode}")
                self._event(child, "exited", f"with {child.proc.returncode}")
            if not child.restart or child.restarts >= self.max_restarts:
                continue
            child.restarts += 1
            self._spawn(child)
            self._event(child, "restarted", f"restart {child.restarts} of at most {self.max_restarts}")
            restarted.append(child.name)
        return restarted

    def _close_instance(self, child: Child, how: str) -> None:
        pid, t0, _, _ = child.instances[-1]
        child.instances[-1] = (pid, t0, time.time(), how)

    def stop(self, name: str, timeout: float = 20.0) -> int | str:
        """SIGTERM and wait (SIGKILL after the timeout); the exit status, or "killed"."""
        child = self.children[name]
        child.restart = False
        if child.proc is None:
            return "never started"
        if child.proc.poll() is None:
            child.proc.send_signal(signal.SIGTERM)
        try:
            code: int | str = child.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            child.proc.kill()
            child.proc.wait(timeout=timeout)
            code = "killed"
        if child.instances and child.instances[-1][2] is None:
            self._close_instance(child, "stopped" if code == 0 else f"stopped ({code})")
            self._event(child, "stopped", f"exit {code}")
        return code

    def stop_many(self, names: list[str], timeout: float = 20.0) -> dict[str, int | str]:
        """Stop these children in this order; from now on nothing is restarted."""
        self._stopping = True
        return {n: self.stop(n, timeout) for n in names if n in self.children}

    def stop_all(self, timeout: float = 20.0) -> dict[str, int | str]:
        """Stop every child, the last started first."""
        return self.stop_many(list(reversed(list(self.children))), timeout)
