"""Object memory on a tiny hand-made map: support, stacking, switching, fusing, ageing, holding."""

import pytest

from services.mapping.detection import Detection
from services.mapping.homemap import HomeMap, MapError, Node, ObjectModel, Place
from services.mapping.logic import MappingLogic
from services.mapping.relations import ObjectMemory, RelationsConfig


def tiny_map() -> HomeMap:
    nodes = [Node("home", "home", "home", False, ""), Node("kitchen", "kitchen", "Rooms", False, "home"),
             Node("table", "table", "Furniture", False, "kitchen"), Node("shelf", "shelf", "Furniture", False, "kitchen"),
             Node("bowl", "bowl", "placable_objects", True, "table"), Node("spoon", "spoon", "placable_objects", True, "table"),
             Node("cup", "cup", "placable_objects", True, "shelf")]
    places = [Place("kitchen", 0, 0, 4, 4, 0.0, 2.0), Place("table", 1, 1, 2, 2, 0.75, 1.0),
              Place("shelf", 3, 1, 3.8, 1.4, 0.5, 0.4), Place("shelf", 3, 1, 3.8, 1.4, 1.0, 0.4)]
    objects = [ObjectModel("bowl", (1, 0, 0), (0.16, 0.16, 0.07)), ObjectModel("spoon", (0, 1, 0), (0.03, 0.14, 0.015)),
               ObjectModel("cup", (0, 0, 1), (0.08, 0.08, 0.12))]
    return HomeMap("t", nodes, places, [], objects)


def det(name, x, y, bottom, height, hx=0.04, hy=0.04, pixels=100, low=None):
    return Detection(name, pixels, x, y, bottom + height, bottom, bottom + 0.005 if low is None else low, hx, hy, 2.0)


def test_support_shelves_stacking_and_fallback():
    m = ObjectMemory(tiny_map())
    m.observe([det("bowl", 1.5, 1.5, 0.75, 0.07, 0.08, 0.08), det("spoon", 1.52, 1.5, 0.82, 0.015),
               det("cup", 3.4, 1.2, 1.0, 0.12)], 0.0)
    rel = m.relations(0.0)
    assert rel["bowl"][0] == "table" and rel["spoon"][0] == "bowl" and rel["cup"][0] == "shelf"
    # the spoon next to the bowl (centre outside its footprint) is on the table, not on the bowl
    assert m.support(det("spoon", 1.75, 1.5, 0.75, 0.015)).parent == "table"
    # a top partly hidden (bottom estimate 5 cm low) still finds the shelf just below, inexact
    s = m.support(det("cup", 3.4, 1.2, 0.45, 0.12, low=0.52))
    assert s.parent == "shelf" and not s.exact
    # the bowl cannot rest on the spoon that rests on it (no cycles)
    assert m.support(det("bowl", 1.52, 1.5, 0.835, 0.07)).parent != "spoon"


def test_one_place_per_object_and_switching():
    home = tiny_map()
    m = ObjectMemory(home, RelationsConfig(switch_votes=2))
    m.observe([det("cup", 3.4, 1.2, 1.0, 0.12)], 0.0)
    assert m.observe([det("cup", 1.5, 1.5, 0.75, 0.12)], 100.0) == ["cup"]  # exact and trusted: moves at once
    assert m.relations(100.0)["cup"][0] == "table"
    # an untrusted view (robot camera) needs two agreeing sightings
    assert m.observe([det("cup", 3.4, 1.2, 1.0, 0.12)], 200.0, trusted=False) == []
    assert m.relations(200.0)["cup"][0] == "table"
    assert m.observe([det("cup", 3.4, 1.2, 1.0, 0.12)], 300.0, trusted=False) == ["cup"]
    logic = MappingLogic(home)
    logic.memory = m
    objects = [r.object for r in logic.graph(300.0)]
    assert len(objects) == len(set(objects))  # never an object in two places


def test_poorer_view_of_the_same_moment_does_not_override():
    m = ObjectMemory(tiny_map())
    m.observe([det("cup", 3.4, 1.2, 1.0, 0.12, pixels=300)], 0.0)
    m.observe([det("cup", 3.4, 1.2, 0.4, 0.12, pixels=20, low=0.45)], 5.0)  # occluded view from another camera
    assert m.relations(5.0)["cup"][0] == "shelf" and m.beliefs["cup"].top == pytest.approx(1.12)
    assert m.counts["sightings_fused"] == 1


def test_confidence_falls_with_age_and_misses_and_holding():
    m = ObjectMemory(tiny_map(), RelationsConfig(half_life_s=600.0))
    m.observe([det("cup", 3.4, 1.2, 1.0, 0.12)], 0.0)
    c0 = m.relations(0.0)["cup"][1]
    assert m.relations(600.0)["cup"][1] == pytest.approx(c0 / 2)
    m.missed(["cup"], 10.0)
    assert m.relations(0.0)["cup"][1] < c0
    assert m.relations(600.0)["cup"][0] == "shelf"  # keeps its last place
    m.set_held("cup", 20.0)
    assert m.observe([det("cup", 1.5, 1.5, 0.4, 0.12)], 30.0) == []  # on the robot's deck: ignored
    m.set_held("", 40.0)
    assert m.observe([det("cup", 1.5, 1.5, 0.75, 0.12)], 50.0) == ["cup"]


def test_bad_map_is_refused():
    home = tiny_map().to_dict()
    assert HomeMap.from_dict(home).movable == ["bowl", "spoon", "cup"]
    home["places"].append({"node": "nowhere", "box": [0, 0, 1, 1], "z": 0})
    with pytest.raises(MapError, match="nowhere"):
        HomeMap.from_dict(home)
    with pytest.raises(MapError, match="missing"):
        HomeMap.from_dict({"nodes": []})
