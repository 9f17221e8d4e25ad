"""dialogue: the predictor's questions to the resident, asked one at a time (see README.md).

Serves `hearth/<home>/dialogue/ask` (Question -> Answer). Each question is rendered, rate-limited,
answered by the configured answerer and replied to; both the question and the answer are also
published (`dialogue/question`, `dialogue/answer`) so that the recorder keeps them. The answerers
that need someone else are queryables too: the simulated resident (`resident/ask`, sim_robot's
bridge) and a person running `hearth ask` (`terminal/ask`). A request made from a bus callback
does not block the bus (hearth.bus.zenoh_bus), so waiting for a person is safe here.
"""

from __future__ import annotations

import itertools
import threading
import time
from dataclasses import dataclass

from hearth.bus import BusError, BusTimeout, keys
from hearth.msgs import Answer, Question, QuestionKind
from hearth.runtime import ConfigError, Service, ServiceConfig, option, resolve_path

from services.dialogue.logic import ACTIVITY, OBJECT, Asking, DialogueLogic, answerer_names, build_answerer, render

KIND_OF = {QuestionKind.QUESTION_KIND_ACTIVITY: ACTIVITY, QuestionKind.QUESTION_KIND_OBJECT: OBJECT}


def question_key(home: str) -> str:
    return keys.topic(home, "dialogue", "question")


def answer_key(home: str) -> str:
    return keys.topic(home, "dialogue", "answer")


RETRY_S = 0.25  # a question that finds no answerer yet is asked again after this, until its timeout


def terminal_key(home: str) -> str:
    """Served by `hearth ask`: a person at a terminal answers the Question."""
    return keys.topic(home, "terminal", "ask")


def resident_key(home: str) -> str:
    """The simulated resident (sim_robot.bridge serves it)."""
    return keys.topic(home, "resident", "ask")


@dataclass
class DialogueConfig(ServiceConfig):
    household: str = option("../shared/homer_plus/householdA", "household folder whose activities answers may name, "
                                                                  "or 'builtin' (the simulated home's)")
    answerer: str = option("resident", f"who answers: {', '.join(answerer_names())}")
    questions_per_hour: int = option(4, "at most this many questions in any hour of household time (0: none)")
    timeout_s: float = option(30.0, "wall seconds to wait for an answer before it counts as no answer")


class DialogueService(Service):
    name = "dialogue"
    Config = DialogueConfig

    def __init__(self, bus, config: DialogueConfig):
        super().__init__(bus, config)
        from hearth.data import DataError, load_household

        try:
            if config.household == "builtin":  # the simulated home's own household (hearth run sim's default)
                from hearth.data.generator import load_definition

                self.household = load_definition().household
            else:
                path = resolve_path(config.household)
                self.household = load_household(path.parent if path.name == "household.json" else path)
        except DataError as e:
            raise ConfigError(f"dialogue household: {e}") from None
        if config.timeout_s <= 0:
            raise ConfigError(f"dialogue: timeout_s must be > 0, got {config.timeout_s}")
        try:
            answer = build_answerer(config.answerer, ask_resident=self._ask_resident, ask_terminal=self._ask_terminal)
            self.logic = DialogueLogic(answer, self.household.activities, config.questions_per_hour, config.timeout_s)
        except ValueError as e:
            raise ConfigError(f"dialogue: {e}") from None
        self._lock = threading.Lock()  # one question at a time
        self._ids = itertools.count(1)

    def start(self) -> None:
        self._questions = self.bus.publisher(question_key(self.home), Question)
        self._answers = self.bus.publisher(answer_key(self.home), Answer)
        self.bus.serve(keys.ask(self.home), Question, self.on_ask)

    def detail(self) -> str:
        return f"answerer {self.config.answerer}, {self.config.questions_per_hour}/h"

    # -- answerers that need the bus ---------------------------------------------------------------
    def _ask_queryable(self, key: str, asking: Asking) -> str | None:
        q = Question(id=asking.id, kind=_kind_enum(asking.kind), text=asking.text, about=asking.about,
                     timeout_s=asking.timeout_s)
        deadline = time.monotonic() + asking.timeout_s
        while True:
            try:
                a = self.bus.request(key, q, Answer, timeout=max(deadline - time.monotonic(), 0.1))
                break
            except BusTimeout as e:  # back early: nobody serves the key yet (just starting?): ask again
                if deadline - time.monotonic() > RETRY_S:
                    time.sleep(RETRY_S)
                    continue
                self.log.info("question %d: %s", asking.id, e)
                return None
            except BusError as e:  # an error reply: no answer
                self.log.info("question %d: %s", asking.id, e)
                return None
        return a.answer if a.answered else None

    def _ask_resident(self, asking: Asking) -> str | None:
        return self._ask_queryable(resident_key(self.home), asking)

    def _ask_terminal(self, asking: Asking) -> str | None:
        return self._ask_queryable(terminal_key(self.home), asking)

    # -- the queryable -----------------------------------------------------------------------------
    def on_ask(self, q: Question) -> Answer:
        with self._lock:
            qid = int(q.id) or next(self._ids)
            kind = KIND_OF.get(q.kind, "")
            timeout = min(q.timeout_s, self.config.timeout_s) if q.timeout_s > 0 else self.config.timeout_s
            asking = Asking(qid, kind, q.about, render(kind, q.about, q.text) if kind else q.text, timeout)
            stamp = int(q.header.stamp_ns)
            out = Question()
            out.CopyFrom(q)
            out.id, out.text, out.timeout_s = qid, asking.text, timeout
            out.header.CopyFrom(self.header(stamp))
            outcome = self.logic.ask(asking, stamp, on_asked=lambda: self._questions.put(out))
            self.counters.update(self.logic.counts)
            self.logic.counts.clear()
            answer = Answer(header=self.header(stamp), question_id=qid, kind=q.kind, answer=outcome.answer,
                            answered=outcome.answered, timeout=outcome.timeout)
            self._answers.put(answer)
            return answer


def _kind_enum(kind: str):
    return QuestionKind.QUESTION_KIND_ACTIVITY if kind == ACTIVITY else QuestionKind.QUESTION_KIND_OBJECT


SERVICE = DialogueService
