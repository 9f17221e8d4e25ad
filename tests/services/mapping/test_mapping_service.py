"""The mapping service on an in-memory bus, fed the messages the simulator's bridge sends."""

import json

import numpy as np
import pytest

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.msgs import CameraFrame, Clock, Header, LidarScan, Pose2D, Pose3D, RobotState, SceneGraph
from hearth.runtime import ConfigError, ServiceRunner, load

from services.mapping.messages import pose_matrix
from services.mapping.service import MappingService
from sim_robot.home_map import home_map
from sim_robot.room_camera_bridge import _quaternion, frame_message
from sim_robot.world import HELD

BASE_NS = 1_767_571_200_000_000_000  # 2026-01-05 00:00 UTC


def room_frame(cam, stamp_s) -> CameraFrame:
    return frame_message(cam, cam.capture(stamp_s), Header(stamp_ns=BASE_NS + int(stamp_s * 1e9)))


def started_mapping(sim, cams, tmp_path, net, home) -> ServiceRunner:
    """The mapping service on `net`, with the simulated home's map."""
    path = tmp_path / "map.json"
    path.write_text(json.dumps(home_map(sim.world, sim.lidar.config.height, cams)))
    cfg = load(MappingService.Config, "mapping", env={}, flags={"home": home, "map": str(path)})
    runner = ServiceRunner(MappingService, cfg, InMemoryBus(home, "mapping", net))
    runner.start()
    return runner


def test_graph_from_room_cameras_and_bad_input(sim_home, tmp_path):
    sim, cams, _ = sim_home
    net, home = InMemoryNetwork(), "flat"
    runner = started_mapping(sim, cams, tmp_path, net, home)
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
    q = _quaternion(R)
    T = pose_matrix(Pose3D(x=1, y=2, z=3, qx=q[0], qy=q[1], qz=q[2], qw=q[3]))
    assert np.allclose(T[:3, :3], R, atol=1e-9) and np.allclose(T[:3, 3], [1, 2, 3])


def test_config_without_map_is_refused():
    cfg = load(MappingService.Config, "mapping", env={}, flags={"home": "flat"})
    with pytest.raises(ConfigError, match="map"):
        MappingService(None, cfg)


def test_repeats_refresh_what_their_frame_showed(sim_home, tmp_path):
    """A room camera's repeat (sim_robot/room_camera_bridge.py) is its last full frame seen again:
    last-seen times move on; a repeat of a frame mapping never got, or a garbled one, is dropped."""
    from sim_robot.room_camera_bridge import repeat_message

    sim, cams, _ = sim_home
    net, home = InMemoryNetwork(), "flat"
    runner = started_mapping(sim, cams, tmp_path, net, home)
    graphs = []
    try:
        bus = InMemoryBus(home, "sim", net)
        bus.subscribe(keys.scene_graph(home), SceneGraph, lambda k, m: graphs.append(m))
        now, later = sim.clock.seconds, sim.clock.seconds + 600
        for cam in cams:
            bus.publish(keys.room_camera(home, cam.name), room_frame(cam, now))
        bus.publish(keys.clock(home), Clock(header={"stamp_ns": BASE_NS + int(now * 1e9)}, tick=0))
        first = {r.object: r for r in graphs[-1].relations}
        for cam in cams:
            f = cam.capture(now)
            bus.publish(keys.room_camera(home, cam.name),
                        repeat_message(cam, f, BASE_NS + int(now * 1e9), Header(stamp_ns=BASE_NS + int(later * 1e9))))
        bus.publish(keys.room_camera(home, cams[0].name),  # refers to a frame never received
                    repeat_message(cam, f, BASE_NS + 5, Header(stamp_ns=BASE_NS + int(later * 1e9))))
        bus.publish(keys.room_camera(home, cams[1].name),
                    CameraFrame(header={"stamp_ns": BASE_NS + int(later * 1e9)}, image=b"x1", image_format="same"))
        bus.publish(keys.clock(home), Clock(header={"stamp_ns": BASE_NS + int(later * 1e9)}, tick=1))
        counters = dict(runner.health().counters)
    finally:
        runner.stop()
    second = {r.object: r for r in graphs[-1].relations}
    movable = {sim.h.nodes[int(i)].name for i in sim.h.movable}
    assert len(movable & set(first)) > 25
    assert counters.get("room_repeats") == len(cams) and counters.get("room_repeats_unmatched") == 1
    assert counters.get("bad_camera") == 1
    for name in movable & set(first):
        assert second[name].parent == first[name].parent
        assert second[name].last_seen_ns == BASE_NS + int(later * 1e9)  # seen again by the repeat
