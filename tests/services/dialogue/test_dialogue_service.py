"""The dialogue service on an in-process bus: questions rendered, answered by the EVALUATION.md
oracle standing in for the resident (served on resident/ask as sim_robot's bridge does), answers
checked, the hourly limit kept, every question and answer published; no answer and garbled
answers come back as not answered, never as an error. And the predictor end to end: a question
it chooses goes through dialogue/ask and the answer gives a second, conditioned prediction."""

from __future__ import annotations

import io
import threading
import time

import pytest

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.commands.ask import TerminalAnswerer
from hearth.data import load_days, load_household
from hearth.msgs import Answer, Header, Prediction, Question, QuestionKind
from hearth.queries import oracle_answer
from hearth.runtime import ConfigError, ServiceRunner, load
from services.dialogue.logic import Asking, DialogueLogic
from services.dialogue.service import DialogueService, answer_key, question_key, resident_key, terminal_key
from services.predictor.logic import stamp_of

HOMER_A = "/work/shared/homer_plus/householdA"
HOME = "flat"
OBJ, ACT = QuestionKind.QUESTION_KIND_OBJECT, QuestionKind.QUESTION_KIND_ACTIVITY


def _runner(net, **flags):
    cfg = load(DialogueService.Config, "dialogue", env={}, flags={"home": HOME, "household": HOMER_A, **flags})
    runner = ServiceRunner(DialogueService, cfg, InMemoryBus(HOME, "dialogue", net))
    runner.start()
    return runner


def test_resident_answers_through_the_queryable_and_everything_is_published():
    h = load_household(HOMER_A)
    day = load_days(HOMER_A, h, names=["060"])[0]
    net = InMemoryNetwork()
    resident = InMemoryBus(HOME, "sim", net)
    tick = {"r": 40}

    def oracle(q: Question) -> Answer:  # the resident knows the day's plan
        kind = "object" if q.kind == OBJ else "activity"
        return Answer(question_id=q.id, kind=q.kind, answered=True,
                      answer=oracle_answer(h, day, tick["r"], kind, q.about or None))

    resident.serve(resident_key(HOME), Question, oracle)
    runner = _runner(net, questions_per_hour=2)
    seen = {"q": [], "a": []}
    resident.subscribe(question_key(HOME), Question, lambda k, m: seen["q"].append(m))
    resident.subscribe(answer_key(HOME), Answer, lambda k, m: seen["a"].append(m))
    try:
        stamp = stamp_of(h, 3, 40)
        a1 = resident.request(keys.ask(HOME), Question(header=Header(stamp_ns=stamp), id=7, kind=OBJ, about="bowl"), Answer)
        assert a1.answered and a1.answer == oracle_answer(h, day, 40, "object", "bowl") and a1.question_id == 7
        a2 = resident.request(keys.ask(HOME), Question(header=Header(stamp_ns=stamp + 60 * 10**9), kind=ACT), Answer)
        assert a2.answered and a2.answer == oracle_answer(h, day, 40, "activity")
        a3 = resident.request(keys.ask(HOME), Question(header=Header(stamp_ns=stamp + 120 * 10**9), kind=OBJ, about="cup"),
                              Answer)
        assert not a3.answered  # a third question within the hour is refused
        a4 = resident.request(keys.ask(HOME), Question(header=Header(stamp_ns=stamp + 3601 * 10**9), kind=OBJ,
                                                       about="cup"), Answer)
        assert a4.answered  # an hour later it may ask again
        assert [q.text for q in seen["q"]][:1] == ["Will you need the bowl in the next half hour?"]
        assert len(seen["q"]) == 3 and len(seen["a"]) == 4  # the refused one was never put to the resident
        assert runner.health().counters["rate_limited"] == 1
    finally:
        runner.stop()


