"""The observation phase: past days played onto the bus as the simulated home would publish them,
without physics, so the services learn from them the way they will run (the predictor collects
scene graphs and labels into days and fits its model; the executor learns where objects live).

Per 10-minute tick k of a day, in the simulator's order: the recogniser's raw labels of tick k-1's
interval (the minutes from k-1 up to k; the activity stand-in of sim_robot, same accuracy and
confusions as in the simulator), the clock of tick k, the true activity and the scene graph of tick k
(the day's `location` row; on `sim/scene_graph`, or with --mapping on `mapping/scene_graph`, where
the services read it). The clock of tick k closes tick k-1's interval, so the scene graph of tick k
waits until the activity service has published its label of tick k-1: the replay runs as fast as
the services keep up and no label arrives after its day has closed.
Every message carries `Header.source = "replay"`.
"""

from __future__ import annotations

from dataclasses import dataclass

from hearth.bus import keys
from hearth.data import Day, Household
from hearth.msgs import ActivityObservation, Clock, Header, RawActivityLabel, Relation, SceneGraph, SceneNode

from .scenario import DemoDay

SOURCE = "replay"
NS_PER_S = 1_000_000_000


@dataclass
class ReplayConfig:
    recogniser: str = "recogniser"  # key segment of the raw labels (as the simulator's stand-in)
    activity_accuracy: float = 0.85  # as `hearth run sim` defaults
    activity_period_s: float = 60.0
    seed: int = 0
    label_timeout_s: float = 2.0  # wait at most this long for the activity service's label of a tick
    graph_source: str = "sim"  # whose scene_graph key the past days' graphs go on: the one the services read


class DayReplay:
    def __init__(self, bus, home: str, household: Household, monitor, config: ReplayConfig | None = None):
        from sim_robot.activity_standin import ActivityStandIn, ActivityStandInConfig  # pure numpy, no pybullet

        self.bus, self.home, self.h, self.monitor = bus, home, household, monitor
        self.c = c = config or ReplayConfig()
        self._standin = lambda seed: ActivityStandIn(household.activities, ActivityStandInConfig(
            accuracy=c.activity_accuracy, period_s=c.activity_period_s, seed=seed))
        self.pub = {
            "clock": bus.publisher(keys.clock(home, "sim"), Clock),
            "graph": bus.publisher(keys.scene_graph(home, c.graph_source), SceneGraph),
            "truth": bus.publisher(keys.topic(home, "sim", "activity_truth"), ActivityObservation),
            "raw": bus.publisher(keys.raw_activity(home, c.recogniser), RawActivityLabel),
        }
        self.late_labels = 0  # ticks whose label did not come back within label_timeout_s

    def wait_for_subscribers(self, timeout: float = 10.0) -> bool:
        """Zenoh drops puts before it knows of the subscriptions: wait for the services to be seen."""
        return all(p.wait_for_subscribers(timeout) for p in self.pub.values())

    def play(self, demo_day: DemoDay, on_tick=None) -> None:
        """Publish one day, tick by tick; on_tick(k) after each."""
        h, day = self.h, demo_day.day
        base_ns = demo_day.epoch_day * 1440 * 60 * NS_PER_S
        standin = self._standin(self.c.seed + demo_day.epoch_day)
        period = self.c.activity_period_s
        t = day.minutes[0] * 60.0
        for k in range(day.n_ticks):
            tick_s = day.minutes[k] * 60.0
            while t < tick_s - 1e-9:  # raw labels of the interval that tick k's clock closes
                truth = h.activities[int(day.activity[_tick_at(day, t)])]
                raw = standin.observe(truth, t)
                if raw is not None:
                    self.pub["raw"].put(RawActivityLabel(header=self._h(base_ns, raw.stamp_s), label=raw.label,
                                                         confidence=raw.confidence))
                t += period
            hdr = self._h(base_ns, tick_s)
            self.pub["clock"].put(Clock(header=hdr, tick=k, minute_of_day=int(day.minutes[k]),
                                        day=day.name))
            self.pub["truth"].put(ActivityObservation(header=self._h(base_ns, tick_s), tick=k, confidence=1.0,
                                                      source="truth",
                                                      label=h.activities[int(day.activity[k])]))
            # the label of tick k-1 before tick k's scene graph: the last graph of a day closes the day
            if k and not self.monitor.wait_label(demo_day.epoch_day, k - 1, self.c.label_timeout_s):
                self.late_labels += 1
            self.pub["graph"].put(self._graph(self._h(base_ns, tick_s), day, k))
            if on_tick is not None:
                on_tick(k)

    def _h(self, base_ns: int, seconds: float) -> Header:
        return Header(stamp_ns=base_ns + int(round(seconds * NS_PER_S)), source=SOURCE, home_id=self.home)

    def _graph(self, header: Header, day: Day, k: int) -> SceneGraph:
        h = self.h
        g = SceneGraph(header=header)
        g.nodes.extend(SceneNode(name=n.name, class_name=n.cls, category=n.category, movable=n.movable)
                       for n in h.nodes)
        root = h.node_index.get("home")
        g.relations.extend(Relation(object=h.nodes[i].name, parent=h.nodes[int(p)].name, confidence=1.0,
                                    last_seen_ns=header.stamp_ns)
                           for i, p in enumerate(day.location[k].tolist()) if i != root)
        return g


def _tick_at(day: Day, seconds: float) -> int:
    """The tick whose interval [minute k, minute k+1) holds this moment (the resident's true activity)."""
    m = seconds / 60.0
    k = int((day.minutes <= m + 1e-9).sum()) - 1
    return min(max(k, 0), day.n_ticks - 1)
