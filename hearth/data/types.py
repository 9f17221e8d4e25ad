"""Household and day types shared by the models, the evaluator and the simulator.

A household is a vocabulary (nodes, activities); a day is 109 ticks of scene graphs
(`location[k][i]` = parent of node i at tick k) and activity labels (`activity[k]` = what the
person does from tick k to k+1), as in shared/homer_plus/README.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

UNKNOWN = "unknown"
IDLE = "idle"


class DataError(ValueError):
    """A malformed or inconsistent data file; the message names the file and the position."""

    def __init__(self, source: str, position: str, message: str):
        self.source, self.position = source, position
        super().__init__(f"{source}: {position}: {message}")


@dataclass(frozen=True)
class Node:
    name: str
    cls: str  # object class, e.g. "kitchen_counter" for "kitchen_counter_2"
    category: str  # home, Rooms, Furniture, Appliances, Decor, Props, placable_objects
    movable: bool


@dataclass(frozen=True)
class Household:
    name: str  # "A", "B", "C" or a generated household's name
    nodes: tuple[Node, ...]
    activities: tuple[str, ...]  # index 0 is "unknown"
    activity_stdev_hours: dict[str, float] = field(default_factory=dict)
    inconsistent_activities: tuple[str, ...] = ()
    dt_minutes: int = 10
    start_minute: int = 360
    end_minute: int = 1440

    @cached_property
    def node_index(self) -> dict[str, int]:
        return {n.name: i for i, n in enumerate(self.nodes)}

    @cached_property
    def activity_index(self) -> dict[str, int]:
        return {a: i for i, a in enumerate(self.activities)}

    @cached_property
    def movable(self) -> np.ndarray:
        """Indices of the movable nodes, ascending."""
        return np.array([i for i, n in enumerate(self.nodes) if n.movable], dtype=np.int64)

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    @property
    def n_ticks(self) -> int:
        return (self.end_minute - self.start_minute) // self.dt_minutes + 1

    @property
    def unknown_id(self) -> int:
        return self.activity_index[UNKNOWN]

    def names(self, indices) -> list[str]:
        return [self.nodes[int(i)].name for i in indices]


@dataclass(frozen=True)
class Day:
    """One day of one household. Arrays are read-only numpy views."""

    name: str  # "000"
    minutes: np.ndarray  # (T,) int, minute of day at each tick
    activity: np.ndarray  # (T,) int, index into Household.activities
    location: np.ndarray  # (T, N) int, parent index of every node at every tick

    @property
    def n_ticks(self) -> int:
        return len(self.minutes)

    def with_activity(self, activity: np.ndarray) -> "Day":
        """The same day with other activity labels (e.g. masked to unknown)."""
        act = np.asarray(activity, dtype=np.int64)
        act.setflags(write=False)
        return Day(self.name, self.minutes, act, self.location)
