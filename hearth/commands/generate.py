"""`hearth generate`: sample days of a household's routine into a HOMER+-format folder.

    hearth generate --out data/generated --days 75 --seed 0
    hearth generate --out data/mine --days 30 --seed 3 --definition path/to/definition_folder

Writes household.json + day_000.json … in the format of shared/homer_plus (README there), so
`hearth eval`, every model and the simulator read generated days like HOMER+ days. The default
definition is Hearth's built-in household (hearth/data/builtin/: its rooms, objects, activity
scripts with 1–3 variations each, and hourly habits). The seed fixes the household's habits and
every day: the same seed gives byte-identical files.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hearth generate", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True, type=Path, help="folder to write household.json and day_NNN.json into")
    p.add_argument("--days", type=int, default=75, help="number of days (default: %(default)s, as HOMER+)")
    p.add_argument("--seed", type=int, default=0, help="seed for habits and days (default: %(default)s)")
    p.add_argument("--definition", type=Path, default=None,
                   help="folder with household.json (nodes with parent) and scripts.json (default: built-in)")
    p.add_argument("--name", default=None, help="household name written to household.json (default: the definition's)")
    p.add_argument("--force", action="store_true", help="write into --out even if it already holds day files")
    return p


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    from rich.progress import track

    from hearth.data import DataError
    from hearth.data.generator import BUILTIN, RoutineGenerator, load_definition, start_time_stats, write_folder

    if args.days < 1:
        print("hearth generate: --days must be at least 1", file=sys.stderr)
        return 2
    if args.out.exists() and any(args.out.glob("day_*.json")) and not args.force:
        print(f"hearth generate: {args.out} already holds day files (use --force to overwrite)", file=sys.stderr)
        return 2
    try:
        definition = load_definition(args.definition or BUILTIN, name=args.name)
    except DataError as e:
        print(f"hearth generate: {e}", file=sys.stderr)
        return 1
    gen = RoutineGenerator(definition, seed=args.seed)
    days = [gen.day(k).day for k in track(range(args.days), description="sampling days", transient=True)]
    household = start_time_stats(definition.household, days)
    write_folder(args.out, household, days)
    moves = [int((d.location[1:] != d.location[:-1]).sum()) for d in days]
    print(f"wrote {args.days} days of household {household.name!r} ({household.n_nodes} nodes, "
          f"{len(household.movable)} movable) to {args.out}; moves a day {min(moves)}–{max(moves)} "
          f"(mean {sum(moves) / len(moves):.1f})")
    return 0
