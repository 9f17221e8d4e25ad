"""`hearth run sim` as a process behind a real Zenoh router: ticks arrive, a task is carried out."""

from hearth.bus import ZenohBus, keys
from hearth.msgs import Clock, RobotTask, TaskAction, TaskState, TaskStatus
from sim_robot.bridge import sim_key


def test_sim_process_publishes_ticks_and_does_a_task(zenoh_router, hearth_process, wait_until):
    got_ticks, got_status = [], []
    with ZenohBus("z", "probe", router=zenoh_router.endpoint) as bus:
        bus.subscribe(sim_key("z", "clock"), Clock, lambda k, m: got_ticks.append(m.tick))
        bus.subscribe(keys.task_status("z", "robot"), TaskStatus, lambda k, m: got_status.append(m))
        sim = hearth_process(["run", "sim", "--router", zenoh_router.endpoint, "--home", "z", "--speed", "300",
                              "--start-delay-s", "1.5", "--camera", "false"])
        sim.wait_for("ready", timeout=60)
        pub = bus.publisher(keys.robot_task("z", "robot"), RobotTask)
        assert pub.wait_for_subscribers(10)
        pub.put(RobotTask(task_id=7, action=TaskAction.TASK_ACTION_FETCH, object="remote", destination="sofa"))
        assert wait_until(lambda: any(s.task_id == 7 and s.state == TaskState.TASK_STATE_DONE for s in got_status), 90), \
            ([(s.task_id, s.state, s.reason) for s in got_status], sim.output())
        assert wait_until(lambda: len(got_ticks) >= 2, 30)
        assert got_ticks == sorted(got_ticks)
        assert sim.stop() == 0
