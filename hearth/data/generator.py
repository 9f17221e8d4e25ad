"""Routine generator: days sampled from hourly habits and activity scripts, HOMER+ style.

The way a day is drawn follows shared/docs/METHOD.md (HOMER and HOMER+):
- a household picks one habit per activity (one option of several), once, from the seed;
- from 06:00, at every free 10-minute step, each available activity starts with the probability
  its habit gives for that hour (spread over the hour's six steps), otherwise the person stays
  idle for 10 minutes; the person is asleep until the `starts_day` activity (wake-up);
- a chosen activity runs for a duration drawn uniformly from its variation's range and is then
  blocked for `block_hours`; activities never overlap;
- leaving home is followed by time away (labelled idle) and then coming home; a day on which the
  person is still out at midnight is rejected and drawn again;
- a script's steps move objects from wherever they are to the named places ('@back': where the
  object was when the activity began) at their point in the activity; the scene graph is recorded
  every 10 minutes, in the same format as shared/homer_plus (hearth.data.Day).

The built-in household (hearth/data/builtin/) is Hearth's own; any folder holding a
household.json with per-node `parent` and a scripts.json in the same schema works too.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .homer import day_to_dict, household_to_dict
from .types import IDLE, UNKNOWN, DataError, Day, Household, Node

BUILTIN = Path(__file__).parent / "builtin"
ROLES = {"", "starts_day", "ends_day", "leaves", "returns"}


@dataclass(frozen=True)
class Variation:
    name: str
    minutes: tuple[int, int]  # duration range
    steps: tuple[tuple[int, str, float | None], ...]  # (object index, destination name or '@back', fraction)
    away: tuple[int, int] | None = None  # for a `leaves` activity: minutes away from home


@dataclass(frozen=True)
class ActivitySpec:
    name: str
    habits: tuple[np.ndarray, ...]  # options, each (24,) probability of starting within each hour
    variations: tuple[Variation, ...]
    role: str = ""
    after: str | None = None
    max_per_day: int = 1


@dataclass(frozen=True)
class RoutineDefinition:
    household: Household
    initial: np.ndarray  # (N,) parent of every node at the start of each day
    activities: dict[str, ActivitySpec]
    block_hours: float = 3.0
    before_wake_label: str = "sleep"


@dataclass(frozen=True)
class ActivityRun:
    """One activity as lived on a generated day: label, first tick, length in ticks, variation."""
    label: str
    start: int
    ticks: int
    variation: str


@dataclass
class GeneratedDay:
    day: Day
    runs: list[ActivityRun] = field(default_factory=list)
    attempts: int = 1  # days drawn until one was accepted (the rest were out at midnight)


def _err(source, where, msg):
    return DataError(str(source), where, msg)


def load_definition(folder: str | Path = BUILTIN, name: str | None = None) -> RoutineDefinition:
    """Read household.json (nodes with `parent`) and scripts.json from `folder`; checks every name."""
    folder = Path(folder)
    hpath, spath = folder / "household.json", folder / "scripts.json"
    try:
        hd, sd = json.loads(hpath.read_text()), json.loads(spath.read_text())
    except FileNotFoundError as e:
        raise _err(e.filename, "file", "not found") from None
    except json.JSONDecodeError as e:
        raise _err(folder, f"line {e.lineno}", f"invalid JSON: {e.msg}") from None
    raw_nodes = hd.get("nodes", [])
    names = [n["name"] for n in raw_nodes]
    index = {n: i for i, n in enumerate(names)}
    if len(index) != len(names):
        raise _err(hpath, "nodes", "duplicate node names")
    nodes, initial = [], []
    for i, n in enumerate(raw_nodes):
        if n.get("parent") not in index:
            raise _err(hpath, f"nodes[{i}] ({n['name']})", f"unknown parent {n.get('parent')!r}")
        nodes.append(Node(n["name"], n.get("class", n["name"]), n["category"], bool(n.get("movable", False))))
        initial.append(index[n["parent"]])
    acts_raw = sd.get("activities", {})
    if not acts_raw:
        raise _err(spath, "activities", "no activities")
    before = sd.get("before_wake_label", "sleep")
    labels = [UNKNOWN, IDLE] + sorted(set(acts_raw) | {before})
    household = Household(name=name or hd.get("household", folder.name), nodes=tuple(nodes), activities=tuple(labels))
    activities = {}
    for a, spec in acts_raw.items():
        where = f"activities.{a}"
        role = spec.get("role", "")
        if role not in ROLES:
            raise _err(spath, where, f"unknown role {role!r} (one of {sorted(ROLES - {''})})")
        habits = []
        for h in spec.get("habits", [{}]):
            arr = np.zeros(24)
            for hour, p in h.items():
                if not (0 <= int(hour) < 24 and 0.0 <= float(p) <= 1.0):
                    raise _err(spath, f"{where}.habits", f"bad entry {hour}: {p}")
                arr[int(hour)] = float(p)
            habits.append(arr)
        variations = []
        for v in spec.get("variations", []):
            steps = []
            for s in v.get("steps", []):
                obj, dest = s[0], s[1]
                if obj not in index or not nodes[index[obj]].movable:
                    raise _err(spath, f"{where}.{v['name']}", f"{obj!r} is not a movable object")
                if dest != "@back" and dest not in index:
                    raise _err(spath, f"{where}.{v['name']}", f"unknown destination {dest!r}")
                steps.append((index[obj], dest, float(s[2]) if len(s) > 2 else None))
            lo, hi = v["minutes"]
            if not 0 < lo <= hi:
                raise _err(spath, f"{where}.{v['name']}.minutes", f"bad range {v['minutes']}")
            variations.append(Variation(v["name"], (int(lo), int(hi)), tuple(steps),
                                        tuple(v["away"]) if "away" in v else None))
        if not variations:
            raise _err(spath, where, "no variations")
        after = spec.get("after")
        if after is not None and after not in acts_raw:
            raise _err(spath, f"{where}.after", f"unknown activity {after!r}")
        activities[a] = ActivitySpec(a, tuple(habits), tuple(variations), role, after, int(spec.get("max_per_day", 1)))
    if any(s.role == "leaves" for s in activities.values()) and not any(s.role == "returns" for s in activities.values()):
        raise _err(spath, "activities", "a 'leaves' activity needs a 'returns' activity")
    initial_arr = np.asarray(initial, dtype=np.int64)
    return RoutineDefinition(household, initial_arr, activities, float(sd.get("block_hours", 3.0)), before)


class RoutineGenerator:
    """Seeded day sampler for one household; the seed also fixes the household's habits."""

    def __init__(self, definition: RoutineDefinition, seed: int = 0, max_attempts: int = 200):
        self.d = definition
        self.seed = int(seed)
        self.max_attempts = max_attempts
        rng = np.random.default_rng([self.seed, 0xBEEF])
        self.habit = {a: s.habits[int(rng.integers(len(s.habits)))] for a, s in sorted(definition.activities.items())}

    @property
    def household(self) -> Household:
        return self.d.household

    def day(self, index: int) -> GeneratedDay:
        rng = np.random.default_rng([self.seed, int(index)])
        for attempt in range(1, self.max_attempts + 1):
            out = self._sample(rng, f"{index:03d}")
            if out is not None:
                out.attempts = attempt
                return out
        raise RuntimeError(f"no acceptable day in {self.max_attempts} attempts (always out at midnight?)")

    def days(self, n: int, start: int = 0) -> list[GeneratedDay]:
        return [self.day(k) for k in range(start, start + n)]

    # ------------------------------------------------------------------
    def _sample(self, rng: np.random.Generator, name: str) -> GeneratedDay | None:
        h, d = self.d.household, self.d
        T, dt = h.n_ticks, h.dt_minutes
        label = np.full(T, h.activity_index[IDLE], dtype=np.int64)
        events: list[tuple[int, int, int]] = []  # (row, object, destination)
        cur = d.initial.copy()
        runs: list[ActivityRun] = []
        counts = {a: 0 for a in d.activities}
        ready_at = {a: 0 for a in d.activities}  # tick from which an activity may start again
        block = int(round(d.block_hours * 60 / dt))
        starter = next((a for a, s in d.activities.items() if s.role == "starts_day"), None)
        returner = next((a for a, s in d.activities.items() if s.role == "returns"), None)
        awake = starter is None
        t = 0
        while t < T - 1:
            hour = (h.start_minute + t * dt) // 60 % 24
            if not awake:
                cands = [starter]
            else:
                cands = [a for a, s in sorted(d.activities.items())
                         if s.role not in ("starts_day", "returns") and counts[a] < s.max_per_day
                         and t >= ready_at[a] and (s.after is None or counts[s.after] > counts[a])]
            steps_per_hour = 60 // dt
            q = np.array([1.0 - (1.0 - self.habit[a][hour]) ** (1.0 / steps_per_hour) for a in cands])
            if q.sum() > 1.0:
                q = q / q.sum()
            u = rng.random()
            pick = int(np.searchsorted(np.cumsum(q), u, side="right")) if len(q) else 0
            if pick >= len(cands):  # idle (or still asleep) for one step
                label[t] = h.activity_index[IDLE if awake else d.before_wake_label]
                t += 1
                continue
            a = cands[pick]
            spec = d.activities[a]
            t = self._run(rng, a, t, label, events, cur, runs)
            counts[a] += 1
            ready_at[a] = t + block
            if spec.role == "starts_day":
                awake = True
            elif spec.role == "ends_day":
                break
            elif spec.role == "leaves":
                away = runs[-1].variation
                var = next(v for v in spec.variations if v.name == away)
                lo, hi = var.away or (60, 120)
                t += max(1, int(round(rng.integers(lo, hi + 1) / dt)))  # out: labelled idle
                if t >= T - 1:
                    return None  # still out at midnight: reject the day
                t = self._run(rng, returner, t, label, events, cur, runs)
                counts[returner] += 1
        label[T - 1] = label[T - 2]
        location = np.repeat(d.initial[None, :], T, axis=0)
        for row, obj, dest in sorted(events, key=lambda e: e[0]):  # stable: script order within a row
            location[row:, obj] = dest
        for arr in (label, location):
            arr.setflags(write=False)
        minutes = np.arange(h.start_minute, h.end_minute + 1, dt, dtype=np.int64)
        minutes.setflags(write=False)
        return GeneratedDay(Day(name, minutes, label, location), runs)

    def _run(self, rng, a: str, t: int, label, events, cur, runs) -> int:
        """Live activity `a` from tick t: label its ticks, queue its moves; returns the next free tick."""
        h, spec = self.d.household, self.d.activities[a]
        T, dt = h.n_ticks, h.dt_minutes
        var = spec.variations[int(rng.integers(len(spec.variations)))]
        if spec.role == "ends_day":
            n = T - 1 - t
        else:
            n = max(1, int(round(rng.integers(var.minutes[0], var.minutes[1] + 1) / dt)))
            n = min(n, T - 1 - t)
        label[t:t + n] = h.activity_index[a]
        if spec.role == "ends_day":
            label[t:] = h.activity_index[a]
        back = cur.copy()
        m = len(var.steps)
        timed = []
        for j, (obj, dest, frac) in enumerate(var.steps):
            f = frac if frac is not None else j / max(m, 1)
            timed.append((t + 1 + min(n - 1, int(math.floor(f * n))), j, obj, dest))
        for row, _, obj, dest in sorted(timed):
            target = int(back[obj]) if dest == "@back" else h.node_index[dest]
            if target == obj or cur[obj] == target:
                continue
            cur[obj] = target
            events.append((row, obj, target))
        runs.append(ActivityRun(a, t, n, var.name))
        return t + n


