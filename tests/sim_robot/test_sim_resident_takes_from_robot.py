"""HomeSim.step: when the resident takes an object out of the robot's gripper, the robot's FAILED
status reaches the step's output (so the bridge publishes it and the executor hears of it at once,
instead of timing the task out)."""

from hearth.data.generator import RoutineGenerator, load_definition
from sim_robot.robot import TaskStatus
from sim_robot.sim import HomeSim, SimConfig


def test_the_failed_status_of_a_task_the_resident_interrupts_is_in_the_step_output():
    d = load_definition()
    h = d.household
    sim = HomeSim(h, RoutineGenerator(d, seed=0).day(0).day, SimConfig(spread_moves=False))
    try:
        sim.resident.schedule, sim.resident._next = [], 0  # nobody moves until we say so
        remote, armchair = h.node_index["remote"], h.node_index["armchair"]
        task = sim.submit("fetch", "remote", "sofa", task_id="7")
        updates = []
        for _ in range(900):
            updates += sim.step().task_updates
            if remote in sim.world.held:
                break
        assert remote in sim.world.held
        t = sim.clock.seconds + 2.0
        sim.resident.schedule = [(t, 1, {remote: armchair})]  # the resident needs it now
        for _ in range(5):
            updates += sim.step().task_updates
        failed = [u for u in updates if u.task_id == "7" and u.status == TaskStatus.FAILED]
        assert task.status == TaskStatus.FAILED
        assert len(failed) == 1 and "resident took" in failed[0].reason, updates
        assert sim.world.scene_graph()[remote] == armchair
    finally:
        sim.close()
