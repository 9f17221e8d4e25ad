"""The simulator's bridge with room cameras on, and the mapping service, on one in-memory bus: the
mapped scene graph equals the simulator's ground truth at the first ticks."""

import threading
import time

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.msgs import SceneGraph
from hearth.runtime import ServiceRunner, load

from services.mapping.service import MappingService
from sim_robot import home_map as home_map_cli
from sim_robot.bridge import SimService, SimServiceConfig, sim_key


def test_mapped_graph_matches_the_simulator(tmp_path, homer_a):
    folder = homer_a
    path = tmp_path / "map.json"
    assert home_map_cli.main([str(folder), str(path)]) == 0
    net, home = InMemoryNetwork(), "t"
    got = {"truth": {}, "mapped": {}}
    lock = threading.Lock()

    def keep(name):
        def cb(key, msg):
            with lock:
                got[name][msg.header.stamp_ns] = {r.object: r.parent for r in msg.relations}
        return cb

    mapping = ServiceRunner(MappingService, load(MappingService.Config, "mapping", env={},
                                                  flags={"home": home, "map": str(path), "change_min_s": 1e9}),
                            InMemoryBus(home, "mapping", net))
    sim = ServiceRunner(SimService, SimServiceConfig(home=home, household=str(folder), day="000", speed=0.0,
                                                     start_delay_s=0.0, camera=False, room_cameras=True),
                        InMemoryBus(home, "sim", net))
    with InMemoryBus(home, "probe", net) as probe:
        probe.subscribe(sim_key(home, "scene_graph"), SceneGraph, keep("truth"))
        probe.subscribe(keys.scene_graph(home), SceneGraph, keep("mapped"))
        mapping.start()
        sim.start()
        try:
            deadline = time.monotonic() + 240
            while time.monotonic() < deadline:
                with lock:
                    common = sorted(set(got["truth"]) & set(got["mapped"]))
                if len(common) >= 3:
                    break
                time.sleep(0.1)
        finally:
            sim.stop()
            mapping.stop()
    assert len(common) >= 3
    for stamp in common[:3]:  # tick 0 too: the room cameras send a round before the first tick
        truth, mapped = got["truth"][stamp], got["mapped"][stamp]
        objects = [o for o in truth if o in mapped and truth[o] != mapped[o]]
        assert len(mapped) >= 0.95 * len(truth) and len(objects) <= 1, objects
