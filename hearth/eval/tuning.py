"""The one routine every model's thresholds and settings go through: cross-validation inside the
training days, never on the days being scored.

- `best_thresholds`: per window, the probability cut that maximises F1 on pooled predictions.
- `fit_tuned`: for each setting in the model's `search_space` (a class attribute: {name: [values]},
  optional), k-fold cross-validation over the training days (contiguous folds; each fold predicted
  by a model fitted on the others), thresholds tuned on the pooled out-of-fold predictions; the
  setting with the best out-of-fold F1 at the headline window wins; the final model is refitted on
  all training days with it and given the out-of-fold thresholds. `folds=1` is a hold-out split
  for expensive models (fit once on the first days, tune on the last ones, no refit).
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

import numpy as np

from hearth.data import Day, Household
from hearth.model.base import _REGISTRY, WINDOWS, Predictor, build

from .masking import mask_days
from .metrics import NO_MOVE, ground_truth, reference_ticks
from .protocol import HEADLINE_WINDOW

DEFAULT_FOLDS = 5
HOLDOUT_DAYS = 6  # for folds=1


@dataclass
class Pool:
    """Out-of-fold predictions pooled per window: candidate probabilities and whether each is right."""

    prob: list[list[np.ndarray]] = field(default_factory=lambda: [[] for _ in range(WINDOWS)])
    correct: list[list[np.ndarray]] = field(default_factory=lambda: [[] for _ in range(WINDOWS)])
    n_true: np.ndarray = field(default_factory=lambda: np.zeros(WINDOWS, np.int64))

    def add(self, prob: np.ndarray, dest: np.ndarray, truth: np.ndarray) -> None:
        for w in range(WINDOWS):
            p, d, t = prob[:, w].ravel(), dest[:, w].ravel(), truth[:, w].ravel()
            keep = p > 0
            self.prob[w].append(p[keep])
            self.correct[w].append((d[keep] == t[keep]) & (t[keep] != NO_MOVE))
            self.n_true[w] += int((t != NO_MOVE).sum())

    def thresholds(self) -> tuple[np.ndarray, np.ndarray]:
        out = [best_threshold(np.concatenate(self.prob[w]), np.concatenate(self.correct[w]), self.n_true[w])
               for w in range(WINDOWS)]
        return np.array([t for t, _ in out]), np.array([f for _, f in out])


def best_threshold(prob: np.ndarray, correct: np.ndarray, n_true: int) -> tuple[float, float]:
    """(threshold, F1): predicting `prob >= threshold` maximises F1 = 2TP / (|R̂| + |R|) here.

    The cut is placed halfway between the lowest kept and the highest dropped probability.
    """
    if len(prob) == 0 or n_true == 0:
        return float("inf"), 0.0
    order = np.argsort(-prob, kind="stable")
    p, c = prob[order], correct[order]
    tp = np.cumsum(c)
    n_pred = np.arange(1, len(p) + 1)
    last_of_tie = np.r_[p[1:] < p[:-1], True]  # a cut can only fall between distinct values
    score = np.where(last_of_tie, 2 * tp / (n_pred + n_true), -1.0)
    i = int(np.argmax(score))
    if score[i] <= 0:
        return float("inf"), 0.0
    below = p[i + 1] if i + 1 < len(p) else 0.0
    return float((p[i] + below) / 2), float(score[i])


def grid(cls: type[Predictor], fixed: dict | None = None) -> list[dict]:
    """Every setting of the model's search_space, with `fixed` values overriding it."""
    space = {k: list(v) for k, v in getattr(cls, "search_space", {}).items()}
    for k, v in (fixed or {}).items():
        space[k] = [v]
    keys = list(space)
    return [dict(zip(keys, vals)) for vals in itertools.product(*(space[k] for k in keys))] or [{}]


def folds_of(n_days: int, folds: int) -> list[np.ndarray]:
    return [f for f in np.array_split(np.arange(n_days), folds) if len(f)]


@dataclass
class Tuned:
    predictor: Predictor
    config: dict
    thresholds: np.ndarray  # (W,)
    cv_f1: np.ndarray  # (W,) out-of-fold F1 of the chosen setting
    trials: list[tuple[dict, float]]  # (setting, out-of-fold headline F1) for every setting tried
    seconds: float


def out_of_fold(name: str, config: dict, household: Household, days: list[Day], masked: list[Day],
                folds: int, truths: list[np.ndarray] | None = None) -> tuple[Pool, Predictor | None]:
    """Pool of out-of-fold predictions; with folds=1 also the hold-out-fitted predictor.

    truths: ground truth of each day at references 1…102 (computed here if not given)."""
    pool = Pool()
    if folds == 1:
        split = [np.arange(max(1, len(days) - HOLDOUT_DAYS), len(days))]
    else:
        split = folds_of(len(days), folds)
    model = None
    for held in split:
        rest = [masked[i] for i in range(len(days)) if i not in set(held.tolist())]
        model = build(name, **config)
        model.fit(household, rest, [masked[i] for i in held])
        for i in held:
            refs = reference_ticks(days[i].n_ticks)
            rel = model.predict_day(household, masked[i], refs)
            truth = truths[i] if truths is not None else ground_truth(household, days[i], refs)
            pool.add(rel.prob, rel.dest, truth)
    return pool, (model if folds == 1 else None)


def fit_tuned(name: str, household: Household, train_days: list[Day], availability: float = 100,
              seed: int = 0, folds: int | None = None, fixed: dict | None = None) -> Tuned:
    """Choose settings and per-window thresholds by cross-validation on `train_days`; fit; return."""
    import hearth.model  # noqa: F401  (registers the built-in predictors)

    cls = _REGISTRY[name] if name in _REGISTRY else type(build(name))
    folds = folds or getattr(cls, "cv_folds", DEFAULT_FOLDS)
    if len(train_days) < 2:
        raise ValueError("threshold tuning needs at least 2 training days")
    folds = min(folds, len(train_days))
    start = time.perf_counter()
    masked = mask_days(household, train_days, availability, seed, stream="train")
    truths = [ground_truth(household, d, reference_ticks(d.n_ticks)) for d in train_days]
    best = None
    trials = []
    for config in grid(cls, fixed):
        pool, holdout_model = out_of_fold(name, config, household, train_days, masked, folds, truths)
        thresholds, cv_f1 = pool.thresholds()
        trials.append((config, float(cv_f1[HEADLINE_WINDOW - 1])))
        if best is None or cv_f1[HEADLINE_WINDOW - 1] > best[2][HEADLINE_WINDOW - 1]:
            best = (config, thresholds, cv_f1, holdout_model)
    config, thresholds, cv_f1, model = best
    if model is None:  # k-fold: refit on every training day with the chosen setting
        model = build(name, **config)
        model.fit(household, masked, masked[-max(1, len(masked) // folds):])
    model.thresholds = thresholds.copy()
    return Tuned(model, config, thresholds, cv_f1, trials, time.perf_counter() - start)
