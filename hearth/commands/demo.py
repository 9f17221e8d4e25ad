"""`hearth demo` (placeholder until the full demo of issue 8): router + services as separate
processes, shown alive through liveliness and their health counters, then stopped cleanly.

    hearth demo                       # router on a free loopback port, the activity service
    hearth demo --services activity --ticks 12
"""

from __future__ import annotations

import argparse
import subprocess
import time

from rich.console import Console
from rich.table import Table

from hearth.runtime import registry
from hearth.runtime.processes import free_port, spawn_hearth, stop, wait_for_line


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hearth demo", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--services", default="activity", help="comma-separated services to start (default: %(default)s)")
    p.add_argument("--ticks", type=int, default=6, help="household ticks to drive through the system (default: %(default)s)")
    p.add_argument("--home", default="demo", help="home id (default: %(default)s)")
    p.add_argument("--quiet", action="store_true", help="hide the services' log lines")
    p.add_argument("--port", type=int, default=0, help="router port on 127.0.0.1 (default: a free one)")
    return p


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
        procs["router"] = spawn_hearth(["router", "--listen", endpoint, "--no-connect"])
        wait_for_line(procs["router"], "router ready", 15)
        console.print(f"router up on {endpoint}")
        for s in services:
            procs[s] = spawn_hearth(["run", s, "--router", endpoint, "--home", args.home, "--health-period-s", "0.5"],
                                    stdout=subprocess.DEVNULL if args.quiet else None)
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
        codes = {name: stop(p) for name, p in reversed(list(procs.items()))}
    console.print(f"stopped: {codes}")
    return 0 if ok and all(c == 0 for c in codes.values()) else 1
