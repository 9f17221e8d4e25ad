"""The predictor side of questions: hearth.queries asked through the dialogue service (services/predictor calls this).

Asking waits for a person, so it runs on a thread of its own: the plain prediction is published at
once, and when a usable answer comes back the prediction given it is published for the same tick
(same stamp, `question` filled in the TickPrediction). No answer, a refusal (rate limit) or a
garbled answer leaves the published prediction as it is; each case is counted.
"""

from __future__ import annotations

import itertools
import threading

from hearth.bus import BusError, keys
from hearth.msgs import Answer, Question, QuestionKind

_ids = itertools.count(1)


def asker(household, options: dict, days=None):
    """hearth.queries.Asker for the model the logic will install (built lazily per model); `days()`
    gives the observed days on which how answers bear on other objects is counted."""
    from hearth.queries import QueryConfig

    config = QueryConfig(**{k: tuple(v) if k == "kinds" else v for k, v in options.items()})
    return _LazyAsker(config, days)


class _LazyAsker:
    """Builds the QueryPolicy for whichever model is installed (a refit swaps the model)."""

    def __init__(self, config, days=None):
        self.config, self.days, self._model, self._asker = config, days, None, None

    def _for(self, model, household):
        from hearth.queries import Asker, QueryPolicy, query_model

        if model is not self._model:
            qm = query_model(model)
            observed = list(self.days() if self.days else [])
            if observed:
                qm.fit_answers(household, observed)
            self._model, self._asker = model, Asker(QueryPolicy(qm, household, self.config))
        return self._asker

    def choose(self, model, household, day, ref, rel):
        return self._for(model, household).choose(model, household, day, ref, rel)

    def condition(self, model, household, day, ref, question, answer):
        return self._for(model, household).condition(model, household, day, ref, question, answer)


def ask_in_background(service, pred, stamp_ns: int) -> threading.Thread:
    t = threading.Thread(target=_ask, args=(service, pred, stamp_ns), name="predictor-ask", daemon=True)
    t.start()
    return t


def _ask(service, pred, stamp_ns: int) -> None:
    from services.predictor.service import to_message

    q = pred.question
    msg = Question(header=service.header(stamp_ns), id=next(_ids), text=q.text, about=q.about or "",
                   kind=QuestionKind.QUESTION_KIND_OBJECT if q.kind == "object" else QuestionKind.QUESTION_KIND_ACTIVITY,
                   window=3, expected_gain=float(q.gain), timeout_s=service.config.ask_timeout_s - 5.0)
    try:
        answer = service.bus.request(keys.ask(service.home), msg, Answer, timeout=service.config.ask_timeout_s)
    except BusError as e:
        service.counters["questions_unanswered"] += 1
        service.log.info("question %r: %s", q.text, e)
        return
    if not answer.answered:
        service.counters["questions_unanswered"] += 1
        service.log.info("question %r: no usable answer%s; prediction kept", q.text, " (timeout)" if answer.timeout else "")
        return
    with service._lock:
        conditioned = service.logic.answered(pred.day, pred.tick, q, answer.answer)
        if conditioned is None:
            service.counters["answers_unused"] += 1
            return
        out = to_message(conditioned, stamp_ns, service.header)
        service._out.put(out)
        service.counters["predictions_conditioned"] += 1
