"""The dialogue service with the real simulated resident (sim_robot's bridge on the same bus):
object and activity questions answered from the simulated day's plan, read and checked."""

from __future__ import annotations

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.msgs import Answer, Question, QuestionKind
from hearth.runtime import ServiceRunner, load
from services.dialogue.service import DialogueService
from sim_robot.bridge import SimService, SimServiceConfig



def test_the_simulated_resident_answers():
    net = InMemoryNetwork()
    sim = ServiceRunner(SimService, SimServiceConfig(home="s", speed=0.0, start_delay_s=30.0, seed=1),
                        InMemoryBus("s", "sim", net))
    sim.start()
    cfg = load(DialogueService.Config, "dialogue", env={}, flags={"home": "s", "household": "builtin", "timeout_s": 10})
    dialogue = ServiceRunner(DialogueService, cfg, InMemoryBus("s", "dialogue", net))
    dialogue.start()
    try:
        with InMemoryBus("s", "predictor", net) as bus:
            obj = bus.request(keys.ask("s"), Question(kind=QuestionKind.QUESTION_KIND_OBJECT, about="mug"), Answer)
            act = bus.request(keys.ask("s"), Question(kind=QuestionKind.QUESTION_KIND_ACTIVITY), Answer)
        assert obj.answered and obj.answer in ("yes", "no")
        from hearth.data.generator import load_definition

        activities = load_definition().household.activities
        assert act.answered and (act.answer == "none" or act.answer in activities)
        assert dialogue.health().counters["answered"] == 2
    finally:
        dialogue.stop()
        sim.stop()
