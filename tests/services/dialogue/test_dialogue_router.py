"""Through a real router: `hearth run dialogue --answerer terminal` and `hearth ask` as their own
processes; a person (this test, writing to `hearth ask`'s stdin) answers the question, which comes
back to the asker and is published with its answer, as the recorder would record them."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from hearth.bus import ZenohBus, keys
from hearth.msgs import Answer, Question, QuestionKind
from services.dialogue.service import answer_key, question_key

HOMER_A = "/work/shared/homer_plus/householdA"


def test_a_person_answers_at_the_terminal(zenoh_router, hearth_process):
    home, ep = "talk", zenoh_router.endpoint
    dialogue = hearth_process(["run", "dialogue", "--router", ep, "--home", home, "--household", HOMER_A,
                               "--answerer", "terminal", "--timeout-s", "45"])
    dialogue.wait_for("dialogue ready")
    person = subprocess.Popen([sys.executable, "-m", "hearth.cli", "ask", "--router", ep, "--home", home, "--count", "1"],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        seen: list = []
        with ZenohBus(home, "predictor", router=ep) as bus:
            bus.subscribe(question_key(home), Question, lambda k, m: seen.append(m))
            bus.subscribe(answer_key(home), Answer, lambda k, m: seen.append(m))
            deadline = time.monotonic() + 90  # a loaded box takes its time to start a Python process
            while not bus.alive(keys.alive(home, "terminal")) and time.monotonic() < deadline:
                time.sleep(0.2)  # `hearth ask` is there
            assert bus.alive(keys.alive(home, "terminal")), person.poll()
            person.stdin.write("yes\n")
            person.stdin.flush()  # typed ahead: read when the question comes
            ans = bus.request(keys.ask(home), Question(id=11, kind=QuestionKind.QUESTION_KIND_OBJECT, about="coffee",
                                                       timeout_s=40), Answer, timeout=50)
            if not ans.answered:  # say what each side saw
                person.kill()
                pytest.fail(f"{ans}\ndialogue:\n{dialogue.output}\nhearth ask:\n{person.communicate()[0]}")
            assert ans.answer == "yes" and ans.question_id == 11
            time.sleep(0.5)
        out, _ = person.communicate(timeout=20)
        assert "Will you need the coffee in the next half hour?" in out
        assert [type(m).__name__ for m in seen] == ["Question", "Answer"]
        assert seen[0].text == "Will you need the coffee in the next half hour?"
    finally:
        if person.poll() is None:
            person.kill()
            person.wait()
