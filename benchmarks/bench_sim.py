"""How fast the simulated home lives a whole day (06:00-24:00) with the robot working and sensing.

    .venv/bin/python benchmarks/bench_sim.py                       # built-in household, generated day
    .venv/bin/python benchmarks/bench_sim.py --household ../shared/homer_plus/householdA --day 003
    .venv/bin/python benchmarks/bench_sim.py --sense-every-step    # lidar + camera at every step
    .venv/bin/python benchmarks/bench_sim.py --hours 2 --check-determinism

Workload: the resident lives the day; every --tasks-every minutes, if the robot is idle, it is sent
to fetch the next object (a seeded cycle over the movable ones) to a random place and, once done,
to return it: about what an eager executor asks for. Prints wall time, household time simulated,
counts (steps, scans, frames, labels, moves, tasks) and where the wall time went. Target (issue 6):
a whole day in <= 2 minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hearth.data import load_days, load_household  # noqa: E402
from hearth.data.generator import RoutineGenerator, load_definition  # noqa: E402
from sim_robot.robot import TaskStatus  # noqa: E402
from sim_robot.sim import HomeSim, SimConfig  # noqa: E402


def build(args) -> HomeSim:
    cfg = SimConfig(seed=args.seed, step_s=args.step)
    cfg.camera.segmentation = not args.no_segmentation
    if args.sense_every_step:
        cfg.lidar_period_s = cfg.camera_period_s = cfg.parked_lidar_period_s = cfg.parked_camera_period_s = args.step
    if args.household:
        h = load_household(args.household)
        day = load_days(args.household, h, [args.day])[0]
    else:
        d = load_definition()
        h, day = d.household, RoutineGenerator(d, seed=args.seed).day(int(args.day)).day
    return HomeSim(h, day, cfg)


def run(args, hours: float | None = None) -> tuple[HomeSim, float, dict]:
    sim = build(args)
    h = sim.h
    rng = np.random.default_rng(args.seed)
    objects = [h.nodes[i].name for i in rng.permutation(h.movable)]
    places = [h.nodes[n].name for n, p in sim.world.layout.pieces.items() if p.spec.kind != "flat"]
    end = sim.clock.end_seconds if hours is None else sim.clock.seconds + hours * 3600
    next_task, k, pending_return = sim.clock.seconds, 0, None
    t0, c0 = time.perf_counter(), time.process_time()
    while not sim.done and sim.clock.seconds < end:
        now = sim.clock.seconds
        if not sim.robot.busy:
            if pending_return is not None:
                sim.submit("return", pending_return)
                pending_return = None
            elif args.tasks_every > 0 and now >= next_task:
                obj = objects[k % len(objects)]
                k += 1
                sim.submit("fetch", obj, places[int(rng.integers(len(places)))])
                pending_return = obj
                next_task = now + args.tasks_every * 60
        sim.step()
    wall = time.perf_counter() - t0
    summary_cpu = time.process_time() - c0
    tasks = list(sim.robot.tasks.values())
    summary = {"done": sum(t.status == TaskStatus.DONE for t in tasks),
               "failed": sum(t.status == TaskStatus.FAILED for t in tasks),
               "reasons": sorted({t.reason for t in tasks if t.status == TaskStatus.FAILED}),
               "cpu": summary_cpu}
    return sim, wall, summary


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--household", type=Path, help="HOMER+-format household folder (default: built-in, generated day)")
    p.add_argument("--day", default="000", help="day name (folder) or index (built-in)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--step", type=float, default=1.0, help="household seconds per step (default 1)")
    p.add_argument("--tasks-every", type=float, default=20.0, help="minutes between fetch tasks (0: none)")
    p.add_argument("--sense-every-step", action="store_true", help="lidar and camera at every step")
    p.add_argument("--no-segmentation", action="store_true", help="camera without the body-id image (as the bridge runs)")
    p.add_argument("--hours", type=float, default=None, help="simulate only this many hours from 06:00")
    p.add_argument("--check-determinism", action="store_true", help="run twice and compare the results")
    args = p.parse_args(argv)

    sim, wall, summary = run(args, args.hours)
    simulated = sim.clock.seconds - sim.h.start_minute * 60
    n = sim.counts
    print(f"household {sim.h.name} day {sim.day.name}: {simulated / 3600:.1f} h simulated in {wall:.1f} s wall "
          f"({simulated / wall:.0f}x real time), {summary['cpu']:.1f} s CPU (the wall time on an idle core); "
          f"target: 18 h in <= 120 s; load average now {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"  steps {n['steps']}  scans {n['scans']}  frames {n['frames']}  raw labels {n['labels']}  "
          f"resident moves {n['moves']}  physics steps {sim.world.physics_steps}")
    print(f"  tasks done {summary['done']}  failed {summary['failed']}  driven {sim.robot.odometer:.0f} m"
          + (f"  reasons: {summary['reasons']}" if summary["reasons"] else ""))
    spent = ", ".join(f"{k} {v:.1f} s" for k, v in sim.timing.items())
    print(f"  wall time by part: {spent}; per scan {1e3 * sim.timing['lidar'] / max(n['scans'], 1):.1f} ms, "
          f"per frame {1e3 * sim.timing['camera'] / max(n['frames'], 1):.1f} ms")
    graph = sim.world.scene_graph()
    sim.close()
    if args.check_determinism:
        sim2, _, _ = run(args, args.hours)
        same = np.array_equal(graph, sim2.world.scene_graph()) and (sim.odom.x, sim.odom.y) == (sim2.odom.x, sim2.odom.y)
        sim2.close()
        print(f"  deterministic (same scene graph and odometry on a second run): {same}")
        return 0 if same else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
