"""Observation → published prediction → robot task dispatched, through a real router on loopback.

`hearth router`, `hearth run predictor` (fitted at start on HOMER+ days) and `hearth run executor`
run as separate processes; this process plays the home: per household tick it publishes the label
of the tick that just ended and the scene graph of the tick (a recorded HOMER+ day, with the robot's
moves applied), and plays the robot (answers every task DONE at once). Figures, from just before the
scene graph is published:
  prediction   until the tick's Prediction arrives here (predictor decode + partial day + model + publish)
  task         until a RobotTask stamped with that tick arrives here, after the tick's prediction
               (i.e. dispatched on it: predictor → executor → robot)
  in-predictor the predictor's own latency_ns (scene graph arrival → prediction ready)

  .venv/bin/python benchmarks/bench_pipeline.py                      # lookup, 20 days of household A
  .venv/bin/python benchmarks/bench_pipeline.py --model markov --days 060,061 --plot latency.png
  .venv/bin/python benchmarks/bench_pipeline.py --model slatepro --train-days 5 --days 060,061,062 \
      --model-options '{"train_config": {"epochs": 1}}'    # inference cost of the neural model
  .venv/bin/python benchmarks/bench_pipeline.py --model slatepro --days 060,061,062 \
      --checkpoint hearth/model/checkpoints/slatepro_A.pt  # the shipped model, no fit
Target (issue 8): task ≤ 50 ms p99.
"""

from __future__ import annotations

import argparse
import statistics
import threading
import time
from pathlib import Path

import numpy as np

from hearth.bus import ZenohBus, keys
from hearth.data import load_days, load_household
from hearth.msgs import (ActivityObservation, Header, Prediction, Relation, RobotTask, SceneGraph, TaskState,
                         TaskStatus)
from hearth.runtime.processes import free_port, spawn_hearth, stop, wait_for_line
from services.predictor.logic import names_of, stamp_of

HOME = "bench"
FIRST_DAY = 30_000  # household day numbers of the replayed days (days since the epoch)


def pct(xs: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(xs), q)) if xs else float("nan")


def line(name: str, ms: list[float]) -> str:
    if not ms:
        return f"  {name:13s} no samples"
    return (f"  {name:13s} n={len(ms):4d}  median {statistics.median(ms):6.2f} ms  p99 {pct(ms, 99):6.2f} ms  "
            f"max {max(ms):6.2f} ms")


class Home:
    """Collects what comes back, keyed by the household stamp of the tick it answers."""

    def __init__(self):
        self.lock = threading.Lock()
        self.pred_at: dict[int, float] = {}
        self.pred_latency: dict[int, float] = {}
        self.tasks: list[tuple[float, RobotTask]] = []
        self.got_pred = threading.Condition(self.lock)

    def on_prediction(self, key: str, msg: Prediction) -> None:
        t = time.perf_counter()
        with self.lock:
            self.pred_at[msg.header.stamp_ns] = t
            self.pred_latency[msg.header.stamp_ns] = msg.latency_ns / 1e6
            self.got_pred.notify_all()

    def on_task(self, key: str, msg: RobotTask) -> None:
        t = time.perf_counter()
        with self.lock:
            self.tasks.append((t, msg))


def run(args) -> int:
    folder = Path(args.data) / f"household{args.household}"
    h = load_household(folder)
    days = load_days(folder, h, names=args.days.split(","))
    ep = f"tcp/127.0.0.1:{free_port()}"
    procs = []
    try:
        router = spawn_hearth(["router", "--config", "deploy/zenoh/hub.json5", "--listen", ep, "--no-connect"])
        procs.append(router)
        wait_for_line(router, "router ready", 20)
        common = ["--router", ep, "--home", HOME, "--scene-graph-source", "sim", "--log-level", "WARNING"]
        fit = (["--checkpoint", args.checkpoint] if args.checkpoint else
               ["--train-folder", str(folder), "--train-days", str(args.train_days)])
        pred = spawn_hearth(["run", "predictor", *common, "--household", str(folder), "--model", args.model, *fit,
                             "--model-options", args.model_options, "--log-level", "INFO"])
        procs.append(pred)
        wait_for_line(pred, f"model {args.model} installed", args.fit_timeout)
        ex = spawn_hearth(["run", "executor", *common, "--threshold", str(args.threshold), "--log-level", "INFO"])
        procs.append(ex)
        wait_for_line(ex, "executor ready", 30)
        for p in procs:  # nobody reads their pipes from here on: send them to /dev/null
            threading.Thread(target=lambda s=p.stdout: [None for _ in s], daemon=True).start()
        return measure(h, days, ep, args)
    finally:
        for p in reversed(procs):
            stop(p)


