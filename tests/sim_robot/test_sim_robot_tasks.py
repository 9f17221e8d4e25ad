"""The stand-in robot: pick-and-place moves the object for real; impossible tasks fail with a reason."""

import math

import pytest

from hearth.data.generator import load_definition
from sim_robot.navigation import Grid
from sim_robot.robot import Robot, TaskStatus
from sim_robot.world import HELD, World


@pytest.fixture
def home():
    d = load_definition()
    world = World(d.household, d.initial)
    robot = Robot(world)
    yield d.household, world, robot
    world.close()


def _run(world, robot, task, now=21600.0, limit_s=900, dt=0.5):
    poses = []
    for _ in range(int(limit_s / dt)):
        robot.update(now, dt)
        now += dt
        world.step_physics(now, dt)
        poses.append((robot.x, robot.y))
        if task.status in (TaskStatus.DONE, TaskStatus.FAILED):
            break
    return now, poses


def test_fetch_moves_the_object_and_reports_done(home):
    h, world, robot = home
    mug, table = h.node_index["mug"], h.node_index["coffee_table"]
    assert world.scene_graph()[mug] == h.node_index["kitchen_cabinet"]
    task = robot.submit("fetch", "mug", "coffee_table", task_id="7")
    assert task.status == TaskStatus.ACCEPTED
    now, poses = _run(world, robot, task)
    assert task.status == TaskStatus.DONE, task.reason
    assert [s for _, s, _ in task.history] == [TaskStatus.ACCEPTED, TaskStatus.RUNNING, TaskStatus.DONE]
    assert world.scene_graph()[mug] == table  # read back from physics, not bookkeeping
    # it drove there: consecutive poses are never further apart than speed * dt
    steps = [math.dist(a, b) for a, b in zip(poses, poses[1:])]
    assert max(steps) <= robot.c.speed * 0.5 + 1e-6 and sum(steps) > 3.0
    assert all(robot.grid.free(x, y) for x, y in poses)
    ret = robot.submit("return", "mug")  # back to where it was at the start of the day
    _run(world, robot, ret, now)
    assert ret.status == TaskStatus.DONE and world.scene_graph()[mug] == h.node_index["kitchen_cabinet"]


def test_pick_holds_the_object(home):
    h, world, robot = home
    task = robot.submit("pick", "novel")
    _run(world, robot, task)
    assert task.status == TaskStatus.DONE and world.scene_graph()[h.node_index["novel"]] == HELD
    other = robot.submit("fetch", "remote", "sofa")
    _run(world, robot, other)
    assert other.status == TaskStatus.FAILED and "holds novel" in other.reason


@pytest.mark.parametrize("kind,obj,dest,reason", [
    ("fetch", "unicorn", "sofa", "no object named 'unicorn'"),
    ("fetch", "sofa", "bed", "sofa cannot be moved"),
    ("fetch", "mug", "home", "home has no surface"),
    ("fetch", "mug", "atlantis", "no place named 'atlantis'"),
    ("fetch", "tooth_mug", "toothbrush", "cannot put tooth_mug on itself"),
    ("place", "mug", None, "needs a destination"),
    ("dance", "mug", None, "unknown task kind"),
])
def test_nonsense_tasks_fail_at_once_with_a_reason(home, kind, obj, dest, reason):
    _, _, robot = home
    task = robot.submit(kind, obj, dest)
    assert task.status == TaskStatus.FAILED and reason in task.reason


def test_unreachable_destination_fails_with_a_reason(home):
    h, world, robot = home
    porch = world.layout.rooms[h.node_index["outside"]]
    # a parcel left in the porch doorway: the robot's grid now has it as an obstacle
    x0, x1 = porch.door
    from sim_robot.layout import Box
    robot.grid = Grid(world.layout, robot.c.grid_resolution, robot.c.radius,
                      extra=[Box(x0 - 0.1, porch.box.y0 - 0.3, x1 + 0.1, porch.box.y0 + 0.3, 0, 1)])
    robot.reachable = robot.grid.reachable_from(robot.x, robot.y)
    task = robot.submit("fetch", "mug", "porch_bench")
    _run(world, robot, task)
    assert task.status == TaskStatus.FAILED and "porch_bench" in task.reason
    assert world.scene_graph()[h.node_index["mug"]] in (HELD, h.node_index["kitchen_cabinet"])


def test_the_resident_can_take_the_object_from_the_gripper(home):
    h, world, robot = home
    task = robot.submit("fetch", "remote", "sofa")
    now = 21600.0
    while h.node_index["remote"] not in world.held:
        robot.update(now, 0.5)
        now += 0.5
    robot.take_from_robot(h.node_index["remote"], now)
    world.move({h.node_index["remote"]: h.node_index["armchair"]}, now)
    world.step_physics(now + 3, 3.0)
    assert task.status == TaskStatus.FAILED and "resident took" in task.reason
    assert world.scene_graph()[h.node_index["remote"]] == h.node_index["armchair"]
