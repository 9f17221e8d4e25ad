"""Sensors: lidar ranges, RGB-D intrinsics (pixels lift to the right world points), odometry."""

import math

import numpy as np
import pytest

from hearth.data.generator import load_definition
from sim_robot.sensors import Camera, Lidar, LidarConfig, OdometryConfig, WheelOdometry
from sim_robot.sim import HomeSim, SimConfig
from sim_robot.world import World


@pytest.fixture(scope="module")
def world():
    d = load_definition()
    w = World(d.household, d.initial)
    yield w
    w.close()


def test_lidar_measures_the_distance_to_the_corridor_wall(world):
    lidar = Lidar(world.p, LidarConfig(noise_m=0.0))
    x, y = world.layout.dock
    scan = lidar.scan(x, y, 0.0, 0.0)
    # beam pointing -y (index 90 of 360, angle -pi/2) hits the corridor's outer wall (inner face y=0.1)
    assert scan.ranges.shape == (1, 360)
    assert scan.ranges[0, 90] == pytest.approx(y - 0.1, abs=0.01)
    # points are in the sensor frame, between the minimum and maximum range
    d = np.linalg.norm(scan.points[:, :2], axis=1)
    assert np.all(d >= lidar.config.min_range - 1e-6) and np.all(d <= lidar.config.max_range + 1e-6)
    scan3d = Lidar(world.p, LidarConfig(rows=16)).scan(x, y, 0.0, 0.0)
    assert scan3d.ranges.shape == (16, 360) and scan3d.points.shape[1] == 3


def test_depth_and_intrinsics_lift_an_object_to_where_it_is(world):
    cam = Camera(world.p)
    mug = world.h.node_index["mug"]
    body = world.object_body[mug]
    (ox, oy, oz), _ = world.p.getBasePositionAndOrientation(body)
    # stand 1 m in front of the mug's shelf unit, looking at it
    piece = world.layout.pieces[world.root_of(mug)]
    fx, fy = piece.facing
    rx, ry = ox + fx * 1.2, oy + fy * 1.2
    frame = cam.capture(rx, ry, math.atan2(-fy, -fx), 0.0)
    ys, xs = np.nonzero(frame.segmentation == body)
    assert len(xs) > 20, "the mug is in view"
    K = frame.intrinsics
    assert K.fy == pytest.approx((K.height / 2) / math.tan(math.radians(30)))
    z = frame.depth[ys, xs]
    pts = np.stack([(xs + 0.5 - K.cx) * z / K.fx, (ys + 0.5 - K.cy) * z / K.fy, z, np.ones_like(z)])
    world_pts = (frame.T_world_cam @ pts)[:3].T
    lo, hi = world.p.getAABB(body)
    inside = np.all((world_pts >= np.array(lo) - 0.02) & (world_pts <= np.array(hi) + 0.02), axis=1)
    assert inside.mean() > 0.9
    # each object has its own colour: the mug's pixels are its colour (up to lighting)
    rgb = frame.rgb[ys, xs].astype(float).mean(0) / 255
    want = np.array(world.object_color[mug])
    assert np.argmax(rgb) == np.argmax(want)


def test_odometry_drifts_a_little_and_integrates_motion():
    odo = WheelOdometry(OdometryConfig(), seed=1)
    for _ in range(100):  # 10 m straight, then a full turn
        o = odo.integrate(0.1, 0.0, 0.1, 0.0, None)
    for _ in range(63):
        o = odo.integrate(0.0, 0.1, 0.1, 0.0, None)
    assert 9.5 < o.x < 10.5 and abs(o.y) < 0.5
    assert (o.x, o.y) != (10.0, 0.0)  # noisy
    exact = WheelOdometry(OdometryConfig(0.0, 0.0, 0.0))
    for _ in range(10):
        e = exact.integrate(0.1, 0.0, 0.1, 0.0, None)
    assert e.x == pytest.approx(1.0) and e.v == pytest.approx(1.0)


def test_the_sim_is_deterministic_for_a_seed():
    def run(seed):
        d = load_definition()
        from hearth.data.generator import RoutineGenerator
        day = RoutineGenerator(d, seed=3).day(0).day
        sim = HomeSim(d.household, day, SimConfig(seed=seed))
        try:
            sim.submit("fetch", "mug", "coffee_table")
            outs = [sim.step() for _ in range(240)]
            odo = [(o.odometry.x, o.odometry.y, o.odometry.yaw) for o in outs]
            scans = [o.scan.ranges.copy() for o in outs if o.scan is not None]
            labels = [o.label.label for o in outs if o.label is not None]
            return odo, scans, labels, sim.world.scene_graph()
        finally:
            sim.close()
    a, b, c = run(1), run(1), run(2)
    assert a[0] == b[0] and all(np.array_equal(x, y) for x, y in zip(a[1], b[1])) and a[2] == b[2]
    assert np.array_equal(a[3], b[3])
    assert a[0] != c[0]  # another seed, other noise


def test_on_arrival_the_robot_faces_the_object_and_a_frame_shows_it():
    d = load_definition()
    from hearth.data.generator import RoutineGenerator
    sim = HomeSim(d.household, RoutineGenerator(d, seed=3).day(0).day, SimConfig(seed=1))
    try:
        visible = {}
        for name, dest in [("remote", "sofa"), ("laptop", "chair")]:
            obj = d.household.node_index[name]
            body = sim.world.object_body[obj]
            task = sim.submit("fetch", name, dest)
            arrival_frames = []
            while task.status.value not in ("done", "failed") and sim.clock.minute < 9 * 60:
                before = sim.robot.arrivals
                out = sim.step()
                if sim.robot.arrivals > before and task.phase == "grasp":  # just arrived at the object
                    arrival_frames.append(out.frame)
                    ox, oy = sim.world.object_xy(obj)
                    err = math.atan2(oy - sim.robot.y, ox - sim.robot.x) - sim.robot.yaw
                    assert abs((err + math.pi) % (2 * math.pi) - math.pi) < 0.01, f"not facing the {name}"
            assert task.status.value == "done" and len(arrival_frames) == 1
            visible[name] = int((arrival_frames[0].segmentation == body).sum())
        assert all(v > 20 for v in visible.values()), visible
    finally:
        sim.close()
