"""Room-camera frames on the bus: what the sim bridge calls to publish them (additive; see
services/mapping/README.md), on hearth/<home>/roomcam/<camera>.

One round of every camera `lead_s` (30 s) before each 10-minute tick, and one when the day starts.
A camera sends its image only when it changed: a full frame is lossless PNG colour + `png16`
millimetre depth (0 = no return) + the calibrated pose (about 55 kB at 640x480); an unchanged
view sends a *repeat* instead, `image_format` "same" with the `header.stamp_ns` of the full frame
it repeats (decimal ASCII) in `image` and no depth (a few hundred bytes), which a subscriber
treats as that frame seen again now. Every `keyframe_s` (1 h) a camera sends its full frame even
if unchanged, so a subscriber that (re)starts mid-day has every view within the hour. Frames are
published lossless (blocking, not dropped): a repeat refers to the frame before it.

    cams = RoomCameraPublisher(bus, home, sim.world, header_of, robot_pose)   # once
    cams.publish_round(now_s, now_s - cams.lead_s)                             # before the first tick
    cams.maybe_publish(now_s)                                                  # after every sim step
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from hearth.bus import keys
from hearth.msgs import CameraFrame, CameraIntrinsics, Pose3D

from .room_cameras import RoomCameraConfig, ViewWatch, room_cameras

SAME = "same"  # image_format of a repeat


def _quaternion(R: np.ndarray) -> tuple[float, float, float, float]:
    w = math.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    return x, y, z, w


def _calibration(cam, K) -> dict:
    T = cam.T_world_cam
    qx, qy, qz, qw = _quaternion(T[:3, :3])
    return {"intrinsics": CameraIntrinsics(fx=K.fx, fy=K.fy, cx=K.cx, cy=K.cy, width=K.width, height=K.height),
            "pose": Pose3D(x=T[0, 3], y=T[1, 3], z=T[2, 3], qx=qx, qy=qy, qz=qz, qw=qw)}


def depth_mm(cam, frame) -> np.ndarray:
    """Depth in uint16 millimetres, 0 where the ray hit nothing (the far plane)."""
    far = cam.camera.config.far
    return np.where(frame.depth >= far * 0.999, 0, np.clip(frame.depth * 1000.0, 0, 65535)).astype(np.uint16)


def frame_message(cam, frame, header, depth_format: str = "png16") -> CameraFrame:
    ok, png = cv2.imencode(".png", frame.rgb[..., ::-1])
    mm = depth_mm(cam, frame)
    if depth_format == "png16":
        ok2, d = cv2.imencode(".png", mm)
        depth = d.tobytes()
    elif depth_format == "u16mm":
        ok2, depth = True, mm.astype("<u2").tobytes()
    else:
        raise ValueError(f"depth_format {depth_format!r} (png16 or u16mm)")
    if not (ok and ok2):
        raise RuntimeError("PNG encoding failed")
    return CameraFrame(header=header, image=png.tobytes(), image_format="png", depth=depth, depth_format=depth_format,
                       **_calibration(cam, frame.intrinsics))


def repeat_message(cam, frame, of_stamp_ns: int, header) -> CameraFrame:
    """`frame` (sent at `of_stamp_ns`) seen again, unchanged."""
    return CameraFrame(header=header, image=str(int(of_stamp_ns)).encode(), image_format=SAME,
                       **_calibration(cam, frame.intrinsics))


def same_pixels(a, b) -> bool:
    return np.array_equal(a.rgb, b.rgb) and np.array_equal(a.depth, b.depth)


class RoomCameraPublisher:
    """Every room camera, one round `lead_s` before each tick (period = the config's); changed
    views as full frames, unchanged ones as repeats (module docstring)."""

    def __init__(self, bus, home: str, world, header_of, robot_pose, config: RoomCameraConfig | None = None,
                 lead_s: float = 30.0, keyframe_s: float = 3600.0):
        self.c = config or RoomCameraConfig()
        self.cams = room_cameras(world, self.c)
        self.views = ViewWatch(world, robot_pose, self.cams)
        self.header_of, self.lead_s, self.keyframe_s = header_of, lead_s, keyframe_s
        self.pubs = {c.name: bus.publisher(keys.room_camera(home, c.name), CameraFrame) for c in self.cams}
        self.sent: dict[str, tuple[int, float, object]] = {}  # camera -> (stamp_ns, household s, frame) of its last full frame
        self.published = self.full = self.repeats = self.bytes = 0

    def maybe_publish(self, now_s: float, step_s: float = 1.0) -> int:
        if (now_s + self.lead_s) % self.c.period_s >= step_s - 1e-9:
            return 0
        return self.publish_round(now_s)

    def publish_round(self, now_s: float, stamp_s: float | None = None) -> int:
        """One round now; stamped `stamp_s` (default now): the bridge stamps the round before the
        first tick `lead_s` early like every other, so no graph mapping makes of it lands on a tick."""
        header = self.header_of(now_s if stamp_s is None else stamp_s)
        for cam in self.cams:
            frame, rendered = self.views.capture(cam, now_s)
            last = self.sent.get(cam.name)
            fresh = last is None or now_s - last[1] >= self.keyframe_s
            if not fresh and (not rendered or same_pixels(frame, last[2])):
                msg = repeat_message(cam, frame, last[0], header)
                self.repeats += 1
            else:
                msg = frame_message(cam, frame, header)
                self.sent[cam.name] = (header.stamp_ns, now_s, frame)
                self.full += 1
            self.bytes += msg.ByteSize()
            self.pubs[cam.name].put(msg)
        self.published += len(self.cams)
        return len(self.cams)
