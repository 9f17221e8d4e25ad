"""The resident: lives one day's plan (a HOMER+ day or a generated one) in the simulated home.

At each tick's moves (rows k-1 → k of the day), the resident picks those objects up from wherever
they are now (the robot may have moved them, or hold them: then they take it from the gripper)
and puts them physically on their new parent. The moves of a tick happen together at a seeded
moment inside the 10 minutes before the tick, so sensors see things change during the interval
and the scene equals row k at tick k. The resident exposes the true activity and answers
questions from the plan (sim_robot.oracle); nothing else that services publish reaches them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from hearth.data import Day

from . import oracle
from .world import World


@dataclass(frozen=True)
class Move:
    stamp_s: float  # household seconds since midnight
    tick: int
    obj: int
    src: int  # where the resident found it (HELD if taken from the gripper)
    dst: int


class Resident:
    def __init__(self, world: World, day: Day, seed: int = 0, spread: bool = True,
                 take_from_robot: Callable[[int, float], None] | None = None):
        self.world, self.day, self.h = world, day, world.h
        self.take_from_robot = take_from_robot
        rng = np.random.default_rng([seed, 0x5E5])
        self.schedule: list[tuple[float, int, dict[int, int]]] = []
        mov = self.h.movable
        for k in range(1, day.n_ticks):
            changed = mov[day.location[k][mov] != day.location[k - 1][mov]]
            if len(changed) == 0:
                continue
            frac = float(rng.uniform(0.1, 0.9)) if spread else 1.0
            t = (day.minutes[k - 1] + frac * (day.minutes[k] - day.minutes[k - 1])) * 60.0
            self.schedule.append((t, k, {int(i): int(day.location[k][i]) for i in changed}))
        self._next = 0
        self.log: list[Move] = []

    def tick_at(self, seconds: float) -> int:
        m = seconds / 60.0
        k = int(np.searchsorted(self.day.minutes, m, side="right")) - 1
        return min(max(k, 0), self.day.n_ticks - 1)

    def update(self, now_s: float) -> list[Move]:
        """Carry out every move due by household time now_s; returns them."""
        done: list[Move] = []
        while self._next < len(self.schedule) and self.schedule[self._next][0] <= now_s + 1e-9:
            t, k, targets = self.schedule[self._next]
            self._next += 1
            for obj in targets:
                if obj in self.world.held and self.take_from_robot is not None:
                    self.take_from_robot(obj, t)
            src = {o: self.world.placement[o].parent if o in self.world.placement else -2 for o in targets}
            self.world.move(targets, t)
            done += [Move(t, k, o, src[o], d) for o, d in targets.items()]
        self.log += done
        return done

    def activity(self, now_s: float) -> str:
        """The true activity label at household time now_s."""
        return self.h.activities[int(self.day.activity[self.tick_at(now_s)])]

    # questions addressed to the resident, answered from the plan
    def answer_next_activity(self, now_s: float) -> str | None:
        return oracle.next_activity(self.day, self.h, self.tick_at(now_s))

    def answer_will_use(self, obj_name: str, now_s: float) -> bool:
        if obj_name not in self.h.node_index:
            raise KeyError(f"no object named {obj_name!r} in household {self.h.name}")
        return oracle.will_use(self.day, self.h.node_index[obj_name], self.tick_at(now_s))
