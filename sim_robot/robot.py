"""The stand-in robot: a round mobile base with a mast, a magic-grasp gripper, and a task queue.

It drives along A* paths on the occupancy grid (turn in place, then straight; never jumps),
grasps by a fixed constraint to the object (collisions between the two off), and carries it on
its deck. Tasks: `pick` (fetch and hold), `place` (take the object to a destination, picking it
first if needed) and `return` (take it back to where it was at the start of the day, or to the
given destination). Every task reports accepted → running → done, or failed with a reason.
"""

from __future__ import annotations

import enum
import itertools
import math
from collections import deque
from dataclasses import dataclass, field

import pybullet as pb

from .catalog import object_size
from .navigation import Grid, NoPath, approach_point
from .world import World


class TaskStatus(str, enum.Enum):
    ACCEPTED = "accepted"
    RUNNING = "running"
    DONE = "done"
    FAILED = "failed"


KINDS = ("pick", "place", "fetch", "return")  # fetch = place (picking the object first if needed)


@dataclass
class RobotConfig:
    radius: float = 0.25
    height: float = 0.35  # deck height
    speed: float = 0.6  # m/s
    turn_rate: float = 1.5  # rad/s
    reach: float = 1.3  # how far from its centre the arm can grasp or place (m)
    grasp_s: float = 4.0  # time to grasp an object
    place_s: float = 4.0  # time to put it down
    replans: int = 3  # times the robot re-plans when the object moved before it arrived
    park_at_dock: bool = True  # drive back to the dock when there is nothing to do
    grid_resolution: float = 0.1


@dataclass
class Task:
    id: str
    kind: str
    obj: int
    dest: int | None
    status: TaskStatus = TaskStatus.ACCEPTED
    reason: str = ""
    phase: str = ""
    history: list[tuple[float, TaskStatus, str]] = field(default_factory=list)
    replans: int = 0


@dataclass(frozen=True)
class TaskUpdate:
    stamp_s: float
    task_id: str
    kind: str
    obj: str
    dest: str
    status: TaskStatus
    reason: str


