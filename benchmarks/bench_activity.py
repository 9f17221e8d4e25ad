"""Activity labels against the simulator's ground truth, over simulated days (issue 8).

The simulated home's recogniser stand-in (sim_robot.activity_standin, seeded as `hearth run sim`
seeds it) watches the resident's true activity (sim_robot.resident, the same day plan and timing as
the simulator: one raw label a minute, from the first step of the day) and the activity service's
own logic (services/activity/logic.py: vocabulary, fusion, smoother, the clock of tick k closing
tick k-1's interval) turns the raw labels into one label per tick. Each published label of tick k
is scored against the plan's `activity[k]`, the label the simulator publishes as the truth of tick
k (sim/activity_truth) and the demo report scores against. No physics: the labels do not depend on
it (the whole system, with physics and the bus, is scored by `hearth demo`'s report, "activity
recognised right").

    .venv/bin/python benchmarks/bench_activity.py                     # built-in household, 5 days
    .venv/bin/python benchmarks/bench_activity.py --household A --days 060,061,062,063,064
    .venv/bin/python benchmarks/bench_activity.py --availability 0.3 --accuracy 0.7

Rows: each smoother; plus `lagged majority`, the service as it was before (the raw labels before
the clock of tick k published as tick k's label, majority of 3), for comparison. Columns: accuracy
over all ticks, over the ticks where the activity changes (the first tick of a new activity), and
how many published labels were `unknown`.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from types import SimpleNamespace

from hearth.data import Day, Household, load_days, load_household

from services.activity.logic import SMOOTHERS, ActivityLogic, VocabularyMapper, build_smoother
from sim_robot.activity_standin import ActivityStandIn, ActivityStandInConfig
from sim_robot.resident import Resident

NS = 1_000_000_000


def builtin_days(n: int, seed: int) -> tuple[Household, list[Day]]:
    from hearth.data.generator import RoutineGenerator, load_definition

    d = load_definition()
    gen = RoutineGenerator(d, seed=seed)
    return d.household, [gen.day(k).day for k in range(n)]


def raw_labels(h: Household, day: Day, c: ActivityStandInConfig, step_s: float = 1.0):
    """What the stand-in emits over the day, as in sim_robot.sim: [(stamp_s, label, confidence)]."""
    resident = Resident(SimpleNamespace(h=h), day, seed=c.seed)
    standin = ActivityStandIn(h.activities, c)
    end = day.minutes[-1] * 60.0
    t = day.minutes[0] * 60.0 + step_s  # the simulator observes after its first step
    out = []
    while t <= end + 1e-9:
        raw = standin.observe(resident.activity(t), t)
        if raw is not None:
            out.append((raw.stamp_s, raw.label, raw.confidence))
        t += c.period_s  # between emissions the stand-in returns None without drawing
    return out


def published(h: Household, day: Day, raws, smoother: str, window: int, lagged: bool = False) -> dict[int, str]:
    """tick -> label, as the activity service publishes them on the day's clocks."""
    logic = ActivityLogic(VocabularyMapper(h.activities), build_smoother(smoother, window=window), 0.2)
    clocks = [int(round(m * 60 * NS)) for m in day.minutes]
    out, i = {}, 0
    for k, stamp in enumerate(clocks):
        while i < len(raws) and int(round(raws[i][0] * NS)) < stamp:
            logic.observe(raws[i][1], raws[i][2], "recogniser", int(round(raws[i][0] * NS)))
            i += 1
        if lagged:  # the old service: everything heard before clock k is tick k's label
            out[k] = logic.tick(None).label
        elif k == 0:
            logic.new_day(stamp)
        else:
            out[k - 1] = logic.tick(stamp).label
    return out


def score(h: Household, days: list[Day], labels: list[dict[int, str]]) -> tuple[float, float, float]:
    right = n = ch_right = ch_n = unknown = 0
    for day, lab in zip(days, labels):
        truth = [h.activities[int(a)] for a in day.activity]
        for k, got in lab.items():
            if not 0 <= k < day.n_ticks - 1:  # the last tick has no interval: never published
                continue
            n += 1
            right += got == truth[k]
            unknown += got == "unknown"
            if k and truth[k] != truth[k - 1]:
                ch_n += 1
                ch_right += got == truth[k]
    return right / max(n, 1), ch_right / max(ch_n, 1), unknown / max(n, 1)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--household", default="builtin", help="builtin, or A/B/C (HOMER+ in --data)")
    p.add_argument("--data", default="../shared/homer_plus", help="folder with householdA/B/C")
    p.add_argument("--days", default="5", help="builtin: how many generated days; A/B/C: comma-separated names")
    p.add_argument("--seed", type=int, default=0, help="day generator and stand-in seed (as `hearth run sim`)")
    p.add_argument("--accuracy", type=float, default=0.85, help="stand-in: probability a label is the true one")
    p.add_argument("--availability", type=float, default=1.0, help="stand-in: probability a label is emitted")
    p.add_argument("--window", type=int, default=3, help="smoother window (ticks)")
    args = p.parse_args(argv)
    if args.household == "builtin":
        try:
            h, days = builtin_days(int(args.days), args.seed)
        except ValueError:
            p.error(f"--days for builtin is a count, got {args.days!r}")
    else:
        folder = Path(args.data) / f"household{args.household.upper()}"
        h = load_household(folder)
        days = load_days(folder, h, names=args.days.split(","))
    t0 = time.perf_counter()
    raws = [raw_labels(h, d, ActivityStandInConfig(args.accuracy, args.availability, seed=args.seed))
            for d in days]
    n_raw = sum(len(r) for r in raws)
    raw_right = sum(lab == t for d, rs in zip(days, raws) for (s, lab, _), t in
                    zip(rs, (h.activities[int(d.activity[min(int((s / 60 - d.minutes[0]) // 10), d.n_ticks - 1)])]
                             for s, _, _ in rs)))
    print(f"activity labels vs the simulator's truth: household {args.household}, {len(days)} days "
          f"({sum(d.n_ticks - 1 for d in days)} ticks), stand-in accuracy {args.accuracy:g}, availability "
          f"{args.availability:g}: {n_raw} raw labels, {raw_right / max(n_raw, 1):.1%} of them right")
    rows = [(name, False) for name in sorted(SMOOTHERS)] + [("majority", True)]
    print(f"  {'smoother':18s} {'all ticks':>10s} {'changes':>10s} {'unknown':>9s}")
    for name, lagged in rows:
        labels = [published(h, d, r, name, args.window, lagged) for d, r in zip(days, raws)]
        acc, ch, unk = score(h, days, labels)
        print(f"  {('lagged ' if lagged else '') + name:18s} {acc:10.1%} {ch:10.1%} {unk:9.1%}")
    print(f"  ({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
