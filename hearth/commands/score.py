"""`hearth score`: recount a JSON-lines export (EVALUATION.md format) against a data folder.

Independent of the model that wrote it: ground truth is recomputed from the data, every reference
1…102 of every day named in the file must have a line, names must exist in household.json.
Prints P / R / F1 per household and window and the macro mean; --json writes the same summary.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hearth.data import DataError
from hearth.data.original import data_folders, load_folder
from hearth.eval import breakdown
from hearth.eval.export import query_rate, score
from hearth.eval.protocol import macro, parse_day_range, summarize


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hearth score", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--export", required=True, type=Path, help="JSON-lines export written by `hearth eval` (or anyone)")
    p.add_argument("--data", required=True, type=Path, help="data root holding the scored days (householdX/ folders)")
    p.add_argument("--train", type=Path, help="data root of the training days, for the consistency split (optional)")
    p.add_argument("--train-days", default="000-059", help="training days for the consistency split (default 000-059)")
    p.add_argument("--json", type=Path, help="write the summary here")
    return p


def recount(export: Path, data: Path, train: Path | None = None, train_days: str = "000-059") -> dict:
    """{"households": {h: summary}, "macro": …} of an export file."""
    households = {}
    for h, (household, C) in score(export, data).items():
        group = None
        if train is not None:
            _, days = load_folder(data_folders(train)[h], parse_day_range(train_days), split="train")
            group, _ = breakdown.object_consistency(household, days)
        households[h] = summarize(C, household, group)
    rates = query_rate(export)
    for h, s in households.items():
        s["query_rate"] = round(rates[h], 4)
    return {"households": households, "macro": macro(households)}


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    from rich.console import Console

    from .eval import table

    console = Console()
    try:
        summary = recount(args.export, args.data, args.train, args.train_days)
    except (DataError, OSError, KeyError) as e:
        console.print(f"[red]hearth score: {e}[/]")
        return 2
    console.print(table({"model": args.export.name, "availability": {"": summary}}, ""))
    rates = {h: s["query_rate"] for h, s in summary["households"].items()}
    console.print("query rate (questions / predictions): " + ", ".join(f"{h} {r:.1%}" for h, r in rates.items()))
    if args.json:
        args.json.write_text(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
