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
`quality` falls with the distance driven blind. The wheels drift metres in minutes, beyond any ICP
capture range, so the first scan after driving blind is first *relocalised*: a correlative search
of x, y, yaw around the wheel guess (radius growing with the distance driven blind), each
candidate scored by how close its points fall to the known obstacles (a distance transform of
the map), coarse then fine, then ICP as usual. Quality recovers only when the registered scan fits
the map (`min_fit` of its points within `fit_tol`); a scan that does not fit leaves the pose
"lost" (quality stays low, its points are not kept in the map) and the next scan searches again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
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
    relocalise_after_m: float = 1.0  # a scan after driving this far blind is relocalised first
    relocalise_base_m: float = 0.5  # search radius: this + relocalise_per_m x metres driven blind ...
    relocalise_per_m: float = 0.03
    relocalise_max_m: float = 6.0  # ... at most
    relocalise_yaw_deg: float = 20.0  # yaw searched either side of the wheel guess (at most)
    fit_tol: float = 0.1  # a scan point fits when it is this close to a known obstacle (m)
    min_fit: float = 0.5  # fraction of fitting points below which the pose is lost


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
        self.dist = DistanceMap(self.map_points) if len(self.map_points) else None
        self.relocalisations = 0
        self.lost_scans = 0
        self.last_fit = 1.0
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
        if self.dist is not None and self._blind_m > self.c.relocalise_after_m:
            guess = self._relocalise(points, guess)
            self.kiss.last_delta = np.linalg.inv(self.kiss.last_pose) @ guess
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
        self.scans += 1
        fits = True
        if self.dist is not None:
            self.last_fit = self.dist.fit(points, x, y, yaw, self.c.fit_tol)
            fits = self.last_fit >= self.c.min_fit
        if len(self.map_points):  # KISS-ICP dropped far points: keep the building in the map
            if not self.c.scan_memory or not fits:  # a scan that does not fit must not stay in the map
                self.kiss.local_map.clear()
            near = np.hypot(self.map_points[:, 0] - x, self.map_points[:, 1] - y) < self.c.max_range
            self.kiss.local_map.add_points(self.map_points[near])
        if fits:
            self._blind_m = 0.0
        else:  # lost: quality stays low and the next scan is relocalised
            self.lost_scans += 1
            driven = float(np.hypot(self.kiss.last_delta[0, 3], self.kiss.last_delta[1, 3]))
            self._blind_m = max(self._blind_m + driven, 4 * self.c.blind_quality_m, 2 * self.c.relocalise_after_m)
        return self.pose

    def _relocalise(self, points: np.ndarray, guess: np.ndarray) -> np.ndarray:
        """The best-fitting pose near `guess` (coarse grid, then fine), by the distance map."""
        c = self.c
        self.relocalisations += 1
        radius = min(c.relocalise_max_m, c.relocalise_base_m + c.relocalise_per_m * self._blind_m)
        yaw_span = math.radians(min(c.relocalise_yaw_deg, 2.0 + 0.05 * self._blind_m))
        x0, y0, yaw0 = flatten(guess)
        pts = points[:: max(1, len(points) // 90), :2]
        best = self.dist.search(pts, x0, y0, yaw0, radius, yaw_span, step=0.2, yaw_step=math.radians(2.0),
                                sigma=0.2)
        fine = points[:: max(1, len(points) // 360), :2]
        x, y, yaw = self.dist.search(fine, *best, 0.25, math.radians(2.5), step=0.05, yaw_step=math.radians(0.5),
                                     sigma=c.fit_tol)
        return se2(x, y, yaw)


class DistanceMap:
    """Distance from any floor-plan point to the nearest known obstacle point (a 5 cm grid)."""

    def __init__(self, map_points: np.ndarray, res: float = 0.05, margin: float = 2.0):
        self.res = res
        self.x0, self.y0 = map_points[:, 0].min() - margin, map_points[:, 1].min() - margin
        w = int((map_points[:, 0].max() + margin - self.x0) / res) + 1
        h = int((map_points[:, 1].max() + margin - self.y0) / res) + 1
        free = np.full((h, w), 255, np.uint8)
        free[((map_points[:, 1] - self.y0) / res).astype(int), ((map_points[:, 0] - self.x0) / res).astype(int)] = 0
        self.d = cv2.distanceTransform(free, cv2.DIST_L2, 5).astype(np.float32) * res
        self.far = float(self.d.max())

    def lookup(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        i = np.rint((y - self.y0) / self.res).astype(np.int64)
        j = np.rint((x - self.x0) / self.res).astype(np.int64)
        ok = (i >= 0) & (i < self.d.shape[0]) & (j >= 0) & (j < self.d.shape[1])
        out = np.full(x.shape, self.far, np.float32)
        out[ok] = self.d[i[ok], j[ok]]
        return out

    def fit(self, points: np.ndarray, x: float, y: float, yaw: float, tol: float) -> float:
        """Fraction of the base-frame scan points within `tol` of an obstacle at pose x, y, yaw."""
        c, s = math.cos(yaw), math.sin(yaw)
        px, py = points[:, 0], points[:, 1]
        return float((self.lookup(x + c * px - s * py, y + s * px + c * py) < tol).mean())

    def search(self, pts: np.ndarray, x0: float, y0: float, yaw0: float, radius: float, yaw_span: float,
               step: float, yaw_step: float, sigma: float) -> tuple[float, float, float]:
        """The grid pose within radius / yaw_span of (x0, y0, yaw0) whose points score best
        (sum of exp(-d^2 / 2 sigma^2) over the points)."""
        offs = np.arange(-radius, radius + 1e-9, step)
        dx, dy = np.meshgrid(offs, offs)
        keep = np.hypot(dx, dy) <= radius + 1e-9
        dx, dy = dx[keep], dy[keep]
        best, arg = -1.0, (x0, y0, yaw0)
        for yaw in yaw0 + np.arange(-yaw_span, yaw_span + 1e-9, yaw_step):
            c, s = math.cos(yaw), math.sin(yaw)
            rx, ry = c * pts[:, 0] - s * pts[:, 1], s * pts[:, 0] + c * pts[:, 1]  # (P,)
            d = self.lookup(x0 + dx[:, None] + rx[None, :], y0 + dy[:, None] + ry[None, :])  # (C, P)
            score = np.exp(-0.5 * (d / sigma) ** 2).sum(1)
            k = int(score.argmax())
            if score[k] > best:
                best, arg = float(score[k]), (x0 + float(dx[k]), y0 + float(dy[k]), float(yaw))
        return arg