class Robot:
    def __init__(self, world: World, config: RobotConfig | None = None):
        self.world, self.h = world, world.h
        self.c = c = config or RobotConfig()
        self.grid = Grid(world.layout, c.grid_resolution, c.radius)
        self.x, self.y = world.layout.dock
        self.yaw = 0.0
        self.reachable = self.grid.reachable_from(self.x, self.y)
        p = world.p
        col = p.createCollisionShapeArray([pb.GEOM_CYLINDER, pb.GEOM_BOX], radii=[c.radius, 0], lengths=[c.height, 0],
                                          halfExtents=[[0, 0, 0], [0.04, 0.04, 0.4]],
                                          collisionFramePositions=[[0, 0, c.height / 2], [0.02, 0, c.height + 0.4]])
        vis = p.createVisualShapeArray([pb.GEOM_CYLINDER, pb.GEOM_BOX], radii=[c.radius, 0], lengths=[c.height, 0],
                                       halfExtents=[[0, 0, 0], [0.04, 0.04, 0.4]],
                                       visualFramePositions=[[0, 0, c.height / 2], [0.02, 0, c.height + 0.4]],
                                       rgbaColors=[[0.15, 0.15, 0.18, 1], [0.3, 0.3, 0.35, 1]])
        self.body = p.createMultiBody(0.0, col, vis, basePosition=[self.x, self.y, 0.0])
        self.holding: int | None = None
        self._constraint: int | None = None
        self.queue: deque[Task] = deque()
        self.current: Task | None = None
        self.tasks: dict[str, Task] = {}
        self.path: list[tuple[float, float]] = []
        self.face: tuple[float, float] | None = None  # point to turn to once the path is driven
        self._park_failed = False  # no path back to the dock: do not re-plan every step
        self._wait = 0.0
        self._spot = None
        self._ids = itertools.count(1)
        self.updates: list[TaskUpdate] = []
        self.odometer = 0.0  # metres driven
        self.arrivals = 0  # paths driven to their end

    # ------------------------------------------------------------------ tasks
    def submit(self, kind: str, obj: str, dest: str | None = None, task_id: str | None = None,
               now_s: float = 0.0) -> Task:
        """Queue a task; it is accepted, or failed at once with a reason if it cannot make sense."""
        tid = task_id or f"t{next(self._ids)}"
        idx = self.h.node_index
        task = Task(tid, kind, idx.get(obj, -1), idx.get(dest, -1) if dest is not None else None)
        self.tasks[tid] = task
        reason = self._check(kind, obj, dest, task)
        if reason:
            self._set(task, TaskStatus.FAILED, now_s, reason)
        else:
            self._set(task, TaskStatus.ACCEPTED, now_s)
            self.queue.append(task)
        return task

    def _check(self, kind, obj, dest, task: Task) -> str:
        if kind not in KINDS:
            return f"unknown task kind {kind!r} (one of {', '.join(KINDS)})"
        if task.obj < 0:
            return f"no object named {obj!r}"
        if not self.h.nodes[task.obj].movable:
            return f"{obj} cannot be moved"
        if kind in ("place", "fetch") and dest is None:
            return f"a {kind} task needs a destination"
        if kind == "return" and dest is None:
            task.dest = self.world.initial_parent(task.obj)
        if task.dest is not None:
            if task.dest < 0:
                return f"no place named {dest!r}"
            if task.dest == task.obj or self._on(task.dest, task.obj):
                return f"cannot put {obj} on itself"
            why = self.world.receptacle_ok(task.dest)
            if why:
                return why
        return ""

    def _on(self, node: int, obj: int) -> bool:
        """Whether node currently rests (transitively) on obj."""
        pl = self.world.placement
        n = 0
        while node in pl and n < 10:
            node, n = pl[node].parent, n + 1
            if node == obj:
                return True
        return False

    def _set(self, task: Task, status: TaskStatus, now_s: float, reason: str = "") -> None:
        task.status, task.reason = status, reason
        task.history.append((now_s, status, reason))
        dest = self.h.nodes[task.dest].name if task.dest is not None and task.dest >= 0 else ""
        obj = self.h.nodes[task.obj].name if task.obj >= 0 else ""
        self.updates.append(TaskUpdate(now_s, task.id, task.kind, obj, dest, status, reason))

    def _fail(self, task: Task, now_s: float, reason: str) -> None:
        self._set(task, TaskStatus.FAILED, now_s, reason)
        self.current, self.path, self.face = None, [], None

    def take_from_robot(self, obj: int, now_s: float) -> None:
        """The resident takes the object out of the gripper (their routine needs it)."""
        if self.holding != obj:
            return
        self._release()
        if self.current is not None and self.current.obj == obj:
            self._fail(self.current, now_s, "the resident took the object")

    # ------------------------------------------------------------------ gripper
    def _grasp(self, obj: int) -> None:
        p, body = self.world.p, self.world.object_body[obj]
        p.setCollisionFilterPair(self.body, body, -1, -1, 0)
        self._carry_pose(obj)
        self._constraint = p.createConstraint(self.body, -1, body, -1, pb.JOINT_FIXED, [0, 0, 0],
                                              [0, 0, self.c.height + 0.08], [0, 0, 0])
        self.world.held.add(obj)
        self.holding = obj

    def _release(self) -> None:
        if self._constraint is not None:
            self.world.p.removeConstraint(self._constraint)
        self._constraint = None
        if self.holding is not None:
            self.world.p.setCollisionFilterPair(self.body, self.world.object_body[self.holding], -1, -1, 1)
            self.world.held.discard(self.holding)
        self.holding = None

    def _carry_pose(self, obj: int) -> None:
        q = self.world.p.getQuaternionFromEuler([0, 0, self.yaw])
        self.world.p.resetBasePositionAndOrientation(self.world.object_body[obj],
                                                     [self.x, self.y, self.c.height + 0.08], q)

    # ------------------------------------------------------------------ motion
    def _plan_to(self, node: int, xy) -> str:
        """Set a path to a standing point within reach of xy in front of node; '' or a failure reason."""
        stand = approach_point(self.grid, self.world.layout, node, xy, self.c.reach, self.reachable)
        if stand is None:
            return f"no place to stand within reach of {self.h.nodes[node].name}"
        try:
            self.path = self.grid.astar((self.x, self.y), stand)[1:]
        except NoPath as e:
            return f"no path to {self.h.nodes[node].name} ({e})"
        self.face = (float(xy[0]), float(xy[1]))  # on arrival, turn to the target (camera looks at it)
        return ""

    def _drive(self, budget: float) -> tuple[float, float, float]:
        """Follow the path for `budget` seconds; returns (distance, rotation, time left)."""
        dist = rot = 0.0
        while budget > 1e-9 and (self.path or self.face is not None):
            if not self.path:  # arrived: turn towards what it came for
                err = (math.atan2(self.face[1] - self.y, self.face[0] - self.x) - self.yaw + math.pi) % (2 * math.pi) - math.pi
                turn = min(abs(err), self.c.turn_rate * budget)
                self.yaw += math.copysign(turn, err)
                rot += math.copysign(turn, err)
                budget -= turn / self.c.turn_rate
                if abs(err) - turn <= 1e-3:
                    self.face = None
                    self.arrivals += 1  # the sim takes a camera frame on arrival
                continue
            tx, ty = self.path[0]
            dx, dy = tx - self.x, ty - self.y
            d = math.hypot(dx, dy)
            if d < 1e-4:
                self.path.pop(0)
                continue
            err = (math.atan2(dy, dx) - self.yaw + math.pi) % (2 * math.pi) - math.pi
            if abs(err) > 1e-3:
                turn = min(abs(err), self.c.turn_rate * budget)
                self.yaw += math.copysign(turn, err)
                rot += math.copysign(turn, err)
                budget -= turn / self.c.turn_rate
                continue
            step = min(d, self.c.speed * budget)
            self.x += step * math.cos(self.yaw)
            self.y += step * math.sin(self.yaw)
            dist += step
            budget -= step / self.c.speed
            if step >= d - 1e-9:
                self.path.pop(0)
                if not self.path and self.face is None:
                    self.arrivals += 1
        self.yaw = (self.yaw + math.pi) % (2 * math.pi) - math.pi
        self.odometer += dist
        return dist, rot, budget

    def _sync_body(self) -> None:
        q = self.world.p.getQuaternionFromEuler([0, 0, self.yaw])
        self.world.p.resetBasePositionAndOrientation(self.body, [self.x, self.y, 0.0], q)
        if self.holding is not None:
            self._carry_pose(self.holding)

    @property
    def moving(self) -> bool:
        return bool(self.path) or self.face is not None

    @property
    def busy(self) -> bool:
        return self.current is not None or bool(self.queue)

    # ------------------------------------------------------------------ the loop
    def update(self, now_s: float, dt: float) -> tuple[float, float]:
        """Advance tasks and motion by dt household seconds; returns the (distance, rotation) driven."""
        dist = rot = 0.0
        budget = dt
        for _ in range(8):  # a few phase changes may happen within one step
            if budget <= 1e-9:
                break
            if self.current is None:
                if not self.queue:
                    if (self.c.park_at_dock and not self.moving and not self._park_failed
                            and math.hypot(self.x - self.world.layout.dock[0], self.y - self.world.layout.dock[1]) > 0.05):
                        try:
                            self.path = self.grid.astar((self.x, self.y), self.world.layout.dock)[1:]
                        except NoPath:
                            self._park_failed = True
                    d, r, budget = self._drive(budget)
                    dist, rot = dist + d, rot + r
                    break
                self.current = self.queue.popleft()
                self._park_failed = False
                self._set(self.current, TaskStatus.RUNNING, now_s)
                self.current.phase = "start"
                self.path, self.face = [], None
            budget = self._advance(self.current, now_s, budget, acc := [0.0, 0.0])
            dist, rot = dist + acc[0], rot + acc[1]
        self._sync_body()
        return dist, rot

    def _advance(self, t: Task, now_s: float, budget: float, acc: list[float]) -> float:
        w = self.world
        if t.phase == "start":
            if self.holding is not None and self.holding != t.obj:
                self._fail(t, now_s, f"the gripper holds {self.h.nodes[self.holding].name}")
                return budget
            if self.holding == t.obj:
                t.phase = "plan_dest" if t.kind != "pick" else "finish"
                return budget
            if t.obj not in w.placement:
                self._fail(t, now_s, f"{self.h.nodes[t.obj].name} is not in the home")
                return budget
            reason = self._plan_to(w.root_of(t.obj), w.object_xy(t.obj))
            if reason:
                self._fail(t, now_s, reason)
                return budget
            t.phase = "to_object"
            return budget
        if t.phase == "to_object":
            d, r, budget = self._drive(budget)
            acc[0] += d
            acc[1] += r
            if self.moving:
                return budget
            ox, oy = w.object_xy(t.obj)
            if t.obj in w.held or math.hypot(ox - self.x, oy - self.y) > self.c.reach:
                t.replans += 1  # it moved while the robot drove there
                if t.replans > self.c.replans:
                    self._fail(t, now_s, f"{self.h.nodes[t.obj].name} kept moving away")
                else:
                    t.phase = "start"
                return budget
            t.phase, self._wait = "grasp", self.c.grasp_s
            return budget
        if t.phase == "grasp":
            used = min(budget, self._wait)
            self._wait -= used
            if self._wait > 1e-9:
                return budget - used
            self._grasp(t.obj)
            t.phase = "finish" if t.kind == "pick" else "plan_dest"
            return budget - used
        if t.phase == "plan_dest":
            spot = w._free_spot(t.dest, object_size(self.h.nodes[t.obj].cls), exclude=t.obj)
            if spot is None:
                self._fail(t, now_s, f"no room on {self.h.nodes[t.dest].name}")
                return budget
            root = t.dest if not self.h.nodes[t.dest].movable else w.root_of(t.dest)
            reason = self._plan_to(root, (spot[1], spot[2]))
            if reason:
                self._fail(t, now_s, reason)
                return budget
            t.phase = "to_dest"
            return budget
        if t.phase == "to_dest":
            d, r, budget = self._drive(budget)
            acc[0] += d
            acc[1] += r
            if not self.moving:
                t.phase, self._wait = "release", self.c.place_s
            return budget
        if t.phase == "release":
            used = min(budget, self._wait)
            self._wait -= used
            if self._wait > 1e-9:
                return budget - used
            obj = t.obj
            self._release()
            if not w.place(obj, t.dest, now_s):
                self._fail(t, now_s, f"no room on {self.h.nodes[t.dest].name}")
                w._force_place(obj, t.dest, now_s)
                return budget - used
            t.phase = "finish"
            return budget - used
        if t.phase == "finish":
            self._set(t, TaskStatus.DONE, now_s)
            self.current = None
            return budget
        raise AssertionError(f"unknown phase {t.phase}")
