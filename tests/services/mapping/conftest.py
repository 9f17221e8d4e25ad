import os
from pathlib import Path

import pytest

HOMER = Path(os.environ.get("HEARTH_HOMER_PLUS", Path(__file__).resolve().parents[4] / "shared" / "homer_plus"))


@pytest.fixture(scope="module")
def homer_a() -> Path:
    """The householdA folder; skipped without the data."""
    folder = HOMER / "householdA"
    if not (folder / "household.json").exists():
        pytest.skip(f"HOMER+ data not found at {folder}")
    return folder


@pytest.fixture(scope="module")
def sim_home(homer_a):
    """(HomeSim of householdA day 000, its room cameras, its HomeMap); skipped without the data."""
    folder = homer_a
    from services.mapping.homemap import HomeMap
    from sim_robot.home_map import home_map
    from sim_robot.room_cameras import room_cameras
    from sim_robot.sim import HomeSim

    sim = HomeSim.from_folder(folder, "000")
    cams = room_cameras(sim.world)
    yield sim, cams, HomeMap.from_dict(home_map(sim.world, sim.lidar.config.height, cams))
    sim.close()
