"""Load the compact-JSON HOMER+ format (shared/homer_plus/README.md) into typed objects.

Every inconsistency is a DataError naming the file and the position, never a silent fix.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .types import UNKNOWN, DataError, Day, Household, Node


def _read_json(path: Path) -> dict:
    try:
        with open(path) as f:
            return json.load(f)
    except FileNotFoundError:
        raise DataError(str(path), "file", "not found") from None
    except json.JSONDecodeError as e:
        raise DataError(str(path), f"line {e.lineno} column {e.colno}", f"invalid JSON: {e.msg}") from None


def _require(obj: dict, key: str, source: str, kind: type):
    if key not in obj:
        raise DataError(source, key, "missing field")
    if not isinstance(obj[key], kind):
        raise DataError(source, key, f"expected {kind.__name__}, got {type(obj[key]).__name__}")
    return obj[key]


def household_from_dict(d: dict, source: str = "<household>") -> Household:
    nodes = []
    for i, n in enumerate(_require(d, "nodes", source, list)):
        try:
            nodes.append(Node(str(n["name"]), str(n["class"]), str(n["category"]), bool(n["movable"])))
        except (KeyError, TypeError) as e:
            raise DataError(source, f"nodes[{i}]", f"bad node entry ({e})") from None
    names = [n.name for n in nodes]
    if len(set(names)) != len(names):
        dup = sorted({x for x in names if names.count(x) > 1})
        raise DataError(source, "nodes", f"duplicate node names {dup}")
    activities = tuple(_require(d, "activities", source, list))
    if not activities or activities[0] != UNKNOWN:
        raise DataError(source, "activities[0]", f"must be '{UNKNOWN}'")
    return Household(
        name=str(_require(d, "household", source, str)),
        nodes=tuple(nodes),
        activities=activities,
        activity_stdev_hours=dict(d.get("activity_stdev_hours", {})),
        inconsistent_activities=tuple(d.get("inconsistent_activities", ())),
        dt_minutes=int(d.get("dt_minutes", 10)),
        start_minute=int(d.get("start_minute", 360)),
        end_minute=int(d.get("end_minute", 1440)),
    )


def day_from_dict(d: dict, household: Household, source: str = "<day>") -> Day:
    minutes = np.asarray(_require(d, "minutes", source, list), dtype=np.int64)
    labels = _require(d, "activity", source, list)
    rows = _require(d, "location", source, list)
    T, N = len(minutes), household.n_nodes
    if len(labels) != T:
        raise DataError(source, "activity", f"{len(labels)} labels for {T} ticks")
    if len(rows) != T:
        raise DataError(source, "location", f"{len(rows)} rows for {T} ticks")
    for k, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != N:
            got = len(row) if isinstance(row, list) else type(row).__name__
            raise DataError(source, f"location[{k}]", f"row has {got} entries, household has {N} nodes")
    location = np.asarray(rows, dtype=np.int64)
    bad = np.argwhere((location < 0) | (location >= N))
    if len(bad):
        k, i = bad[0]
        raise DataError(source, f"location[{k}][{i}]", f"unknown node index {location[k, i]} (N={N})")
    act_index = household.activity_index
    activity = np.empty(T, dtype=np.int64)
    for k, a in enumerate(labels):
        if a not in act_index:
            raise DataError(source, f"activity[{k}]", f"unknown activity label {a!r}")
        activity[k] = act_index[a]
    _check_day(household, location, source)
    for arr in (minutes, activity, location):
        arr.setflags(write=False)
    return Day(str(d.get("day", Path(source).stem.removeprefix("day_"))), minutes, activity, location)


def _check_day(household: Household, location: np.ndarray, source: str) -> None:
    """Fixed nodes keep their parent; no node is its own parent except the root `home`."""
    N = household.n_nodes
    self_parent = location == np.arange(N)[None, :]
    root = household.node_index.get("home")
    if root is not None:
        self_parent[:, root] = False
    if self_parent.any():
        k, i = np.argwhere(self_parent)[0]
        raise DataError(source, f"location[{k}][{i}]", f"{household.nodes[i].name} has no parent (is its own)")
    fixed = np.array([not n.movable for n in household.nodes])
    moved = (location[1:] != location[:1]) & fixed[None, :]
    if moved.any():
        k, i = np.argwhere(moved)[0]
        raise DataError(source, f"location[{k + 1}][{i}]", f"fixed node {household.nodes[i].name} changed parent")


def load_household(folder: str | Path) -> Household:
    folder = Path(folder)
    path = folder / "household.json"
    return household_from_dict(_read_json(path), str(path))


def day_paths(folder: str | Path) -> list[Path]:
    return sorted(Path(folder).glob("day_*.json"))


def load_day(path: str | Path, household: Household) -> Day:
    path = Path(path)
    return day_from_dict(_read_json(path), household, str(path))


def load_days(folder: str | Path, household: Household | None = None, names=None) -> list[Day]:
    """All days of a household folder (or those whose name is in `names`), in name order."""
    household = household or load_household(folder)
    paths = day_paths(folder)
    if names is not None:
        wanted = {str(n) for n in names}
        paths = [p for p in paths if p.stem.removeprefix("day_") in wanted]
    return [load_day(p, household) for p in paths]


def household_folders(root: str | Path) -> dict[str, Path]:
    """{household name: folder} for a data root holding householdX/ folders (or one such folder)."""
    root = Path(root)
    if (root / "household.json").exists():
        return {load_household(root).name: root}
    found = {load_household(p).name: p for p in sorted(root.iterdir()) if (p / "household.json").exists()}
    if not found:
        raise DataError(str(root), "folder", "no household.json here nor in any sub-folder")
    return found


def day_to_dict(day: Day, household: Household) -> dict:
    return {
        "day": day.name,
        "minutes": day.minutes.tolist(),
        "activity": [household.activities[a] for a in day.activity],
        "location": day.location.tolist(),
    }


def household_to_dict(h: Household) -> dict:
    return {
        "household": h.name, "dt_minutes": h.dt_minutes, "start_minute": h.start_minute,
        "end_minute": h.end_minute,
        "nodes": [{"name": n.name, "class": n.cls, "category": n.category, "movable": n.movable} for n in h.nodes],
        "activities": list(h.activities),
        "activity_stdev_hours": dict(h.activity_stdev_hours),
        "inconsistent_activities": list(h.inconsistent_activities),
    }
