"""Validation table: shipped SLaTe-PRO and STOT checkpoints next to the baselines, same run, same masks.

Train 000–059 (the checkpoints were selected on 054–059 only), score 060–064, references 1…102,
30-minute F1 per household and macro, label availability masks seeded as `hearth eval` (seed 0).
Baselines are fitted here with their cross-validated settings and thresholds (hearth.eval.tuning).

  .venv/bin/python benchmarks/bench_model_table.py --write docs/results/models_validation.md
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hearth.eval.metrics import f1
from hearth.eval.protocol import HEADLINE_WINDOW, evaluate, validation_split
from hearth.eval.tuning import fit_tuned
from hearth.model.neural import load_predictor

from _markdown import write_block  # benchmarks/ (run as a script)

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "homer_plus"
CHECKPOINTS = ROOT / "hearth" / "model" / "checkpoints"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--neural", default="slatepro,stot")
    ap.add_argument("--baselines", default="lookup,markov")
    ap.add_argument("--availability", type=float, nargs="+", default=[0, 25, 50, 75, 100])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--write", type=Path, help="markdown file for the table")
    args = ap.parse_args()
    data = validation_split(args.data)
    w = HEADLINE_WINDOW - 1
    table: dict[tuple[str, float], dict[str, float]] = {}
    seconds: dict[str, list[float]] = {}
    models = [m for m in args.neural.split(",") if m] + [m for m in args.baselines.split(",") if m]
    for model in models:
        for p in args.availability:
            row = {}
            for h, (household, train, test) in data.items():
                start = time.perf_counter()
                if model in args.neural.split(","):
                    predictor = load_predictor(CHECKPOINTS / f"{model}_{h}.pt")
                else:
                    predictor = fit_tuned(model, household, train, p, args.seed).predictor
                ev = evaluate(predictor, household, test, p, args.seed, keep=False)
                seconds.setdefault(model, []).append(time.perf_counter() - start)
                row[h] = float(f1(ev.counts)[w])
            row["macro"] = float(np.mean([row[h] for h in data]))
            table[(model, p)] = row
            print(f"{model:>9} {p:5.0f} % " + " ".join(f"{h} {row[h]:.3f}" for h in data) + f"  macro {row['macro']:.3f}",
                  flush=True)
    lines = ["| model | availability | A | B | C | macro |", "|---|---:|---:|---:|---:|---:|"]
    for (model, p), row in table.items():
        lines.append(f"| {model} | {p:g} % | " + " | ".join(f"{row[h]:.3f}" for h in data) + f" | **{row['macro']:.3f}** |")
    best = {}
    for p in args.availability:
        for h in list(data) + ["macro"]:
            base = max((table[(m, p)][h] for m in args.baselines.split(",") if m), default=float("nan"))
            best[(p, h)] = base
    if "slatepro" in args.neural.split(","):
        lines += ["", "SLaTe-PRO minus the best baseline (per household, same availability):", "",
                  "| availability | A | B | C | macro |", "|---:|---:|---:|---:|---:|"]
        for p in args.availability:
            lines.append(f"| {p:g} % | " + " | ".join(f"{table[('slatepro', p)][h] - best[(p, h)]:+.3f}"
                                                   for h in list(data) + ["macro"]) + " |")
    text = "\n".join(lines)
    print(text)
    print("seconds per household and availability (load or fit + score):",
          {m: round(float(np.mean(s)), 2) for m, s in seconds.items()})
    if args.write:
        write_block(args.write, text)
        print(f"wrote {args.write}")


if __name__ == "__main__":
    main()
