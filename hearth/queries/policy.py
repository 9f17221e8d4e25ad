"""Choosing the one question worth asking, and folding its answer back in.

Candidates at a reference (METHOD.md): one activity question, and one object question per movable
object whose move within the horizon is uncertain (objects the model is more than 90 % sure will
move or stay are skipped). Each is valued by its expected information gain over the relocation
distribution, Σ_u p(u) (H(p) − H(p | u)), with p(u) from the model's own beliefs (the object's
move probability; the predicted next activity, or none), H(p | u) from the model conditioned on
u, and H(p) that of the belief the answers average back to (hearth.queries.gain). The best
question is asked when its gain reaches the threshold (bits, default 0.5) and the day's budget is
not spent. Activity answers beyond the `activity_answers` most likely are not rolled
out: they are taken to leave the entropy as it is, which keeps choosing fast (≤ 100 ms).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hearth.data import Day, Household
from hearth.model.base import Relocations

from .beliefs import Beliefs, to_relocations
from .gain import expected_gain
from .models import Asked, QueryModel
from .questions import ACTIVITY, HORIZON, NO_NEW_ACTIVITY, OBJECT, Question, activity_text, object_text

KINDS = (ACTIVITY, OBJECT)


@dataclass
class QueryConfig:
    threshold: float = 0.5  # bits of expected information gain needed to ask
    kinds: tuple[str, ...] = KINDS  # which questions may be asked (the ablation restricts this)
    confident: float = 0.9  # objects predicted to move or stay with more than this are not asked about
    activity_answers: int = 6  # most likely activity answers rolled out when valuing the activity question
    daily_budget: int | None = None  # at most this many questions a day (None: no limit)

    def __post_init__(self):
        bad = set(self.kinds) - set(KINDS)
        if bad:
            raise ValueError(f"unknown question kinds {sorted(bad)}; known: {list(KINDS)}")
        if not 0.5 <= self.confident <= 1.0:
            raise ValueError(f"confident must be in [0.5, 1], got {self.confident}")


@dataclass
class Candidate:
    question: Question
    answers: list[tuple[Asked, float]]  # hypothetical answers rolled out, with p(u)
    posteriors: list[Beliefs] = field(default_factory=list)  # the model given each answer

    def given(self, asked: Asked) -> Beliefs | None:
        for (a, _), b in zip(self.answers, self.posteriors):
            if a == asked:
                return b
        return None


class QueryPolicy:
    def __init__(self, model: QueryModel, household: Household, config: QueryConfig | None = None):
        self.model, self.household = model, household
        self.config = config or QueryConfig()
        self.names = list(household.names(household.movable))

    def candidates(self, b: Beliefs) -> list[Candidate]:
        cfg, out = self.config, []
        kinds = [k for k in cfg.kinds if k in self.model.kinds]
        if OBJECT in kinds:
            pm = b.p_move[HORIZON - 1]
            for m in np.nonzero((pm <= cfg.confident) & (pm >= 1 - cfg.confident))[0]:
                q = Question(OBJECT, self.names[m], text=object_text(self.names[m]))
                out.append(Candidate(q, [(Asked(b.ref, OBJECT, int(m), True), float(pm[m])),
                                         (Asked(b.ref, OBJECT, int(m), False), float(1 - pm[m]))]))
        if ACTIVITY in kinds and b.next_activity is not None:
            p = b.p_new_activity * b.next_activity
            top = [int(a) for a in np.argsort(-p, kind="stable")[: cfg.activity_answers] if p[a] > 0]
            answers = [(Asked(b.ref, ACTIVITY, activity=a), float(p[a])) for a in top]
            answers.append((Asked(b.ref, ACTIVITY, activity=-1), 1.0 - b.p_new_activity))
            likely = self.household.activities[top[0]] if top else None
            out.append(Candidate(Question(ACTIVITY, text=activity_text(likely)), answers))
        return out

    def value(self, ctx, beliefs: list[Beliefs]) -> list[list[Candidate]]:
        """Every candidate of every reference, rolled out under each answer and valued (batched)."""
        per_ref = [self.candidates(b) for b in beliefs]
        asked = [a for cands in per_ref for c in cands for a, _ in c.answers]
        base = {b.ref: b for b in beliefs}
        post = iter(self.model.conditioned(ctx, base, asked) if asked else [])
        for b, cands in zip(beliefs, per_ref):
            for c in cands:
                c.posteriors = [next(post) for _ in c.answers]
                gain = expected_gain(b.at_horizon(), [p for _, p in c.answers],
                                     [p.at_horizon() for p in c.posteriors])
                q = c.question
                c.question = Question(q.kind, q.about, round(gain, 4), q.text)
        return per_ref

    def best(self, cands: list[Candidate]) -> Candidate | None:
        return max(cands, key=lambda c: c.question.gain, default=None)

    def asked_for(self, ref: int, question: Question, answer: str) -> Asked | None:
        """The Asked of a textual answer, or None when it cannot be read (the prediction then stays)."""
        from .questions import parse_activity_answer, parse_object_answer

        if question.kind == OBJECT:
            moves = parse_object_answer(answer)
            if moves is None or question.about not in self.names:
                return None
            return Asked(ref, OBJECT, self.names.index(question.about), moves)
        label = parse_activity_answer(answer, self.household.activities)
        if label is None:
            return None
        return Asked(ref, ACTIVITY, activity=-1 if label == NO_NEW_ACTIVITY else self.household.activity_index[label])

    def posterior(self, ctx, base: Beliefs, cand: Candidate | None, asked: Asked) -> Beliefs:
        """The model given an answer (re-used from valuing when that answer was rolled out)."""
        got = cand.given(asked) if cand is not None else None
        return got if got is not None else self.model.conditioned(ctx, {base.ref: base}, [asked])[0]


class Asker:
    """The policy at one reference after another of a live day (services/predictor): keeps the
    day's question count for the budget and the last reference's candidates for conditioning.
    Implements services.predictor.logic.QuestionPolicy."""

    def __init__(self, policy: QueryPolicy):
        self.policy = policy
        self._day, self._count, self._last = None, 0, None

    def choose(self, model, household: Household, day: Day, ref: int, rel: Relocations) -> Question | None:
        cfg = self.policy.config
        if day.name != self._day:
            self._day, self._count = day.name, 0
        ctx = self.policy.model.prepare(household, day)
        base = self.policy.model.beliefs(ctx, np.array([ref]))[0]
        cands = self.policy.value(ctx, [base])[0]
        best = self.policy.best(cands)
        self._last = (day.name, ref, ctx, base, best)
        if best is None or best.question.gain < cfg.threshold:
            return None
        if cfg.daily_budget is not None and self._count >= cfg.daily_budget:
            return None
        self._count += 1
        return best.question

    def condition(self, model, household: Household, day: Day, ref: int, question: Question,
                  answer: str) -> Relocations | None:
        """The prediction given the answer; None when the answer cannot be read (keep the old one)."""
        asked = self.policy.asked_for(ref, question, answer)
        if asked is None:
            return None
        if self._last is not None and self._last[:2] == (day.name, ref):
            _, _, ctx, base, cand = self._last
            cand = cand if cand is not None and cand.question.kind == question.kind and \
                cand.question.about == question.about else None
        else:
            ctx = self.policy.model.prepare(household, day)
            base, cand = self.policy.model.beliefs(ctx, np.array([ref]))[0], None
        return to_relocations([self.policy.posterior(ctx, base, cand, asked)])
