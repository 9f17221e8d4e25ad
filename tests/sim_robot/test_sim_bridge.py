"""The bridge on a bus: ticks, ground truth, sensors, a task round trip and the resident's answers."""

import threading
import time

import numpy as np
import pytest

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.msgs import (Answer, CameraFrame, Clock, LidarScan, Question, QuestionKind, RawActivityLabel, RobotTask,
                         SceneGraph, TaskAction, TaskState, TaskStatus)
from hearth.runtime import ConfigError, ServiceRunner
from sim_robot.bridge import SimService, SimServiceConfig, resident_ask, robot_key, sim_key


def test_bridge_publishes_the_day_and_executes_tasks():
    net = InMemoryNetwork()
    cfg = SimServiceConfig(home="t", speed=0.0, start_delay_s=0.0, seed=3)
    got: dict[str, list] = {k: [] for k in ("clock", "graph", "raw", "status", "scan", "camera")}
    lock = threading.Lock()

    def keep(name):
        def cb(key, msg):
            with lock:
                got[name].append(msg)
        return cb

    with InMemoryBus("t", "probe", net) as probe:
        probe.subscribe(sim_key("t", "clock"), Clock, keep("clock"))
        probe.subscribe(sim_key("t", "scene_graph"), SceneGraph, keep("graph"))
        probe.subscribe(keys.raw_activity("t", "recogniser"), RawActivityLabel, keep("raw"))
        probe.subscribe(keys.task_status("t", "robot"), TaskStatus, keep("status"))
        probe.subscribe(robot_key("t", "robot", "scan"), LidarScan, keep("scan"))
        probe.subscribe(robot_key("t", "robot", "camera"), CameraFrame, keep("camera"))
        bus = InMemoryBus("t", "sim", net)
        runner = ServiceRunner(SimService, cfg, bus)
        runner.start()
        try:
            probe.publish(keys.robot_task("t", "robot"), RobotTask(task_id=41, action=TaskAction.TASK_ACTION_FETCH,
                                                                  object="mug", destination="coffee_table"))
            probe.publish(keys.robot_task("t", "robot"), RobotTask(task_id=42, action=TaskAction.TASK_ACTION_FETCH,
                                                                  object="unicorn", destination="sofa"))
            ans = probe.request(resident_ask("t"), Question(id=1, kind=QuestionKind.QUESTION_KIND_OBJECT,
                                                            about="phone"), Answer)
            assert ans.answered and ans.answer in ("yes", "no")
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:
                with lock:
                    done = len(got["clock"]) >= 4 and any(s.task_id == 41 and s.state == TaskState.TASK_STATE_DONE
                                                          for s in got["status"])
                if done:
                    break
                time.sleep(0.05)
        finally:
            runner.stop()
            bus.close()
    with lock:
        ticks = [c.tick for c in got["clock"]]
        assert ticks[:4] == [0, 1, 2, 3] and got["clock"][1].minute_of_day == 370
        stamps = [c.header.stamp_ns for c in got["clock"]]
        assert stamps[1] - stamps[0] == 600 * 10**9  # household time, not wall time
        states41 = [s.state for s in got["status"] if s.task_id == 41]
        assert states41[:3] == [TaskState.TASK_STATE_ACCEPTED, TaskState.TASK_STATE_RUNNING, TaskState.TASK_STATE_DONE]
        failed = [s for s in got["status"] if s.task_id == 42]
        assert failed and failed[0].state == TaskState.TASK_STATE_FAILED and "unicorn" in failed[0].reason
        last = {r.object: r.parent for r in got["graph"][-1].relations}
        assert last["mug"] == "coffee_table"  # ground truth shows the robot's work
        assert got["raw"] and got["scan"] and got["camera"]
        scan = got["scan"][0]
        assert len(scan.ranges) == 360 and scan.angle_increment == pytest.approx(2 * np.pi / 360)
        frame = got["camera"][-1]
        depth = np.frombuffer(frame.depth, dtype="<u2").reshape(frame.intrinsics.height, frame.intrinsics.width)
        assert frame.image_format == "jpeg" and frame.image[:2] == b"\xff\xd8" and depth.max() > 0


def test_bad_config_fails_before_any_connection():
    with pytest.raises(ConfigError, match="no day_999"):
        SimService(None, SimServiceConfig(household="../shared/homer_plus/householdA", day="999"))
