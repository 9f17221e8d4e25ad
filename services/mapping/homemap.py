"""The known map of a home the mapping service works in: places, obstacles, objects, room cameras.

A JSON file (written for a simulated home by `sim_robot/home_map.py`; surveyed once for a real one):

    {"home": "A",
     "nodes": [{"name": "cupboard", "class": "cupboard", "category": "Furniture", "movable": false,
                "parent": "dining_room"}, ...],            # every scene-graph node, fixed parents
     "places": [{"node": "cupboard", "box": [x0, y0, x1, y1], "z": 0.5, "headroom": 0.44}, ...],
     "obstacles": [[x0, y0, x1, y1], ...],                 # footprints the lidar sees (walls, furniture)
     "objects": [{"name": "mug", "rgb": [r, g, b], "size": [sx, sy, sz]}, ...],   # rgb in 0..1
     "shades": [0.6, 0.75, 0.94],                          # brightness of a face under the home's light
     "background_rgb": [[r, g, b], ...],                   # albedos of walls, floor, furniture, robot
     "cameras": [{"name": "kitchen_fridge", "T_world_cam": [16 floats, row-major],
                  "intrinsics": [fx, fy, cx, cy, width, height]}, ...]}

A place is a support surface of a fixed node (a shelf board, a table top, a room's floor); an
object whose bottom rests on it, inside its rectangle, is on/in that node.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


class MapError(ValueError):
    """A home map file that cannot be used (says which field and why)."""


@dataclass(frozen=True)
class Node:
    name: str
    cls: str
    category: str
    movable: bool
    parent: str  # fixed nodes: their fixed parent; movable: where they were when the map was made


@dataclass(frozen=True)
class Place:
    node: str
    x0: float
    y0: float
    x1: float
    y1: float
    z: float
    headroom: float


@dataclass(frozen=True)
class ObjectModel:
    name: str
    rgb: tuple[float, float, float]
    size: tuple[float, float, float]


@dataclass(frozen=True)
class CameraModel:
    name: str
    T_world_cam: np.ndarray  # 4x4, OpenCV optical frame (x right, y down, z forward)
    intrinsics: tuple[float, float, float, float, int, int]  # fx, fy, cx, cy, width, height


@dataclass
class HomeMap:
    home: str
    nodes: list[Node]
    places: list[Place]
    obstacles: list[tuple[float, float, float, float]]
    objects: list[ObjectModel]
    shades: tuple[float, ...] = (1.0,)
    background_rgb: list[tuple[float, float, float]] = field(default_factory=list)
    cameras: list[CameraModel] = field(default_factory=list)

    def __post_init__(self):
        names = [n.name for n in self.nodes]
        if len(set(names)) != len(names):
            raise MapError("home map: node names repeat")
        known = set(names)
        for p in self.places:
            if p.node not in known:
                raise MapError(f"home map: place on unknown node {p.node!r}")
        for o in self.objects:
            if o.name not in known:
                raise MapError(f"home map: object {o.name!r} is not a node")
        self.node = {n.name: n for n in self.nodes}

    @property
    def movable(self) -> list[str]:
        return [n.name for n in self.nodes if n.movable]

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict:
        return {"home": self.home,
                "nodes": [{"name": n.name, "class": n.cls, "category": n.category, "movable": n.movable,
                           "parent": n.parent} for n in self.nodes],
                "places": [{"node": p.node, "box": [p.x0, p.y0, p.x1, p.y1], "z": p.z, "headroom": p.headroom}
                           for p in self.places],
                "obstacles": [list(b) for b in self.obstacles],
                "objects": [{"name": o.name, "rgb": list(o.rgb), "size": list(o.size)} for o in self.objects],
                "shades": list(self.shades), "background_rgb": [list(c) for c in self.background_rgb],
                "cameras": [{"name": c.name, "T_world_cam": np.asarray(c.T_world_cam).reshape(-1).tolist(),
                             "intrinsics": list(c.intrinsics)} for c in self.cameras]}

    @classmethod
    def from_dict(cls, d: dict) -> "HomeMap":
        try:
            return cls(
                home=str(d.get("home", "")),
                nodes=[Node(n["name"], n.get("class", n["name"]), n.get("category", ""), bool(n["movable"]),
                            n.get("parent", "")) for n in d["nodes"]],
                places=[Place(p["node"], *map(float, p["box"]), float(p["z"]), float(p.get("headroom", 1.0)))
                        for p in d["places"]],
                obstacles=[tuple(map(float, b)) for b in d.get("obstacles", [])],
                objects=[ObjectModel(o["name"], tuple(map(float, o["rgb"])), tuple(map(float, o["size"])))
                         for o in d["objects"]],
                shades=tuple(float(s) for s in d.get("shades", [1.0])),
                background_rgb=[tuple(map(float, c)) for c in d.get("background_rgb", [])],
                cameras=[CameraModel(c["name"], np.asarray(c["T_world_cam"], dtype=np.float64).reshape(4, 4),
                                     tuple(c["intrinsics"])) for c in d.get("cameras", [])],
            )
        except (KeyError, TypeError, ValueError) as e:
            if isinstance(e, MapError):
                raise
            raise MapError(f"home map: bad or missing field ({type(e).__name__}: {e})") from None

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict()))

    @classmethod
    def load(cls, path: str | Path) -> "HomeMap":
        p = Path(path)
        try:
            d = json.loads(p.read_text())
        except OSError as e:
            raise MapError(f"home map {p}: {e.strerror}") from None
        except json.JSONDecodeError as e:
            raise MapError(f"home map {p}: not JSON ({e})") from None
        return cls.from_dict(d)
