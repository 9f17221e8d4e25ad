"""The compact-JSON loader names the file and position of every inconsistency."""

import json
from pathlib import Path

import pytest

from hearth.data import DataError, load_day, load_household

ROOT = Path(__file__).resolve().parents[3].parent / "shared" / "homer_plus"
pytestmark = pytest.mark.skipif(not ROOT.exists(), reason="shared/homer_plus not present")


def _write_day(tmp_path, edit):
    d = json.loads((ROOT / "householdB" / "day_003.json").read_text())
    edit(d)
    path = tmp_path / "day_003.json"
    path.write_text(json.dumps(d))
    return path


def _error(tmp_path, edit) -> DataError:
    household = load_household(ROOT / "householdB")
    path = _write_day(tmp_path, edit)
    with pytest.raises(DataError) as e:
        load_day(path, household)
    assert str(path) in str(e.value)
    return e.value


def test_short_row(tmp_path):
    err = _error(tmp_path, lambda d: d["location"][40].pop())
    assert err.position == "location[40]" and "80 entries" in str(err)


def test_unknown_node(tmp_path):
    def edit(d):
        d["location"][7][55] = 81

    err = _error(tmp_path, edit)
    assert err.position == "location[7][55]" and "unknown node index 81" in str(err)


def test_object_without_parent(tmp_path):
    def edit(d):
        d["location"][9][60] = 60  # its own parent: no real parent

    err = _error(tmp_path, edit)
    assert err.position == "location[9][60]" and "no parent" in str(err)


def test_unknown_label(tmp_path):
    def edit(d):
        d["activity"][3] = "juggling"

    err = _error(tmp_path, edit)
    assert err.position == "activity[3]"


def test_bad_json(tmp_path):
    household = load_household(ROOT / "householdB")
    path = tmp_path / "day_001.json"
    path.write_text('{"day": "001", ')
    with pytest.raises(DataError, match="invalid JSON"):
        load_day(path, household)
