"""Score a fitted predictor on a household's days exactly as EVALUATION.md says.

The predictor gets each day masked to the availability; the ground truth is always taken from the
unmasked day. Counts are kept per (true activity at the reference, window, object) so that every
breakdown is a sum (hearth.eval.breakdown).
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field

import numpy as np

from hearth.data import DataError, Day, Household
from hearth.model.base import WINDOWS, Predictor

from .breakdown import by_activity, by_group, by_object
from .masking import mask_day
from .metrics import f1, ground_truth, outcomes, precision_recall, reference_ticks

HEADLINE_WINDOW = 3  # 30 minutes


@dataclass
class DayPredictions:
    """One day's predicted sets next to its ground truth (everything (R, W, M))."""

    day: Day  # unmasked
    refs: np.ndarray
    predicted: np.ndarray
    dest: np.ndarray
    prob: np.ndarray
    truth: np.ndarray


@dataclass
class HouseholdEval:
    household: Household
    availability: float
    C: np.ndarray  # (A, W, M, 3) counts [TP, FP, FN]
    days: list[DayPredictions] = field(default_factory=list)
    seconds: float = 0.0  # time spent predicting and counting

    @property
    def counts(self) -> np.ndarray:
        return self.C.sum(axis=(0, 2))  # (W, 3)


def tally(household: Household, day: Day, refs, predicted, dest, truth) -> np.ndarray:
    """C[A, W, M, 3] of one day: outcomes summed by the true activity at each reference."""
    tp, fp, fn = outcomes(predicted, dest, truth)
    per_ref = np.stack([tp, fp, fn], axis=-1).astype(np.int64)  # (R, W, M, 3)
    C = np.zeros((len(household.activities),) + per_ref.shape[1:], dtype=np.int64)
    np.add.at(C, day.activity[refs], per_ref)
    return C


def evaluate(predictor: Predictor, household: Household, days: list[Day], availability: float = 100,
             seed: int = 0, keep: bool = True, on_day=None) -> HouseholdEval:
    """Predict every reference 1…102 of every day (masked at `availability`) and count."""
    M = len(household.movable)
    result = HouseholdEval(household, availability, np.zeros((len(household.activities), WINDOWS, M, 3), np.int64))
    start = time.perf_counter()
    for day in days:
        refs = reference_ticks(day.n_ticks)
        rel = predictor.predict_day(household, mask_day(household, day, availability, seed), refs)
        if rel.dest.shape != (len(refs), WINDOWS, M):
            raise ValueError(f"{predictor.name}: predicted shape {rel.dest.shape}, expected {(len(refs), WINDOWS, M)}")
        predicted = predictor.decide(rel)
        truth = ground_truth(household, day, refs)
        result.C += tally(household, day, refs, predicted, rel.dest, truth)
        if keep:
            result.days.append(DayPredictions(day, refs, predicted, rel.dest, rel.prob, truth))
        if on_day is not None:
            on_day(day)
    result.seconds = time.perf_counter() - start
    return result


def summarize_counts(counts: np.ndarray) -> dict:
    """{counts, precision, recall, f1} lists over windows from (W, 3) counts."""
    p, r = precision_recall(counts)
    return {"counts": np.asarray(counts).tolist(), "precision": p.round(4).tolist(),
            "recall": r.round(4).tolist(), "f1": f1(counts).round(4).tolist()}


def summarize(C: np.ndarray, household: Household, group: np.ndarray | None = None) -> dict:
    """JSON-ready summary of one household's C tensor, with every breakdown."""
    out = summarize_counts(C.sum(axis=(0, 2)))
    out["activities"] = {a: summarize_counts(c) for a, c in by_activity(C, household).items()}
    out["objects"] = {o: summarize_counts(c) for o, c in by_object(C, household).items()}
    if group is not None:
        out["groups"] = {g: summarize_counts(c) for g, c in by_group(C, group).items()}
    return out


def macro(summaries: dict[str, dict]) -> dict:
    """Mean over households of precision, recall, F1 per window (and per consistency group)."""
    keys = ("precision", "recall", "f1")
    out = {k: np.mean([s[k] for s in summaries.values()], axis=0).round(4).tolist() for k in keys}
    if all("groups" in s for s in summaries.values()) and summaries:
        names = next(iter(summaries.values()))["groups"].keys()
        out["groups"] = {g: {"f1": np.mean([s["groups"][g]["f1"] for s in summaries.values()], axis=0).round(4).tolist(),
                             "moves": int(sum(np.asarray(s["groups"][g]["counts"])[HEADLINE_WINDOW - 1][[0, 2]].sum()
                                              for s in summaries.values()))}
                         for g in names}
    return out


def parse_day_range(text: str) -> list[str]:
    """'000-059' or '060,061,063' or '000-004,010' → zero-padded day names."""
    names: list[str] = []
    for part in text.split(","):
        part = part.strip()
        m = re.fullmatch(r"(\d+)\s*-\s*(\d+)", part)
        if m:
            width = len(m.group(1))
            lo, hi = int(m.group(1)), int(m.group(2))
            if hi < lo:
                raise ValueError(f"day range {part!r} is empty")
            names += [str(i).zfill(width) for i in range(lo, hi + 1)]
        elif part.isdigit():
            names.append(part)
        elif part:
            raise ValueError(f"bad day list {text!r} (expected e.g. 000-059 or 060,061)")
    return names


def select_days(days: list[Day], names: list[str], source: str) -> list[Day]:
    """Those of `days` named in `names`, failing clearly if some are missing."""
    have = {d.name: d for d in days}
    missing = [n for n in names if n not in have]
    if missing:
        raise DataError(source, "days", f"missing day(s) {missing[:5]}{'…' if len(missing) > 5 else ''}")
    return [have[n] for n in names]


def validation_split(root, households: str = "ABC", train: str = "000-059", test: str = "060-064"
                     ) -> dict[str, tuple[Household, list[Day], list[Day]]]:
    """{household: (household, training days, scored days)} of a HOMER+ data root (the validation protocol)."""
    from pathlib import Path

    from hearth.data import load_days, load_household

    out = {}
    for h in households:
        folder = Path(root) / f"household{h}"
        household = load_household(folder)
        days = load_days(folder, household)
        out[h] = (household, select_days(days, parse_day_range(train), str(folder)),
                  select_days(days, parse_day_range(test), str(folder)))
    return out
