"""`hearth train`: train a neural routine model (slatepro, stot) for one household, write a checkpoint.

Trains on the training days (default 000–059) minus a hold-out of their last days (default 6), which
alone serves early stopping and the per-window decision thresholds; the protocol's validation days
(060–064) are never read. Activity labels are masked per day and epoch at a random availability
(0/25/50/75/100 %), so one model serves any availability, unless --availability fixes it.
Two seeds are trained side by side, one per core, and the one with the better hold-out F1 is kept
(--seeds). Seeded and repeatable. The checkpoint is self-describing (config, vocabulary, schema version,
thresholds, count priors) and loads without a bus or a data folder:

    hearth eval --train DATA --test DATA --model slatepro --checkpoint OUT/slatepro_{household}.pt
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hearth train", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="example: hearth train --data ../shared/homer_plus --household A "
                                       "--model slatepro --out runs/train")
    p.add_argument("--data", required=True, type=Path, help="data root with householdX/ folders (or one household folder)")
    p.add_argument("--household", required=True, help="household name, e.g. A")
    p.add_argument("--model", default="slatepro", choices=["slatepro", "stot"], help="model (default slatepro)")
    p.add_argument("--availability", type=float, metavar="P",
                   help="fixed label availability in %% during training (default: drawn per day and epoch)")
    p.add_argument("--epochs", type=int, help="maximum epochs (default: the training config's)")
    p.add_argument("--lr-schedule", choices=["constant", "cosine"],
                   help="learning rate over the steps: constant (the default) or cosine, decayed to 0 over --epochs")
    p.add_argument("--patience", type=int, help="epochs without a better hold-out F1 before stopping")
    p.add_argument("--validate-from", type=int, metavar="E",
                   help="first epoch scored on the hold-out for early stopping (the last is always scored; default: "
                        "the training config's, 10: hold-out F1 rose through the first ten epochs in every run)")
    p.add_argument("--seed", type=int, default=0, help="seed of initialisation, masks and order (default 0)")
    p.add_argument("--seeds", type=int, default=2, metavar="N",
                   help="train N seeds (--seed, --seed + 1, …), each in its own process, and keep the one with the "
                        "best hold-out F1 (default 2: one per core of a 2-core machine; 1 trains --seed alone)")
    p.add_argument("--jobs", type=int, help="with --seeds: trainings at once, one core each (default: N, at most "
                   "the number of cores)")
    p.add_argument("--train-days", default="000-059", help="training days (default 000-059)")
    p.add_argument("--holdout", type=int, default=6, help="last N training days held out for early stopping (default 6)")
    p.add_argument("--config", help="JSON object of model options, e.g. '{\"d_latent\": 16}'")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1: faster than 2 on 2 busy cores)")
    p.add_argument("--max-minutes", type=float, help="wall-clock budget for training (default none; a budget makes the result depend on machine load)")
    p.add_argument("--ema", type=float, dest="ema_decay",
                   help="decay per step of a moving average of the weights, validated and kept instead of the last "
                        "step's (default: the training config's)")
    p.add_argument("--threshold-rule", choices=["best", "half_best"],
                   help="how the hold-out gives the decision thresholds: 'best', the F1-maximising cut there, or "
                        "'half_best', half that F1 (less noisy on a few days; default: the training config's)")
    p.add_argument("--out", required=True, type=Path, help="output folder: MODEL_HOUSEHOLD.pt and MODEL_HOUSEHOLD.json")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    from rich.console import Console

    from hearth.data import DataError, household_folders, load_days, load_household

    console = Console()
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    try:
        if not args.data.is_dir():
            raise DataError(str(args.data), "folder", "not found")
        folders = household_folders(args.data)
        if args.household not in folders:
            raise DataError(str(args.data), "household", f"{args.household!r} not found (have {sorted(folders)})")
    except DataError as e:
        console.print(f"[red]hearth train: {e}[/]")
        return 2
    if args.seeds < 1 or (args.jobs is not None and args.jobs < 1):
        console.print("[red]hearth train: --seeds and --jobs must be at least 1[/]")
        return 2
    if args.seeds > 1:  # each child checks the rest; this process stays small (no torch, no days) meanwhile
        return train_seeds(argv, args, console)
    from hearth.eval.protocol import parse_day_range, select_days
    from hearth.model.base import build

    try:
        household = load_household(folders[args.household])
        names = parse_day_range(args.train_days)
        days = select_days(load_days(folders[args.household], household, names), names, str(folders[args.household]))
        if not 1 <= args.holdout < len(days):
            raise ValueError(f"--holdout {args.holdout} must leave training days (have {len(days)})")
        config = json.loads(args.config) if args.config else {}
        if not isinstance(config, dict):
            raise ValueError("--config must be a JSON object")
    except (DataError, ValueError) as e:
        console.print(f"[red]hearth train: {e}[/]")
        return 2
    train_cfg = {"seed": args.seed, "threads": args.threads}
    if args.availability is not None:
        if not 0 <= args.availability <= 100:
            console.print(f"[red]hearth train: --availability must be in 0…100, got {args.availability}[/]")
            return 2
        train_cfg["availability"] = args.availability / 100
    for key, value in (("epochs", args.epochs), ("patience", args.patience), ("validate_from", args.validate_from),
                       ("max_minutes", args.max_minutes), ("lr_schedule", args.lr_schedule),
                       ("ema_decay", args.ema_decay), ("threshold_rule", args.threshold_rule)):
        if value is not None:
            train_cfg[key] = value
    try:
        model = build(args.model, config=config, train_config=train_cfg, progress=not args.quiet)
    except (TypeError, ValueError) as e:
        console.print(f"[red]hearth train: {e}[/]")
        return 2
    train, hold = days[:-args.holdout], days[-args.holdout:]
    console.print(f"training {args.model} for household {household.name} on {len(train)} days "
                  f"({train[0].name}–{train[-1].name}), early stopping on {hold[0].name}–{hold[-1].name}")
    start = time.perf_counter()
    model.fit(household, train, hold)
    seconds = time.perf_counter() - start
    stem = f"{args.model}_{household.name}"
    path = model.save(args.out / f"{stem}.pt")
    summary = {"model": args.model, "household": household.name, "seconds": round(seconds, 1),
               "cpu_seconds": round(model.summary["cpu_seconds"], 1),
               "best_epoch": model.summary["best_epoch"], "holdout_f1": round(model.summary["best_val_f1"], 4),
               "network_holdout_f1": round(model.summary["network_val_f1"], 4), "blend": model.blend,
               "blend_trials": model.summary["blend_trials"], "peak_rss_mb": round(model.summary["peak_rss_mb"]),
               "thresholds": [round(float(t), 4) for t in model.thresholds], "config": model.config.to_dict(),
               "train_config": model.train_config.to_dict(), "history": model.summary["history"]}
    (args.out / f"{stem}.json").write_text(json.dumps(summary, indent=1))
    console.print(f"best epoch {summary['best_epoch']}, hold-out F1@30min {summary['holdout_f1']:.3f} "
                  f"(network alone {summary['network_holdout_f1']:.3f}, prior blend {model.blend:g}), "
                  f"{seconds:.0f} s; wrote {path} ({path.stat().st_size / 1024:.0f} KiB) and {stem}.json")
    return 0


class SeedFailed(Exception):
    def __init__(self, seed: int, rc: int, log: Path):
        super().__init__(f"seed {seed} exited {rc}")
        self.seed, self.rc, self.log = seed, rc, log


def train_seeds(argv: list[str], args, console) -> int:
    """Train seeds --seed … --seed + N - 1 in child processes (`hearth train` each, one core each) and
    keep the checkpoint with the best hold-out F1; the others' figures go into its summary.

    Seeds of one procedure differ by up to 0.02 F1 on five scored days; keeping the better of two by
    hold-out F1 gained +0.002 macro over 20 scored days (docs/results/models_validation.md), and on
    a 2-core machine the second core is otherwise idle while one trains."""
    import os
    import shutil
    import subprocess
    import tempfile
    from concurrent.futures import ThreadPoolExecutor

    seeds = list(range(args.seed, args.seed + args.seeds))
    jobs = args.jobs or min(len(seeds), os.cpu_count() or 1)
    stem = f"{args.model}_{args.household}"
    args.out.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="hearth_seeds_", dir=args.out))  # kept when a seed crashes: its log
    console.print(f"training {len(seeds)} seeds ({', '.join(map(str, seeds))}), {jobs} at a time; logs in {work}")
    start = time.perf_counter()

    def run(seed: int) -> dict:
        out = work / f"seed_{seed}"
        out.mkdir(parents=True)
        cmd = [sys.executable, "-m", "hearth.cli", "train", *argv, "--seed", str(seed), "--seeds", "1",
               "--out", str(out), "--quiet"]  # later options win
        with open(out / "train.log", "w") as log:
            rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT).returncode
        if rc != 0:
            raise SeedFailed(seed, rc, out / "train.log")
        summary = json.loads((out / f"{stem}.json").read_text())
        console.print(f"seed {seed}: hold-out F1@30min {summary['holdout_f1']:.4f} (best epoch "
                      f"{summary['best_epoch']}, {summary['seconds']:.0f} s)")
        return {"seed": seed, "holdout_f1": summary["holdout_f1"], "best_epoch": summary["best_epoch"],
                "seconds": summary["seconds"], "peak_rss_mb": summary["peak_rss_mb"], "dir": out}

    try:
        with ThreadPoolExecutor(jobs) as pool:
            trials = list(pool.map(run, seeds))
    except SeedFailed as e:
        tail = e.log.read_text().strip().splitlines()[-5:]
        if e.rc == 2:  # bad input: the child's message says it all; nothing worth keeping
            shutil.rmtree(work)
            console.print("\n".join(tail), markup=False, highlight=False)
            return 2
        console.print(f"[red]hearth train: seed {e.seed} failed (exit {e.rc}; log {e.log}):[/]")
        console.print("\n".join(tail), markup=False, highlight=False)
        return e.rc
    best = max(trials, key=lambda t: (t["holdout_f1"], -t["seed"]))  # ties: the lower seed
    record = [{k: v for k, v in t.items() if k != "dir"} for t in trials]
    from hearth.model import checkpoint  # only now: while the seeds train, this process holds no torch

    path = checkpoint.copy_with_summary(best["dir"] / f"{stem}.pt", args.out / f"{stem}.pt", seed_trials=record)
    summary = json.loads((best["dir"] / f"{stem}.json").read_text())
    summary.update(seed_trials=record, chosen_seed=best["seed"], seconds=round(time.perf_counter() - start, 1),
                   peak_rss_mb_all_jobs=round(sum(sorted(t["peak_rss_mb"] for t in trials)[-jobs:])))  # at once, at most
    (args.out / f"{stem}.json").write_text(json.dumps(summary, indent=1))
    shutil.rmtree(work)
    console.print(f"kept seed {best['seed']} (hold-out F1@30min {best['holdout_f1']:.4f}), "
                  f"{summary['seconds']:.0f} s in all; wrote {path} and {stem}.json")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
