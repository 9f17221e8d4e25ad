"""The routine generator: METHOD.md's sampling rules, the HOMER+ file format, determinism."""

import json
import shutil

import numpy as np
import pytest

from hearth.data import DataError, load_days, load_household
from hearth.data.generator import BUILTIN, RoutineGenerator, load_definition, start_time_stats, write_folder


@pytest.fixture(scope="module")
def definition():
    return load_definition()


@pytest.fixture(scope="module")
def days(definition):
    return RoutineGenerator(definition, seed=7).days(12)


def test_same_seed_same_days_other_seed_other_days(definition):
    a = RoutineGenerator(definition, seed=3).days(3)
    b = RoutineGenerator(definition, seed=3).days(3)
    c = RoutineGenerator(definition, seed=4).days(3)
    for x, y in zip(a, b):
        assert np.array_equal(x.day.location, y.day.location) and np.array_equal(x.day.activity, y.day.activity)
    assert any(not np.array_equal(x.day.activity, z.day.activity) for x, z in zip(a, c))


def test_written_folder_loads_with_the_homer_loader(tmp_path, definition, days):
    h = start_time_stats(definition.household, [g.day for g in days])
    write_folder(tmp_path, h, [g.day for g in days])
    h2 = load_household(tmp_path)
    loaded = load_days(tmp_path, h2)
    assert len(loaded) == len(days) and h2.n_nodes == h.n_nodes
    for g, d in zip(days, loaded):
        assert np.array_equal(g.day.location, d.location) and np.array_equal(g.day.activity, d.activity)
        assert d.n_ticks == 109 and d.minutes[0] == 360 and d.minutes[-1] == 1440
    assert h2.activity_stdev_hours and set(h2.inconsistent_activities) <= set(h2.activity_stdev_hours)


def test_runs_follow_the_sampling_rules(definition, days):
    h = definition.household
    block = int(definition.block_hours * 6)
    for g in days:
        runs = g.runs
        assert runs[0].label == "wake_up"
        assert all(h.activities[a] == "sleep" for a in g.day.activity[:runs[0].start])
        for prev, nxt in zip(runs, runs[1:]):
            assert nxt.start >= prev.start + prev.ticks  # no overlap
            if prev.label == "leave_home":
                assert nxt.label == "come_home"
        last_end = {}
        for r in runs:
            assert all(h.activities[a] == r.label for a in g.day.activity[r.start:r.start + r.ticks])
            if r.label in last_end:
                assert r.start >= last_end[r.label] + block  # blocked 3 h after it ends
            last_end[r.label] = r.start + r.ticks
        # every move happens inside an activity: at a row in (start, start + ticks]
        moved_rows = np.flatnonzero((g.day.location[1:] != g.day.location[:-1]).any(1)) + 1
        inside = set()
        for r in runs:
            inside.update(range(r.start + 1, r.start + r.ticks + 1))
        assert set(moved_rows.tolist()) <= inside
        assert len(moved_rows) > 5


def test_at_least_one_day_leaves_home_and_returns(days):
    labels = [r.label for g in days for r in g.runs]
    assert "leave_home" in labels and labels.count("leave_home") == labels.count("come_home")


def test_bad_definition_names_the_problem(tmp_path):
    shutil.copytree(BUILTIN, tmp_path / "def")
    path = tmp_path / "def" / "scripts.json"
    s = json.loads(path.read_text())
    s["activities"]["lunch"]["variations"][0]["steps"].append(["unicorn", "sofa"])
    path.write_text(json.dumps(s))
    with pytest.raises(DataError, match="unicorn"):
        load_definition(tmp_path / "def")


def test_generate_command_is_deterministic(tmp_path):
    from hearth.commands.generate import main
    assert main(["--out", str(tmp_path / "a"), "--days", "3", "--seed", "5"]) == 0
    assert main(["--out", str(tmp_path / "b"), "--days", "3", "--seed", "5"]) == 0
    for name in ("household.json", "day_000.json", "day_002.json"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    assert main(["--out", str(tmp_path / "a"), "--days", "3"]) == 2  # refuses to overwrite
