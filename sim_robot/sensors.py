"""The robot's sensors: ray-cast lidar, RGB-D camera with intrinsics, noisy wheel odometry.

Frames: the base frame is x forward, y left, z up, at floor level under the robot's centre.
The camera's optical frame is x right, y down, z forward (OpenCV): a pixel (u, v) with depth z
lifts to `T_world_cam @ [(u - cx) z / fx, (v - cy) z / fy, z, 1]`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as pb


def yaw_matrix(x: float, y: float, yaw: float, z: float = 0.0) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = (x, y, z)
    return T


# ---------------------------------------------------------------------------- lidar
@dataclass
class LidarConfig:
    beams: int = 360  # horizontal rays per row
    rows: int = 1  # 1 = planar scan; 16 = a 16-line 3D lidar
    vfov_deg: float = 30.0  # vertical spread of the rows (ignored for rows=1)
    height: float = 0.3  # mount height above the floor (m)
    min_range: float = 0.3  # rays start this far from the centre (outside the robot's body)
    max_range: float = 8.0
    noise_m: float = 0.01  # std-dev of range noise


@dataclass(frozen=True)
class Scan:
    stamp_s: float
    ranges: np.ndarray  # (rows, beams) float32 metres; inf where nothing was hit
    points: np.ndarray  # (M, 3) float32 hit points in the lidar frame (x forward, y left, z up)
    pose_truth: tuple[float, float, float]  # (x, y, yaw) of the base when scanned, for scoring only
    config: LidarConfig


class Lidar:
    def __init__(self, client, config: LidarConfig | None = None, seed: int = 0):
        self.p = client
        self.config = c = config or LidarConfig()
        az = np.linspace(-math.pi, math.pi, c.beams, endpoint=False)
        el = np.zeros(1) if c.rows == 1 else np.radians(np.linspace(-c.vfov_deg / 2, c.vfov_deg / 2, c.rows))
        A, E = np.meshgrid(az, el)
        self.dirs = np.stack([np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)], -1).reshape(-1, 3)
        self.rng = np.random.default_rng([seed, 0x11DA])

    def scan(self, x: float, y: float, yaw: float, stamp_s: float) -> Scan:
        c = self.config
        R = yaw_matrix(x, y, yaw)[:3, :3]
        d = self.dirs @ R.T
        origin = np.array([x, y, c.height])
        starts = origin + d * c.min_range
        ends = origin + d * c.max_range
        fractions = np.empty(len(d))
        for k in range(0, len(d), 16384):  # pybullet takes at most 16384 rays a call
            res = self.p.rayTestBatch(starts[k:k + 16384].tolist(), ends[k:k + 16384].tolist(), numThreads=1)  # 1 thread: fastest on 2 shared cores, and deterministic
            fractions[k:k + len(res)] = [r[2] if r[0] >= 0 else np.inf for r in res]
        ranges = c.min_range + fractions * (c.max_range - c.min_range)
        hit = np.isfinite(ranges)
        ranges[hit] += self.rng.normal(0.0, c.noise_m, int(hit.sum()))
        pts = (self.dirs[hit] * ranges[hit, None]).astype(np.float32)
        return Scan(stamp_s, ranges.reshape(c.rows, c.beams).astype(np.float32), pts, (x, y, yaw), c)


# ---------------------------------------------------------------------------- camera
@dataclass
class CameraConfig:
    width: int = 320
    height: int = 240
    vfov_deg: float = 60.0  # vertical field of view
    near: float = 0.05
    far: float = 8.0
    mount_xyz: tuple[float, float, float] = (0.12, 0.0, 1.1)  # in the base frame
    pitch_deg: float = -30.0  # negative looks down
    segmentation: bool = True  # render the body-id image too (ground truth for detectors; ~25 % dearer)


@dataclass(frozen=True)
class Intrinsics:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])


@dataclass(frozen=True)
class Frame:
    stamp_s: float
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32 metres along the optical axis (far where nothing)
    segmentation: np.ndarray | None  # (H, W) int32 pybullet body id, -1 for nothing (ground truth); None if off
    intrinsics: Intrinsics
    T_base_cam: np.ndarray  # (4, 4) camera optical frame in the base frame (fixed mount)
    T_world_cam: np.ndarray  # (4, 4) camera optical frame in the world (ground truth, for scoring)


class Camera:
    def __init__(self, client, config: CameraConfig | None = None):
        self.p = client
        self.config = c = config or CameraConfig()
        fy = (c.height / 2) / math.tan(math.radians(c.vfov_deg) / 2)
        self.intrinsics = Intrinsics(c.width, c.height, fy, fy, c.width / 2, c.height / 2)
        self.proj = self.p.computeProjectionMatrixFOV(c.vfov_deg, c.width / c.height, c.near, c.far)
        pitch = math.radians(c.pitch_deg)
        # optical axes in the base frame: z forward-and-down, x right (= -y base), y down
        zc = np.array([math.cos(pitch), 0.0, math.sin(pitch)])
        xc = np.array([0.0, -1.0, 0.0])
        yc = np.cross(zc, xc)
        T = np.eye(4)
        T[:3, :3] = np.stack([xc, yc, zc], 1)
        T[:3, 3] = c.mount_xyz
        self.T_base_cam = T

    def capture(self, x: float, y: float, yaw: float, stamp_s: float) -> Frame:
        c = self.config
        T = yaw_matrix(x, y, yaw) @ self.T_base_cam
        eye = T[:3, 3]
        target = eye + T[:3, 2]
        up = -T[:3, 1]
        view = self.p.computeViewMatrix(eye.tolist(), target.tolist(), up.tolist())
        _, _, rgba, zbuf, seg = self.p.getCameraImage(c.width, c.height, view, self.proj,
                                                      renderer=pb.ER_TINY_RENDERER,
                                                      flags=0 if c.segmentation else pb.ER_NO_SEGMENTATION_MASK)
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(c.height, c.width, 4)
        zbuf = np.asarray(zbuf, dtype=np.float32).reshape(c.height, c.width)
        depth = c.far * c.near / (c.far - (c.far - c.near) * zbuf)
        if c.segmentation:
            seg = np.asarray(seg, dtype=np.int32).reshape(c.height, c.width)
            seg = np.where(seg < 0, -1, seg & ((1 << 24) - 1))
        else:
            seg = None
        return Frame(stamp_s, rgba[..., :3].copy(), depth.astype(np.float32), seg, self.intrinsics, self.T_base_cam, T)


# ---------------------------------------------------------------------------- odometry
@dataclass
class OdometryConfig:
    trans_noise: float = 0.02  # relative std-dev of each measured translation
    rot_noise: float = 0.02  # relative std-dev of each measured rotation
    yaw_drift: float = 0.005  # rad of yaw noise std-dev per metre driven (wheel slip)


@dataclass(frozen=True)
class Odometry:
    stamp_s: float
    x: float  # pose in the odometry frame (= world frame at the start, then drifts)
    y: float
    yaw: float
    v: float  # measured forward speed (m/s)
    w: float  # measured yaw rate (rad/s)
    pose_truth: tuple[float, float, float]  # world pose, for scoring only


class WheelOdometry:
    """Integrates noisy wheel increments from the start pose: the odometry frame is the world
    frame at the start of the day, and drifts from it as the robot drives."""

    def __init__(self, config: OdometryConfig | None = None, seed: int = 0, start=(0.0, 0.0, 0.0)):
        self.config = config or OdometryConfig()
        self.rng = np.random.default_rng([seed, 0x0D0])
        self.x, self.y, self.yaw = (float(v) for v in start)

    def integrate(self, d_trans: float, d_rot: float, dt: float, stamp_s: float, truth) -> Odometry:
        c = self.config
        mt = d_trans * (1.0 + self.rng.normal(0.0, c.trans_noise)) if d_trans else 0.0
        sd = c.rot_noise * abs(d_rot) + c.yaw_drift * abs(d_trans)
        mr = d_rot + (self.rng.normal(0.0, sd) if sd > 0 else 0.0)
        mid = self.yaw + mr / 2
        self.x += mt * math.cos(mid)
        self.y += mt * math.sin(mid)
        self.yaw = (self.yaw + mr + math.pi) % (2 * math.pi) - math.pi
        return Odometry(stamp_s, self.x, self.y, self.yaw, mt / dt if dt else 0.0, mr / dt if dt else 0.0, truth)
