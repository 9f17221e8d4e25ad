"""The evaluation protocol of shared/docs/EVALUATION.md: metrics, masking, breakdowns, threshold
tuning by cross-validation on training days, JSON-lines export and its scorer, plots."""

from .masking import AVAILABILITIES, mask_day, mask_days
from .metrics import NO_MOVE, count, f1, ground_truth, precision_recall, reference_ticks
from .protocol import HEADLINE_WINDOW, HouseholdEval, evaluate, macro, parse_day_range, summarize

__all__ = ["AVAILABILITIES", "HEADLINE_WINDOW", "NO_MOVE", "HouseholdEval", "count", "evaluate", "f1",
           "ground_truth", "macro", "mask_day", "mask_days", "parse_day_range", "precision_recall",
           "reference_ticks", "summarize"]