def start_time_stats(household: Household, days: list[Day], inconsistent_above: float = 1.0) -> Household:
    """The household with `activity_stdev_hours` (std-dev of each activity's start time over `days`)
    and `inconsistent_activities` (σ above `inconsistent_above` hours), as in HOMER+'s household.json."""
    starts: dict[str, list[float]] = {}
    for day in days:
        prev = None
        for k, a in enumerate(day.activity.tolist()):
            if a != prev and k > 0:  # tick 0 is the day's start, not an activity's
                starts.setdefault(household.activities[a], []).append(day.minutes[k] / 60.0)
            prev = a
    sd = {a: round(float(np.std(v)), 6) for a, v in starts.items() if a not in (IDLE, UNKNOWN)}
    sd = dict(sorted(sd.items(), key=lambda kv: kv[1]))
    inc = tuple(a for a, s in sd.items() if s > inconsistent_above)
    return Household(household.name, household.nodes, household.activities, sd, inc,
                     household.dt_minutes, household.start_minute, household.end_minute)


def write_folder(out: str | Path, household: Household, days: list[Day]) -> Path:
    """Write household.json + day_NNN.json (the shared/homer_plus format) into `out`."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "household.json").write_text(json.dumps(household_to_dict(household), indent=1))
    for day in days:
        (out / f"day_{day.name}.json").write_text(json.dumps(day_to_dict(day, household), separators=(",", ":")))
    return out
