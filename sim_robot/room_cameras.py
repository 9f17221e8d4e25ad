"""Fixed RGB-D cameras in the rooms (an additive option for the mapping service).

Each room gets one camera high in each corner, looking diagonally across the room and down, so
that every piece's open front is seen by some camera from the far side. A room camera is the
robot's `Camera` model with a fixed "base" pose: its pose and intrinsics are known (installed and
calibrated), so mapping lifts its detections without any localisation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .sensors import Camera, CameraConfig, Frame
from .world import World


@dataclass
class RoomCameraConfig:
    width: int = 320
    height: int = 240
    vfov_deg: float = 60.0
    mount_height: float = 2.1  # m above the floor
    pitch_deg: float = -32.0
    inset: float = 0.12  # distance from the walls (m)
    period_s: float = 120.0  # household seconds between captures of one camera


@dataclass(frozen=True)
class RoomCamera:
    name: str  # "<room>_<corner>", a valid key segment
    room: str
    base: tuple[float, float, float]  # x, y, yaw of the mount point on the floor plan
    camera: Camera

    @property
    def T_world_cam(self) -> np.ndarray:
        from .sensors import yaw_matrix
        return yaw_matrix(*self.base) @ self.camera.T_base_cam

    def capture(self, stamp_s: float) -> Frame:
        return self.camera.capture(*self.base, stamp_s)


def room_cameras(world: World, config: RoomCameraConfig | None = None) -> list[RoomCamera]:
    c = config or RoomCameraConfig()
    cam_cfg = CameraConfig(width=c.width, height=c.height, vfov_deg=c.vfov_deg, mount_xyz=(0.0, 0.0, c.mount_height),
                           pitch_deg=c.pitch_deg)
    out = []
    for room in world.layout.rooms.values():
        b = room.box
        name = world.h.nodes[room.node].name
        corners = {"fl": (b.x0 + c.inset, b.y0 + c.inset), "fr": (b.x1 - c.inset, b.y0 + c.inset),
                   "bl": (b.x0 + c.inset, b.y1 - c.inset), "br": (b.x1 - c.inset, b.y1 - c.inset)}
        cx, cy = (b.x0 + b.x1) / 2, (b.y0 + b.y1) / 2
        for tag, (x, y) in corners.items():
            yaw = math.atan2(cy - y, cx - x)
            out.append(RoomCamera(f"{name}_{tag}", name, (x, y, yaw), Camera(world.p, replace(cam_cfg))))
    return out
