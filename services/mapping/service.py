"""mapping: robot scans, room and robot camera frames in; the scene graph and the robot's pose out (README.md)."""

from __future__ import annotations

import threading
from dataclasses import dataclass

from hearth.bus import keys
from hearth.msgs import CameraFrame, Clock, LidarScan, Pose2D, RobotState, SceneGraph
from hearth.runtime import ConfigError, Service, ServiceConfig, option, resolve_path

from services.mapping.homemap import HomeMap, MapError
from services.mapping.logic import MappingConfig, MappingLogic
from services.mapping.messages import REPEAT, BadMessage, camera_frame, repeat_of, scan_points, scene_graph


@dataclass
class MappingServiceConfig(ServiceConfig):
    map: str = option("", "home map JSON: places, obstacles, objects (python -m sim_robot.home_map HOUSEHOLD OUT)")
    robot: str = option("robot", "robot name: its scan, state and camera are hearth/<home>/<robot>/...")
    detector: str = option("colour", "object detector, by registered name")
    robot_camera: bool = option(True, "use the robot's camera frames as well as the room cameras")
    lidar_height: float = option(0.3, "lidar mount height (m), to drop the floor from 3-D scans")
    clock_source: str = option("sim", "service whose hearth/<home>/<it>/clock drives the per-tick graph")
    change_min_s: float = option(60.0, "household seconds between two graphs published on change")
    dead_reckon_after_s: float = option(3.0, "a robot state this long after the last scan moves the pose by wheels alone")


class MappingService(Service):
    name = "mapping"
    Config = MappingServiceConfig

    def __init__(self, bus, config: MappingServiceConfig):
        super().__init__(bus, config)
        if not config.map:
            raise ConfigError("mapping: set map (a home map JSON; python -m sim_robot.home_map writes one)")
        try:
            keys.segment(config.robot, "robot")
            self.home_map = HomeMap.load(resolve_path(config.map))
            self.logic = MappingLogic(self.home_map, MappingConfig(detector=config.detector))
        except (MapError, keys.InvalidKey, ValueError) as e:
            raise ConfigError(f"mapping: {e}") from None
        self._lock = threading.Lock()
        self._last_scan_s = -1e18
        self._last_graph_s = -1e18
        self._room_frames: dict[str, tuple[int, object]] = {}  # room camera key -> (stamp_ns, Frame) of its last full frame

    def start(self) -> None:
        h, r, b = self.home, self.config.robot, self.bus
        self.graph_pub = b.publisher(keys.scene_graph(h), SceneGraph)
        self.pose_pub = b.publisher(keys.robot_pose(h), RobotState, lossless=False)
        b.subscribe(keys.topic(h, r, "scan"), LidarScan, self.on_scan)
        b.subscribe(keys.topic(h, r, "state"), RobotState, self.on_state)
        if self.config.robot_camera:
            b.subscribe(keys.topic(h, r, "camera"), CameraFrame, self.on_robot_camera)
        b.subscribe(keys.room_camera_any(h), CameraFrame, self.on_room_camera)
        b.subscribe(keys.clock(h, self.config.clock_source), Clock, self.on_clock)

    # ------------------------------------------------------------------ sensors
    def on_scan(self, key: str, msg: LidarScan) -> None:
        try:
            pts = scan_points(msg, self.config.lidar_height)
        except BadMessage as e:
            return self._bad("scan", e)
        stamp = msg.header.stamp_ns / 1e9
        with self._lock:
            pose = self.logic.on_scan(pts, (msg.odom.x, msg.odom.y, msg.odom.yaw), stamp)
            self._last_scan_s = stamp
            self._sync_counts()
        self._publish_pose(msg.header.stamp_ns, pose)

    def on_state(self, key: str, msg: RobotState) -> None:
        stamp = msg.header.stamp_ns / 1e9
        with self._lock:
            self.logic.on_holding(msg.holding, stamp)
            blind = stamp - self._last_scan_s > self.config.dead_reckon_after_s
            pose = self.logic.on_wheel((msg.pose.x, msg.pose.y, msg.pose.yaw), stamp) if blind else None
        if pose is not None:
            self._publish_pose(msg.header.stamp_ns, pose)

    def on_robot_camera(self, key: str, msg: CameraFrame) -> None:
        self._camera(msg, robot=True)

    def on_room_camera(self, key: str, msg: CameraFrame) -> None:
        """A full frame, or a repeat of the last one (sim_robot/room_camera_bridge.py): the same
        image seen again now, processed again (it confirms what it shows, and misses count)."""
        if msg.image_format != REPEAT:
            frame = self._camera(msg, robot=False)
            if frame is not None:
                self._room_frames[key] = (msg.header.stamp_ns, frame)
            return
        try:
            ref = repeat_of(msg)
        except BadMessage as e:
            return self._bad("camera", e)
        last = self._room_frames.get(key)
        if last is None or last[0] != ref:  # started after that frame, or it was lost: wait for a full one
            self.counters["room_repeats_unmatched"] += 1
            return
        self.counters["room_repeats"] += 1
        self._camera(msg, robot=False, frame=last[1])

    def _camera(self, msg: CameraFrame, robot: bool, frame=None):
        if frame is None:
            try:
                frame = camera_frame(msg)
            except BadMessage as e:
                return self._bad("camera", e)
        stamp = msg.header.stamp_ns / 1e9
        with self._lock:
            changed = self.logic.on_camera(frame, stamp, robot=robot)
            self._sync_counts()
            due = changed and stamp - self._last_graph_s >= self.config.change_min_s
        if due:
            self._publish_graph(msg.header.stamp_ns)
            self.counters["graphs_on_change"] += 1
        return frame

    def on_clock(self, key: str, msg: Clock) -> None:
        self._publish_graph(msg.header.stamp_ns)
        self.counters["graphs_on_tick"] += 1

    # ------------------------------------------------------------------ out
    def _publish_graph(self, stamp_ns: int) -> None:
        with self._lock:
            rels = self.logic.graph(stamp_ns / 1e9)
            self._last_graph_s = stamp_ns / 1e9
        self.graph_pub.put(scene_graph(self.home_map, rels, self.header(stamp_ns)))

    def _publish_pose(self, stamp_ns: int, pose) -> None:
        self.pose_pub.put(RobotState(header=self.header(stamp_ns), pose=Pose2D(x=pose.x, y=pose.y, yaw=pose.yaw)))

    def _bad(self, what: str, e: Exception) -> None:
        self.counters[f"bad_{what}"] += 1
        self.log.warning("dropped a %s message: %s", what, e)

    def _sync_counts(self) -> None:
        self.counters.update(self.logic.take_counts())

    def detail(self) -> str:
        p = self.logic.pose
        return (f"{len(self.logic.memory.beliefs)}/{len(self.home_map.movable)} objects known, "
                f"pose {p.x:.2f},{p.y:.2f} quality {p.quality:.2f}")


SERVICE = MappingService
