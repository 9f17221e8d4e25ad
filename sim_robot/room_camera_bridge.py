"""Room-camera frames on the bus: what the sim bridge calls to publish them (additive; see
services/mapping/README.md). Lossless PNG colour, u16 millimetre depth (0 = no return), the
calibrated camera pose, on hearth/<home>/roomcam/<camera>.

    cams = RoomCameraPublisher(bus, home, sim.world, header_of)   # once, after the sim is built
    cams.maybe_publish(now_s)                                      # after every sim step
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from hearth.bus import keys
from hearth.msgs import CameraFrame, CameraIntrinsics, Pose3D

from .room_cameras import RoomCameraConfig, room_cameras


def _quaternion(R: np.ndarray) -> tuple[float, float, float, float]:
    w = math.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    return x, y, z, w


def frame_message(cam, frame, header) -> CameraFrame:
    ok, png = cv2.imencode(".png", frame.rgb[..., ::-1])
    if not ok:
        raise RuntimeError("PNG encoding failed")
    far = cam.camera.config.far
    mm = np.where(frame.depth >= far * 0.999, 0, np.clip(frame.depth * 1000.0, 0, 65535)).astype("<u2")
    T = cam.T_world_cam
    qx, qy, qz, qw = _quaternion(T[:3, :3])
    K = frame.intrinsics
    return CameraFrame(header=header, image=png.tobytes(), image_format="png", depth=mm.tobytes(), depth_format="u16mm",
                       intrinsics=CameraIntrinsics(fx=K.fx, fy=K.fy, cx=K.cx, cy=K.cy, width=K.width, height=K.height),
                       pose=Pose3D(x=T[0, 3], y=T[1, 3], z=T[2, 3], qx=qx, qy=qy, qz=qz, qw=qw))


class RoomCameraPublisher:
    """Captures every room camera `lead_s` before each tick (period = the config's) and publishes."""

    def __init__(self, bus, home: str, world, header_of, config: RoomCameraConfig | None = None, lead_s: float = 30.0):
        self.c = config or RoomCameraConfig()
        self.cams = room_cameras(world, self.c)
        self.header_of, self.lead_s = header_of, lead_s
        self.pubs = {c.name: bus.publisher(keys.room_camera(home, c.name), CameraFrame, lossless=False) for c in self.cams}
        self.published = 0

    def maybe_publish(self, now_s: float, step_s: float = 1.0) -> int:
        if (now_s + self.lead_s) % self.c.period_s >= step_s - 1e-9:
            return 0
        for cam in self.cams:
            self.pubs[cam.name].put(frame_message(cam, cam.capture(now_s), self.header_of(now_s)))
        self.published += len(self.cams)
        return len(self.cams)
