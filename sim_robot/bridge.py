"""The simulated home on the bus: the one module of sim_robot that knows about hearth.bus/msgs.

    hearth run sim --household builtin --speed 120          # the built-in household, generated day
    hearth run sim --household ../shared/homer_plus/householdA --day 003 --speed 0

The day runs in a thread of its own (all pybullet calls stay on it); bus callbacks only queue
tasks, and the resident answers questions from the day's plan. Every message is stamped in
household time (`Header.stamp_ns`, see sim_robot/clock.py).

Publishes (home `h`, robot `robot`, recogniser `recogniser` by default):
  hearth/h/sim/clock                 Clock, every 10-minute tick (tick, minute_of_day, day)
  hearth/h/recogniser/raw_activity   RawActivityLabel from the activity stand-in
  hearth/h/robot/task_status         TaskStatus for every task received (accepted/running/done/failed)
  hearth/h/robot/state               RobotState: odometry pose, holding, current task, v, w
  hearth/h/robot/scan                LidarScan (planar: ranges; 3-D: points), odometry pose at scan time
  hearth/h/robot/camera              CameraFrame: JPEG colour, u16 millimetre depth (0 = no return),
                                     intrinsics, camera pose from odometry (what the robot believes)
  ground truth, for scoring only (no service may read it to do its job):
  hearth/h/sim/scene_graph           SceneGraph every tick, confidence 1 (held objects left out)
  hearth/h/sim/activity_truth        ActivityObservation, the true label every tick
  hearth/h/sim/robot_truth           RobotState with the true pose, with every scan
Subscribes:
  hearth/h/executor/task_robot       RobotTask (PICK, PLACE, FETCH, RETURN; RETURN without destination
                                     = where the object was at the start of the day)
Serves:
  hearth/h/resident/ask              Question -> Answer, from the plan (EVALUATION.md queries):
                                     activity: the next activity, or "none"; object: "yes" / "no"
"""

from __future__ import annotations

import math
import queue
import threading
from dataclasses import dataclass

import numpy as np

from hearth.bus import keys
from hearth.msgs import (ActivityObservation, Answer, CameraFrame, CameraIntrinsics, Clock, Header, LidarScan,
                         Pose2D, Pose3D, Question, QuestionKind, RawActivityLabel, Relation, RobotState, RobotTask,
                         SceneGraph, SceneNode, TaskAction, TaskState, TaskStatus)
from hearth.runtime import ConfigError, Service, ServiceConfig, option, resolve_path

from .activity_standin import ActivityStandInConfig
from .clock import ClockConfig
from .robot import TaskStatus as SimTaskStatus
from .sensors import CameraConfig, yaw_matrix
from .sim import HomeSim, SimConfig, StepOutput

ACTIONS = {TaskAction.TASK_ACTION_PICK: "pick", TaskAction.TASK_ACTION_PLACE: "place",
           TaskAction.TASK_ACTION_FETCH: "fetch", TaskAction.TASK_ACTION_RETURN: "return"}
STATES = {SimTaskStatus.ACCEPTED: TaskState.TASK_STATE_ACCEPTED, SimTaskStatus.RUNNING: TaskState.TASK_STATE_RUNNING,
          SimTaskStatus.DONE: TaskState.TASK_STATE_DONE, SimTaskStatus.FAILED: TaskState.TASK_STATE_FAILED}


# Keys of the simulator (built with hearth.bus.keys' validated builders).
def sim_key(home: str, topic: str) -> str:
    return keys.topic(home, "sim", topic)


def robot_key(home: str, robot: str, topic: str) -> str:
    return keys.topic(home, robot, topic)


def resident_ask(home: str) -> str:
    return keys.topic(home, "resident", "ask")


