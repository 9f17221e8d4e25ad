"""Fixed RGB-D cameras in the rooms, aimed at the places (an additive option for the mapping service).

A camera hangs under the ceiling in front of every top-level piece of furniture (what stands on
it, a sink or a microwave, is seen with it), looking down at the piece's open front; a few more
look at the floor strip along each room's front wall, where things are put down on the floor.
A room camera is the robot's `Camera` model with a fixed "base" pose: its pose and intrinsics are
known (installed and calibrated), so mapping lifts its detections without any localisation.

`ViewWatch` renders a camera only when its view may have changed (something in its room moved);
otherwise the last render is the same pixels (the renderer is deterministic) and is re-used. This
is what keeps room cameras affordable in a simulated day: most rounds re-use most views.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .sensors import Camera, CameraConfig, Frame, yaw_matrix
from .world import World


@dataclass
class RoomCameraConfig:
    width: int = 640
    height: int = 480
    vfov_deg: float = 60.0
    mount_height: float = 2.15  # m above the floor (above the tallest furniture)
    distance: float = 1.8  # how far in front of a piece its camera hangs (less where the room ends)
    floor_span: float = 3.0  # one floor-strip camera per this many metres of strip
    period_s: float = 600.0  # household seconds between two captures of one camera (one round per tick)


@dataclass(frozen=True)
class RoomCamera:
    name: str  # "<room>_<what it looks at>", a valid key segment
    room: str
    base: tuple[float, float, float]  # x, y, yaw of the mount point on the floor plan
    camera: Camera

    @property
    def T_world_cam(self) -> np.ndarray:
        return yaw_matrix(*self.base) @ self.camera.T_base_cam

    def capture(self, stamp_s: float) -> Frame:
        return self.camera.capture(*self.base, stamp_s)


def _aimed(world: World, c: RoomCameraConfig, name: str, room: str, x: float, y: float, tx: float, ty: float,
           tz: float) -> RoomCamera:
    yaw = math.atan2(ty - y, tx - x)
    pitch = -math.degrees(math.atan2(c.mount_height - tz, math.hypot(tx - x, ty - y)))
    cfg = CameraConfig(width=c.width, height=c.height, vfov_deg=c.vfov_deg, mount_xyz=(0.0, 0.0, c.mount_height),
                       pitch_deg=pitch)
    return RoomCamera(name, room, (x, y, yaw), Camera(world.p, cfg))


def room_cameras(world: World, config: RoomCameraConfig | None = None) -> list[RoomCamera]:
    c = config or RoomCameraConfig()
    lay, h = world.layout, world.h
    out = []
    for piece in lay.pieces.values():
        if world.initial_parent(piece.node) != piece.room:
            continue  # stands on another piece: seen by that piece's camera
        if not piece.shelves:
            continue
        rb = lay.rooms[piece.room].box
        (ax, ay), (bx, by) = piece.front
        fx, fy = piece.facing
        mx, my = (ax + bx) / 2, (ay + by) / 2
        room_left = (rb.x1 - mx if fx > 0 else mx - rb.x0) if fx else (rb.y1 - my if fy > 0 else my - rb.y0)
        d = max(0.6, min(c.distance, room_left - 0.1))
        b = piece.bounds
        out.append(_aimed(world, c, f"{h.nodes[piece.room].name}_{h.nodes[piece.node].name}", h.nodes[piece.room].name,
                          mx + fx * d, my + fy * d, mx, my, (b.z0 + b.z1) / 2))
    for room in lay.rooms.values():
        f, rb = room.floor, room.box
        n = max(1, math.ceil((f.x1 - f.x0) / c.floor_span))
        for k in range(n):
            tx = f.x0 + (k + 0.5) * (f.x1 - f.x0) / n
            out.append(_aimed(world, c, f"{h.nodes[room.node].name}_floor{k}", h.nodes[room.node].name,
                              tx, min(rb.y1 - 0.1, f.y1 + 2.0), tx, (f.y0 + f.y1) / 2, 0.0))
    return out


class ViewWatch:
    """Renders a room camera only when what stands in its room changed since its last render.

    A view's state: every object within 0.3 m of the camera's room box (position at 1 mm,
    orientation at 1e-3) and the robot's pose when within 0.6 m of it (it drives through doors).
    Only the robot and the objects move in the simulated home, so an equal state means equal pixels.
    """

    def __init__(self, world: World, robot_pose: Callable[[], tuple[float, float, float]], cams: list[RoomCamera]):
        self.world, self.robot_pose = world, robot_pose
        boxes = {world.h.nodes[r.node].name: r.box for r in world.layout.rooms.values()}
        self.box = {c.name: boxes[c.room] for c in cams}
        self.last: dict[str, tuple[tuple, Frame]] = {}
        self.renders = self.reuses = 0

    def state(self, cam: RoomCamera) -> tuple:
        b, w = self.box[cam.name], self.world

        def inside(x: float, y: float, m: float) -> bool:
            return b.x0 - m <= x <= b.x1 + m and b.y0 - m <= y <= b.y1 + m

        objs = []
        for i, body in w.object_body.items():
            (x, y, z), q = w.p.getBasePositionAndOrientation(body)
            if inside(x, y, 0.3):
                objs.append((i, round(x, 3), round(y, 3), round(z, 3), *(round(v, 3) for v in q)))
        rx, ry, ryaw = self.robot_pose()
        robot = (round(rx, 3), round(ry, 3), round(ryaw, 3)) if inside(rx, ry, 0.6) else None
        return tuple(objs), robot

    def capture(self, cam: RoomCamera, stamp_s: float) -> tuple[Frame, bool]:
        """(frame, rendered now); a re-used frame keeps the stamp of its render."""
        state = self.state(cam)
        hit = self.last.get(cam.name)
        if hit is not None and hit[0] == state:
            self.reuses += 1
            return hit[1], False
        f = cam.capture(stamp_s)
        self.last[cam.name] = (state, f)
        self.renders += 1
        return f, True
