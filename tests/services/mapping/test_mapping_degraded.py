"""A simulated hour of householdA through the mapping logic, clean and degraded (benchmarks/bench_mapping.py's
harness): lost frames and cameras blinded halfway make ages grow and confidence fall, and the
graph still never holds an object in two places."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[3] / "benchmarks" / "bench_mapping.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_mapping", BENCH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_mapping"] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


def test_clean_and_degraded_hour(bench, sim_home):
    folder = bench.DATA / "householdA"
    if not (folder / "household.json").exists():
        pytest.skip("no HOMER+ data")
    _, cams, _ = sim_home
    dining = tuple(c.name for c in cams if c.room == "dining_room")
    clean = bench.run_day(folder, "000", hours=1.0, drive=False, progress=False)
    bad = bench.run_day(folder, "000", hours=1.0, drive=False, progress=False,
                        degrade=bench.Degrade(drop_frames=0.3, blind=dining, blind_after_s=1800.0, seed=3))
    assert clean.ticks == bad.ticks == 6
    assert clean.accuracy >= 0.98 and clean.two_places == 0 and clean.unseen == 0
    assert bad.two_places == 0
    assert bad.counts.get("frames_blind", 0) > 0
    c, b = np.asarray(clean.per_tick), np.asarray(bad.per_tick)
    # after the blinding the degraded graph is older and less sure of itself, but still mostly right
    assert b[-1, 3] > c[-1, 3] and b[-1, 2] < c[-1, 2]
    assert bad.accuracy >= 0.9


def test_lidar_dropout_while_driving(bench):
    """Ten minutes without scans while the robot drives fetch tasks: the pose runs on wheels alone,
    robot-camera frames are dropped while its quality is poor (they cannot move anything), the room
    cameras keep the graph right, the pose comes back with the scans, and no object is in two places."""
    folder = bench.DATA / "householdA"
    if not (folder / "household.json").exists():
        pytest.skip("no HOMER+ data")
    from hearth.data import load_household

    start = 60.0 * load_household(folder).start_minute
    res = bench.run_day(folder, "000", hours=0.5, drive=True, progress=False,
                        degrade=bench.Degrade(lidar_dropout=(start + 600.0, start + 1200.0)))
    assert res.two_places == 0 and res.odometer_m > 300
    assert res.counts.get("wheel_only", 0) > 0 and res.counts.get("robot_frames_poor_pose", 0) > 0
    e = np.asarray(res.pose_err)
    err = np.hypot(e[:, 1], e[:, 2])
    blind = (e[:, 0] >= start + 600.0) & (e[:, 0] < start + 1200.0)
    after = e[:, 0] >= start + 1260.0
    assert err[blind].max() > 0.1  # wheels alone drift ...
    assert float(np.sqrt((err[after] ** 2).mean())) < 0.05  # ... and the map pulls the pose back
    assert res.accuracy >= 0.95
