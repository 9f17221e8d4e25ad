"""The demo's observation replay and the real activity service on one (in-memory) bus: each tick's
published label is what the resident did in that tick (the plan's activity[k]), not the tick
before, and every tick's label comes before the next tick's scene graph."""

from __future__ import annotations

import numpy as np

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.demo.monitor import Monitor
from hearth.demo.observe import DayReplay, ReplayConfig
from hearth.demo.scenario import build
from hearth.msgs import ActivityObservation, SceneGraph
from hearth.runtime import ServiceRunner, load
from services.activity.service import ActivityService

HOME = "replay"


def test_replayed_days_give_each_tick_its_own_activity(tmp_path):
    scen = build("builtin", 2, 1, out=tmp_path)
    h = scen.household
    net = InMemoryNetwork()
    cfg = load(ActivityService.Config, "activity", env={}, flags={"home": HOME, "vocabulary": list(h.activities)})
    runner = ServiceRunner(ActivityService, cfg, InMemoryBus(HOME, "activity", net))
    runner.start()
    try:
        bus = InMemoryBus(HOME, "demo", net)
        events: list[tuple[str, int, int, str]] = []  # (what, epoch day, tick, label)
        bus.subscribe(keys.activity_label(HOME), ActivityObservation,
                      lambda k, m: events.append(("label", m.header.stamp_ns, m.tick, m.label)))
        bus.subscribe(keys.scene_graph(HOME, "sim"), SceneGraph,
                      lambda k, m: events.append(("graph", m.header.stamp_ns, -1, "")))
        replay = DayReplay(bus, HOME, h, Monitor(bus, HOME), ReplayConfig(label_timeout_s=2.0))
        for day in scen.observe:
            n0 = len(events)
            replay.play(day)
            got = [(e[2], e[3]) for e in events[n0:] if e[0] == "label"]
            truth = [h.activities[int(a)] for a in day.day.activity]
            assert [k for k, _ in got] == list(range(day.day.n_ticks - 1))  # every tick but the last (no end)
            right = np.mean([lab == truth[k] for k, lab in got])
            one_late = np.mean([lab == truth[k - 1] for k, lab in got if k])
            assert right >= 0.95, right  # 10 raw labels a tick at 85 %: the vote is nearly always right
            assert one_late < right - 0.2, (right, one_late)  # the activity changes often: a lag would show
            kinds = [e[0] for e in events[n0:]]
            # graph k comes after label k-1: label, graph alternate after the first graph
            assert kinds[0] == "graph" and kinds[1:] == ["label", "graph"] * (day.day.n_ticks - 1)
        assert replay.late_labels == 0
    finally:
        runner.stop()
