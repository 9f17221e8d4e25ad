"""Mapping: lidar + wheel odometry -> pose; camera frames -> detections -> object memory -> scene graph.

Pure: no bus. The service decodes messages and calls `on_scan`, `on_wheel`, `on_camera`,
`on_holding`, and publishes `graph()`.

Two kinds of camera (the design: see README.md): fixed room cameras, whose pose is calibrated and
carried in every frame, and the robot's camera, whose frame pose is given in the robot's wheel
odometry frame and is corrected here with the lidar localisation (`T_map_odom`). Robot frames
are JPEG and their pose is estimated, so one robot sighting only confirms or doubts what the
memory holds; it takes two agreeing ones to move an object (`trusted=False`). They are skipped
while the pose is poor (lidar dropout).
"""

from __future__ import annotations

import time
from collections import Counter, defaultdict
from dataclasses import dataclass, field

import numpy as np

from .detection import Frame, build_detector
from .homemap import HomeMap
from .odometry import LidarOdometry, OdometryConfig, Pose2, se2
from .relations import ObjectMemory, RelationsConfig


@dataclass
class MappingConfig:
    detector: str = "colour"  # a name in detection.DETECTORS
    odometry: OdometryConfig = field(default_factory=OdometryConfig)
    relations: RelationsConfig = field(default_factory=RelationsConfig)
    robot_min_quality: float = 0.5  # robot-camera frames are used only while the pose quality is this good
    robot_weight: float = 0.8  # confidence factor of what the robot's camera sees
    expect_min_px: float = 8.0  # an object is expected in view when its width would span this many pixels
    occlusion_tol: float = 0.12  # ... and nothing in the depth image is this much nearer than it (m)
    blind_std: float = 4.0  # a colour image whose grey-level spread is below this is blind (covered, dark)


@dataclass(frozen=True)
class GraphRelation:
    object: str
    parent: str
    confidence: float
    last_seen_s: float


class MappingLogic:
    def __init__(self, home: HomeMap, config: MappingConfig | None = None):
        self.home = home
        self.c = c = config or MappingConfig()
        self.detector = build_detector(c.detector, home)
        self.memory = ObjectMemory(home, c.relations)
        self.odometry = LidarOdometry(home.obstacles, c.odometry)
        self.T_map_odom = np.eye(4)  # lidar localisation minus wheel odometry, from the last scan
        self.counts: Counter = Counter()
        # CPU seconds of this thread per sensor frame, by kind (what one core spends, whatever else runs)
        self.timings: dict[str, list[float]] = defaultdict(list)
        self.last_change_s = -1.0

    # ------------------------------------------------------------------ pose
    def on_scan(self, points: np.ndarray, wheel: tuple[float, float, float], stamp_s: float) -> Pose2:
        t = time.thread_time()
        o = self.odometry
        before = (o.relocalisations, o.lost_scans)
        pose = o.register(points, wheel)
        self.counts["relocalisations"] += o.relocalisations - before[0]
        self.counts["scans_lost"] += o.lost_scans - before[1]
        self.T_map_odom = se2(pose.x, pose.y, pose.yaw) @ np.linalg.inv(se2(*wheel))
        self.timings["scan"].append(time.thread_time() - t)
        self.counts["scans"] += 1
        return pose

    def on_wheel(self, wheel: tuple[float, float, float], stamp_s: float) -> Pose2:
        """A wheel pose with no scan (between scans, or the lidar is out): dead-reckon."""
        pose = self.odometry.predict(wheel)
        self.T_map_odom = se2(pose.x, pose.y, pose.yaw) @ np.linalg.inv(se2(*wheel))
        self.counts["wheel_only"] += 1
        return pose

    @property
    def pose(self) -> Pose2:
        return self.odometry.pose

    # ------------------------------------------------------------------ objects
    def on_holding(self, holding: str, stamp_s: float) -> None:
        self.memory.set_held(holding, stamp_s)

    def on_camera(self, frame: Frame, stamp_s: float, robot: bool = False) -> list[str]:
        """One camera frame; returns the objects whose parent changed."""
        t = time.thread_time()
        try:
            return self._camera(frame, stamp_s, robot)
        finally:
            self.timings["robot_frame" if robot else "room_frame"].append(time.thread_time() - t)

    def _camera(self, frame: Frame, stamp_s: float, robot: bool) -> list[str]:
        weight, trusted = 1.0, True
        if robot:
            q = self.odometry.pose.quality
            if self.odometry.scans == 0 or q < self.c.robot_min_quality:
                self.counts["robot_frames_poor_pose"] += 1
                return []
            frame = Frame(frame.rgb, frame.depth, frame.K, self.T_map_odom @ frame.T_world_cam, frame.lossy)
            weight, trusted = self.c.robot_weight * q, False
        if float(frame.rgb[::4, ::4].std()) < self.c.blind_std:
            self.counts["frames_blind"] += 1  # no evidence either way: nothing is "missed"
            return []
        dets = self.detector.detect(frame)
        self.counts["frames"] += 1
        self.counts["detections"] += len(dets)
        changed = self.memory.observe(dets, stamp_s, weight, trusted)
        seen = {d.name for d in dets}
        self.memory.missed([n for n in self._expected(frame) if n not in seen], stamp_s)
        if changed:
            self.last_change_s = stamp_s
        return changed

    def _expected(self, frame: Frame) -> list[str]:
        """Objects in memory that this frame should show: in the image, large enough, not hidden."""
        names = [n for n, b in self.memory.beliefs.items() if not b.held]
        if not names:
            return []
        B = self.memory.beliefs
        P = np.asarray([(B[n].x, B[n].y, B[n].top - 0.01, 1.0) for n in names])
        half = np.asarray([min(B[n].hx, B[n].hy) for n in names])
        cam = (np.linalg.inv(frame.T_world_cam) @ P.T).T
        z = cam[:, 2]
        fx, fy, cx, cy = frame.K
        H, W = frame.depth.shape
        with np.errstate(divide="ignore", invalid="ignore"):
            u = fx * cam[:, 0] / z + cx
            v = fy * cam[:, 1] / z + cy
        big = fx * 2 * half / np.maximum(z, 1e-6) >= self.c.expect_min_px
        ok = (z > 0.2) & (u >= 2) & (u < W - 2) & (v >= 2) & (v < H - 2) & big
        out = []
        for k in np.flatnonzero(ok):
            d = frame.depth[int(v[k]), int(u[k])]
            if np.isfinite(d) and d > 0 and d >= z[k] - self.c.occlusion_tol:
                out.append(names[k])
        return out

    # ------------------------------------------------------------------ the graph
    def graph(self, now_s: float) -> list[GraphRelation]:
        """Every node's relation: fixed nodes from the map, objects from the memory (never seen: none)."""
        out = [GraphRelation(n.name, n.parent, 1.0, now_s) for n in self.home.nodes if not n.movable and n.parent]
        for name, (parent, conf, seen) in sorted(self.memory.relations(now_s).items()):
            out.append(GraphRelation(name, parent, conf, seen))
        return out

    def take_counts(self) -> Counter:
        """Counters since the last call (the logic's and the memory's), then cleared."""
        out = self.counts + Counter(self.memory.counts)
        self.counts.clear()
        self.memory.counts.clear()
        return out
