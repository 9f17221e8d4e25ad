"""Importer for the public HOMER+ release's own processed format (shared/homer_plus/README.md).

A release household folder holds `common_data.json` (vocabulary) and `train/`, `test/` folders of
`NNN.pt` files, each a `torch.save` dict: `nodes (N,)` global class ids (indices into
`node_classes`), `edges (T,N,N)` one-hot parent matrix (`edges[t, i, j] = 1`: j is i's parent),
`times (T,)` minutes, `active_edges (N,N)` (object, destination) pairs that may change (a node
with a non-zero row is movable), `activity (T,)` indices into `activities`.

It yields the same Household / Day objects as the compact JSON loader (hearth.data.homer); node
names are the class names with `_1`, `_2` … suffixes where a class occurs more than once, as in
household.json. torch is imported only here, and only when a .pt file is read.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np

from .homer import _check_day, _read_json, load_days, load_household
from .types import UNKNOWN, DataError, Day, Household, Node

KEYS = ("nodes", "edges", "times", "active_edges", "activity")


def _load_pt(path: Path) -> dict:
    import torch  # lazily: the rest of hearth.data must not need torch

    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise DataError(str(path), "file", "not found") from None
    except Exception as e:  # torch raises many kinds for a corrupt file
        raise DataError(str(path), "file", f"not a readable torch.save file ({type(e).__name__}: {e})") from None
    if not isinstance(data, dict):
        raise DataError(str(path), "file", f"expected a dict, got {type(data).__name__}")
    missing = [k for k in KEYS if k not in data]
    if missing:
        raise DataError(str(path), "keys", f"missing {missing}")
    return {k: data[k].detach().cpu().numpy() for k in KEYS}


def _household_name(folder: Path) -> str:
    return folder.name.removeprefix("household") or folder.name


def _node_names(classes: list[str]) -> list[str]:
    total, seen = Counter(classes), Counter()
    names = []
    for c in classes:
        seen[c] += 1
        names.append(f"{c}_{seen[c]}" if total[c] > 1 else c)
    return names


def household_from_original(common: dict, sample: dict, name: str, source: str = "<common_data>",
                            sample_source: str = "<day>") -> Household:
    """Vocabulary from common_data.json plus one day file (which gives the node ids and movability)."""
    for key, kind in (("node_classes", list), ("node_categories", list), ("activities", list)):
        if not isinstance(common.get(key), kind):
            raise DataError(source, key, "missing field" if key not in common else f"expected {kind.__name__}")
    classes, categories = common["node_classes"], common["node_categories"]
    ids = np.asarray(sample["nodes"]).astype(np.int64)
    bad = np.flatnonzero((ids < 0) | (ids >= len(classes)))
    if len(bad):
        raise DataError(sample_source, f"nodes[{bad[0]}]", f"unknown node id {ids[bad[0]]} "
                        f"(common_data has {len(classes)} node classes)")
    active = np.asarray(sample["active_edges"])
    N = len(ids)
    if active.shape != (N, N):
        raise DataError(sample_source, "active_edges", f"shape {active.shape}, expected ({N}, {N})")
    movable = active.sum(axis=1) > 0
    node_classes = [classes[i] for i in ids]
    nodes = tuple(Node(n, c, categories[i], bool(m))
                  for n, c, i, m in zip(_node_names(node_classes), node_classes, ids, movable))
    activities = tuple(common["activities"])
    if not activities or activities[0] != UNKNOWN:
        raise DataError(source, "activities[0]", f"must be '{UNKNOWN}'")
    return Household(
        name=name, nodes=nodes, activities=activities,
        activity_stdev_hours={k: float(v) for k, v in common.get("activity_stdev", {}).items()},
        inconsistent_activities=tuple(common.get("inconsistent_activities", ())),
        dt_minutes=int(common.get("dt", 10)), start_minute=int(common.get("start_time", 360)),
        end_minute=int(common.get("end_time", 1440)))


def day_from_original(data: dict, household: Household, name: str, source: str = "<day>",
                      node_ids: np.ndarray | None = None) -> Day:
    """One release day dict (arrays) to a Day; every inconsistency is a DataError with position."""
    N = household.n_nodes
    if node_ids is not None:
        ids = np.asarray(data["nodes"]).astype(np.int64)
        if ids.shape != node_ids.shape or (ids != node_ids).any():
            i = int(np.flatnonzero(ids != node_ids)[0]) if ids.shape == node_ids.shape else 0
            raise DataError(source, f"nodes[{i}]" if ids.shape == node_ids.shape else "nodes",
                            "node ids differ from the household's first day file")
    edges = np.asarray(data["edges"])
    times = np.asarray(data["times"])
    act = np.asarray(data["activity"])
    if edges.ndim != 3 or edges.shape[1] != N or edges.shape[2] != N:
        raise DataError(source, "edges", f"shape {edges.shape}, expected (T, {N}, {N})")
    T = edges.shape[0]
    if times.shape != (T,):
        raise DataError(source, "times", f"shape {times.shape} for {T} ticks")
    if act.shape != (T,):
        raise DataError(source, "activity", f"shape {act.shape} for {T} ticks")
    parents = (edges != 0).sum(axis=2)  # (T, N) number of parents of every node at every tick
    bad = np.argwhere(parents != 1)
    if len(bad):
        k, i = bad[0]
        what = "no parent" if parents[k, i] == 0 else f"{parents[k, i]} parents"
        raise DataError(source, f"edges[{k}][{i}]", f"{household.nodes[i].name} has {what}")
    location = edges.argmax(axis=2).astype(np.int64)
    activity = act.astype(np.int64)
    wrong = np.flatnonzero((activity < 0) | (activity >= len(household.activities)))
    if len(wrong):
        k = wrong[0]
        raise DataError(source, f"activity[{k}]", f"unknown activity index {activity[k]} "
                        f"({len(household.activities)} labels)")
    _check_day(household, location, source)
    minutes = np.rint(times).astype(np.int64)
    for arr in (minutes, activity, location):
        arr.setflags(write=False)
    return Day(name, minutes, activity, location)


def load_original(folder: str | Path, split: str = "train", names=None) -> tuple[Household, list[Day]]:
    """(household, days) of one release household folder's `split` (train / test), in name order."""
    folder = Path(folder)
    common_path = folder / "common_data.json"
    common = _read_json(common_path)
    paths = sorted((folder / split).glob("*.pt"))
    if names is not None:
        wanted = {str(n) for n in names}
        paths = [p for p in paths if p.stem in wanted]
    if not paths:
        raise DataError(str(folder / split), "folder", "no .pt day files")
    first = _load_pt(paths[0])
    household = household_from_original(common, first, _household_name(folder), str(common_path), str(paths[0]))
    ids = np.asarray(first["nodes"]).astype(np.int64)
    days = []
    for p in paths:
        data = first if p == paths[0] else _load_pt(p)
        days.append(day_from_original(data, household, p.stem, str(p), ids))
    return household, days