@dataclass
class SimServiceConfig(ServiceConfig):
    household: str = option("builtin", "'builtin' (a generated day of the built-in household) or a HOMER+-format folder")
    day: str = option("000", "day to live: a day_NNN name in the folder, or the generated day's index for builtin")
    seed: int = option(0, "seed for the generated day, sensor noise, the stand-in and the resident's timing")
    speed: float = option(60.0, "household seconds per wall second (0: as fast as it computes)")
    step_s: float = option(1.0, "household seconds per simulation step")
    date: str = option("2026-01-05", "calendar date of the simulated day (stamp_ns)")
    robot: str = option("robot", "robot name (key segment)")
    recogniser: str = option("recogniser", "activity stand-in name (key segment of raw_activity)")
    activity_accuracy: float = option(0.85, "stand-in: probability an emitted label is the true one")
    activity_availability: float = option(1.0, "stand-in: probability a label is emitted at all each period")
    activity_period_s: float = option(60.0, "stand-in: household seconds between raw labels")
    camera: bool = option(True, "publish camera frames")
    jpeg_quality: int = option(90, "JPEG quality of camera images")
    start_delay_s: float = option(1.0, "wall seconds to wait before the day starts (let subscribers connect)")
    room_cameras: bool = option(False, "also publish the fixed room cameras (PNG, calibrated pose) on "
                                       "hearth/<home>/roomcam/<camera>, 30 s before every tick, changed views "
                                       "in full and unchanged ones as repeats (for mapping)")


