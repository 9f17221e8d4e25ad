"""The resident replays a day: the scene graph read back from physics equals the day's rows."""

import numpy as np
import pytest

from hearth.data import load_days, load_household
from hearth.data.generator import RoutineGenerator, load_definition
from sim_robot.resident import Resident
from sim_robot.world import World


def _replay_and_compare(h, day):
    world = World(h, day.location[0])
    try:
        resident = Resident(world, day, seed=1, spread=True)
        mov = h.movable
        assert np.array_equal(world.scene_graph()[mov], day.location[0][mov])
        t_prev = day.minutes[0] * 60.0
        for k in range(1, day.n_ticks):
            t = day.minutes[k] * 60.0
            for s in np.arange(t_prev + 60.0, t + 1e-9, 60.0):  # one-minute steps, as a sim would
                resident.update(s)
                world.step_physics(s, 60.0)
            g = world.scene_graph()
            wrong = [(h.nodes[i].name, h.nodes[day.location[k][i]].name, int(g[i])) for i in mov if g[i] != day.location[k][i]]
            assert not wrong, f"tick {k}: {wrong[:5]}"
            t_prev = t
        assert len(resident.log) == int((day.location[1:, mov] != day.location[:-1, mov]).sum())
        return world
    finally:
        world.close()


@pytest.mark.parametrize("name,day", [("A", "003"), ("B", "010"), ("C", "020")])
def test_replaying_a_homer_day_matches_its_rows_at_every_tick(name, day, homer_folder):
    folder = homer_folder(name)
    h = load_household(folder)
    _replay_and_compare(h, load_days(folder, h, [day])[0])


def test_replaying_a_generated_day_matches_its_rows():
    d = load_definition()
    _replay_and_compare(d.household, RoutineGenerator(d, seed=11).day(0).day)


def test_moves_happen_inside_the_interval_before_their_tick():
    d = load_definition()
    day = RoutineGenerator(d, seed=2).day(1).day
    world = World(d.household, day.location[0])
    try:
        r = Resident(world, day, seed=5)
        for t, k, _ in r.schedule:
            assert day.minutes[k - 1] * 60 < t <= day.minutes[k] * 60
    finally:
        world.close()


def test_homesim_ground_truth_follows_the_day_while_the_robot_parks(homer_folder):
    from sim_robot.sim import HomeSim, SimConfig
    sim = HomeSim.from_folder(homer_folder("B"), "004", SimConfig(step_s=5.0, spread_moves=False))
    try:
        truths = []
        while sim.clock.minute < 9 * 60:
            out = sim.step()
            if out.truth is not None:
                truths.append(out.truth)
        mov = sim.h.movable
        assert [t.tick for t in truths] == list(range(1, 19))
        for t in truths:  # moves due exactly at the tick (spread off) are in that tick's scene
            assert np.array_equal(t.parents[mov], sim.day.location[t.tick][mov]), t.tick
        assert sim.counts["moves"] == int((sim.day.location[1:19, mov] != sim.day.location[:18, mov]).sum())
    finally:
        sim.close()
