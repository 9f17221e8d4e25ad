"""`hearth demo` (placeholder until the full demo of issue 8): router + services as separate
processes, shown alive through liveliness and their health counters, then stopped cleanly.

    hearth demo                       # router on a free loopback port, the activity service
    hearth demo --services activity --ticks 12
"""

from __future__ import annotations

import argparse
import signal
import socket
import subprocess
import sys
import time

from rich.console import Console
from rich.table import Table

from hearth.runtime import registry


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hearth demo", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--services", default="activity", help="comma-separated services to start (default: %(default)s)")
    p.add_argument("--ticks", type=int, default=6, help="household ticks to drive through the system (default: %(default)s)")
    p.add_argument("--home", default="demo", help="home id (default: %(default)s)")
    p.add_argument("--port", type=int, default=0, help="router port on 127.0.0.1 (default: a free one)")
    return p


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _spawn(args: list[str]) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "hearth.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def _wait_for_line(proc: subprocess.Popen, text: str, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if text in line:
            return
        if not line and proc.poll() is not None:
            break
    raise RuntimeError(f"process {proc.args} did not print {text!r} within {timeout:g} s")


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    from hearth.bus import ZenohBus, keys
    from hearth.msgs import Clock, RawActivityLabel, ServiceHealth

    console = Console()
    services = [s.strip() for s in args.services.split(",") if s.strip()]
    unknown = [s for s in services if s not in registry.available()]
    if unknown:
        console.print(f"[red]unknown services {unknown}; available: {registry.available()}")
        return 2
    endpoint = f"tcp/127.0.0.1:{args.port or free_port()}"
    procs: dict[str, subprocess.Popen] = {}
    try:
        procs["router"] = _spawn(["router", "--listen", endpoint, "--no-connect"])
        _wait_for_line(procs["router"], "router ready", 15)
        console.print(f"router up on {endpoint}")
        for s in services:
            procs[s] = _spawn(["run", s, "--router", endpoint, "--home", args.home, "--health-period-s", "0.5"])
        health: dict[str, ServiceHealth] = {}
        with ZenohBus(args.home, "demo", router=endpoint) as bus:
            bus.subscribe(keys.health_any(args.home), ServiceHealth, lambda k, m: health.__setitem__(m.service, m))
            wanted = {keys.alive(args.home, s) for s in services}
            deadline = time.monotonic() + 30
            while not wanted <= bus.alive(keys.alive_any(args.home)) and time.monotonic() < deadline:
                time.sleep(0.2)
            alive = bus.alive(keys.alive_any(args.home))
            console.print(f"alive: {sorted(alive)}")
            # A stand-in recogniser and clock, so the counters show traffic.
            for key, msg_type in ((keys.raw_activity(args.home, "standin"), RawActivityLabel),
                                  (keys.clock(args.home), Clock)):
                bus.publisher(key, msg_type).wait_for_subscribers(5.0)
            labels = ["breakfast", "breakfast", "Reading", "breakfast", "watching tv", "nap"]
            for t in range(args.ticks):
                bus.publish(keys.raw_activity(args.home, "standin"),
                            RawActivityLabel(label=labels[t % len(labels)], confidence=0.9))
                bus.publish(keys.clock(args.home), Clock(tick=t, minute_of_day=360 + 10 * t))
                time.sleep(0.1)
            time.sleep(1.2)
        table = Table(title=f"services of home {args.home!r}")
        for col in ("service", "alive", "status", "received", "published", "bad", "counters"):
            table.add_column(col)
        for s in services:
            h = health.get(s)
            table.add_row(s, "yes" if keys.alive(args.home, s) in alive else "NO",
                          ServiceHealth.DESCRIPTOR.fields_by_name["status"].enum_type.values_by_number[h.status].name
                          .removeprefix("HEALTH_STATUS_") if h else "-",
                          str(h.received if h else "-"), str(h.published if h else "-"),
                          str(h.bad_messages if h else "-"),
                          ", ".join(f"{k}={v}" for k, v in sorted(h.counters.items())) if h else "-")
        console.print(table)
        ok = all(keys.alive(args.home, s) in alive for s in services)
    finally:
        for name, p in reversed(list(procs.items())):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        codes = {}
        for name, p in procs.items():
            try:
                codes[name] = p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                codes[name] = "killed"
    console.print(f"stopped: {codes}")
    return 0 if ok and all(c == 0 for c in codes.values()) else 1