def convert(folder: str | Path, out: str | Path, split: str = "train") -> Path:
    """Write a release household folder as a compact-JSON household folder; returns it."""
    from .homer import day_to_dict, household_to_dict

    household, days = load_original(folder, split)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "household.json").write_text(json.dumps(household_to_dict(household), indent=1))
    for d in days:
        (out / f"day_{d.name}.json").write_text(json.dumps(day_to_dict(d, household)))
    return out


def data_folders(root: str | Path) -> dict[str, Path]:
    """{household name: folder} for a data root of compact (household.json) or release
    (common_data.json) household folders, or for one such folder."""
    root = Path(root)

    def kind(p: Path) -> bool:
        return (p / "household.json").exists() or (p / "common_data.json").exists()

    if kind(root):
        folders = [root]
    elif root.is_dir():
        folders = [p for p in sorted(root.iterdir()) if kind(p)]
    else:
        raise DataError(str(root), "folder", "not found")
    if not folders:
        raise DataError(str(root), "folder", "no household.json / common_data.json here nor in any sub-folder")
    out = {}
    for p in folders:
        name = load_household(p).name if (p / "household.json").exists() else _household_name(p)
        out[name] = p
    return out


def load_folder(folder: str | Path, names=None, split: str = "train") -> tuple[Household, list[Day]]:
    """(household, days) of a compact folder, or of a release folder's `split` (train / test)."""
    folder = Path(folder)
    if (folder / "household.json").exists():
        household = load_household(folder)
        return household, load_days(folder, household, names)
    return load_original(folder, split, names)
