"""When to ask, and which kind: asking rules compared over the four blocks of scored days (issue 5).

Every rule here works on what `hearth.eval.queries` already computes per reference (the best object
question, the best activity question, their gains and the predictions given the oracle's answers),
so one pass per day serves them all. For each block (the fold checkpoints of bench_model_folds.py;
the shipped ones for 060–064) the asking threshold is chosen on the model's own hold-out days as
`hearth eval --queries` chooses it (best macro F1 with at most 18 % less the rate margin, one point,
asked there), then the block is
scored; printed: F1 gain over no questions, overall / on the less consistent objects, and the
query rate, per block and their mean.

Rules: free choice (the product's), object only, free choice with the activity question's gain
weighted by w (w < 1: activity questions valued lower), free choice with a daily budget (the
threshold chosen with the budget in place), and an online controller that raises the threshold
after each question and lowers it otherwise (aiming at a rate below 18 % on any day).

  .venv/bin/python benchmarks/bench_asking_rules.py --data ../shared/homer_plus --fold-dir runs/folds \\
      --query-cache runs/queries/cache [--rate-margin 0]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hearth.eval import breakdown
from hearth.eval.protocol import select_days, validation_split
from hearth.eval.queries import choose_threshold, evaluate_queries
from hearth.eval.query_report import RATE_MARGIN, _f1s, _macro
from hearth.model.neural import load_predictor
from hearth.queries import QueryConfig

from bench_model_folds import checkpoint, fold_parser, training_days  # benchmarks/ (run as a script)

MAX_RATE = 0.18


def weighted(w: float):
    """Free choice with the activity question's gain times w."""
    def prepare(day, name):
        go, ga = day.gain["object"], day.gain["activity"]
        act = w * ga > go
        day.gain[name] = np.where(act, w * ga, go)
        for field in ("q_dest", "q_prob"):
            getattr(day, field)[name] = np.where(act[:, None, None], getattr(day, field)["activity"],
                                                 getattr(day, field)["object"])
    return prepare


def controlled(eta: float, target: float):
    """Online: ask when the free-choice gain reaches tau; tau += eta·(asked − target) after every reference."""
    def prepare(day, name, tau0):
        g, tau, ask = day.gain["free"], tau0, np.zeros(len(day.gain["free"]), bool)
        for i in range(len(g)):
            ask[i] = g[i] >= tau
            tau += eta * (float(ask[i]) - target)
        day.gain[name] = np.where(ask, np.inf, -np.inf)
        day.q_dest[name], day.q_prob[name] = day.q_dest["free"], day.q_prob["free"]
    return prepare


def paced(rate: float, capacity: float):
    """A token bucket: `rate` questions per reference accrue (none at the day's start), at most
    `capacity` kept; ask when the free-choice gain reaches tau and a whole token is there. A day
    then never has more than rate × its references questions, whatever its gains."""
    def prepare(day, name, tau):
        g, tokens, ask = day.gain["free"], 0.0, np.zeros(len(day.gain["free"]), bool)
        for i in range(len(g)):
            tokens = min(tokens + rate, capacity)
            if g[i] >= tau and tokens >= 1.0:
                ask[i], tokens = True, tokens - 1.0
        day.gain[name] = np.where(ask, np.inf, -np.inf)
        day.q_dest[name], day.q_prob[name] = day.q_dest["free"], day.q_prob["free"]
    return prepare


def choose_prepared(tune: dict, groups: dict, name: str, prepare, max_rate: float) -> float:
    """The tau with the best macro F1 on the tuning days with the rule in place (≤ max_rate asked)."""
    from hearth.eval.queries import THRESHOLD_GRID

    best = (float(THRESHOLD_GRID[-1]), -1.0)
    for tau in THRESHOLD_GRID:
        for ev in tune.values():
            for d in ev.days:
                prepare(d, name, tau)
        w = _macro([_f1s(tune[h], groups[h], name, 0.0, None) for h in tune])
        if w["rate"] <= max_rate and w["f1"] > best[1]:
            best = (float(tau), w["f1"])
    return best[0]


def choose(evals, mode: str, budget: int | None, max_rate: float) -> float:
    """The threshold with the best macro F1 at ≤ max_rate asked on the tuning days."""
    return choose_threshold(list(evals), mode, max_rate, budget=budget)[0]


