"""Baselines on the validation protocol (train 000–059, score 060–064), and how fast scoring is.

For every baseline, household and availability: settings and thresholds by 5-fold CV inside the
training days (hearth.eval.tuning), refit, score the 5 validation days. Prints the 30-minute F1
table, the time to tune and to score one model on one household, and with --write saves the table
as markdown. Same numbers as `hearth eval --model NAME --availability 0 25 50 75 100` per model.

  .venv/bin/python benchmarks/bench_eval.py --write docs/results/baselines_validation.md
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hearth.eval.metrics import NO_MOVE, f1, ground_truth, reference_ticks
from hearth.eval.protocol import HEADLINE_WINDOW, evaluate, validation_split
from hearth.eval.tuning import fit_tuned

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "homer_plus"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--models", default="persistence,lookup,markov,fremen")
    ap.add_argument("--availability", type=float, nargs="+", default=[0, 25, 50, 75, 100])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--write", type=Path, help="markdown file for the table")
    args = ap.parse_args()
    models = args.models.split(",")
    data = validation_split(args.data)
    w = HEADLINE_WINDOW - 1

    def moves(household, days):
        return sum(int((ground_truth(household, d, reference_ticks(d.n_ticks))[:, w] != NO_MOVE).sum()) for d in days)

    sanity = {h: (moves(hh, tr), moves(hh, te)) for h, (hh, tr, te) in data.items()}
    print("ground-truth relocations at 30 min (train 000-059 / validation 060-064): "
          + ", ".join(f"{h} {a} / {b}" for h, (a, b) in sanity.items()))
    rows, timing = [], []
    for name in models:
        for p in args.availability:
            scores = {}
            for h, (household, train, test) in data.items():
                tuned = fit_tuned(name, household, train, p, args.seed)
                start = time.perf_counter()
                ev = evaluate(tuned.predictor, household, test, p, args.seed, keep=False)
                scoring = time.perf_counter() - start
                scores[h] = f1(ev.counts)[w]
                timing.append((name, h, p, tuned.seconds, scoring, tuned.config))
            rows.append((name, p, scores, float(np.mean(list(scores.values())))))
            print(f"{name:12s} {p:5.0f} %  " + "  ".join(f"{h} {s:.3f}" for h, s in scores.items())
                  + f"  macro {rows[-1][3]:.3f}", flush=True)
    print("\ntime per model and household (5-fold CV tuning incl. refit | scoring 5 days × 102 refs):")
    for name in models:
        t = [x for x in timing if x[0] == name]
        print(f"  {name:12s} tune {np.mean([x[3] for x in t]):6.2f} s   score {np.mean([x[4] for x in t]) * 1000:7.1f} ms")
    if args.write:
        write_markdown(args.write, rows, timing, args, sanity)


def write_markdown(path: Path, rows, timing, args, sanity) -> None:
    lines = ["# Baselines on the validation days", "",
             "30-minute F1 (window w = 3) per household and macro, trained on days 000–059, scored on 060–064",
             "(references 1…102, first-destination matching, micro per household). Settings and per-window",
             "thresholds chosen by 5-fold cross-validation inside the training days only; training days masked",
             f"at the same availability (mask seed {args.seed}). Reproduce:", "",
             "    .venv/bin/python benchmarks/bench_eval.py --write docs/results/baselines_validation.md", "",
             "or per model `hearth eval --train ../shared/homer_plus --test ../shared/homer_plus --model NAME "
             "--availability 0 25 50 75 100`.", "",
             "These are validation days, not the paper's held-out test days; published test-day figures for",
             "reference: STOT 0.43, SLaTe-PRO 0.52 (no labels) / 0.57 (labels). persistence is 0 by",
             "construction; markov and fremen do not read activity labels, so their rows do not change with",
             "availability.", "",
             "Ground-truth relocations at 30 minutes (counting check, cf. EVALUATION.md's 1501 / 1225 / 1266 on",
             "the 10 held-out days): " + ", ".join(f"{h} {a} on 000–059, {b} on 060–064" for h, (a, b) in sanity.items())
             + ".", "",
             "| model | availability | A | B | C | macro |", "|---|---:|---:|---:|---:|---:|"]
    for name, p, scores, mean in rows:
        lines.append(f"| {name} | {p:.0f} % | " + " | ".join(f"{scores[h]:.3f}" for h in "ABC") + f" | **{mean:.3f}** |")
    lines += ["", "Time per model and household on this machine (2 shared CPU cores):", "",
              "| model | CV tuning + refit (s) | scoring 5 days (ms) | settings chosen (A, 100 % or last) |",
              "|---|---:|---:|---|"]
    for name in dict.fromkeys(r[0] for r in rows):
        t = [x for x in timing if x[0] == name]
        chosen = [x[5] for x in t if x[1] == "A"][-1]
        lines.append(f"| {name} | {np.mean([x[3] for x in t]):.2f} | {np.mean([x[4] for x in t]) * 1000:.1f} | {chosen} |")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
