"""The JSON-lines export of EVALUATION.md and a scorer that recounts it against a data folder.

One line per (household, day, reference):
  {"household": "A", "day": "003", "ref": 17,
   "relocations": {"1": [["bowl", "table", 0.81]], ..., "6": [...]},
   "query": {"kind": "activity", "about": null, "answer": "breakfast"}}   # only if one was asked
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import IO, Iterator

import numpy as np

from hearth.data import DataError, Household
from hearth.data.original import data_folders, load_folder
from hearth.model.base import WINDOWS

from .metrics import ground_truth, reference_ticks
from .protocol import DayPredictions, tally


def lines(household: Household, days: list[DayPredictions], queries: dict | None = None) -> Iterator[dict]:
    """Export records of one household's predictions (queries: {(day, ref): query dict}, optional)."""
    names = household.names(range(household.n_nodes))
    objects = household.names(household.movable)
    for dp in days:
        for j, r in enumerate(dp.refs):
            rel = {}
            for w in range(WINDOWS):
                ms = np.flatnonzero(dp.predicted[j, w])
                rel[str(w + 1)] = [[objects[m], names[dp.dest[j, w, m]], round(float(dp.prob[j, w, m]), 4)]
                                   for m in ms]
            rec = {"household": household.name, "day": dp.day.name, "ref": int(r), "relocations": rel}
            q = (queries or {}).get((dp.day.name, int(r)))
            if q is not None:
                rec["query"] = q
            yield rec


def write(f: IO[str], records) -> int:
    n = 0
    for rec in records:
        f.write(json.dumps(rec, separators=(",", ":")) + "\n")
        n += 1
    return n


def read(path: str | Path) -> dict[str, dict[str, dict[int, dict]]]:
    """{household: {day: {ref: record}}}; a malformed or repeated line is a DataError with its line."""
    out: dict = defaultdict(lambda: defaultdict(dict))
    with open(path) as f:
        for n, text in enumerate(f, 1):
            if not text.strip():
                continue
            try:
                rec = json.loads(text)
                key = (str(rec["household"]), str(rec["day"]), int(rec["ref"]))
                rel = rec["relocations"]
                assert isinstance(rel, dict)
            except (json.JSONDecodeError, KeyError, TypeError, ValueError, AssertionError) as e:
                raise DataError(str(path), f"line {n}", f"not an export record ({type(e).__name__}: {e})") from None
            if key[2] in out[key[0]][key[1]]:
                raise DataError(str(path), f"line {n}", f"second line for household {key[0]} day {key[1]} ref {key[2]}")
            rec["_line"] = n
            out[key[0]][key[1]][key[2]] = rec
    return out


def _arrays(household: Household, records: dict[int, dict], refs: np.ndarray, source: str, day: str):
    node = household.node_index
    obj = {name: m for m, name in enumerate(household.names(household.movable))}
    R, M = len(refs), len(household.movable)
    predicted = np.zeros((R, WINDOWS, M), bool)
    dest = np.full((R, WINDOWS, M), -2, np.int64)
    for j, r in enumerate(refs):
        rec = records.get(int(r))
        if rec is None:
            raise DataError(source, f"household {household.name} day {day} ref {r}", "no line for this reference")
        for w in range(1, WINDOWS + 1):
            for item in rec["relocations"].get(str(w), []):
                pos = f"line {rec['_line']} window {w}"
                if not (isinstance(item, list) and len(item) in (2, 3)):
                    raise DataError(source, pos, f"expected [object, destination, probability], got {item!r}")
                o, d = item[0], item[1]
                if o not in obj:
                    raise DataError(source, pos, f"unknown movable object {o!r}")
                if d not in node:
                    raise DataError(source, pos, f"unknown destination {d!r}")
                if predicted[j, w - 1, obj[o]]:
                    raise DataError(source, pos, f"object {o!r} predicted twice")
                predicted[j, w - 1, obj[o]] = True
                dest[j, w - 1, obj[o]] = node[d]
    return predicted, dest


def query_rate(path: str | Path) -> dict[str, float]:
    """{household: questions asked / predictions made} of an export file."""
    out = {}
    for h, per_day in read(path).items():
        recs = [rec for day in per_day.values() for rec in day.values()]
        out[h] = sum("query" in rec for rec in recs) / max(len(recs), 1)
    return out


def score(path: str | Path, data: str | Path) -> dict[str, tuple[Household, np.ndarray]]:
    """Recount an export file: {household: (household, C[A, W, M, 3])} over every day it covers.

    Every reference 1…102 of every day named in the file must have a line. `data` may be compact
    or release-format (whose test/ split is then read).
    """
    export = read(path)
    folders = data_folders(data)
    out = {}
    for h, per_day in export.items():
        if h not in folders:
            raise DataError(str(path), f"household {h}", f"not in data folder {data} (has {sorted(folders)})")
        household, days = load_folder(folders[h], list(per_day), split="test")
        missing = sorted(set(per_day) - {d.name for d in days})
        if missing:
            raise DataError(str(path), f"household {h}", f"days {missing} not in {folders[h]}")
        C = 0
        for day in days:
            refs = reference_ticks(day.n_ticks)
            predicted, dest = _arrays(household, per_day[day.name], refs, str(path), day.name)
            C = C + tally(household, day, refs, predicted, dest, ground_truth(household, day, refs))
        out[h] = (household, C)
    return out
