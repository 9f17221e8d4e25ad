"""The default `hearth demo`, timed, with its targets checked (issue 8).

    .venv/bin/python benchmarks/bench_demo.py                    # the default run (`make demo`)
    .venv/bin/python benchmarks/bench_demo.py --cores 2          # pinned to 2 CPU cores (taskset)
    .venv/bin/python benchmarks/bench_demo.py -- --assist-days 3 --household A   # any demo flags after --

Targets: the whole run (start to report) in <= 5 minutes on 2 cores; a non-trivial report (the robot
had objects ready in time more often than it made needless or late fetches); every message of the run recorded
(per process, against what it published). Prints wall and CPU time (all processes), the machine's
load, the report's figures and PASS/FAIL per target. The pipeline latency target (observation ->
prediction -> task <= 50 ms p99) is benchmarks/bench_pipeline.py's; the demo's own figures for it
(recorder receive times) are printed for reference.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_S = 300.0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--cores", type=int, default=0, help="pin the demo and all its processes to this many cores "
                                                        "(taskset -c 0..N-1; 0 = no pinning)")
    p.add_argument("--out", default="", help="demo output folder (default: a temporary one, removed after)")
    p.add_argument("demo_args", nargs="*", help="extra `hearth demo` flags (after --)")
    args = p.parse_args()
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="bench_demo_"))
    cmd = [sys.executable, "-m", "hearth.cli", "demo", "--out", str(out), *args.demo_args]
    if args.cores:
        if not shutil.which("taskset"):
            print("taskset not found: cannot pin cores", file=sys.stderr)
            return 2
        cmd = ["taskset", "-c", f"0-{args.cores - 1}", *cmd]
    load0 = os.getloadavg()
    t0 = time.monotonic()
    code = subprocess.call(cmd, cwd=ROOT, env={**os.environ, "COLUMNS": os.environ.get("COLUMNS", "120")})
    wall = time.monotonic() - t0
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    load1 = os.getloadavg()
    report_path = out / "latest" / "report.json"
    if code != 0 or not report_path.exists():
        print(f"hearth demo exited with {code}; no report at {report_path}")
        return 1
    r = json.loads(report_path.read_text())
    days = r["days"]
    in_time = sum(d["in_time"] for d in days)
    in_the_way = sum(d["needless"] + d["late"] for d in days)  # as the demo's verdict: needless or late
    lost = {f"{m['process']}:{m['pid']}": m["lost"] for m in r["messages"]}
    print()
    print(f"bench_demo: household {r['household']}, model {r['model']}, {r['observe_days']} days observed, "
          f"{r['assist_days']} assisted, speed {r['speed']}, cores {args.cores or os.cpu_count()} "
          f"(machine has {os.cpu_count()})")
    print(f"  wall {wall:.1f} s; CPU of all processes {ru.ru_utime + ru.ru_stime:.1f} s; load average "
          f"{load0[0]:.1f} before, {load1[0]:.1f} after")
    print("  phases: " + ", ".join(f"{k} {v:.1f} s" for k, v in r["timing_s"].items()))
    for d in days:
        print(f"  {d['label']}: {d['predictions']} predictions, 30-min F1 {d['f1_30']:.2f}; tasks {d['tasks_done']} "
              f"done; fetches in time {d['in_time']}, late {d['late']}, needless {d['needless']}, failed "
              f"{d['failed']}; returns {d['returns_done']}; questions {d['questions']}; prediction compute p99 "
              f"{d['predict_ms_p99']:.1f} ms, graph->prediction p99 {d['graph_to_prediction_ms_p99']:.1f} ms, "
              f"graph->task p99 {d['graph_to_task_ms_p99']:.1f} ms")
    print(f"  messages: " + ", ".join(f"{m['process']} {m['recorded']}/{m['published']}" for m in r["messages"]))
    checks = {
        f"run <= {TARGET_S:.0f} s": wall <= TARGET_S,
        f"robot in time more often than in the way ({in_time} vs {in_the_way} needless or late)": in_time > in_the_way,
        "no message lost": all(v == 0 for v in lost.values()),
    }
    for name, ok in checks.items():
        print(f"  {'PASS' if ok else 'FAIL'}  {name}")
    if not args.out:
        shutil.rmtree(out, ignore_errors=True)
    return 0 if all(checks.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
