"""Lidar odometry on real pybullet ray-cast scans while the robot drives fetch tasks."""

import math

import numpy as np
import pytest

from services.mapping.odometry import LidarOdometry, planar_points


def drive(sim, seconds, odo, dropout=None, seed=1):
    """Drive random fetch tasks for `seconds`; per scan: stamp, xy error, quality, wheel xy error,
    true x, true y, error x, error y."""
    h, w = sim.h, sim.world
    rng = np.random.default_rng(seed)
    recept = [i for i in range(h.n_nodes) if not h.nodes[i].movable and w.receptacle_ok(i) is None]
    mov = [int(i) for i in h.movable]
    out = []
    end = sim.clock.seconds + seconds
    while sim.clock.seconds < end:
        if not sim.robot.busy:
            sim.submit("fetch", h.nodes[int(rng.choice(mov))].name, h.nodes[int(rng.choice(recept))].name)
        o = sim.step()
        if o.scan is None:
            continue
        wheel = (o.odometry.x, o.odometry.y, o.odometry.yaw)
        if dropout and dropout[0] <= o.stamp_s < dropout[1]:
            p = odo.predict(wheel)
        else:
            p = odo.register(planar_points(o.scan.ranges[0], -math.pi, 2 * math.pi / o.scan.ranges.shape[1]), wheel)
        tx, ty, _ = o.scan.pose_truth
        out.append((o.stamp_s, math.hypot(p.x - tx, p.y - ty), p.quality, math.hypot(wheel[0] - tx, wheel[1] - ty),
                    tx, ty, p.x - tx, p.y - ty))
    return np.asarray(out)


def test_map_anchored_odometry_beats_wheels_and_survives_a_dropout(sim_home):
    sim, _, home = sim_home
    odo = LidarOdometry(home.obstacles)
    t0 = sim.clock.seconds
    e = drive(sim, 240, odo, dropout=(t0 + 100, t0 + 130))
    blind = (e[:, 0] >= t0 + 100) & (e[:, 0] < t0 + 130)
    seen = ~blind
    rmse = float(np.sqrt((e[seen, 1] ** 2).mean()))
    assert rmse < 0.05, f"xy RMSE {rmse:.3f} m with scans"
    assert rmse < 0.5 * float(np.sqrt((e[:, 3] ** 2).mean()))  # the wheels alone drift more
    assert e[blind, 2].min() < 0.5 and e[seen, 2].min() == 1.0  # quality drops while blind ...
    after = e[e[:, 0] >= t0 + 140]
    # ... and the map pulls the pose back once scans return (single scans still spike to ~10 cm)
    assert after[:, 1].max() < 0.12 and float(np.sqrt((after[:, 1] ** 2).mean())) < 0.03


def test_bad_scan_shape_is_refused():
    odo = LidarOdometry()
    with pytest.raises(ValueError, match="Nx3"):
        odo.register(np.zeros((10, 2)), (0.0, 0.0, 0.0))


def test_relocalises_after_metres_of_wheel_drift_and_says_when_lost(sim_home):
    """300 m driven blind, and the wheels end 2.5 m and 8 degrees from where the robot is (drift):
    the next scan is relocalised against the map; a scan that fits nothing leaves the pose lost
    (quality low), and the next good one finds it again."""
    sim, _, home = sim_home
    x, y, yaw = sim.robot.x, sim.robot.y, sim.robot.yaw
    scan = sim.lidar.scan(x, y, yaw, sim.clock.seconds)
    pts = planar_points(scan.ranges[0], -math.pi, 2 * math.pi / scan.ranges.shape[1])
    odo = LidarOdometry(home.obstacles)
    assert odo.register(pts, (x, y, yaw)).quality == 1.0 and odo.last_fit > 0.9
    c, s = math.cos(math.radians(8)), math.sin(math.radians(8))
    drift = (x + 1.5 * c - 2.0 * s, y + 1.5 * s + 2.0 * c, yaw + math.radians(8))  # the wheels' pose now
    for k in range(120):  # back and forth, 2.5 m a leg, ending at the drifted pose
        odo.predict(drift if k % 2 else (x, y, yaw))
    assert odo.predict(drift).quality < 0.01
    p = odo.register(pts, drift)  # the robot never moved: same scan
    # the wheel delta is taken as motion, so the truth is the drifted wheel pose minus that motion: here, (x, y)
    assert math.hypot(p.x - x, p.y - y) < 0.05 and abs(p.yaw - yaw) < math.radians(1.5)
    assert odo.relocalisations == 1 and p.quality == 1.0

    junk = np.random.default_rng(0).uniform(-3, 3, (360, 3)) * [1, 1, 0]
    lost = odo.register(junk, drift)
    assert odo.lost_scans == 1 and lost.quality < 0.5 and odo.last_fit < 0.5
    back = odo.register(pts, drift)
    assert math.hypot(back.x - x, back.y - y) < 0.05 and back.quality == 1.0
