"""Floor plans for HOMER+ A, B, C and the built-in household: nothing overlaps, all is reachable."""

import itertools

import numpy as np
import pytest

from hearth.data import load_days, load_household
from hearth.data.generator import load_definition
from sim_robot.layout import build_layout
from sim_robot.navigation import Grid, approach_point


def _household(name, homer_folder=None):
    if name == "builtin":
        d = load_definition()
        return d.household, d.initial
    folder = homer_folder(name)
    h = load_household(folder)
    return h, load_days(folder, h, ["000"])[0].location[0]


@pytest.mark.parametrize("name", ["A", "B", "C", "builtin"])
def test_layout_has_no_overlaps_and_every_place_is_reachable(name, homer_folder):
    h, row = _household(name, homer_folder)
    lay = build_layout(h, list(row))
    fixed = [i for i, n in enumerate(h.nodes) if not n.movable and n.category not in ("Rooms", "home")]
    assert sorted(lay.pieces) == fixed  # every piece of furniture and appliance is built
    pieces = list(lay.pieces.values())
    for a, b in itertools.combinations(pieces, 2):
        for x in a.boxes:
            for y in b.boxes:
                assert not x.overlaps(y), f"{h.nodes[a.node].name} overlaps {h.nodes[b.node].name}"
    for p in pieces:
        room = lay.rooms[p.room].box
        assert room.x0 - 1e-6 <= p.bounds.x0 and p.bounds.x1 <= room.x1 + 1e-6
        assert room.y0 - 1e-6 <= p.bounds.y0 and p.bounds.y1 <= room.y1 + 1e-6
        assert lay.room_of(p.node) == lay.room_of(int(row[p.node])) or int(row[p.node]) in lay.pieces
        for w in lay.walls:
            assert not w.overlaps(p.bounds), f"{h.nodes[p.node].name} is in a wall"
    grid = Grid(lay)
    reach = grid.reachable_from(*lay.dock)
    assert reach[grid.cell(*lay.dock)]
    places = [(p.node, s) for p in pieces for s in p.shelves] + [(r.node, r.floor) for r in lay.rooms.values()]
    for node, s in places:
        for tx, ty in [((s.x0 + s.x1) / 2, (s.y0 + s.y1) / 2), (s.x0, s.y0), (s.x1, s.y1), (s.x0, s.y1), (s.x1, s.y0)]:
            stand = approach_point(grid, lay, node, (tx, ty), 1.3, reach)  # free and connected to the dock
            assert stand is not None, f"cannot reach {h.nodes[node].name} at {tx:.2f},{ty:.2f}"
        path = grid.astar(lay.dock, stand)  # and A* finds the way (checked for one corner a place)
        assert np.hypot(path[-1][0] - stand[0], path[-1][1] - stand[1]) < 1e-9
        assert all(grid.free(x, y) for x, y in path[1:])


def test_layout_is_deterministic():
    h, row = _household("builtin")
    a, b = build_layout(h, list(row)), build_layout(h, list(row))
    assert [p.bounds for p in a.pieces.values()] == [p.bounds for p in b.pieces.values()]
