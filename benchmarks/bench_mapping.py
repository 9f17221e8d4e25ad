"""Mapping over a simulated day: relation accuracy, odometry error, processing time, degraded input.

Runs HomeSim (pybullet) for one household day with the room cameras (sim_robot/room_cameras.py)
and the robot driving fetch tasks all day (as an executor would keep it busy), feeds the mapping
logic exactly what the bus would carry (scans with the wheel pose, JPEG robot frames with their
odometry-frame pose, lossless room frames with their calibrated pose, what the gripper holds), and
scores against the simulator's ground truth at every 10-minute tick:

- relation accuracy: objects whose mapped parent is the true one / objects with a true parent
  (objects in the gripper are counted apart: the graph has no "held" parent);
- odometry: xy RMSE and max of the lidar pose against the true pose, at every scan;
- CPU time per sensor frame (scan, room frame, robot frame) on one core: median, p99, max.

  .venv/bin/python benchmarks/bench_mapping.py                          # householdA day 000, whole day
  .venv/bin/python benchmarks/bench_mapping.py --hours 2 --drop-frames 0.5 --blind dining_room_cupboard
  .venv/bin/python benchmarks/bench_mapping.py --lidar-dropout 9:00-9:30 --plot mapping.png
  .venv/bin/python benchmarks/bench_mapping.py --odometry-only          # a whole day of driving: odometry only
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from rich.progress import Progress

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from services.mapping.detection import Frame  # noqa: E402
from services.mapping.homemap import HomeMap  # noqa: E402
from services.mapping.logic import MappingLogic  # noqa: E402
from services.mapping.odometry import planar_points  # noqa: E402
from sim_robot.home_map import home_map  # noqa: E402
from sim_robot.room_cameras import RoomCameraConfig, ViewWatch, room_cameras  # noqa: E402
from sim_robot.sensors import CameraConfig, yaw_matrix  # noqa: E402
from sim_robot.sim import HomeSim, SimConfig  # noqa: E402
from sim_robot.world import HELD  # noqa: E402

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "homer_plus"


@dataclass
class Degrade:
    drop_frames: float = 0.0  # probability that a camera frame (room or robot) is lost
    blind: tuple[str, ...] = ()  # room cameras whose images are black ...
    blind_after_s: float = 0.0  # ... from this many household seconds into the run on
    lidar_dropout: tuple[float, float] | None = None  # household seconds with no scans (wheel only)
    seed: int = 0


@dataclass
class DayResult:
    ticks: int = 0
    correct: int = 0
    scored: int = 0
    held: int = 0
    unseen: int = 0  # objects with a true parent the map has never seen
    pose_err: list = field(default_factory=list)  # (stamp, dx, dy, dyaw) per scan
    per_tick: list = field(default_factory=list)  # (tick, accuracy, mean confidence, mean age s)
    wrong: list = field(default_factory=list)  # (tick, object, mapped, true)
    two_places: int = 0
    mapped_rows: dict = field(default_factory=dict)  # tick -> parent index of every node, from the mapped graph
    odometer_m: float = 0.0
    timings: dict = field(default_factory=dict)
    counts: dict = field(default_factory=dict)
    wall_s: float = 0.0

    @property
    def accuracy(self) -> float:
        return self.correct / max(self.scored, 1)

    def odometry_rmse(self) -> tuple[float, float]:
        e = np.asarray(self.pose_err)
        if not len(e):
            return float("nan"), float("nan")
        d = np.hypot(e[:, 1], e[:, 2])
        return float(np.sqrt((d ** 2).mean())), float(d.max())


def _jpeg(rgb: np.ndarray, quality: int = 90) -> np.ndarray:
    ok, buf = cv2.imencode(".jpg", rgb[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, quality])
    return cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1].copy()


def run_day(folder: Path, day: str, hours: float | None = None, drive: bool = True, degrade: Degrade | None = None,
            room_period_s: float = 600.0, robot_camera: bool = True, seed: int = 0, progress: bool = True,
            cameras: bool = True) -> DayResult:
    """cameras=False: odometry only (no room cameras, the robot's camera neither used nor rendered
    beyond a token 32x24 on arrivals), for a whole day of driving in minutes."""
    deg = degrade or Degrade()
    rng = np.random.default_rng([deg.seed, 7])
    res = DayResult()
    cfg = SimConfig(seed=seed)
    if not cameras:
        cfg.camera_period_s = cfg.parked_camera_period_s = 1e12
        cfg.camera = CameraConfig(width=32, height=24)
        robot_camera = False
    sim = HomeSim.from_folder(folder, day, cfg)
    try:
        h, w = sim.h, sim.world
        cams = room_cameras(w, RoomCameraConfig(period_s=room_period_s)) if cameras else []
        home = HomeMap.from_dict(home_map(w, sim.lidar.config.height, cams))
        logic = MappingLogic(home)
        cache = ViewWatch(w, lambda: (sim.robot.x, sim.robot.y, sim.robot.yaw), cams)
        recept = [i for i in range(h.n_nodes) if not h.nodes[i].movable and w.receptacle_ok(i) is None]
        movable = [int(i) for i in h.movable]
        end_s = sim.clock.end_seconds if hours is None else sim.clock.seconds + hours * 3600
        start_s = sim.clock.seconds
        t0 = time.perf_counter()
        with Progress(disable=not progress) as bar:
            job = bar.add_task(f"{h.name} day {day}", total=end_s - start_s)
            try:
                while not sim.done and sim.clock.seconds < end_s:
                    if drive and not sim.robot.busy:
                        sim.submit("fetch", h.nodes[int(rng.choice(movable))].name, h.nodes[int(rng.choice(recept))].name)
                    out = sim.step()
                    now = out.stamp_s
                    od = out.odometry
                    wheel = (od.x, od.y, od.yaw)
                    logic.on_holding(h.nodes[sim.robot.holding].name if sim.robot.holding is not None else "", now)
                    if out.scan is not None:
                        s = out.scan
                        if deg.lidar_dropout and deg.lidar_dropout[0] <= now < deg.lidar_dropout[1]:
                            pose = logic.on_wheel(wheel, now)
                        else:
                            pts = planar_points(s.ranges[0], -math.pi, 2 * math.pi / s.ranges.shape[1])
                            pose = logic.on_scan(pts, wheel, now)
                        tx, ty, tyaw = s.pose_truth
                        res.pose_err.append((now, pose.x - tx, pose.y - ty, (pose.yaw - tyaw + math.pi) % (2 * math.pi) - math.pi))
                    if out.frame is not None and robot_camera and rng.random() >= deg.drop_frames:
                        f = out.frame
                        K = (f.intrinsics.fx, f.intrinsics.fy, f.intrinsics.cx, f.intrinsics.cy)
                        T_odom_cam = yaw_matrix(*wheel) @ f.T_base_cam  # what the robot reports
                        logic.on_camera(Frame(_jpeg(f.rgb), f.depth, K, T_odom_cam, lossy=True), now, robot=True)
                    if cams and (now - start_s + 30.0) % room_period_s < sim.c.step_s - 1e-9:  # 30 s before each tick
                        for cam in cams:
                            if rng.random() < deg.drop_frames:
                                continue
                            f, _ = cache.capture(cam, now)  # the same pixels as a repeat on the bus
                            blind = cam.name in deg.blind and now - start_s >= deg.blind_after_s
                            rgb = np.zeros_like(f.rgb) if blind else f.rgb
                            K = (f.intrinsics.fx, f.intrinsics.fy, f.intrinsics.cx, f.intrinsics.cy)
                            logic.on_camera(Frame(rgb, f.depth, K, cam.T_world_cam), now)
                    if out.truth is not None and cams:
                        _score(res, logic, h, out.truth, now)
                    bar.update(job, completed=now - start_s)
            except KeyboardInterrupt:  # stopped early (Ctrl-C, SIGTERM): report what was scored
                res.counts["stopped_at_s"] = sim.clock.seconds
        res.counts["renders"], res.counts["renders_reused"] = cache.renders, cache.reuses
        res.wall_s = time.perf_counter() - t0
        res.odometer_m = sim.robot.odometer
        res.timings = {k: v for k, v in logic.timings.items()}
        res.counts = {**dict(logic.take_counts()), **res.counts}
    finally:
        sim.close()
    return res


def _score(res: DayResult, logic: MappingLogic, h, truth, now: float) -> None:
    graph = logic.graph(now)
    mapped = {}
    for r in graph:
        if r.object in mapped:
            res.two_places += 1
        mapped[r.object] = r
    ok = n = 0
    confs, ages = [], []
    for i in h.movable:
        i = int(i)
        p = int(truth.parents[i])
        name = h.nodes[i].name
        if p == HELD:
            res.held += 1
            continue
        if p < 0:
            continue
        n += 1
        r = mapped.get(name)
        if r is None:
            res.unseen += 1
        elif r.parent == h.nodes[p].name:
            ok += 1
        else:
            res.wrong.append((truth.tick, name, r.parent, h.nodes[p].name))
        if r is not None:
            confs.append(r.confidence)
            ages.append(now - r.last_seen_s)
    row = np.array(truth.parents, dtype=np.int64)  # fixed nodes: fixed parents; objects: overwritten below
    prev = res.mapped_rows.get(truth.tick - 1)
    for i in h.movable:
        r = mapped.get(h.nodes[int(i)].name)
        row[int(i)] = h.node_index[r.parent] if r is not None else (prev[int(i)] if prev is not None else row[int(i)])
    res.mapped_rows[truth.tick] = row
    res.ticks += 1
    res.correct += ok
    res.scored += n
    res.per_tick.append((truth.tick, ok / max(n, 1), float(np.mean(confs)) if confs else 0.0,
                         float(np.mean(ages)) if ages else 0.0))


def in_the_loop(folder: Path, day_name: str, res: DayResult, model: str = "lookup", seed: int = 0) -> dict:
    """30-minute F1 of `model` (trained on days 000-059 with true graphs) on this day, fed the true
    graphs versus the mapped ones; scored against the true day either way. Tick 0 (before the first
    camera round) is taken from the true day."""
    from hearth.data import Day, load_days, load_household
    from hearth.eval.metrics import count, f1, ground_truth, reference_ticks
    from hearth.eval.protocol import HEADLINE_WINDOW
    from hearth.eval.tuning import fit_tuned

    h = load_household(folder)
    days = load_days(folder, h)
    true = next(d for d in days if d.name == day_name)
    loc = np.array(true.location)
    for k, row in res.mapped_rows.items():
        if 0 < k < true.n_ticks:
            loc[k] = row
    mapped = Day(true.name, true.minutes, true.activity, loc)
    tuned = fit_tuned(model, h, [d for d in days if d.name < "060"], 100, seed)
    refs = reference_ticks(true.n_ticks)
    truth = ground_truth(h, true, refs)
    out = {}
    for tag, d in (("truth", true), ("mapped", mapped)):
        rel = tuned.predictor.predict_day(h, d, refs)
        out[tag] = float(f1(count(tuned.predictor.decide(rel), rel.dest, truth))[HEADLINE_WINDOW - 1])
    out["ratio"] = out["mapped"] / out["truth"] if out["truth"] else float("nan")
    out["rows_differing"] = int((loc[:, h.movable] != np.asarray(true.location)[:, h.movable]).sum())
    print(f"in the loop ({model}, day {day_name}): F1@30min on true graphs {out['truth']:.4f}, on mapped graphs "
          f"{out['mapped']:.4f}, ratio {out['ratio']:.3f} ({out['rows_differing']} object-ticks differ from the day's rows)")
    return out


def _stats(v) -> str:
    a = 1000 * np.asarray(v)
    return f"median {np.median(a):.1f} ms, p99 {np.percentile(a, 99):.1f} ms, max {a.max():.1f} ms (n={len(a)})" if len(a) else "none"


def report(res: DayResult) -> dict:
    rmse, mx = res.odometry_rmse()
    e = np.asarray(res.pose_err)
    yaw = float(np.degrees(np.sqrt((e[:, 3] ** 2).mean()))) if len(e) else float("nan")
    if res.ticks:
        print(f"relation accuracy {res.accuracy:.4f} ({res.correct}/{res.scored} object-ticks over {res.ticks} ticks; "
              f"{res.held} held, {res.unseen} never seen), objects in two places: {res.two_places}")
    hours = (e[-1, 0] - e[0, 0]) / 3600.0 if len(e) else 0.0
    print(f"odometry xy RMSE {100 * rmse:.2f} cm, max {100 * mx:.2f} cm, yaw RMSE {yaw:.2f} deg over "
          f"{res.odometer_m / 1000:.2f} km driven in {hours:.1f} household hours ({len(e)} scans)")
    for k, v in res.timings.items():
        print(f"time per {k}: {_stats(v)}")
    if res.wrong:
        print("wrong relations (first 10):", res.wrong[:10])
    print(f"counts: {res.counts}; wall {res.wall_s:.0f} s")
    return {"accuracy": res.accuracy, "correct": res.correct, "scored": res.scored, "held": res.held,
            "unseen": res.unseen, "two_places": res.two_places, "odometry_rmse_m": rmse, "odometry_max_m": mx,
            "yaw_rmse_deg": yaw, "odometer_m": res.odometer_m,
            "timing_ms": {k: {"median": 1000 * float(np.median(v)), "p99": 1000 * float(np.percentile(v, 99)),
                              "max": 1000 * float(np.max(v))} for k, v in res.timings.items() if len(v)},
            "per_tick": res.per_tick, "counts": res.counts}


def plot(res: DayResult, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = np.asarray(res.per_tick)
    fig, ax = plt.subplots(3 if len(t) else 1, 1, figsize=(9, 8 if len(t) else 3), squeeze=False)
    ax = ax[:, 0]
    if len(t):  # relations were scored (not --odometry-only)
        ax[0].plot(t[:, 0], t[:, 1], label="relation accuracy")
        ax[0].plot(t[:, 0], t[:, 2], label="mean confidence")
        ax[0].set_xlabel("tick")
        ax[0].legend()
        ax[1].plot(t[:, 0], t[:, 3] / 60.0)
        ax[1].set_ylabel("mean age (min)")
    e = np.asarray(res.pose_err)
    ax[-1].plot((e[:, 0] - e[0, 0]) / 3600.0, 100 * np.hypot(e[:, 1], e[:, 2]), lw=0.5)
    ax[-1].set_xlabel("hours")
    ax[-1].set_ylabel("xy error (cm)")
    fig.tight_layout()
    fig.savefig(path)
    print(f"plot: {path}")


def _stop(*_) -> None:
    raise KeyboardInterrupt  # SIGTERM: report the ticks scored so far


def _hhmm(s: str) -> float:
    h, m = s.split(":")
    return int(h) * 3600 + int(m) * 60


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--household", default="A")
    ap.add_argument("--day", default="000")
    ap.add_argument("--hours", type=float, help="stop after this many household hours (default: the whole day)")
    ap.add_argument("--no-drive", action="store_true", help="leave the robot parked")
    ap.add_argument("--no-robot-camera", action="store_true")
    ap.add_argument("--odometry-only", action="store_true",
                    help="no cameras at all: lidar + wheel odometry only (a whole day of driving in minutes)")
    ap.add_argument("--room-period", type=float, default=600.0, help="household seconds between room-camera rounds")
    ap.add_argument("--drop-frames", type=float, default=0.0, help="probability a camera frame is lost")
    ap.add_argument("--blind", nargs="*", default=[], help="room cameras that see black all day")
    ap.add_argument("--blind-after", type=float, default=0.0, help="household minutes into the run before --blind starts")
    ap.add_argument("--lidar-dropout", help="HH:MM-HH:MM with no scans")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--in-the-loop", metavar="MODEL",
                    help="also score MODEL's F1 on mapped vs true graphs (use a held-out day, e.g. 060)")
    ap.add_argument("--json", type=Path, help="write the figures as JSON")
    ap.add_argument("--plot", type=Path, help="PNG of accuracy, confidence, age and pose error over the day")
    a = ap.parse_args(argv)
    signal.signal(signal.SIGTERM, _stop)
    folder = a.data / f"household{a.household}"
    if not (folder / "household.json").exists():
        ap.error(f"no household at {folder}")
    drop = tuple(_hhmm(x) for x in a.lidar_dropout.split("-")) if a.lidar_dropout else None
    degrade = Degrade(drop_frames=a.drop_frames, blind=tuple(a.blind), blind_after_s=60.0 * a.blind_after,
                      lidar_dropout=drop, seed=a.seed)
    res = run_day(folder, a.day, a.hours, not a.no_drive, degrade,
                  a.room_period, not a.no_robot_camera, a.seed, cameras=not a.odometry_only)
    out = report(res)
    if a.in_the_loop:
        out["in_the_loop"] = in_the_loop(folder, a.day, res, a.in_the_loop, a.seed)
    if a.json:
        a.json.write_text(json.dumps(out, indent=1))
    if a.plot:
        plot(res, a.plot)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
