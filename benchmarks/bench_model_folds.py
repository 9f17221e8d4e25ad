"""SLaTe-PRO against the baselines over several blocks of scored days (rolling cross-validation).

Five scored days (060–064) make a noisy table: seeds of one training procedure differ by up to 0.02
there. This scores more days the same way. For each block of days (default 045–049, 050–054,
055–059, 060–064) every model is fitted on the other days of 000–064 (SLaTe-PRO by `hearth train
--train-days …`, its hold-out the last 6 of them; baselines with their cross-validated settings and
thresholds, hearth.eval.tuning) and scored on the block, as `hearth eval` scores 060–064 (references
1…102, label masks seed 0, 30-minute F1). Counts are pooled over the blocks, per household and
availability; the margin of SLaTe-PRO over the best baseline comes with a bootstrap interval over
the scored days (days resampled with replacement).

The block 060–064 uses the shipped checkpoints; the others are trained into --fold-dir when missing
(`hearth train`'s defaults: two seeds side by side, one per core, 8–12 min each):

  .venv/bin/python benchmarks/bench_model_folds.py --data ../shared/homer_plus --fold-dir runs/folds \\
      --write docs/results/models_folds.md
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from hearth.eval.metrics import f1
from hearth.eval.protocol import HEADLINE_WINDOW, evaluate, parse_day_range, validation_split
from hearth.eval.tuning import fit_tuned
from hearth.model.neural import load_predictor

from _markdown import write_block  # benchmarks/ (run as a script)

ROOT = Path(__file__).resolve().parents[1]
CHECKPOINTS = ROOT / "hearth" / "model" / "checkpoints"
ALL_DAYS = "000-064"
SHIPPED_BLOCK = "060-064"


def training_days(block: str) -> str:
    held = set(parse_day_range(block))
    return ",".join(d for d in parse_day_range(ALL_DAYS) if d not in held)


def checkpoint(fold_dir: Path, block: str, household: str) -> Path:
    if block == SHIPPED_BLOCK:
        return CHECKPOINTS / f"slatepro_{household}.pt"
    return fold_dir / block / f"slatepro_{household}.pt"


def train_missing(data: Path, fold_dir: Path, blocks: list[str], households: str, jobs: int) -> None:
    todo = [(b, h) for b in blocks for h in households if not checkpoint(fold_dir, b, h).exists()]

    def run(job):
        b, h = job
        out = fold_dir / b
        out.mkdir(parents=True, exist_ok=True)
        cli = "import sys; from hearth.cli import main; sys.exit(main())"  # `hearth`, with this interpreter
        cmd = [sys.executable, "-c", cli, "train", "--data", str(data), "--household", h, "--model", "slatepro",
               "--train-days", training_days(b), "--out", str(out), "--quiet"]
        start = time.monotonic()
        with open(out / f"train_{h}.log", "w") as log:
            subprocess.run(cmd, check=True, stdout=log, stderr=subprocess.STDOUT)
        print(f"trained {h} for block {b} in {time.monotonic() - start:.0f} s", flush=True)

    if todo:
        print(f"training {len(todo)} fold checkpoint(s) into {fold_dir} ({jobs} at a time)", flush=True)
        with ThreadPoolExecutor(jobs) as pool:
            list(pool.map(run, todo))


def day_counts(predictor, household, days, p: float, seed: int) -> np.ndarray:
    """(days, 3) headline-window [TP, FP, FN] of each scored day."""
    return np.stack([evaluate(predictor, household, [d], p, seed, keep=False).counts[HEADLINE_WINDOW - 1]
                     for d in days])


def bootstrap(a: np.ndarray, b: np.ndarray, reps: int, rng: np.random.Generator) -> tuple[float, float]:
    """5th and 95th percentile of F1(a) − F1(b) with the days (rows) resampled."""
    idx = rng.integers(0, len(a), size=(reps, len(a)))
    fa, fb = (f1(x[idx].sum(axis=1)) for x in (a, b))  # f1 over the last axis of (reps, 3)
    diff = fa - fb
    return float(np.percentile(diff, 5)), float(np.percentile(diff, 95))


def fold_parser(doc: str) -> argparse.ArgumentParser:
    """The options every benchmark over the fold checkpoints takes."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, required=True, help="HOMER+ data root (householdX/ folders)")
    ap.add_argument("--fold-dir", type=Path, required=True, help="where the other blocks' checkpoints are (or go)")
    ap.add_argument("--blocks", nargs="+", default=["045-049", "050-054", "055-059", SHIPPED_BLOCK])
    ap.add_argument("--households", default="ABC")
    ap.add_argument("--availability", type=float, nargs="+", default=[0, 25, 50, 75, 100])
    return ap