def measure(h, days, ep: str, args) -> int:
    home = Home()
    sent_at: dict[int, float] = {}
    with ZenohBus(HOME, "sim", router=ep) as bus:
        bus.subscribe(keys.prediction(HOME), Prediction, home.on_prediction)
        bus.subscribe(keys.robot_task(HOME), RobotTask, home.on_task)
        graphs = bus.publisher(keys.scene_graph(HOME, "sim"), SceneGraph)
        labels = bus.publisher(keys.activity_label(HOME), ActivityObservation)
        status = bus.publisher(keys.task_status(HOME), TaskStatus)
        if not (graphs.wait_for_subscribers(10) and labels.wait_for_subscribers(10)):
            raise RuntimeError("predictor/executor never subscribed")
        time.sleep(0.3)
        answered = 0
        for n, day in enumerate(days):
            world = day.location.copy()
            dayno = FIRST_DAY + n
            for k in range(h.n_ticks):
                stamp = stamp_of(h, dayno, k)
                if k:
                    labels.put(ActivityObservation(header=Header(stamp_ns=stamp_of(h, dayno, k - 1)),
                                                   label=h.activities[day.activity[k - 1]], tick=k - 1))
                msg = SceneGraph(header=Header(stamp_ns=stamp), relations=[
                    Relation(object=o, parent=p, confidence=1.0) for o, p in names_of(h, world[k]).items()
                    if o != "home"])
                time.sleep(args.gap)  # let the label land first, as a tick's label comes well before
                sent_at[stamp] = time.perf_counter()
                graphs.put(msg)
                with home.lock:
                    if 1 <= k <= h.n_ticks - 7:
                        home.got_pred.wait_for(lambda: stamp in home.pred_at, timeout=5)
                time.sleep(args.settle)
                with home.lock:
                    new, answered = home.tasks[answered:], len(home.tasks)
                for _, t in new:  # the robot: done at once, the world follows
                    status.put(TaskStatus(header=Header(stamp_ns=stamp + 1), task_id=t.task_id,
                                          state=TaskState.TASK_STATE_DONE, attempt=1))
                    world[k + 1:, h.node_index[t.object]] = h.node_index[t.destination]
        time.sleep(0.5)
    pred_ms = [(home.pred_at[s] - sent_at[s]) * 1e3 for s in home.pred_at if s in sent_at]
    task_ms, any_ms, per_tick = [], [], set()
    for t, task in home.tasks:
        s = task.header.stamp_ns
        if s in sent_at and s not in per_tick:  # the first task a tick's observation led to
            per_tick.add(s)
            any_ms.append((t - sent_at[s]) * 1e3)
            if s in home.pred_at and t >= home.pred_at[s]:  # ... after (on) the tick's prediction
                task_ms.append((t - sent_at[s]) * 1e3)
    n_ticks = sum(1 for s in sent_at)
    fitted = f"from {args.checkpoint}" if args.checkpoint else f"fitted on {args.train_days} days"
    print(f"pipeline latency, model {args.model} {fitted} of household {args.household}, "
          f"{len(days)} replayed days ({n_ticks} scene graphs), executor threshold {args.threshold}, "
          f"real router on loopback, 3 processes + this one")
    print(line("prediction", pred_ms))
    print(line("task", task_ms))
    print(line("task, any", any_ms) + "   (incl. tasks sent on the scene graph itself, e.g. returns)")
    print(line("in-predictor", list(home.pred_latency.values())))
    print(f"  tasks received: {len(home.tasks)} (the others were sent on task-done statuses)")
    if args.plot:
        plot_cdf(args.plot, {"prediction": pred_ms, "task (on a prediction)": task_ms,
                             "in-predictor (from its arrival there)": list(home.pred_latency.values())}, args)
    p99 = pct(task_ms, 99)
    ok = bool(task_ms) and p99 <= 50.0
    print(f"  target task p99 <= 50 ms: {'met' if ok else 'NOT met'} ({p99:.2f} ms)")
    return 0 if ok else 1


def plot_cdf(path: str, series: dict[str, list[float]], args) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for name, ms in series.items():
        if ms:
            xs = np.sort(ms)
            ax.plot(xs, np.arange(1, len(xs) + 1) / len(xs), label=f"{name} (n={len(xs)})")
    ax.axvline(50, color="grey", ls="--", lw=1, label="target p99 50 ms")
    ax.axhline(0.99, color="grey", ls=":", lw=1)
    ax.set_xscale("log")
    ax.set_xlabel("latency from scene graph published (ms)")
    ax.set_ylabel("fraction of ticks")
    ax.set_title(f"observation -> prediction -> task, {args.model}, real router on loopback")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"  plot: {path}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", default="../shared/homer_plus", help="HOMER+ folder with householdA/B/C")
    p.add_argument("--household", default="A", choices=["A", "B", "C"])
    p.add_argument("--model", default="lookup", help="predictor by registry name")
    p.add_argument("--model-options", default="{}",
                   help='model options (JSON), e.g. \'{"train_config": {"epochs": 1}}\' for a quick neural fit')
    p.add_argument("--train-days", type=int, default=45, help="days 000.. to fit on at predictor start")
    p.add_argument("--checkpoint", default="", help="load this fitted model instead (stot/slatepro, e.g. "
                                                     "hearth/model/checkpoints/slatepro_A.pt)")
    p.add_argument("--days", default=",".join(f"{d:03d}" for d in range(45, 65)),
                   help="comma-separated day names to replay (default 045..064: not fitted on)")
    p.add_argument("--threshold", type=float, default=0.3, help="executor threshold (lower = more tasks)")
    p.add_argument("--gap", type=float, default=0.005, help="seconds between a tick's label and its graph")
    p.add_argument("--settle", type=float, default=0.03, help="seconds after a tick's prediction before the next")
    p.add_argument("--fit-timeout", type=float, default=600, help="seconds to wait for the predictor's fit")
    p.add_argument("--plot", default="", help="write a latency CDF (PNG) here")
    return run(p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
