"""The mapping service on an in-memory bus, fed the messages the simulator's bridge sends."""

import json

import cv2
import numpy as np
import pytest

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.msgs import CameraFrame, CameraIntrinsics, Clock, LidarScan, Pose2D, Pose3D, RobotState, SceneGraph
from hearth.runtime import ConfigError, ServiceRunner, load

from services.mapping.messages import pose_matrix
from services.mapping.service import MappingService
from sim_robot.home_map import home_map
from sim_robot.world import HELD

BASE_NS = 1_767_571_200_000_000_000  # 2026-01-05 00:00 UTC


def room_frame(cam, stamp_s) -> CameraFrame:
    f = cam.capture(stamp_s)
    ok, png = cv2.imencode(".png", f.rgb[..., ::-1])
    mm = np.clip(f.depth * 1000, 0, 65535).astype("<u2")
    T = cam.T_world_cam
    q = rotation_to_quat(T[:3, :3])
    K = f.intrinsics
    return CameraFrame(header={"stamp_ns": BASE_NS + int(stamp_s * 1e9)}, image=png.tobytes(), image_format="png",
                       depth=mm.tobytes(), depth_format="u16mm",
                       intrinsics=CameraIntrinsics(fx=K.fx, fy=K.fy, cx=K.cx, cy=K.cy, width=K.width, height=K.height),
                       pose=Pose3D(x=T[0, 3], y=T[1, 3], z=T[2, 3], qx=q[0], qy=q[1], qz=q[2], qw=q[3]))


def rotation_to_quat(R):
    w = np.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = np.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2
    y = np.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2
    z = np.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2
    x = np.copysign(x, R[2, 1] - R[1, 2])
    y = np.copysign(y, R[0, 2] - R[2, 0])
    z = np.copysign(z, R[1, 0] - R[0, 1])
    return x, y, z, w


def test_graph_from_room_cameras_and_bad_input(sim_home, tmp_path):
    sim, cams, _ = sim_home
    path = tmp_path / "map.json"
    path.write_text(json.dumps(home_map(sim.world, sim.lidar.config.height, cams)))
    net, home = InMemoryNetwork(), "flat"
    cfg = load(MappingService.Config, "mapping", env={}, flags={"home": home, "map": str(path)})
    runner = ServiceRunner(MappingService, cfg, InMemoryBus(home, "mapping", net))
    runner.start()
    graphs, poses = [], []
    try:
        bus = InMemoryBus(home, "sim", net)
        bus.subscribe(keys.scene_graph(home), SceneGraph, lambda k, m: graphs.append(m))
        bus.subscribe(keys.robot_pose(home), RobotState, lambda k, m: poses.append(m))
        now = sim.clock.seconds
        scan = sim.lidar.scan(sim.robot.x, sim.robot.y, sim.robot.yaw, now)
        bus.publish(keys.topic(home, "robot", "scan"),
                    LidarScan(header={"stamp_ns": BASE_NS + int(now * 1e9)}, angle_min=-np.pi,
                              angle_increment=2 * np.pi / 360, ranges=scan.ranges[0].tolist(), range_min=0.3,
                              range_max=8.0, odom=Pose2D(x=sim.robot.x, y=sim.robot.y, yaw=sim.robot.yaw)))
        bad = CameraFrame(header={"stamp_ns": BASE_NS}, image=b"not an image", image_format="jpeg")
        bus.publish(keys.room_camera(home, "broken"), bad)
        for cam in cams[:8]:
            bus.publish(keys.room_camera(home, cam.name), room_frame(cam, now))
        bus.publish(keys.clock(home), Clock(header={"stamp_ns": BASE_NS + int(now * 1e9)}, tick=0))
        health = runner.health()
    finally:
        runner.stop()
    assert poses and abs(poses[-1].pose.x - sim.robot.x) < 0.05
    assert dict(health.counters).get("bad_camera", 0) == 1
    g = graphs[-1]
    rel = {r.object: r for r in g.relations}
    assert len(rel) == len(g.relations)  # one relation per object
    truth = sim.world.scene_graph()
    h = sim.h
    seen = [int(i) for i in h.movable if h.nodes[int(i)].name in rel]
    assert len(seen) > 25
    for i in seen:
        assert truth[i] != HELD and rel[h.nodes[i].name].parent == h.nodes[int(truth[i])].name
        assert 0 < rel[h.nodes[i].name].confidence <= 1


def test_pose_matrix_round_trip():
    R = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
    q = rotation_to_quat(R)
    T = pose_matrix(Pose3D(x=1, y=2, z=3, qx=q[0], qy=q[1], qz=q[2], qw=q[3]))
    assert np.allclose(T[:3, :3], R, atol=1e-9) and np.allclose(T[:3, 3], [1, 2, 3])


def test_config_without_map_is_refused():
    cfg = load(MappingService.Config, "mapping", env={}, flags={"home": "flat"})
    with pytest.raises(ConfigError, match="map"):
        MappingService(None, cfg)
