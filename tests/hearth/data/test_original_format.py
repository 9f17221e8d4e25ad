"""The release-format importer gives the same objects as the compact JSON, and names bad input."""

import shutil
from pathlib import Path

import pytest
import torch

from hearth.data import DataError, load_days, load_household
from hearth.data.original import convert, load_original

ROOT = Path(__file__).resolve().parents[3].parent / "shared" / "homer_plus"
ORIGINAL = ROOT / "original_format"
pytestmark = pytest.mark.skipif(not ORIGINAL.exists(), reason="shared/homer_plus not present")


@pytest.mark.parametrize("h", ["A", "B", "C"])
def test_sample_day_equals_compact_day(h):
    household, (day,) = load_original(ORIGINAL / f"household{h}")
    compact_household = load_household(ROOT / f"household{h}")
    assert household == compact_household  # same names, classes, categories, movability, labels
    # the release's train/000.pt is compact day_000 (found by comparing against all 65 days)
    matches = [d.name for d in load_days(ROOT / f"household{h}", compact_household)
               if (d.location == day.location).all() and (d.activity == day.activity).all()]
    assert matches == ["000"]
    compact = load_days(ROOT / f"household{h}", compact_household, ["000"])[0]
    assert (compact.minutes == day.minutes).all()


def test_convert_round_trips(tmp_path):
    out = convert(ORIGINAL / "householdC", tmp_path / "householdC")
    household = load_household(out)
    (day,) = load_days(out, household)
    ref = load_days(ROOT / "householdC", load_household(ROOT / "householdC"), ["000"])[0]
    assert (day.location == ref.location).all() and (day.activity == ref.activity).all()


def _broken_copy(tmp_path, edit):
    folder = tmp_path / "householdA"
    (folder / "train").mkdir(parents=True)
    shutil.copy(ORIGINAL / "householdA" / "common_data.json", folder)
    data = torch.load(ORIGINAL / "householdA" / "train" / "000.pt", weights_only=True)
    edit(data)
    torch.save(data, folder / "train" / "000.pt")
    return folder


def _error(folder) -> DataError:
    with pytest.raises(DataError) as e:
        load_original(folder)
    assert "000.pt" in str(e.value)
    return e.value


def test_object_with_no_parent(tmp_path):
    def edit(d):
        d["edges"][37, 60, :] = 0

    err = _error(_broken_copy(tmp_path, edit))
    assert err.position == "edges[37][60]" and "no parent" in str(err)


def test_wrong_row_length(tmp_path):
    def edit(d):
        d["edges"] = d["edges"][:, :, :-1]

    err = _error(_broken_copy(tmp_path, edit))
    assert err.position == "edges" and "(T, 81, 81)" in str(err)


def test_unknown_node_id(tmp_path):
    def edit(d):
        d["nodes"][5] = 500

    err = _error(_broken_copy(tmp_path, edit))
    assert err.position == "nodes[5]" and "unknown node id 500" in str(err)


def test_unknown_activity_index(tmp_path):
    def edit(d):
        d["activity"][12] = 99

    err = _error(_broken_copy(tmp_path, edit))
    assert err.position == "activity[12]"


def test_missing_key(tmp_path):
    err = _error(_broken_copy(tmp_path, lambda d: d.pop("times")))
    assert "times" in str(err)
