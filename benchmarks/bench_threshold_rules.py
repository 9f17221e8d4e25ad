"""Decision-threshold rules for SLaTe-PRO compared over 20 scored days (the fold checkpoints).

A checkpoint's 30-minute decision threshold comes from its six hold-out days (the last of its
training days), pooled over the five label availabilities. This scores, for each rule, the F1 the
resulting threshold gives on the blocks of `bench_model_folds.py` (each checkpoint on the 5 days it
never saw; 060–064 with the shipped checkpoints), pooled per household over the 20 days:

- best: the cut that maximises F1 on the hold-out (before 2026-12-17 the only rule);
- half_best: half that best F1 (for calibrated probabilities the F1-optimal cut is F*/2);
- expected: the cut maximising the F1 the model's own probabilities expect (sum of p as true positives);
- mid: halfway between best and half_best;
- smooth: the arg max of the hold-out F1 curve averaged over ±0.05;
- bagged: the median of the best cut over 200 bootstrap resamples of the hold-out days.

The network, its prior blend and the scored predictions are the same for every rule: only the cut
moves. Needs the fold checkpoints (`bench_model_folds.py` trains them):

  .venv/bin/python benchmarks/bench_threshold_rules.py --data ../shared/homer_plus --fold-dir runs/folds
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hearth.data import household_folders, load_days, load_household
from hearth.eval.masking import mask_day
from hearth.eval.metrics import NO_MOVE, ground_truth, reference_ticks
from hearth.eval.protocol import HEADLINE_WINDOW, parse_day_range
from hearth.model.inference import best_threshold, decision_threshold
from hearth.model.neural import load_predictor
from hearth.model.training import AVAILABILITY_LEVELS, ValidationSet

from bench_model_folds import checkpoint, fold_parser  # benchmarks/ (run as a script)

W = HEADLINE_WINDOW - 1
GRID = np.arange(0.05, 0.95, 0.01)


def candidates(rel, truth) -> tuple[np.ndarray, np.ndarray, int]:
    """(probabilities, correct?, true moves) of one day's 30-minute predictions."""
    t = truth[:, W]
    return rel.prob[:, W].ravel(), ((rel.dest[:, W] == t) & (t != NO_MOVE)).ravel(), int((t != NO_MOVE).sum())


def pool(items) -> tuple[np.ndarray, np.ndarray, int]:
    return (np.concatenate([i[0] for i in items]), np.concatenate([i[1] for i in items]),
            sum(i[2] for i in items))


def f1_at(prob, ok, n_true, th) -> float:
    kept = prob >= th
    return 2 * (ok & kept).sum() / (kept.sum() + n_true)


def smooth_argmax(prob, ok, n_true, half_width: int = 5) -> float:
    curve = np.array([f1_at(prob, ok, n_true, t) for t in GRID])
    k = half_width
    smooth = np.convolve(np.pad(curve, k, mode="edge"), np.ones(2 * k + 1) / (2 * k + 1), "valid")
    return float(GRID[np.argmax(smooth)])


def bagged(days: list[list], reps: int = 200) -> float:
    """days: per hold-out day, its candidates at every availability."""
    rng = np.random.default_rng(0)
    picks = [best_threshold(*pool([c for i in rng.integers(0, len(days), len(days)) for c in days[i]]))[0]
             for _ in range(reps)]
    return float(np.median(picks))


def expected(prob, n_true) -> float:
    return float(GRID[np.argmax([2 * prob[prob >= t].sum() / ((prob >= t).sum() + n_true) for t in GRID])])


RULES = {
    "best": lambda days, p, ok, n: decision_threshold(p, ok, n, "best")[0],
    "half_best": lambda days, p, ok, n: decision_threshold(p, ok, n, "half_best")[0],
    "expected": lambda days, p, ok, n: expected(p, n),
    "mid": lambda days, p, ok, n: (decision_threshold(p, ok, n, "best")[0] + decision_threshold(p, ok, n, "half_best")[0]) / 2,
    "smooth": lambda days, p, ok, n: smooth_argmax(p, ok, n),
    "bagged": lambda days, p, ok, n: bagged(days),
}


def predictions(path: Path, data: Path, block: str, levels) -> tuple[list[list], dict]:
    """Hold-out candidates per day (every training availability) and scored candidates per level."""
    model = load_predictor(path)
    folder = household_folders(data)[model.vocab.household]
    household = load_household(folder)
    hold_days = load_days(folder, household, model.summary["val_days"])
    val = ValidationSet(household, model.vocab, model.prior, hold_days, AVAILABILITY_LEVELS, model.train_config.seed)
    preds = val.predictions(model.net, household.activity_index.get("idle", 0), model.blend)
    hold = [[candidates(preds[p][i], val.truth[d.name]) for p in preds] for i, d in enumerate(hold_days)]
    scored = {p: [] for p in levels}
    for d in load_days(folder, household, parse_day_range(block)):
        refs = reference_ticks(d.n_ticks)
        truth = ground_truth(household, d, refs)
        for p in levels:
            scored[p].append(candidates(model.predict_day(household, mask_day(household, d, p, 0), refs), truth))
    return hold, scored


def main() -> None:
    args = fold_parser(__doc__).parse_args()
    table = {}  # (rule, household) -> F1 per availability
    for h in args.households:
        tallies = {(r, p): np.zeros(3) for r in RULES for p in args.availability}  # TP, predicted, true
        for block in args.blocks:
            hold, scored = predictions(checkpoint(args.fold_dir, block, h), args.data, block, args.availability)
            prob, ok, n_true = pool([c for day in hold for c in day])
            for r, rule in RULES.items():
                th = rule(hold, prob, ok, n_true)
                for p in args.availability:
                    sp, sok, sn = pool(scored[p])
                    tallies[r, p] += [(sok & (sp >= th)).sum(), (sp >= th).sum(), sn]
            print(f"household {h} block {block}: done", flush=True)
        for r in RULES:
            table[r, h] = [2 * tallies[r, p][0] / (tallies[r, p][1] + tallies[r, p][2]) for p in args.availability]
    print(f"\n30-minute F1 pooled over {', '.join(args.blocks)}, per rule (mean over availabilities; "
          f"{' / '.join(f'{p:g}' for p in args.availability)} %):\n")
    print("| rule | " + " | ".join(args.households) + " | macro |")
    print("|---|" + "---|" * len(args.households) + "---:|")
    for r in RULES:
        cells = [f"{np.mean(table[r, h]):.3f} ({' / '.join(f'{x:.3f}' for x in table[r, h])})" for h in args.households]
        macro = np.mean([np.mean(table[r, h]) for h in args.households])
        print(f"| {r} | " + " | ".join(cells) + f" | {macro:.3f} |")


if __name__ == "__main__":
    main()
