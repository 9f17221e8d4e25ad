"""Choose a checkpoint's decision thresholds (and prior blend) again on its own hold-out days.

The network is not touched: this is the step that ends `hearth train` (training.choose_blend on the
checkpoint's early-stopping days, `summary["val_days"]`), run again with another threshold rule, so
that a checkpoint gets exactly the thresholds `hearth train --threshold-rule RULE` would give it.

    .venv/bin/python benchmarks/retune_checkpoints.py --data ../shared/homer_plus --rule half_best \\
        hearth/model/checkpoints/slatepro_{A,B,C}.pt
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hearth.data import household_folders, load_days, load_household
from hearth.model.inference import THRESHOLD_RULES
from hearth.model.neural import load_predictor


def retune(path: Path, data: Path, rule: str) -> tuple[np.ndarray, np.ndarray]:
    model = load_predictor(path)
    folder = household_folders(data)[model.vocab.household]
    household = load_household(folder)
    names = model.summary.get("val_days")
    if not names:
        raise SystemExit(f"{path}: the checkpoint does not name its hold-out days")
    before = model.thresholds.copy()
    model.train_config.threshold_rule = rule
    model.retune(household, load_days(folder, household, names))
    model.save(path)
    summary = path.with_suffix(".json")  # what `hearth train` wrote beside it
    if summary.exists():
        d = json.loads(summary.read_text())
        d.update(thresholds=[round(float(t), 4) for t in model.thresholds], blend=model.blend,
                 holdout_f1=round(float(model.summary["best_val_f1"]), 4))
        d.setdefault("train_config", {})["threshold_rule"] = rule
        summary.write_text(json.dumps(d, indent=1))
    return before, model.thresholds


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", type=Path, required=True, help="HOMER+ data root (householdX/ folders)")
    p.add_argument("--rule", choices=THRESHOLD_RULES, required=True)
    p.add_argument("checkpoints", nargs="+", type=Path)
    args = p.parse_args()
    for path in args.checkpoints:
        before, after = retune(path, args.data, args.rule)
        print(f"{path}: thresholds {np.round(before, 3).tolist()} -> {np.round(after, 3).tolist()}", flush=True)


if __name__ == "__main__":
    main()
