"""SLaTe-PRO / STOT speed figures against the targets of issue 4.

- training time and peak memory: with --train, runs `hearth train` per household in a child
  process (wall clock, peak RSS of the child); otherwise reads them from the shipped checkpoints'
  training summaries (recorded when they were trained);
- per-prediction latency: one reference, all objects, 6-step rollout, one thread (median of many);
- evaluation time: all references of the 5 validation days (060–064), one availability.

  .venv/bin/python benchmarks/bench_model.py [--model slatepro] [--train] [--households ABC]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from hearth.data import load_days, load_household
from hearth.eval.metrics import f1
from hearth.eval.protocol import HEADLINE_WINDOW, evaluate
from hearth.model.neural import load_predictor

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "homer_plus"
CHECKPOINTS = ROOT / "hearth" / "model" / "checkpoints"


def train_child(model: str, household: str, data: Path, out: Path) -> tuple[float, float, Path]:
    """(wall seconds, peak RSS MiB) of `hearth train` in a child process."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "hearth.cli", "train", "--data", str(data), "--household", household,
                    "--model", model, "--out", str(out), "--quiet"], check=True)
    wall = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    summary = json.loads((out / f"{model}_{household}.json").read_text())
    peak = summary.get("peak_rss_mb_all_jobs", peak)  # seeds trained side by side: their peaks summed
    return wall, peak, out / f"{model}_{household}.pt"


def latency_ms(predictor, household, day, cold: bool = False, sweeps: int = 3) -> tuple[float, float]:
    """CPU ms (one thread) of one prediction as the predictor service makes them: one reference per
    tick, in order (the latents of earlier ticks cached), or `cold`: every call encodes its history
    afresh. `sweeps` passes over the day; returns (median of every call, median over ticks of each
    tick's fastest call). On this shared virtual machine a neighbour's load shows up as CPU time
    too, and only ever adds: the second figure is the cost with the least interference."""
    predictor.predict_day(household, day, np.array([50]))  # warm-up
    times = np.zeros((sweeps, 102))
    for s in range(sweeps):
        predictor.latents.clear()
        for i, r in enumerate(range(1, 103)):
            if cold:
                predictor.latents.clear()
            t = time.process_time()
            predictor.predict_day(household, day, np.array([r]))
            times[s, i] = time.process_time() - t
    return 1000 * float(np.median(times)), 1000 * float(np.median(times.min(0)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--model", default="slatepro", choices=["slatepro", "stot"])
    ap.add_argument("--households", default="ABC")
    ap.add_argument("--train", action="store_true", help="train afresh (minutes per household) instead of "
                    "reading the shipped checkpoints' training summaries")
    args = ap.parse_args()
    torch.set_num_threads(1)
    tmp = Path(tempfile.mkdtemp(prefix="bench_model_"))
    rows = []
    for h in args.households:
        folder = args.data / f"household{h}"
        household = load_household(folder)
        if args.train:
            wall, peak, path = train_child(args.model, h, args.data, tmp)
        else:
            path = CHECKPOINTS / f"{args.model}_{h}.pt"
            summary = json.loads(path.with_suffix(".json").read_text()) if path.with_suffix(".json").exists() else {}
            wall, peak = summary.get("seconds", float("nan")), summary.get("peak_rss_mb", float("nan"))
        predictor = load_predictor(path)
        days = load_days(folder, household, names=[f"{i:03d}" for i in range(60, 65)])
        (lat, lat_best), (cold, _) = (latency_ms(predictor, household, days[0]),
                                      latency_ms(predictor, household, days[0], cold=True, sweeps=1))
        start = time.perf_counter()
        ev = evaluate(predictor, household, days, 100, 0, keep=False)
        eval_s = time.perf_counter() - start
        rows.append((h, wall, peak, lat, lat_best, cold, eval_s, float(f1(ev.counts)[HEADLINE_WINDOW - 1])))
    print(f"{args.model}: targets — training ≤ 600 s wall, peak ≤ 2048 MiB, one prediction ≤ 10 ms, "
          f"a household's evaluation ≤ 30 s (here 5 validation days; the test set has 10)")
    print(f"{'household':>9} {'train s':>8} {'peak MiB':>9} {'predict ms':>11} {'(fastest) ms':>13} {'(cold) ms':>10} "
          f"{'eval 5 days s':>14} {'F1@30 100%':>11}")
    for h, wall, peak, lat, best, cold, ev, score in rows:
        print(f"{h:>9} {wall:8.0f} {peak:9.0f} {lat:11.2f} {best:13.2f} {cold:10.2f} {ev:14.2f} {score:11.3f}")
    print("predict ms: median CPU time of one reference per tick in order, as the predictor service calls it "
          "(earlier ticks' latents cached), three passes over day 060; fastest: the median over ticks of each "
          "tick's fastest pass (a neighbour's load on this virtual machine counts as CPU time too); cold: the "
          "history encoded afresh every call")
    print("(training figures " + ("measured now" if args.train else "from the checkpoints' summaries") + ")")


if __name__ == "__main__":
    main()