def test_no_answer_and_garbled_answers_are_not_answered():
    net = InMemoryNetwork()
    other = InMemoryBus(HOME, "terminal", net)
    replies = iter(["I am not sure", "yes"])
    other.serve(terminal_key(HOME), Question, lambda q: Answer(question_id=q.id, answer=next(replies), answered=True))
    runner = _runner(net, answerer="terminal", questions_per_hour=10)
    try:
        ask = lambda: other.request(keys.ask(HOME), Question(kind=OBJ, about="bowl"), Answer)  # noqa: E731
        garbled, good = ask(), ask()
        assert not garbled.answered and not garbled.timeout
        assert good.answered and good.answer == "yes"
        assert runner.health().counters["garbled"] == 1
    finally:
        runner.stop()
    runner = _runner(InMemoryNetwork(), answerer="terminal")  # nobody at the terminal
    try:
        got = runner.service.on_ask(Question(kind=ACT, timeout_s=1.0))
        assert not got.answered and got.timeout
    finally:
        runner.stop()
    net = InMemoryNetwork()
    runner = _runner(net, answerer="terminal")  # the person starts `hearth ask` just after the question
    late = InMemoryBus(HOME, "terminal", net)
    timer = threading.Timer(0.6, lambda: late.serve(terminal_key(HOME), Question,
                                                     lambda q: Answer(question_id=q.id, answer="yes", answered=True)))
    timer.start()
    try:
        got = runner.service.on_ask(Question(kind=OBJ, about="bowl", timeout_s=5.0))
        assert got.answered and got.answer == "yes"
    finally:
        timer.join()
        runner.stop()


def test_logic_survives_a_broken_answerer_and_config_is_checked():
    def broken(asking):
        raise RuntimeError("speaker unplugged")

    logic = DialogueLogic(broken, ("unknown", "idle", "breakfast"), per_hour=5)
    out = logic.ask(Asking(1, "activity", "", "What will you do next?", 1.0), 0)
    assert not out.answered and out.reason == "answerer_error"
    with pytest.raises(ConfigError, match="unknown answerer"):
        DialogueService(None, load(DialogueService.Config, "dialogue", env={}, flags={"household": HOMER_A,
                                                                                         "answerer": "psychic"}))


def test_terminal_answerer_reads_a_line():
    out = io.StringIO()
    t = TerminalAnswerer(io.StringIO("breakfast\n"), out)
    a = t(Question(id=3, kind=ACT, text="What will you do next?", timeout_s=1))
    assert a.answered and a.answer == "breakfast" and "What will you do next?" in out.getvalue()
    assert not TerminalAnswerer(io.StringIO(""), io.StringIO())(Question(id=4, kind=OBJ, about="cup")).answered


def test_predictor_asks_and_publishes_the_conditioned_prediction():
    from hearth.msgs import ActivityObservation, Relation, SceneGraph
    from services.predictor.logic import names_of
    from services.predictor.service import PredictorService

    h = load_household(HOMER_A)
    day = load_days(HOMER_A, h, names=["060"])[0]
    net = InMemoryNetwork()
    home = InMemoryBus(HOME, "sim", net)
    now = {"r": 0}
    home.serve(resident_key(HOME), Question, lambda q: Answer(
        question_id=q.id, kind=q.kind, answered=True,
        answer=oracle_answer(h, day, now["r"], "object" if q.kind == OBJ else "activity", q.about or None)))
    dialogue = _runner(net, questions_per_hour=60)
    cfg = load(PredictorService.Config, "predictor", env={}, flags={
        "home": HOME, "household": HOMER_A, "model": "lookup", "train_folder": HOMER_A, "train_days": 4,
        "val_days": 1, "label_wait_s": 0.05, "questions": {"threshold": 0.0}})
    predictor = ServiceRunner(PredictorService, cfg, InMemoryBus(HOME, "predictor", net))
    predictor.start()
    got: list[Prediction] = []
    home.subscribe(keys.prediction(HOME), Prediction, lambda k, m: got.append(m))
    try:
        deadline = time.monotonic() + 120
        while predictor.service.logic.phase != "assisting" and time.monotonic() < deadline:
            time.sleep(0.1)
        assert predictor.service.logic.phase == "assisting"
        for k in range(50):
            now["r"] = k
            if k:
                home.publish(keys.activity_label(HOME), ActivityObservation(
                    header=Header(stamp_ns=stamp_of(h, 30, k - 1)), label=h.activities[day.activity[k - 1]], tick=k - 1))
            home.publish(keys.scene_graph(HOME), SceneGraph(header=Header(stamp_ns=stamp_of(h, 30, k)), relations=[
                Relation(object=o, parent=p) for o, p in names_of(h, day.location[k]).items()]))
            time.sleep(0.02)  # the question goes out on a thread of its own
        deadline = time.monotonic() + 10
        while predictor.health().counters["predictions_conditioned"] == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        c = predictor.health().counters
        assert c["questions_chosen"] > 0 and c["predictions_conditioned"] > 0, dict(c)
        ticks = [p.tick for p in got]
        assert len(ticks) > len(set(ticks))  # a tick asked about is published again, given the answer
        assert dialogue.health().counters["answered"] == c["predictions_conditioned"] + c.get("answers_unused", 0)
    finally:
        predictor.stop()
        dialogue.stop()
