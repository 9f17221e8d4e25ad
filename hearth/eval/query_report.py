"""`hearth eval … --queries`: the interactive-mode report (table, JSON, export, F1-vs-query-rate plot).

The asking threshold is chosen on tuning days that are never scored: by default the model's own
hold-out days (a checkpoint's six early-stopping days, 054–059; three held the query rate less
well) or else the last 6 training days; the highest-F1 threshold whose query rate there stays
within --max-query-rate less --query-rate-margin (a threshold chosen right at the cap passes it on
about half the days it was not chosen on). The scored days are then evaluated once at that
threshold (and at every threshold of the grid, for the plot only).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hearth.queries import QueryConfig

from . import breakdown, export
from .metrics import f1
from .protocol import HEADLINE_WINDOW
from .queries import MODES, THRESHOLD_GRID, QueryEval, choose_threshold, evaluate_queries

GROUPS = ("consistent", "moderate", "inconsistent")
# The tuning days' rate at a threshold misses a 5-day block's by about a point (one standard deviation
# over the fold checkpoints' hold-out days: the pooled rate's day-to-day spread, 1.8 points, for 6 days
# against 5; docs/results/queries_validation.md), so the threshold is chosen a point under the cap.
RATE_MARGIN = 0.01


def add_arguments(p) -> None:
    g = p.add_argument_group("queries (with --queries)")
    g.add_argument("--query-threshold", type=float, help="ask when the expected information gain (bits) reaches "
                   "this; default: chosen on the tuning days (the model's hold-out) under --max-query-rate")
    g.add_argument("--max-query-rate", type=float, default=0.18, help="the query rate not to pass (default 0.18, "
                   "the paper's); the threshold is chosen on the tuning days at this less --query-rate-margin")
    g.add_argument("--query-rate-margin", type=float, default=RATE_MARGIN, help="how far under --max-query-rate "
                   "the tuning days' rate must stay when choosing the threshold, so that the days it was not "
                   f"chosen on stay under the cap (default {RATE_MARGIN}: the tuning rate's error for a 5-day block)")
    g.add_argument("--query-budget", type=int, help="at most this many questions a day (default: no limit); the "
                   "threshold is then chosen with the budget in place")
    g.add_argument("--query-cache", type=Path, help="folder keeping each day's query results, so that a rerun (or "
                   "one run per household in parallel, then one over all) reuses them; each file is keyed by "
                   "the content hash of the model (weights, thresholds), configuration, day and code, so a "
                   "changed checkpoint never reuses stale results")
    g.add_argument("--tune-days", help="days (of --train) on which the threshold is chosen; default: the "
                   "model's own hold-out days (all of them: three held the query rate less well), or the last 6 "
                   "training days")


def _tune_names(model, train_names: list[str], given: str | None) -> list[str]:
    from .protocol import parse_day_range

    if given:
        return parse_day_range(given)
    held = list(getattr(model, "summary", {}).get("val_days", []) or [])
    return held or train_names[-6:]


def _f1s(ev: QueryEval, group: np.ndarray, mode: str | None, th: float, budget) -> dict:
    C, asked, n = ev.counts(mode, th, budget)
    out = {"f1": float(f1(C.sum(axis=(0, 2)))[HEADLINE_WINDOW - 1]), "asked": asked, "predictions": n}
    for g, c in breakdown.by_group(C, group).items():
        if g in GROUPS:
            out[g] = float(f1(c)[HEADLINE_WINDOW - 1])
    return out


def _macro(rows: list[dict]) -> dict:
    out = {k: float(np.mean([r[k] for r in rows])) for k in ("f1",) + GROUPS if all(k in r for r in rows)}
    out["rate"] = sum(r["asked"] for r in rows) / max(sum(r["predictions"] for r in rows), 1)
    return out


def run(args, data: dict, fitted, console) -> int:
    """data: {household: (Household, train days, test days)}; fitted(household, train, p) -> (model, info)."""
    from rich.progress import Progress
    from rich.table import Table

    from .protocol import parse_day_range, select_days

    args.out.mkdir(parents=True, exist_ok=True)
    train_names = parse_day_range(args.train_days)
    results = {"model": args.model, "seed": args.seed, "max_query_rate": args.max_query_rate,
               "query_rate_margin": args.query_rate_margin,
               "budget": args.query_budget, "availability": {}}
    for p in args.availability:
        tune, test, groups, infos = {}, {}, {}, {}
        n_days = sum(len(t) for _, _, t in data.values()) * 2
        with Progress(console=console, transient=True) as progress:
            task = progress.add_task("queries", total=n_days)
            for h, (household, train, days) in data.items():
                model, infos[h] = fitted(household, train, p)
                names = _tune_names(model, train_names, args.tune_days)
                tune_days = select_days(train, [n for n in names if n in {d.name for d in train}], "training days")
                held = set(getattr(model, "summary", {}).get("val_days", []) or []) | {d.name for d in tune_days}
                answer_days = [d for d in train if d.name not in held]  # what the model itself was fitted on
                progress.update(task, description=f"{h} @ {p:g} %: tuning days {names[0]}–{names[-1]}")
                tune[h] = evaluate_queries(model, household, tune_days, p, args.seed, QueryConfig(),
                                           cache=args.query_cache, answer_days=answer_days)
                progress.update(task, description=f"{h} @ {p:g} %: scored days")
                test[h] = evaluate_queries(model, household, days, p, args.seed, QueryConfig(),
                                           on_day=lambda d: progress.advance(task, 2), cache=args.query_cache,
                                           answer_days=answer_days)
                groups[h], _ = breakdown.object_consistency(household, train, args.consistency)
                infos[h].update(tune_days=[d.name for d in tune_days], seconds=round(test[h].seconds, 1),
                                answer_days=f"{answer_days[0].name}-{answer_days[-1].name}" if answer_days else None)
                console.log(f"household {h} @ {p:g} %: {len(days)} scored days with queries in {test[h].seconds:.1f} s")
        run_ = {"households": infos, "modes": {}}
        plain = _macro([_f1s(test[h], groups[h], None, np.inf, None) for h in test])
        run_["plain"] = plain
        for mode in MODES:
            if args.query_threshold is not None:
                th, tune_f1, tune_rate = args.query_threshold, None, None
            else:
                th, tune_f1, tune_rate = choose_threshold(list(tune.values()), mode,
                                                   args.max_query_rate - args.query_rate_margin,
                                                   budget=args.query_budget)
            with_q = _macro([_f1s(test[h], groups[h], mode, th, args.query_budget) for h in test])
            curve = [dict(threshold=float(t), **_macro([_f1s(test[h], groups[h], mode, t, args.query_budget)
                                                       for h in test])) for t in THRESHOLD_GRID]
            run_["modes"][mode] = {"threshold": th, "tune_f1": tune_f1, "tune_rate": tune_rate,
                                   "with": with_q, "curve": curve,
                                   "per_household": {h: _f1s(test[h], groups[h], mode, th, args.query_budget)
                                                     for h in test}}
        path = args.export or args.out / "predictions_queries.jsonl"
        if len(args.availability) > 1:
            path = path.with_name(f"{path.stem}_a{p:g}{path.suffix}")
        th = run_["modes"]["free"]["threshold"]
        with open(path, "w") as f:
            export.write(f, [r for h in test for r in export.lines(test[h].household,
                                                                     test[h].day_predictions("free", th, args.query_budget),
                                                                     test[h].queries("free", th, args.query_budget))])
        run_["export"] = str(path)
        results["availability"][f"{p:g}"] = run_
        t = Table(title=f"{args.model} @ {p:g} % labels, with queries: macro F1 at 30 min (scored days)")
        for c in ("questions", "threshold", "query rate", "F1", "consistent", "moderate", "inconsistent"):
            t.add_column(c, justify="right")
        t.add_row("none", "-", "0.0 %", *(f"{plain[k]:.3f}" for k in ("f1",) + GROUPS))
        for mode, r in run_["modes"].items():
            w = r["with"]
            t.add_row(mode, f"{r['threshold']:g}", f"{100 * w['rate']:.1f} %",
                      *(f"{w[k]:.3f} ({w[k] - plain[k]:+.3f})" for k in ("f1",) + GROUPS))
        console.print(t)
    (args.out / "results_queries.json").write_text(json.dumps(results, indent=1))
    fig = plot(results, args.out / "f1_vs_query_rate.png")
    console.print(f"wrote {args.out / 'results_queries.json'}, the export(s) and {fig}")
    return 0


def plot(results: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = results["availability"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=False)
    for ax, key, title in ((axes[0], "f1", "all objects"), (axes[1], "inconsistent", "less consistent objects")):
        for p, run_ in runs.items():
            for mode, r in run_["modes"].items():
                pts = sorted((c["rate"], c[key]) for c in r["curve"] if key in c)
                line, = ax.plot([100 * x for x, _ in pts], [y for _, y in pts], marker=".",
                                label=f"{mode} ({p} % labels)")
                w = r["with"]
                if key in w:
                    ax.plot([100 * w["rate"]], [w[key]], marker="*", ms=12, color=line.get_color())
            if key in run_["plain"]:
                ax.axhline(run_["plain"][key], ls="--", color="grey", lw=1)
        ax.axvline(100 * results.get("max_query_rate", 0.18), ls=":", color="black", lw=1)
        ax.set(xlabel="query rate (% of predictions)", ylabel="macro F1 at 30 min", title=title)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"{results['model']}: F1 against query rate as the asking threshold varies "
                 "(★ chosen on tuning days; dashed: no questions)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
