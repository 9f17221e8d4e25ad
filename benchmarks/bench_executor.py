"""The executor's threshold, chosen by a stated rule on observed days (never on the days it is judged on).

Rule: a needless fetch costs about what an in-time fetch saves (one robot trip there and an undo
trip back, against one trip of the resident's saved), so the threshold is the one that maximises
in-time minus needless fetches (net help) on held-out *observed* days: the model is fitted on the
first observed days, the executor (services/executor/offline.py: predictor and executor logic,
an instant robot, the recorded resident) learns where things live on the next `--warmup` days and
is scored on the last `--score` days. The demo's assistance days are not used.

    .venv/bin/python benchmarks/bench_executor.py                       # built-in household, demo's 30 days
    .venv/bin/python benchmarks/bench_executor.py --household A         # HOMER+ A: training days 000-059
    .venv/bin/python benchmarks/bench_executor.py --hysteresis 0,0.15,0.3

A fetch is *in time* when the resident's next move of the object (within the hour) goes to the very
place it was fetched to, else *needless*.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from hearth.data import load_days, load_household
from hearth.model import build
from services.executor.logic import RETURN, ExecutorConfig
from services.executor.offline import helped, live_days


def observed_days(args):
    if args.household == "builtin":
        from hearth.data.generator import RoutineGenerator, load_definition, start_time_stats

        d = load_definition()
        gen = RoutineGenerator(d, seed=args.seed)
        days = [gen.day(k).day for k in range(args.observe_days)]
        return start_time_stats(d.household, days), days
    folder = Path(args.data) / f"household{args.household.upper()}"
    h = load_household(folder)
    return h, load_days(folder, h)[:60][-args.observe_days:]  # the demo observes the last training days


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--household", default="builtin", help="builtin, or A/B/C (HOMER+ in --data)")
    p.add_argument("--data", default="../shared/homer_plus", help="folder with householdA/B/C")
    p.add_argument("--observe-days", type=int, default=30, help="observed days, as `hearth demo --observe-days`")
    p.add_argument("--score", type=int, default=5, help="last observed days to score on (not fitted on)")
    p.add_argument("--warmup", type=int, default=3, help="days before them the executor learns places on")
    p.add_argument("--seed", type=int, default=0, help="built-in day generator seed (as the demo's)")
    p.add_argument("--model", default="lookup", help="predictor by registry name")
    p.add_argument("--lead-window", type=int, default=3, help="as `hearth demo --lead-window`")
    p.add_argument("--thresholds", default="0.3,0.4,0.5,0.6,0.7,0.8,0.9", help="comma-separated grid")
    p.add_argument("--hysteresis", default="0.15", help="comma-separated grid (each below the threshold)")
    args = p.parse_args(argv)
    h, days = observed_days(args)
    n_fit = len(days) - args.score
    if n_fit < 1 or args.warmup > n_fit:
        p.error(f"{len(days)} observed days cannot give {args.score} to score after {args.warmup} warm-up days")
    t0 = time.perf_counter()
    model = build(args.model)
    model.fit(h, days[:n_fit], days[n_fit:n_fit + 1])
    lived = days[n_fit - args.warmup:]
    print(f"executor threshold on observed days: household {args.household}, {args.model} fitted on "
          f"{n_fit} days, executor warm-up {args.warmup} days, scored on the last {args.score}, "
          f"lead window {args.lead_window}")
    print(f"  {'threshold':>9s} {'hysteresis':>10s} {'in time':>8s} {'needless':>8s} {'net':>5s} {'returns':>7s}")
    best = None
    for hy in (float(x) for x in args.hysteresis.split(",")):
        for th in (float(x) for x in args.thresholds.split(",")):
            cfg = ExecutorConfig(threshold=th, hysteresis=min(hy, th - 0.01), lead_window=args.lead_window)
            log, _ = live_days(h, model, lived, cfg)
            scored = [e for e in log if e[0] >= args.warmup]
            good, bad = helped(h, lived, scored)
            returns = sum(t.action == RETURN for _, _, t, _ in scored)
            print(f"  {th:9.2f} {cfg.hysteresis:10.2f} {good:8d} {bad:8d} {good - bad:5d} {returns:7d}")
            key = (good - bad, -returns, cfg.hysteresis)  # ties: fewer robot trips, then steadier
            if best is None or key > best[0]:
                best = (key, th, cfg.hysteresis)
    print(f"  rule (max in time - needless): threshold {best[1]:g}, hysteresis {best[2]:g} (net {best[0][0]:+d}); "
          f"{time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
