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
