"""Starting `hearth ...` commands as child processes (demo, benchmarks, tools), and free ports."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def spawn_hearth(args: list[str], **popen) -> subprocess.Popen:
    """`python -m hearth.cli <args>`, by default with stdout+stderr merged into proc.stdout (text).
    Read that pipe, or pass stdout=... (a file, DEVNULL): a full pipe blocks the child."""
    popen = {"stdout": subprocess.PIPE, "stderr": subprocess.STDOUT, "text": True, **popen}
    return subprocess.Popen([sys.executable, "-m", "hearth.cli", *args], **popen)


def wait_for_line(proc: subprocess.Popen, text: str, timeout: float) -> None:
    """Read proc.stdout until a line contains `text`; RuntimeError on timeout or exit.
    (A line that never ends blocks readline: use it for processes that print whole lines.)"""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if text in line:
            return
        if not line and proc.poll() is not None:
            break
    raise RuntimeError(f"{' '.join(map(str, proc.args))} did not print {text!r} within {timeout:g} s "
                       f"(exit {proc.poll()})")


def stop(proc: subprocess.Popen, timeout: float = 15.0) -> int | str:
    """SIGTERM and wait; SIGKILL after the timeout. The exit status, or "killed"."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=timeout)
        return "killed"
