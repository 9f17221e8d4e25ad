"""Offline evaluation of interactive queries (EVALUATION.md "Queries") with the oracle.

For every reference of every day, the policy values each candidate question from the model's own
beliefs (hearth.queries); the oracle answers from the unmasked day; the prediction given that
answer replaces the plain one when the question's gain reaches the threshold. What the threshold
changes is only whether to ask, so one pass per day gives F1 and query rate at every threshold,
for each choice of question kinds: "free" (the best of both), "object" only, "activity" only.
"""

from __future__ import annotations

import pickle
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hearth.data import Day, Household
from hearth.model.base import Predictor
from hearth.queries import OBJECT, QueryConfig, QueryPolicy, oracle_answer, query_model
from hearth.queries.beliefs import to_relocations

from . import query_cache
from .masking import mask_day
from .metrics import ground_truth, reference_ticks
from .protocol import tally

MODES = {"free": ("activity", "object"), "object": ("object",), "activity": ("activity",)}
ANSWER_OPTIONS: dict = {}  # hearth.queries.likelihood.AnswerLikelihood options
THRESHOLD_GRID = np.round(np.concatenate([np.arange(0.0, 1.0, 0.05), np.arange(1.0, 3.01, 0.1)]), 3)


@dataclass
class DayQueries:
    """One day: the plain prediction and, per mode, the best question, its gain and the prediction
    given the oracle's answer (everything per reference)."""

    day: Day
    refs: np.ndarray
    truth: np.ndarray  # (R, W, M)
    dest: np.ndarray  # (R, W, M) plain
    prob: np.ndarray
    gain: dict[str, np.ndarray] = field(default_factory=dict)  # mode -> (R,), -inf where no candidate
    q_dest: dict[str, np.ndarray] = field(default_factory=dict)  # mode -> (R, W, M)
    q_prob: dict[str, np.ndarray] = field(default_factory=dict)
    asked: dict[str, list] = field(default_factory=dict)  # mode -> per reference {kind, about, answer} or None


def query_day(policy: QueryPolicy, household: Household, day: Day, availability: float, seed: int) -> DayQueries:
    refs = reference_ticks(day.n_ticks)
    masked = mask_day(household, day, availability, seed)
    model = policy.model
    ctx = model.prepare(household, masked)
    base = model.beliefs(ctx, refs)
    plain = to_relocations(base)
    cands = policy.value(ctx, base)
    out = DayQueries(day, refs, ground_truth(household, day, refs), plain.dest, plain.prob)
    chosen, missing = {}, []  # (mode, i) -> (question, answer, Asked, candidate); answers not rolled out yet
    for mode, kinds in MODES.items():
        for i, (b, cs) in enumerate(zip(base, cands)):
            best = policy.best([c for c in cs if c.question.kind in kinds])
            if best is None:
                continue
            q = best.question
            answer = oracle_answer(household, day, int(refs[i]), q.kind, q.about)  # the unmasked day
            asked = policy.asked_for(int(refs[i]), q, answer)
            chosen[mode, i] = (q, answer, asked, best)
            if best.given(asked) is None:
                missing.append(asked)
    extra = dict(zip(missing, model.conditioned(ctx, {b.ref: b for b in base}, missing))) if missing else {}
    for mode in MODES:
        gain = np.full(len(refs), -np.inf)
        dest, prob, asked_at = plain.dest.copy(), plain.prob.copy(), [None] * len(refs)
        for i in range(len(refs)):
            if (mode, i) not in chosen:
                continue
            q, answer, asked, best = chosen[mode, i]
            post = best.given(asked) or extra[asked]
            d, p = post.relocations()
            gain[i], dest[i], prob[i] = q.gain, d, p
            asked_at[i] = {"kind": q.kind, "about": q.about if q.kind == OBJECT else None, "answer": answer,
                           "gain": q.gain}
        out.gain[mode], out.q_dest[mode], out.q_prob[mode], out.asked[mode] = gain, dest, prob, asked_at
    return out


