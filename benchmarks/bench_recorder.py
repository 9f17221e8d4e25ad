"""How fast the recorder writes 1 KB messages, and whether it loses any behind a real router.

Three figures, each over --n messages of a ~1 KB hearth.v1.SceneGraph:
  writer     McapFileWriter.write() alone (raw bytes + Header stamp read), per compression
  recorder   the recorder service's path without a network: submit() from a producer thread,
             queue, writer thread, zstd, 64 KiB chunks; time until the last message is written
  e2e        `hearth router` + `hearth run recorder` as separate processes on loopback, this
             process publishing at full speed (lossless); time from the first publish until the
             recorder's health says all were written; then the file is read back and counted

  .venv/bin/python benchmarks/bench_recorder.py            # all three, 100k messages
  .venv/bin/python benchmarks/bench_recorder.py --n 20000 --skip-e2e
Target (issue 8): >= 20 k msg/s through the recorder path, none lost end to end.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import threading
import time
from pathlib import Path

from hearth.msgs import Header, Relation, SceneGraph
from hearth.recording import McapFileWriter, Recording, SessionInfo, WriterConfig, verify

KEY = "hearth/bench/mapping/scene_graph"
SCHEMA = "hearth.v1.SceneGraph"


def one_kb_graph() -> SceneGraph:
    g = SceneGraph(header=Header(stamp_ns=1_772_438_400 * 10**9, seq=1, source="mapping", home_id="bench"))
    i = 0
    while g.ByteSize() < 1000:
        g.relations.append(Relation(object=f"coffee_mug_{i}", parent="kitchen_counter_1", confidence=0.9,
                                    last_seen_ns=123456789))
        i += 1
    return g


def bench_writer(n: int, tmp: Path) -> None:
    data = one_kb_graph().SerializeToString()
    for comp in ("zstd", "lz4", "none"):
        path = tmp / f"writer_{comp}.mcap"
        w = McapFileWriter(path, WriterConfig(compression=comp))
        t = time.perf_counter()
        for _ in range(n):
            w.write(KEY, data, SCHEMA)
        w.close()
        dt = time.perf_counter() - t
        print(f"writer   {comp:5s} {n / dt:9,.0f} msg/s  ({len(data)} B messages, {path.stat().st_size / n:.0f} B/msg on disk)")


def bench_recorder_path(n: int, tmp: Path) -> None:
    from services.recorder.logic import Recorder

    g = one_kb_graph()
    payloads = []
    for i in range(n):
        g.header.seq = i + 1
        payloads.append(g.SerializeToString())
    rec = Recorder(tmp / "path", SessionInfo("bench"), WriterConfig())
    t = time.perf_counter()
    for p in payloads:
        rec.submit(KEY, p, SCHEMA)
    submitted = time.perf_counter() - t
    rec.close()
    dt = time.perf_counter() - t
    s = rec.stats
    print(f"recorder path    {n / dt:9,.0f} msg/s  (submit {n / submitted:,.0f}/s; written {s.written}/{s.received}, "
          f"seq gaps {s.seq_gaps}, queue peak {s.queue_peak})")


def bench_e2e(n: int, tmp: Path) -> None:
    from hearth.bus import ZenohBus, keys
    from hearth.msgs import ServiceHealth
    from hearth.runtime.processes import free_port, spawn_hearth, stop, wait_for_line

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    out = tmp / "e2e"
    procs = []
    try:
        procs.append(spawn_hearth(["router", "--listen", endpoint, "--no-connect", "--log-level", "WARNING"]))
        wait_for_line(procs[-1], "router ready", 30)
        procs.append(spawn_hearth(["run", "recorder", "--router", endpoint, "--home", "bench", "--out-dir", str(out),
                             "--health-period-s", "0.25"]))
        wait_for_line(procs[-1], "recorder ready", 30)
        # keep draining the children's output so they never block on a full pipe
        for p in procs:
            threading.Thread(target=lambda p=p: [None for _ in p.stdout], daemon=True).start()
        written = [0]
        done = threading.Event()
        with ZenohBus("bench", "mapping", router=endpoint) as bus:
            def on_health(_key, h: ServiceHealth) -> None:
                written[0] = h.counters["written"]
                if written[0] >= n:
                    done.set()

            bus.subscribe(keys.health("bench", "recorder"), ServiceHealth, on_health)
            pub = bus.publisher(KEY, SceneGraph)
            assert pub.wait_for_subscribers(10), "recorder subscription not seen"
            g = one_kb_graph()
            t = time.perf_counter()
            for _ in range(n):
                pub.put(g)
            published_s = time.perf_counter() - t
            if not done.wait(120):
                print(f"e2e: recorder wrote only {written[0]} of {n} within 120 s after publishing")
            dt = time.perf_counter() - t
        stop(procs[1], 60)  # SIGTERM: the recorder closes its file
        files = sorted(out.glob("*.mcap"))
        recorded = sum(1 for m in Recording(files).messages(key=KEY, decode=False))
        seqs_ok = all(verify(f).ok for f in files)
        print(f"e2e              {n / dt:9,.0f} msg/s  (publisher {n / published_s:,.0f}/s; "
              f"recorded {recorded}/{n} published, lost {n - recorded}; files verify: {seqs_ok})")
    finally:
        for p in reversed(procs):
            stop(p)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=100_000, help="messages per figure (default: %(default)s)")
    ap.add_argument("--skip-e2e", action="store_true", help="no router (writer and recorder path only)")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_recorder_"))
    try:
        bench_writer(args.n, tmp)
        bench_recorder_path(args.n, tmp)
        if not args.skip_e2e:
            bench_e2e(args.n, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
