"""The simulated home as one steppable object: world, resident, activity stand-in, robot, clock.

    sim = HomeSim.from_folder("../shared/homer_plus/householdA", day="003")
    while not sim.done:
        out = sim.step()          # everything produced in this step, stamped in household time
    sim.close()

Each step advances the household clock by `step_s`: the resident carries out the moves that are
due, the robot advances its task and drives, physics steps while anything is awake, and the
sensors fire on their own periods (faster while the robot moves, slower when it is parked). The
core has no bus dependency; sim_robot/bridge.py publishes a step's outputs.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hearth.data import Day, Household, load_days, load_household

from .activity_standin import ActivityStandIn, ActivityStandInConfig, RawLabel
from .clock import ClockConfig, HouseholdClock
from .resident import Move, Resident
from .robot import Robot, RobotConfig, TaskUpdate
from .sensors import Camera, CameraConfig, Frame, Lidar, LidarConfig, Odometry, OdometryConfig, Scan, WheelOdometry
from .world import World


@dataclass
class SimConfig:
    step_s: float = 1.0  # household seconds per step
    lidar_period_s: float = 1.0  # while the robot moves
    camera_period_s: float = 5.0  # while the robot moves; plus one frame whenever it arrives somewhere
    parked_lidar_period_s: float = 30.0  # while it stands still
    parked_camera_period_s: float = 300.0
    seed: int = 0
    spread_moves: bool = True  # resident's moves at a seeded moment within the 10 min before a tick
    robot: RobotConfig = field(default_factory=RobotConfig)
    lidar: LidarConfig = field(default_factory=LidarConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    odometry: OdometryConfig = field(default_factory=OdometryConfig)
    activity: ActivityStandInConfig = field(default_factory=ActivityStandInConfig)
    clock: ClockConfig = field(default_factory=ClockConfig)


@dataclass(frozen=True)
class GroundTruth:
    """The true state at a 10-minute tick (for scoring only; no service reads it)."""
    stamp_s: float
    tick: int
    parents: np.ndarray  # scene graph read from physics (world.HELD for the gripper)
    activity: str
    robot_pose: tuple[float, float, float]


@dataclass
class StepOutput:
    stamp_s: float
    odometry: Odometry
    scan: Scan | None = None
    frame: Frame | None = None
    label: RawLabel | None = None
    moves: list[Move] = field(default_factory=list)
    task_updates: list[TaskUpdate] = field(default_factory=list)
    truth: GroundTruth | None = None


class HomeSim:
    def __init__(self, household: Household, day: Day, config: SimConfig | None = None):
        self.h, self.day = household, day
        self.c = c = config or SimConfig()
        self.clock = HouseholdClock(ClockConfig(c.clock.date, household.start_minute, household.end_minute, c.clock.speed))
        self.world = World(household, day.location[0])
        self.robot = Robot(self.world, c.robot)
        self.resident = Resident(self.world, day, seed=c.seed, spread=c.spread_moves,
                                 take_from_robot=self.robot.take_from_robot)
        self.standin = ActivityStandIn(household.activities, c.activity)
        self.lidar = Lidar(self.world.p, c.lidar, seed=c.seed)
        self.camera = Camera(self.world.p, c.camera)
        self.odom = WheelOdometry(c.odometry, seed=c.seed, start=(self.robot.x, self.robot.y, self.robot.yaw))
        self._next_lidar = self._next_camera = self.clock.seconds
        self._last_tick = -1
        self._arrivals = 0
        self.counts = {"steps": 0, "scans": 0, "frames": 0, "labels": 0, "moves": 0}
        self.timing = {k: 0.0 for k in ("resident", "robot", "physics", "lidar", "camera", "other")}  # wall s

    @classmethod
    def from_folder(cls, folder: str | Path, day: str = "000", config: SimConfig | None = None) -> "HomeSim":
        h = load_household(folder)
        days = load_days(folder, h, [day])
        if not days:
            raise FileNotFoundError(f"{folder}: no day_{day}.json")
        return cls(h, days[0], config)

    @property
    def done(self) -> bool:
        return self.clock.done

    def submit(self, kind: str, obj: str, dest: str | None = None, task_id: str | None = None):
        return self.robot.submit(kind, obj, dest, task_id, now_s=self.clock.seconds)

    def step(self) -> StepOutput:
        c, now, tm, clock = self.c, self.clock.seconds, self.timing, time.perf_counter
        t0 = clock()
        self.clock.advance(c.step_s)
        now = self.clock.seconds
        self.robot.updates = []  # before the resident: taking an object from the gripper fails the task
        moves = self.resident.update(now)  # every move due by now, so a tick's scene is complete
        t1 = clock()
        dist, rot = self.robot.update(now, c.step_s)
        t2 = clock()
        self.world.step_physics(now, c.step_s)
        t3 = clock()
        tm["resident"] += t1 - t0
        tm["robot"] += t2 - t1
        tm["physics"] += t3 - t2
        r = self.robot
        pose = (r.x, r.y, r.yaw)
        out = StepOutput(now, self.odom.integrate(dist, rot, c.step_s, now, pose), moves=moves,
                         task_updates=list(r.updates))
        moving = dist > 0 or rot != 0 or r.busy
        if now + 1e-9 >= self._next_lidar:
            t = clock()
            out.scan = self.lidar.scan(r.x, r.y, r.yaw, now)
            tm["lidar"] += clock() - t
            self._next_lidar = now + (c.lidar_period_s if moving else c.parked_lidar_period_s)
        elif moving:
            self._next_lidar = min(self._next_lidar, now + c.lidar_period_s)
        arrived = r.arrivals != self._arrivals
        self._arrivals = r.arrivals
        if arrived or now + 1e-9 >= self._next_camera:
            t = clock()
            out.frame = self.camera.capture(r.x, r.y, r.yaw, now)
            tm["camera"] += clock() - t
            self._next_camera = now + (c.camera_period_s if moving else c.parked_camera_period_s)
        elif moving:
            self._next_camera = min(self._next_camera, now + c.camera_period_s)
        t = clock()
        out.label = self.standin.observe(self.resident.activity(now), now)
        tick = self.clock.tick(self.h.dt_minutes)
        on_tick = math.isclose(now / 60.0, self.h.start_minute + tick * self.h.dt_minutes, abs_tol=1e-6)
        if on_tick and tick != self._last_tick:
            self._last_tick = tick
            out.truth = GroundTruth(now, tick, self.world.scene_graph(), self.resident.activity(now), pose)
        n = self.counts
        n["steps"] += 1
        n["scans"] += out.scan is not None
        n["frames"] += out.frame is not None
        n["labels"] += out.label is not None
        n["moves"] += len(moves)
        tm["other"] += clock() - t
        return out

    def truth_now(self) -> GroundTruth:
        r = self.robot
        return GroundTruth(self.clock.seconds, self.clock.tick(self.h.dt_minutes), self.world.scene_graph(),
                           self.resident.activity(self.clock.seconds), (r.x, r.y, r.yaw))

    def close(self) -> None:
        self.world.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
