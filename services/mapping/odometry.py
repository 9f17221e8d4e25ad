"""Planar lidar odometry: KISS-ICP with the wheel odometry as motion prior, anchored to the known map.

Each scan is registered by KISS-ICP (voxel map, adaptive threshold, robust ICP) with the initial
guess `last_pose @ wheel_delta` (FACTS.md: without a prior, fast turns lose track). The robot is a
planar base, so only x, y and yaw are kept: the pose is re-flattened after every scan (z, roll and
pitch drift indoors and mean nothing here).

Known map: walls and furniture footprints of the home (`HomeMap.obstacles`) are sampled into
points that stay in KISS-ICP's voxel map (re-added near the robot after each scan, since KISS-ICP
drops points beyond `max_range`). Scans then align to the building, not only to earlier scans,
so the error stays bounded over a day of driving instead of drifting. Without obstacles it is plain
KISS-ICP odometry.

Lidar dropout: `predict(wheel_pose)` moves the estimate by the wheel increment alone; the pose's
`quality` falls with the distance driven blind and recovers on the next registered scan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from kiss_icp.config import KISSConfig
from kiss_icp.kiss_icp import KissICP
from kiss_icp.mapping import VoxelHashMap
from kiss_icp.voxelization import voxel_down_sample


@dataclass
class OdometryConfig:
    voxel_size: float = 0.1  # KISS-ICP voxel (m)
    max_points_per_voxel: int = 5
    max_range: float = 8.0  # scan points beyond this are dropped (the simulated lidar's range)
    min_range: float = 0.3
    map_spacing: float = 0.05  # spacing of the points sampled along the known obstacles (m)
    scan_memory: bool = True  # keep registered scans in the voxel map (False: align to the known map only)
    fixed_threshold: float | None = 0.15  # ICP correspondence scale (m); None = KISS-ICP's adaptive one
    coarse_voxel: float = 0.4  # a first alignment to a coarse voxel map widens the capture range (0 = off)
    convergence: float = 1e-6  # ICP stops below this step; KISS-ICP's 1e-4 stops early when sliding along walls
    blind_quality_m: float = 2.0  # quality halves every this many metres driven without a scan


@dataclass(frozen=True)
class Pose2:
    x: float
    y: float
    yaw: float
    quality: float  # 1 right after a registered scan, falling while dead-reckoning


def se2(x: float, y: float, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[0, 3], T[1, 3] = x, y
    return T


def flatten(T: np.ndarray) -> tuple[float, float, float]:
    return float(T[0, 3]), float(T[1, 3]), math.atan2(T[1, 0], T[0, 0])


def obstacle_points(boxes, spacing: float) -> np.ndarray:
    """Points along the outline of each xy rectangle (x0, y0, x1, y1), at z = 0."""
    pts = []
    for x0, y0, x1, y1 in boxes:
        for (ax, ay), (bx, by) in (((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)), ((x0, y1), (x0, y0))):
            n = max(2, int(math.hypot(bx - ax, by - ay) / spacing) + 1)
            t = np.linspace(0.0, 1.0, n)
            pts.append(np.stack([ax + (bx - ax) * t, ay + (by - ay) * t, np.zeros(n)], 1))
    return np.concatenate(pts) if pts else np.zeros((0, 3))


def planar_points(ranges: np.ndarray, angle_min: float, angle_increment: float,
                  sensor: tuple[float, float, float] = (0.0, 0.0, 0.0), min_range: float = 0.0,
                  max_range: float = math.inf) -> np.ndarray:
    """Finite ranges of a planar scan as Nx3 points in the base frame (z = 0)."""
    r = np.asarray(ranges, dtype=np.float64).ravel()
    a = angle_min + angle_increment * np.arange(len(r))
    ok = np.isfinite(r) & (r >= min_range) & (r <= max_range)
    sx, sy, syaw = sensor
    a, r = a[ok] + syaw, r[ok]
    return np.stack([sx + r * np.cos(a), sy + r * np.sin(a), np.zeros(len(r))], 1)


class LidarOdometry:
    """x, y, yaw of the base in the map frame from scans and wheel odometry."""

    def __init__(self, obstacles=(), config: OdometryConfig | None = None, start: tuple[float, float, float] | None = None):
        """`start`: map pose at the first scan; None = the first scan's wheel pose (a robot whose
        odometry frame is the map frame at its start, as the simulated one)."""
        self.c = c = config or OdometryConfig()
        kc = KISSConfig()
        kc.data.max_range, kc.data.min_range, kc.data.deskew = c.max_range, c.min_range, False
        kc.mapping.voxel_size, kc.mapping.max_points_per_voxel = c.voxel_size, c.max_points_per_voxel
        kc.registration.max_num_threads = 1  # one core per service
        kc.registration.convergence_criterion = c.convergence
        # the adaptive threshold starts at 2 m until the robot has moved: far too loose indoors
        kc.adaptive_threshold.fixed_threshold = c.fixed_threshold
        self.kiss = KissICP(kc)
        self._start = start
        self.map_points = obstacle_points(list(obstacles), c.map_spacing)
        self.coarse: VoxelHashMap | None = None
        if len(self.map_points):
            self.kiss.local_map.add_points(self.map_points)
            if c.coarse_voxel > 0:
                # KISS-ICP looks for correspondences in the neighbouring voxels only, so a 0.1 m map
                # cannot pull in a pose that is 0.3 m off (after a dropout, or wheel slip)
                self.coarse = VoxelHashMap(c.coarse_voxel, 1e9, 20)
                self.coarse.add_points(self.map_points)
        self._wheel_prev: np.ndarray | None = None  # wheel pose at the last scan or prediction
        self._blind_m = 0.0
        self._sigma = c.fixed_threshold or 0.0
        self.scans = 0
        self.last_correction_m = 0.0  # how far ICP moved the wheel-predicted pose at the last scan

    @property
    def pose(self) -> Pose2:
        x, y, yaw = flatten(self.kiss.last_pose)
        return Pose2(x, y, yaw, 0.5 ** (self._blind_m / self.c.blind_quality_m))

    def _wheel_delta(self, wheel: tuple[float, float, float]) -> np.ndarray:
        W = se2(*wheel)
        if self._wheel_prev is None:
            self.kiss.last_pose = se2(*self._start) if self._start is not None else W.copy()
            self._wheel_prev = W
        delta = np.linalg.inv(self._wheel_prev) @ W
        self._wheel_prev = W
        return delta

    def predict(self, wheel: tuple[float, float, float]) -> Pose2:
        """Dead-reckon to the wheel pose `wheel` (no scan: dropout, or between scans)."""
        delta = self._wheel_delta(wheel)
        self.kiss.last_pose = self.kiss.last_pose @ delta
        self._blind_m += float(np.hypot(delta[0, 3], delta[1, 3]))
        return self.pose

    def register(self, points: np.ndarray, wheel: tuple[float, float, float]) -> Pose2:
        """Register one scan (Nx3 base-frame points) taken at wheel-odometry pose `wheel`."""
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"scan points must be Nx3, got shape {points.shape}")
        self.kiss.last_delta = self._wheel_delta(wheel)
        guess = self.kiss.last_pose @ self.kiss.last_delta
        if len(points) < 10:  # nothing to align: keep the wheel prediction
            self.kiss.last_pose = guess
            self._blind_m += float(np.hypot(self.kiss.last_delta[0, 3], self.kiss.last_delta[1, 3]))
            return self.pose
        if self.c.fixed_threshold is not None:  # after driving blind, search wider, narrowing scan by scan
            q = 0.5 ** (self._blind_m / self.c.blind_quality_m)
            self._sigma = max(self.c.fixed_threshold / max(q, 0.2), self._sigma * 0.8)
            self.kiss.adaptive_threshold.fixed_threshold = self._sigma
        if self.coarse is not None:
            src = voxel_down_sample(points, self.c.coarse_voxel / 2)
            coarse = self.kiss.registration.align_points_to_map(src, self.coarse, guess, 3 * self.c.coarse_voxel,
                                                                self.c.coarse_voxel)
            self.kiss.last_delta = np.linalg.inv(self.kiss.last_pose) @ coarse
        self.kiss.register_frame(points, np.zeros(len(points)))
        x, y, yaw = flatten(self.kiss.last_pose)
        self.kiss.last_pose = se2(x, y, yaw)  # planar base: drop z, roll and pitch
        self.last_correction_m = float(math.hypot(x - guess[0, 3], y - guess[1, 3]))
        if len(self.map_points):  # KISS-ICP dropped far points: keep the building in the map
            if not self.c.scan_memory:
                self.kiss.local_map.clear()
            near = np.hypot(self.map_points[:, 0] - x, self.map_points[:, 1] - y) < self.c.max_range
            self.kiss.local_map.add_points(self.map_points[near])
        self._blind_m = 0.0
        self.scans += 1
        return self.pose
