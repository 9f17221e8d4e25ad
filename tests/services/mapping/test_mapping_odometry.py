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