@dataclass
class QueryEval:
    household: Household
    thresholds: np.ndarray  # the predictor's per-window decision thresholds
    days: list[DayQueries]
    seconds: float = 0.0

    def asking(self, mode: str, threshold: float, budget: int | None = None) -> list[np.ndarray]:
        """Per day, (R,) bool: where a question is asked (the first `budget` of the day at most)."""
        out = []
        for d in self.days:
            ask = d.gain[mode] >= threshold
            if budget is not None:
                ask &= np.cumsum(ask) <= budget
            out.append(ask)
        return out

    def counts(self, mode: str | None, threshold: float = np.inf, budget: int | None = None) -> tuple[np.ndarray, int, int]:
        """(C[A, W, M, 3], questions asked, predictions made); mode None: no questions."""
        h = self.household
        C = np.zeros((len(h.activities),) + self.days[0].dest.shape[1:] + (3,), np.int64) if self.days else None
        asked = n = 0
        masks = self.asking(mode, threshold, budget) if mode else [np.zeros(len(d.refs), bool) for d in self.days]
        for d, ask in zip(self.days, masks):
            dest = np.where(ask[:, None, None], d.q_dest[mode], d.dest) if mode else d.dest
            prob = np.where(ask[:, None, None], d.q_prob[mode], d.prob) if mode else d.prob
            predicted = prob >= self.thresholds[None, :, None]
            C += tally(h, d.day, d.refs, predicted, dest, d.truth)
            asked, n = asked + int(ask.sum()), n + len(d.refs)
        return C, asked, n

    def queries(self, mode: str, threshold: float, budget: int | None = None) -> dict:
        """{(day, ref): query record} for the JSON-lines export."""
        out = {}
        for d, ask in zip(self.days, self.asking(mode, threshold, budget)):
            for i in np.nonzero(ask)[0]:
                q = dict(d.asked[mode][i])
                q.pop("gain", None)
                out[(d.day.name, int(d.refs[i]))] = q
        return out

    def day_predictions(self, mode: str, threshold: float, budget: int | None = None):
        """hearth.eval.protocol.DayPredictions of the interactive predictions (for the export)."""
        from .protocol import DayPredictions

        result = []
        for d, ask in zip(self.days, self.asking(mode, threshold, budget)):
            dest = np.where(ask[:, None, None], d.q_dest[mode], d.dest)
            prob = np.where(ask[:, None, None], d.q_prob[mode], d.prob)
            result.append(DayPredictions(d.day, d.refs, prob >= self.thresholds[None, :, None], dest, prob, d.truth))
        return result


def evaluate_queries(predictor: Predictor, household: Household, days: list[Day], availability: float = 100,
                     seed: int = 0, config: QueryConfig | None = None, on_day=None,
                     cache: Path | None = None, answer_days: list[Day] | None = None) -> QueryEval:
    """One pass over the days with every mode's best question valued and answered. `cache`: a
    folder keeping each day's result, so that an interrupted or parallel run (one household per
    process) is not computed twice; a file is named by the content hash of everything it depends on
    (the model's weights and thresholds, the configuration, the answer days, the day, the code:
    hearth.eval.query_cache), so a changed checkpoint never reuses another's results.
    `answer_days`: training days on which how answers bear on other objects is counted (none: only
    the model's own conditioning)."""
    config = config or QueryConfig()
    model = query_model(predictor)
    if answer_days:
        model.fit_answers(household, answer_days, **ANSWER_OPTIONS)
    policy = QueryPolicy(model, household, config)
    start = time.perf_counter()
    result = QueryEval(household, np.asarray(predictor.thresholds, dtype=np.float64), [])
    run = query_cache.run_key(predictor, config, answer_days, ANSWER_OPTIONS) if cache is not None else None
    if cache is not None and run is None:
        warnings.warn(f"{predictor.name}: its content cannot be hashed, so query results are not cached")
    for day in days:
        path = query_cache.day_path(cache, run, household, day, availability, seed) if run else None
        if path is not None and path.exists():
            result.days.append(pickle.loads(path.read_bytes()))
        else:
            result.days.append(query_day(policy, household, day, availability, seed))
            if path is not None:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.with_suffix(".tmp").write_bytes(pickle.dumps(result.days[-1]))
                path.with_suffix(".tmp").replace(path)
        if on_day is not None:
            on_day(day)
    result.seconds = time.perf_counter() - start
    return result


def choose_threshold(evals: list[QueryEval], mode: str = "free", max_rate: float = 0.18, window: int = 3,
                     grid=THRESHOLD_GRID, budget: int | None = None) -> tuple[float, float, float]:
    """The threshold (from `grid`) with the best macro F1 at `window` whose pooled query rate is at most
    `max_rate`, on the days of `evals` (never the scored days), with the daily `budget` in place as it
    will be when scoring. Returns (threshold, F1, rate)."""
    from .metrics import f1

    best = (float(grid[-1]), -1.0, 0.0)
    for th in grid:
        stats = [e.counts(mode, th, budget) for e in evals]
        rate = sum(s[1] for s in stats) / max(sum(s[2] for s in stats), 1)
        score = float(np.mean([f1(s[0].sum(axis=(0, 2)))[window - 1] for s in stats]))
        if rate <= max_rate and score > best[1]:
            best = (float(th), score, rate)
    return best
