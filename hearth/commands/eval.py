"""`hearth eval`: fit (or load) a model per household, score it on test days per EVALUATION.md.

Thresholds and settings are chosen by cross-validation inside the training days (hearth.eval.tuning),
never on the days being scored. Prints the table (per household and macro, every window, P/R/F1),
writes results.json, the JSON-lines export and the figures into --out.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hearth.data import DataError
from hearth.data.original import data_folders, load_folder
from hearth.eval import breakdown, export, plots
from hearth.eval.masking import AVAILABILITIES
from hearth.eval.protocol import HEADLINE_WINDOW, evaluate, macro, parse_day_range, select_days, summarize
from hearth.eval.tuning import fit_tuned
from hearth.model.base import WINDOWS, names


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hearth eval", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example: hearth eval --train ../shared/homer_plus --test ../shared/homer_plus --model lookup "
               "--availability 0 100 --out runs/lookup")
    p.add_argument("--train", required=True, type=Path, help="data root with householdX/ folders (or one household "
                   "folder), compact JSON or the release's format (common_data.json + train/*.pt)")
    p.add_argument("--test", required=True, type=Path, help="data root of the days to score (same layout; "
                   "for a release folder its test/ split is scored)")
    p.add_argument("--model", required=True, help="registered model name (persistence, lookup, markov, fremen, …)")
    p.add_argument("--checkpoint", help="load the fitted model instead of training (the model class's load(path)); "
                   "'{household}' in the path is replaced by the household name")
    p.add_argument("--availability", type=float, nargs="+", default=[100.0], metavar="P",
                   help=f"activity label availability in %% (default 100; the protocol reports {list(AVAILABILITIES)})")
    p.add_argument("--households", help="comma-separated household names (default: all in --test)")
    p.add_argument("--train-days", default="000-059", help="training day names (default 000-059)")
    p.add_argument("--test-days", help="day names to score (default: 060-064, the validation days, when --test is "
                   "the training folder; otherwise every day in --test)")
    p.add_argument("--seed", type=int, default=0, help="seed of the availability masks (default 0)")
    p.add_argument("--folds", type=int, help="cross-validation folds inside the training days (default: the model's, 5)")
    p.add_argument("--consistency", choices=["least_consistent", "most_frequent"], default="least_consistent",
                   help="how an object gets its consistency group: the least consistent activity it moves during "
                        "on training days (EVALUATION.md, default) or the one it moves during most often")
    p.add_argument("--queries", action="store_true", help="interactive mode: at most one question per reference, "
                   "answered by the oracle (hearth.eval.query_report)")
    p.add_argument("--export", type=Path, help="JSON-lines export file (default OUT/predictions.jsonl; "
                   "with several availabilities _aP is added before the suffix)")
    p.add_argument("--out", type=Path, default=Path("runs/eval"), help="output folder (default runs/eval)")
    from hearth.eval import query_report

    query_report.add_arguments(p)
    return p


def _export_path(args, p: float) -> Path:
    path = args.export or args.out / "predictions.jsonl"
    if len(args.availability) > 1:
        path = path.with_name(f"{path.stem}_a{p:g}{path.suffix}")
    return path


def _fitted(args, household, train_days, p, console):
    if args.checkpoint:
        import hearth.model
        from hearth.model.base import _REGISTRY

        cls = _REGISTRY.get(args.model) or type(hearth.model.build(args.model))
        if not hasattr(cls, "load"):
            raise SystemExit(f"hearth eval: model {args.model!r} cannot load checkpoints (no load())")
        return cls.load(args.checkpoint.replace("{household}", household.name)), {"checkpoint": args.checkpoint}
    tuned = fit_tuned(args.model, household, train_days, p, args.seed, args.folds)
    console.log(f"household {household.name} @ {p:g} %: chose {tuned.config or 'defaults'} by "
                f"{args.folds or 'default'}-fold CV on {len(train_days)} training days "
                f"(CV F1@30min {tuned.cv_f1[HEADLINE_WINDOW - 1]:.3f}, {tuned.seconds:.1f} s)")
    return tuned.predictor, {"config": tuned.config, "cv_f1": tuned.cv_f1.round(4).tolist(),
                             "tuning_seconds": round(tuned.seconds, 2),
                             "trials": [[c, round(f, 4)] for c, f in tuned.trials]}


def table(results: dict, p: str):
    from rich.table import Table

    run = results["availability"][p]
    t = Table(title=f"{results['model']} @ {p} % activity labels: precision / recall / F1 per window")
    t.add_column("household", no_wrap=True)
    for w in range(1, WINDOWS + 1):
        t.add_column(f"{10 * w} min", justify="right")
    rows = [(f"{h}", s) for h, s in run["households"].items()] + [("macro", run["macro"])]
    for name, s in rows:
        cells = [f"{s['precision'][w]:.2f} / {s['recall'][w]:.2f} / [bold]{s['f1'][w]:.3f}[/]" for w in range(WINDOWS)]
        t.add_row(name, *cells, style="bold" if name == "macro" else None)
    return t


def group_table(results: dict):
    """Macro F1 at 30 minutes by consistency group, one row per availability."""
    from rich.table import Table

    t = Table(title=f"{results['model']}: {10 * HEADLINE_WINDOW}-minute F1 by activity consistency (macro; moves)")
    t.add_column("labels", no_wrap=True)
    for g in breakdown.GROUPS:
        t.add_column(g, justify="right")
    for p, run in results["availability"].items():
        groups = run["macro"].get("groups", {})
        t.add_row(f"{p} %", *(f"{groups[g]['f1'][HEADLINE_WINDOW - 1]:.3f} ({groups[g]['moves']})" if g in groups else "-"
                              for g in breakdown.GROUPS))
    return t


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    from rich.console import Console

    console = Console()
    try:
        train_folders, test_folders = data_folders(args.train), data_folders(args.test)
        wanted = args.households.split(",") if args.households else sorted(test_folders)
        unknown = [h for h in wanted if h not in test_folders or h not in train_folders]
        if unknown:
            raise DataError(str(args.test), "households", f"{unknown} not in both data roots "
                            f"(train has {sorted(train_folders)}, test has {sorted(test_folders)})")
        train_names = parse_day_range(args.train_days)
        if args.model not in names():
            raise ValueError(f"unknown model {args.model!r}; known: {', '.join(names())}")
        if not all(0 <= p <= 100 for p in args.availability):
            raise ValueError(f"--availability must be in 0…100 %, got {args.availability}")
        if args.query_budget is not None and args.query_budget < 0:
            raise ValueError(f"--query-budget must be at least 0, got {args.query_budget}")
        if args.queries and not 0 <= args.query_rate_margin < args.max_query_rate <= 1:
            raise ValueError(f"--max-query-rate {args.max_query_rate} and --query-rate-margin "
                             f"{args.query_rate_margin}: need 0 <= margin < rate <= 1")
        same = {h for h in wanted if train_folders[h].resolve() == test_folders[h].resolve()
                and not (train_folders[h] / "common_data.json").exists()}  # a release folder has train/ and test/
        default = "060-064" if same else None  # None: every day of the test folder
        test_names = parse_day_range(args.test_days or default) if (args.test_days or default) else None
        overlap = sorted(set(train_names) & set(test_names or ()))
        if overlap and same:
            raise ValueError(f"days {overlap[:5]} would be both trained on and scored (households {sorted(same)})")
        data = {}
        for h in wanted:
            household, train = load_folder(train_folders[h], train_names, "train")
            test_household, test = load_folder(test_folders[h], test_names, "test")
            if test_household != household:
                raise DataError(str(test_folders[h]), "household", "differs from the training household's")
            train = select_days(train, train_names, str(train_folders[h]))
            if test_names is not None:
                test = select_days(test, test_names, str(test_folders[h]))
            elif not test:
                raise DataError(str(test_folders[h]), "days", "no days to score")
            data[h] = (household, train, test)
    except (DataError, ValueError) as e:
        console.print(f"[red]hearth eval: {e}[/]")
        return 2

    from hearth.model.checkpoint import CheckpointError

    try:
        if args.queries:
            from hearth.eval import query_report

            return query_report.run(args, data, lambda h, train, p: _fitted(args, h, train, p, console), console)
        return _score(args, data, console)
    except CheckpointError as e:  # a missing or unreadable --checkpoint: found when it is first loaded
        console.print(f"[red]hearth eval: {e}[/]")
        return 2


def _score(args, data: dict, console) -> int:
    """Every household and availability scored (no questions); tables, JSON, export, plots."""
    from rich.progress import Progress

    args.out.mkdir(parents=True, exist_ok=True)
    results = {"model": args.model, "seed": args.seed, "consistency_rule": args.consistency,
               "train_days": args.train_days, "test_days": {h: [d.name for d in t] for h, (_, _, t) in data.items()},
               "train": str(args.train), "test": str(args.test), "availability": {}}
    n_days = sum(len(t) for _, _, t in data.values()) * len(args.availability)
    with Progress(console=console, transient=True) as progress:
        task = progress.add_task("scoring days", total=n_days)
        for p in args.availability:
            households, records = {}, []
            for h, (household, train, test) in data.items():
                progress.update(task, description=f"fitting {args.model} for {h} @ {p:g} %")
                model, info = _fitted(args, household, train, p, console)
                progress.update(task, description=f"scoring {h} @ {p:g} %")
                ev = evaluate(model, household, test, p, args.seed, on_day=lambda d: progress.advance(task))
                group, _ = breakdown.object_consistency(household, train, args.consistency)
                s = summarize(ev.C, household, group)
                s.update(info, thresholds=[round(float(x), 4) for x in model.thresholds],
                         scoring_seconds=round(ev.seconds, 3), days=len(test))
                console.log(f"household {h} @ {p:g} %: scored {len(test)} days in {ev.seconds:.2f} s")
                households[h] = s
                records += list(export.lines(household, ev.days))
            path = _export_path(args, p)
            with open(path, "w") as f:
                export.write(f, records)
            results["availability"][f"{p:g}"] = {"households": households, "macro": macro(households),
                                                 "export": str(path)}
    for p in results["availability"]:
        console.print(table(results, p))
    console.print(group_table(results))
    (args.out / "results.json").write_text(json.dumps(results, indent=1))
    figures = plots.all_figures(results, args.out)
    console.print(f"wrote {args.out / 'results.json'}, the export(s) and {', '.join(str(f) for f in figures)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