def main() -> None:
    ap = fold_parser(__doc__)
    ap.add_argument("--baselines", default="lookup,markov")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=1, help="trainings at once (default 1: each "
                    "trains two seeds side by side, one per core)")
    ap.add_argument("--reps", type=int, default=2000, help="bootstrap resamples")
    ap.add_argument("--write", type=Path, help="markdown file for the tables")
    args = ap.parse_args()
    train_missing(args.data, args.fold_dir, args.blocks, args.households, args.jobs)
    baselines = [m for m in args.baselines.split(",") if m]
    models = ["slatepro"] + baselines
    counts: dict[tuple[str, str, float], list[np.ndarray]] = {}
    for block in args.blocks:
        data = validation_split(args.data, args.households, training_days(block), block)
        for h, (household, train, test) in data.items():
            net = load_predictor(checkpoint(args.fold_dir, block, h))
            held = set(net.summary.get("val_days", [])) | set(net.summary.get("train_days", []))
            if held & {d.name for d in test}:
                raise SystemExit(f"{checkpoint(args.fold_dir, block, h)} was trained on days of block {block}")
            for p in args.availability:
                for m in models:
                    predictor = net if m == "slatepro" else fit_tuned(m, household, train, p, args.seed).predictor
                    counts.setdefault((m, h, p), []).append(day_counts(predictor, household, test, p, args.seed))
            print(f"block {block} household {h}: scored", flush=True)
    rng = np.random.default_rng(args.seed)
    n_days = {h: sum(len(c) for c in counts[("slatepro", h, args.availability[0])]) for h in args.households}
    lines = [f"30-minute F1 pooled over the blocks {', '.join(args.blocks)} "
             f"({', '.join(f'{h}: {n_days[h]} days' for h in args.households)}):", "",
             "| model | availability | " + " | ".join(args.households) + " | macro |",
             "|---|---:|" + "---:|" * (len(args.households) + 1)]
    pooled = {k: np.concatenate(v) for k, v in counts.items()}
    score = {k: float(f1(v.sum(axis=0))) for k, v in pooled.items()}
    for m in models:
        for p in args.availability:
            row = [score[(m, h, p)] for h in args.households]
            lines.append(f"| {m} | {p:g} % | " + " | ".join(f"{x:.3f}" for x in row) + f" | **{np.mean(row):.3f}** |")
    lines += ["", "SLaTe-PRO minus the best baseline (per household and availability), with the bootstrap "
              "90 % interval over the scored days:", "",
              "| availability | " + " | ".join(args.households) + " |", "|---:|" + "---:|" * len(args.households)]
    for p in args.availability:
        cells = []
        for h in args.households:
            best = max(baselines, key=lambda m: score[(m, h, p)])
            lo, hi = bootstrap(pooled[("slatepro", h, p)], pooled[(best, h, p)], args.reps, rng)
            cells.append(f"{score[('slatepro', h, p)] - score[(best, h, p)]:+.3f} [{lo:+.3f}, {hi:+.3f}] ({best})")
        lines.append(f"| {p:g} % | " + " | ".join(cells) + " |")
    ends = (args.availability[0], args.availability[-1])
    lines += ["", f"Per block (SLaTe-PRO minus the best baseline at {ends[0]:g} / {ends[1]:g} %):", "",
              "| block | " + " | ".join(args.households) + " |", "|---|" + "---|" * len(args.households)]
    for i, block in enumerate(args.blocks):
        cells = []
        for h in args.households:
            parts = []
            for p in ends:
                s = {m: float(f1(counts[(m, h, p)][i].sum(axis=0))) for m in models}
                parts.append(f"{s['slatepro'] - max(s[m] for m in baselines):+.3f}")
            cells.append(" / ".join(parts))
        lines.append(f"| {block} | " + " | ".join(cells) + " |")
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_block(args.write, text)
        print(f"wrote {args.write}")


if __name__ == "__main__":
    main()