class SimService(Service):
    """sim: the simulated home (resident, activity stand-in, robot and its sensors) on the bus."""

    name = "sim"
    Config = SimServiceConfig

    def __init__(self, bus, config: SimServiceConfig):
        super().__init__(bus, config)
        for k in ("robot", "recogniser"):
            try:
                keys.segment(getattr(config, k), k)
            except keys.InvalidKey as e:
                raise ConfigError(str(e)) from None
        try:
            self.sim = _build_sim(config)
        except (OSError, ValueError) as e:
            raise ConfigError(f"sim: {e}") from None
        self.tasks: queue.SimpleQueue = queue.SimpleQueue()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.day_done = threading.Event()

    # ------------------------------------------------------------------ wiring
    def start(self) -> None:
        home, c, b = self.home, self.config, self.bus
        self.pub = {
            "clock": b.publisher(sim_key(home, "clock"), Clock),
            "truth_graph": b.publisher(sim_key(home, "scene_graph"), SceneGraph),
            "truth_activity": b.publisher(sim_key(home, "activity_truth"), ActivityObservation),
            "truth_robot": b.publisher(sim_key(home, "robot_truth"), RobotState, lossless=False),
            "raw": b.publisher(keys.raw_activity(home, c.recogniser), RawActivityLabel),
            "status": b.publisher(keys.task_status(home, c.robot), TaskStatus),
            "state": b.publisher(robot_key(home, c.robot, "state"), RobotState, lossless=False),
            "scan": b.publisher(robot_key(home, c.robot, "scan"), LidarScan, lossless=False),
            "camera": b.publisher(robot_key(home, c.robot, "camera"), CameraFrame, lossless=False),
        }
        self.room_cams = None
        if c.room_cameras:  # additive (mapping, issue 7): renders on the sim thread, like everything else
            from .room_camera_bridge import RoomCameraPublisher
            r = self.sim.robot
            self.room_cams = RoomCameraPublisher(b, home, self.sim.world, self._h, lambda: (r.x, r.y, r.yaw))
        b.subscribe(keys.robot_task(home, c.robot), RobotTask, self.on_task)
        b.serve(resident_ask(home), Question, self.on_question)
        self._thread = threading.Thread(target=self._loop, name="sim-day", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10)
        self.sim.close()

    def detail(self) -> str:
        s = self.sim
        return f"{s.h.name} day {s.day.name} at {s.clock.hhmm()}" + (" (day over)" if self.day_done.is_set() else "")

    def on_task(self, key: str, msg: RobotTask) -> None:
        self.tasks.put(msg)  # handled on the sim thread
        self.counters["tasks_received"] += 1

    def on_question(self, q: Question) -> Answer:
        now = self.sim.clock.seconds
        header = self.header(self.sim.clock.stamp_at(now))
        self.counters["questions"] += 1
        if q.kind == QuestionKind.QUESTION_KIND_ACTIVITY:
            nxt = self.sim.resident.answer_next_activity(now)
            return Answer(header=header, question_id=q.id, kind=q.kind, answer=nxt or "none", answered=True)
        if q.kind == QuestionKind.QUESTION_KIND_OBJECT:
            try:
                yes = self.sim.resident.answer_will_use(q.about, now)
            except KeyError:
                return Answer(header=header, question_id=q.id, kind=q.kind, answer="", answered=False)
            return Answer(header=header, question_id=q.id, kind=q.kind, answer="yes" if yes else "no", answered=True)
        return Answer(header=header, question_id=q.id, kind=q.kind, answer="", answered=False)

    # ------------------------------------------------------------------ the day
    def _loop(self) -> None:
        if self._stop.wait(self.config.start_delay_s):
            return
        sim = self.sim
        if self.room_cams is not None:  # mapping sees the home before the first tick
            now = sim.clock.seconds
            self.counters["room_frames"] += self.room_cams.publish_round(now, now - self.room_cams.lead_s)
        self._publish_tick(sim.truth_now())
        while not self._stop.is_set() and not sim.done:
            while True:
                try:
                    t = self.tasks.get_nowait()
                except queue.Empty:
                    break
                kind = ACTIONS.get(t.action, f"action {int(t.action)}")
                sim.submit(kind, t.object, t.destination or None, task_id=str(t.task_id))
            for u in sim.robot.updates:  # tasks failed at submit
                self._publish_status(u)
            sim.robot.updates = []
            out = sim.step()
            sim.robot.updates = []  # out.task_updates has them
            self._publish(out)
            if self.room_cams is not None:
                self.counters["room_frames"] += self.room_cams.maybe_publish(out.stamp_s, self.config.step_s)
        self.day_done.set()
        self.log.info("day %s over at %s", sim.day.name, sim.clock.hhmm())

    def _publish(self, out: StepOutput) -> None:
        for u in out.task_updates:
            self._publish_status(u)
        if out.label is not None:
            self.pub["raw"].put(RawActivityLabel(header=self._h(out.label.stamp_s), label=out.label.label,
                                                 confidence=out.label.confidence))
        if out.scan is not None:
            self.pub["scan"].put(self._scan(out))
            self.pub["state"].put(self._state(out, truth=False))
            self.pub["truth_robot"].put(self._state(out, truth=True))
            self.counters["scans"] += 1
        if out.frame is not None and self.config.camera:
            self.pub["camera"].put(self._frame(out))
            self.counters["frames"] += 1
        if out.truth is not None:
            self._publish_tick(out.truth)

    def _publish_tick(self, truth) -> None:
        sim, h = self.sim, self.sim.h
        hdr = self._h(truth.stamp_s)
        minute = int(round(truth.stamp_s / 60.0))
        self.pub["clock"].put(Clock(header=hdr, tick=truth.tick, minute_of_day=minute, day=sim.day.name))
        self.pub["truth_activity"].put(ActivityObservation(header=self._h(truth.stamp_s), label=truth.activity,
                                                           confidence=1.0, source="truth", tick=truth.tick))
        graph = SceneGraph(header=self._h(truth.stamp_s))
        graph.nodes.extend(SceneNode(name=n.name, class_name=n.cls, category=n.category, movable=n.movable)
                           for n in h.nodes)
        stamp = hdr.stamp_ns
        root = h.node_index.get("home")
        for i, p in enumerate(truth.parents.tolist()):
            if i == root or p < 0:  # HELD (in the gripper) or resting on nothing known
                continue
            graph.relations.append(Relation(object=h.nodes[i].name, parent=h.nodes[p].name, confidence=1.0,
                                            last_seen_ns=stamp))
        self.pub["truth_graph"].put(graph)
        self.counters["ticks"] += 1

    def _publish_status(self, u) -> None:
        try:
            tid = int(u.task_id)
        except ValueError:
            tid = 0
        self.pub["status"].put(TaskStatus(header=self._h(u.stamp_s), task_id=tid, state=STATES[u.status],
                                          reason=u.reason, attempt=1))
        self.counters[f"tasks_{u.status.value}"] += 1

    # ------------------------------------------------------------------ conversions
    def _h(self, stamp_s: float) -> Header:
        return self.header(self.sim.clock.stamp_at(stamp_s))

    def _odom_pose(self, out: StepOutput) -> Pose2D:
        o = out.odometry
        return Pose2D(x=o.x, y=o.y, yaw=o.yaw)

    def _scan(self, out: StepOutput) -> LidarScan:
        s, c = out.scan, out.scan.config
        msg = LidarScan(header=self._h(s.stamp_s), range_min=c.min_range, range_max=c.max_range,
                        sensor_pose=Pose2D(x=0.0, y=0.0, yaw=0.0), odom=self._odom_pose(out))
        if c.rows == 1:
            msg.angle_min = -math.pi
            msg.angle_increment = 2 * math.pi / c.beams
            msg.ranges.extend(s.ranges[0].tolist())
        else:
            msg.points.extend(s.points.reshape(-1).tolist())
        return msg

    def _state(self, out: StepOutput, truth: bool) -> RobotState:
        r = self.sim.robot
        o = out.odometry
        pose = Pose2D(x=o.pose_truth[0], y=o.pose_truth[1], yaw=o.pose_truth[2]) if truth else self._odom_pose(out)
        holding = self.sim.h.nodes[r.holding].name if r.holding is not None else ""
        tid = 0
        if r.current is not None and r.current.id.isdigit():
            tid = int(r.current.id)
        return RobotState(header=self._h(out.stamp_s), pose=pose, holding=holding, task_id=tid, v=o.v, w=o.w)

    def _frame(self, out: StepOutput) -> CameraFrame:
        import cv2

        f = out.frame
        ok, jpg = cv2.imencode(".jpg", f.rgb[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, self.config.jpeg_quality])
        if not ok:
            raise RuntimeError("JPEG encoding failed")
        far = self.sim.camera.config.far
        mm = np.where(f.depth >= far * 0.999, 0, np.clip(f.depth * 1000.0, 0, 65535)).astype("<u2")
        o = out.odometry
        T = yaw_matrix(o.x, o.y, o.yaw) @ f.T_base_cam  # where the robot believes its camera is
        qx, qy, qz, qw = _quaternion(T[:3, :3])
        K = f.intrinsics
        return CameraFrame(header=self._h(f.stamp_s), image=jpg.tobytes(), image_format="jpeg",
                           depth=mm.tobytes(), depth_format="u16mm",
                           intrinsics=CameraIntrinsics(fx=K.fx, fy=K.fy, cx=K.cx, cy=K.cy, width=K.width,
                                                       height=K.height),
                           pose=Pose3D(x=T[0, 3], y=T[1, 3], z=T[2, 3], qx=qx, qy=qy, qz=qz, qw=qw))