def score(tune: dict, test: dict, groups: dict, max_rate: float) -> dict[str, tuple[float, float, float]]:
    """{rule: (gain, gain on the less consistent objects, query rate)} on the scored days, each
    rule's threshold chosen with at most `max_rate` asked on the tuning days."""
    plain = _macro([_f1s(test[h], groups[h], None, np.inf, None) for h in test])
    out = {}

    def row(mode, th, budget=None):
        w = _macro([_f1s(test[h], groups[h], mode, th, budget) for h in test])
        return w["f1"] - plain["f1"], w["inconsistent"] - plain["inconsistent"], w["rate"]

    for mode in ("free", "object"):
        out[mode] = row(mode, choose(tune.values(), mode, None, max_rate))
    for w in (0.5, 0.7, 0.85):
        name = f"activity gain x{w}"
        for ev in list(tune.values()) + list(test.values()):
            for d in ev.days:
                weighted(w)(d, name)
        out[name] = row(name, choose(tune.values(), name, None, max_rate))
    out["free, 18 a day at most"] = row("free", choose(tune.values(), "free", 18, max_rate), 18)
    tau0 = choose(tune.values(), "free", None, max_rate)
    for eta in (0.02, 0.05, 0.1):
        name = f"free, controller eta {eta}"
        for ev in test.values():
            for d in ev.days:
                controlled(eta, 0.17)(d, name, tau0)
        out[name] = row(name, 0.0)
    for capacity in (3.0, 6.0, 18.0):
        name = f"free, paced 0.18 a reference, {capacity:g} saved at most"
        rule = paced(MAX_RATE, capacity)
        tau = choose_prepared(tune, groups, name, rule, max_rate)
        for ev in test.values():
            for d in ev.days:
                rule(d, name, tau)
        out[name] = row(name, 0.0)
    return out


def main() -> None:
    ap = fold_parser(__doc__)
    ap.set_defaults(availability=[100, 0, 50])
    ap.add_argument("--query-cache", type=Path, help="as `hearth eval --query-cache` (shared with it)")
    ap.add_argument("--max-rate", type=float, default=MAX_RATE, help="the query rate not to pass (default 0.18, "
                    "the protocol's; as `hearth eval --max-query-rate`)")
    ap.add_argument("--rate-margin", type=float, default=RATE_MARGIN, help="each threshold is chosen with at most "
                    f"max-rate less this asked on the hold-out days (default {RATE_MARGIN}, as `hearth eval "
                    "--query-rate-margin`)")
    args = ap.parse_args()
    results = {}  # (availability, rule) -> {block: (gain, less, rate)}
    for block in args.blocks:
        data = validation_split(args.data, args.households, training_days(block), block)
        models = {h: load_predictor(checkpoint(args.fold_dir, block, h)) for h in data}
        for p in args.availability:
            tune, test, groups = {}, {}, {}
            for h, (household, train, days) in data.items():
                model = models[h]
                held = model.summary["val_days"]
                answer_days = [d for d in train if d.name not in set(held)]  # what the model was fitted on
                kw = dict(cache=args.query_cache, answer_days=answer_days)
                tune[h] = evaluate_queries(model, household, select_days(train, held, "training days"), p, 0,
                                           QueryConfig(), **kw)
                test[h] = evaluate_queries(model, household, days, p, 0, QueryConfig(), **kw)
                groups[h], _ = breakdown.object_consistency(household, train, "least_consistent")
            for rule, cell in score(tune, test, groups, args.max_rate - args.rate_margin).items():
                results.setdefault((p, rule), {})[block] = cell
            print(f"block {block} at {p:g} %: done", flush=True)
    for p in args.availability:
        print(f"\n{p:g} % labels: gain overall / less consistent at the query rate, per block and mean\n")
        print("| rule | " + " | ".join(args.blocks) + " | mean |")
        print("|---|" + "---|" * len(args.blocks) + "---|")
        for (q, rule), cells in results.items():
            if q != p:
                continue
            mean = np.mean([cells[b] for b in args.blocks], axis=0)
            print(f"| {rule} | " + " | ".join(f"{g:+.3f} / {l:+.3f} at {100 * r:.1f} %" for g, l, r in
                                             (cells[b] for b in args.blocks))
                  + f" | {mean[0]:+.3f} / {mean[1]:+.3f} at {100 * mean[2]:.1f} % |")


if __name__ == "__main__":
    main()
