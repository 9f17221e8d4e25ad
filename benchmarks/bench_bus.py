"""Round-trip latency and throughput of protobuf messages through a real router, between processes.

    .venv/bin/python benchmarks/bench_bus.py [--sizes 64,1024,16384] [--rtt-n 2000] [--tput-n 50000]

Three processes: a `hearth router` on a free loopback port, an echo peer (decodes each message
and publishes it back, like a service would), and this one. Latency: one message in flight at a
time, ping -> echo -> pong, median and p99 over --rtt-n; also request/reply through a queryable.
Throughput: --tput-n messages published back to back (lossless, CongestionControl.BLOCK), counted
and decoded by the peer; rate = messages / time until the peer reports the last one.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import threading
import time

import numpy as np

from hearth.bus import ZenohBus, keys
from hearth.msgs import CameraFrame, Clock
from hearth.runtime.processes import free_port, spawn_hearth, stop, wait_for_line

HOME = "bench"
PING, PONG = keys.topic(HOME, "bench", "ping"), keys.topic(HOME, "echo", "pong")
FLOOD, DONE = keys.topic(HOME, "bench", "flood"), keys.topic(HOME, "echo", "done")
QUERY = keys.topic(HOME, "echo", "query")


def echo(router: str) -> int:
    """The peer process: echo pings, answer queries, count floods and report each completed batch."""
    stop_evt = threading.Event()
    import signal
    signal.signal(signal.SIGTERM, lambda *_: stop_evt.set())
    with ZenohBus(HOME, "echo", router=router) as bus:
        pong, done = bus.publisher(PONG, CameraFrame), bus.publisher(DONE, Clock)
        count = {"n": 0, "want": 0}

        def on_flood(key, msg: CameraFrame):
            if msg.header.stamp_ns < 0:  # a batch header: how many to expect
                count["n"], count["want"] = 0, -msg.header.stamp_ns
                return
            count["n"] += 1
            if count["n"] == count["want"]:
                done.put(Clock(tick=count["n"]))

        bus.subscribe(PING, CameraFrame, lambda k, m: pong.put(m))
        bus.subscribe(FLOOD, CameraFrame, on_flood)
        bus.serve(QUERY, CameraFrame, lambda m: m)
        print("echo ready", flush=True)
        stop_evt.wait(600)
    return 0


def frame(size: int) -> CameraFrame:
    return CameraFrame(image=b"\x5a" * size, image_format="raw")


def rtt(bus: ZenohBus, size: int, n: int) -> np.ndarray:
    got = threading.Event()
    bus.subscribe(PONG, CameraFrame, lambda k, m: got.set())
    ping = bus.publisher(PING, CameraFrame)
    ping.wait_for_subscribers(10)
    msg, out = frame(size), []
    for i in range(n + 50):  # the first 50 warm up
        got.clear()
        t = time.perf_counter_ns()
        ping.put(msg)
        if not got.wait(5):
            raise RuntimeError(f"no pong for ping {i}")
        if i >= 50:
            out.append(time.perf_counter_ns() - t)
    return np.array(out) / 1e6


def query_rtt(bus: ZenohBus, size: int, n: int) -> np.ndarray:
    msg, out = frame(size), []
    for i in range(n + 20):
        t = time.perf_counter_ns()
        bus.request(QUERY, msg, CameraFrame, timeout=5)
        if i >= 20:
            out.append(time.perf_counter_ns() - t)
    return np.array(out) / 1e6


def throughput(bus: ZenohBus, size: int, n: int) -> float:
    done = threading.Event()
    bus.subscribe(DONE, Clock, lambda k, m: done.set() if m.tick == n else None)
    flood = bus.publisher(FLOOD, CameraFrame)
    flood.wait_for_subscribers(10)
    header = CameraFrame()
    header.header.stamp_ns = -n
    flood.put(header)
    time.sleep(0.2)
    msg = frame(size)
    t = time.perf_counter()
    for _ in range(n):
        flood.put(msg)
    if not done.wait(120):
        raise RuntimeError("the peer did not receive every message (lossless topic lost some?)")
    return n / (time.perf_counter() - t)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sizes", default="64,1024,16384", help="payload sizes in bytes (default: %(default)s)")
    p.add_argument("--rtt-n", type=int, default=2000, help="round trips per size (default: %(default)s)")
    p.add_argument("--tput-n", type=int, default=50000, help="messages per throughput run (default: %(default)s)")
    p.add_argument("--role", default="main", help=argparse.SUPPRESS)
    p.add_argument("--router", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.role == "echo":
        return echo(args.router)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = spawn_hearth(["router", "--listen", endpoint, "--no-connect", "--log-level", "WARNING"])
    peer = None
    try:
        wait_for_line(router, "router ready", 20)
        peer = subprocess.Popen([sys.executable, __file__, "--role", "echo", "--router", endpoint],
                                stdout=subprocess.PIPE, text=True)
        wait_for_line(peer, "echo ready", 20)
        print(f"router {endpoint}; 3 processes (router, echo peer, this); protobuf CameraFrame payloads")
        print(f"{'size':>7} {'pub/sub RTT median':>19} {'p99':>8} {'query RTT median':>17} {'p99':>8} "
              f"{'throughput':>14} {'MB/s':>7}")
        for size in [int(s) for s in args.sizes.split(",")]:
            with ZenohBus(HOME, "bench", router=endpoint) as bus:
                r = rtt(bus, size, args.rtt_n)
                q = query_rtt(bus, size, max(args.rtt_n // 2, 1))
                n = args.tput_n if size <= 4096 else max(args.tput_n // 5, 1)
                tput = throughput(bus, size, n)
            print(f"{size:>6}B {np.median(r):>16.3f} ms {np.percentile(r, 99):>5.3f} ms "
                  f"{np.median(q):>14.3f} ms {np.percentile(q, 99):>5.3f} ms "
                  f"{tput:>10,.0f} msg/s {tput * size / 1e6:>7.1f}", flush=True)
    finally:
        if peer is not None:
            stop(peer)
        stop(router)
    return 0


if __name__ == "__main__":
    sys.exit(main())