def _quaternion(R: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        return ((R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, 0.25 * s)
    i = int(np.argmax([R[0, 0], R[1, 1], R[2, 2]]))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k]) * 2
    q = [0.0, 0.0, 0.0]
    q[i] = 0.25 * s
    q[j] = (R[j, i] + R[i, j]) / s
    q[k] = (R[k, i] + R[i, k]) / s
    return q[0], q[1], q[2], (R[k, j] - R[j, k]) / s


def _build_sim(c: SimServiceConfig) -> HomeSim:
    cfg = SimConfig(seed=c.seed, step_s=c.step_s, camera=CameraConfig(segmentation=False),  # not published
                    activity=ActivityStandInConfig(c.activity_accuracy, c.activity_availability, c.activity_period_s,
                                                   seed=c.seed),
                    clock=ClockConfig(date=c.date, speed=c.speed or None))
    if c.household == "builtin":
        from hearth.data.generator import RoutineGenerator, load_definition
        d = load_definition()
        try:
            index = int(c.day)
        except ValueError:
            raise ValueError(f"for the built-in household, day is a number (got {c.day!r})") from None
        return HomeSim(d.household, RoutineGenerator(d, seed=c.seed).day(index).day, cfg)
    from hearth.data import DataError
    try:
        return HomeSim.from_folder(resolve_path(c.household), c.day, cfg)
    except DataError as e:
        raise ValueError(str(e)) from None


SERVICE = SimService

