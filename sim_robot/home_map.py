"""The known map of a simulated home, as the mapping service reads it (services/mapping/homemap.py).

What a survey of a real home would give once: the scene-graph nodes with their fixed parents, the
support surfaces of every fixed node, the footprints the lidar sees at its height, each object's
colour and size, the light's face shades, the colours of everything that is not an object, and
the calibrated room cameras. Nothing in it changes during the day (no object positions).

    python -m sim_robot.home_map ../shared/homer_plus/householdA map.json
"""

from __future__ import annotations

import argparse
import json

from .catalog import object_size
from .room_cameras import RoomCamera
from .world import World

# TinyRenderer's default light gives each face of an axis-aligned box one of these brightness
# factors (the top, and three side orientations); measured, and checked by tests/services/mapping.
SHADES = (0.595, 0.685, 0.745, 0.935)


def home_map(world: World, lidar_height: float, cameras: list[RoomCamera] = ()) -> dict:
    h, lay = world.h, world.layout
    parents = [world.initial_parent(i) for i in range(h.n_nodes)]
    nodes = [{"name": n.name, "class": n.cls, "category": n.category, "movable": n.movable,
              "parent": h.nodes[parents[i]].name if 0 <= parents[i] < h.n_nodes and parents[i] != i else ""}
             for i, n in enumerate(h.nodes)]
    places = [{"node": h.nodes[s.node].name, "box": [s.x0, s.y0, s.x1, s.y1], "z": s.z, "headroom": s.headroom}
              for piece in lay.pieces.values() for s in piece.shelves]
    places += [{"node": h.nodes[r.node].name, "box": [r.box.x0, r.box.y0, r.box.x1, r.box.y1], "z": 0.0,
                "headroom": r.box.z1} for r in lay.rooms.values()]
    obstacles = [[b.x0, b.y0, b.x1, b.y1] for b in lay.walls]
    obstacles += [[b.x0, b.y0, b.x1, b.y1] for p in lay.pieces.values() for b in p.boxes if b.z0 <= lidar_height <= b.z1]
    objects = [{"name": h.nodes[i].name, "rgb": list(world.object_color[i]), "size": list(object_size(h.nodes[i].cls))}
               for i in world.object_body]
    object_bodies = set(world.object_body.values())
    background = set()
    for body in range(world.p.getNumBodies()):
        b = world.p.getBodyUniqueId(body)
        if b in object_bodies:
            continue
        for shape in world.p.getVisualShapeData(b):
            background.add(tuple(round(float(v), 4) for v in shape[7][:3]))
    cams = [{"name": c.name, "T_world_cam": c.T_world_cam.reshape(-1).tolist(),
             "intrinsics": [c.camera.intrinsics.fx, c.camera.intrinsics.fy, c.camera.intrinsics.cx,
                            c.camera.intrinsics.cy, c.camera.intrinsics.width, c.camera.intrinsics.height]}
            for c in cameras]
    return {"home": h.name, "nodes": nodes, "places": places, "obstacles": obstacles, "objects": objects,
            "shades": list(SHADES), "background_rgb": sorted(background), "cameras": cams}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Write the known map of a simulated home (day 000's layout) as JSON.")
    ap.add_argument("household", help="HOMER+-format household folder")
    ap.add_argument("out", help="JSON file to write")
    ap.add_argument("--no-cameras", action="store_true", help="leave the room cameras out")
    a = ap.parse_args(argv)
    from .room_cameras import room_cameras
    from .sim import HomeSim
    with HomeSim.from_folder(a.household, "000") as sim:
        cams = [] if a.no_cameras else room_cameras(sim.world)
        with open(a.out, "w") as f:
            json.dump(home_map(sim.world, sim.lidar.config.height, cams), f)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
