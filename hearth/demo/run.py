"""The whole system on one machine: router, services and simulated home as separate processes, an
observation phase, assistance days, and the report (hearth/demo/report.py) read from the recording.

    opts = DemoOptions(household="builtin", observe_days=30, assist_days=1)
    code = run_demo(opts, Console())

Order: router → recorder (first, so it keeps everything) → activity, predictor, executor (and the
optional services that exist) → observation days replayed onto the bus → the predictor fits →
each assistance day: `hearth run sim` for that day, until 24:00 → everything stopped (recorder and
router last) → report, plots, report.json.
"""

from __future__ import annotations

import datetime as dt
import json
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

from hearth.runtime import registry
from hearth.runtime.processes import free_port
from hearth.runtime.service import resolve_path

from . import scenario as scenario_mod
from .supervisor import Supervisor

CORE = ("activity", "predictor", "executor")  # the services the demo cannot run without
OPTIONAL = ("dialogue",)  # started when it exists (issue 5); mapping (issue 7) only when asked for (--mapping)
HOME = "demo"


@dataclass
class DemoOptions:
    household: str = "builtin"
    observe_days: int = 30
    assist_days: int = 1
    speed: float = 0.0  # household seconds per wall second in the simulator; 0 = as fast as it computes
    model: str = "lookup"
    model_options: dict = field(default_factory=dict)
    checkpoint: str = ""
    threshold: float = 0.5  # executor's fetch threshold
    lead_window: int = 3  # executor: act on moves predicted within this many ticks (see bench_demo / README)
    questions: dict = field(default_factory=lambda: {"daily_budget": 20})  # hearth.queries QueryConfig options
    seed: int = 0
    out: str = "demo_out"
    data: str = "../shared/homer_plus"
    kills: list[tuple[str, int]] = field(default_factory=list)  # (service, minute of day) on assistance day 1
    optional: tuple[str, ...] = OPTIONAL  # optional services to start when they exist
    camera: bool = False  # sim camera frames (only mapping uses them)
    room_cameras: bool = False  # sim room-camera frames, changed views only (mapping's main input)
    fit_timeout_s: float = 600.0
    day_timeout_s: float = 1800.0
    plots: bool = True


class DemoInterrupted(Exception):
    """Ctrl-C or SIGTERM: stop everything cleanly."""


_received: dict[str, str | None] = {"signal": None}  # the stop signal of the running demo, if one came


def _raise_interrupt(signum, frame):
    _received["signal"] = signal.Signals(signum).name
    raise DemoInterrupted(_received["signal"])


def _check_interrupt() -> None:
    """Raise a stop signal again at a point of our own: the handler's exception is lost when the
    signal lands while a library runs Python code for us (a callback whose errors it swallows)."""
    if _received["signal"] is not None:
        raise DemoInterrupted(_received["signal"])


def run_demo(opts: DemoOptions, console: Console) -> int:
    from hearth.bus import ZenohBus

    from .monitor import Monitor
    from .observe import DayReplay, ReplayConfig

    t_start = time.monotonic()
    run_dir = _run_dir(Path(opts.out).resolve())
    try:
        scen = scenario_mod.build(opts.household, opts.observe_days, opts.assist_days, seed=opts.seed,
                                  data_root=resolve_path(opts.data), out=run_dir)
    except scenario_mod.ScenarioError:
        shutil.rmtree(run_dir, ignore_errors=True)
        raise
    _link_latest(run_dir)
    present = set(registry.available())
    missing = [s for s in ("recorder", *CORE, "sim") if s not in present]
    if missing:
        console.print(f"[red]hearth demo: services missing from services/: {missing}")
        return 2
    optional = [s for s in opts.optional if s in present]
    console.print(f"[bold]Hearth demo[/]: household {scen.name} ({scen.household.n_nodes} nodes, "
                  f"{len(scen.household.movable)} movable objects), observe {len(scen.observe)} days, "
                  f"assist {len(scen.assist)}; model {opts.model}; output {run_dir}")
    if "mapping" not in optional:
        console.print("  scene graphs: the simulator's ground truth (sim/scene_graph; --mapping for the mapping service's)")
    if "dialogue" not in optional:
        console.print("  questions: none (no dialogue service)")

    sup = Supervisor(run_dir / "logs")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    _received["signal"] = None
    old_term = signal.signal(signal.SIGTERM, _raise_interrupt)
    old_int = signal.signal(signal.SIGINT, _raise_interrupt)
    state = {"phase": "starting", "interrupted": False, "bus_published": 0, "bus_pid_start": time.time()}
    timing: dict[str, float] = {}
    bus = monitor = None
    try:
        sup.start("router", ["router", "--config", str(resolve_path("deploy/zenoh/hub.json5")), "--listen", endpoint,
                             "--no-connect"],
                  restart=False)
        sup.wait_for_log("router", "router ready", 30)
        common = ["--router", endpoint, "--home", HOME, "--health-period-s", "0.5"]
        services = _service_args(opts, scen, run_dir, optional)
        for name, args in services.items():
            sup.start(name, ["run", name, *common, *args])
        bus = ZenohBus(HOME, "demo", router=endpoint, config_file=resolve_path("deploy/zenoh/client.json5"))
        monitor = Monitor(bus, HOME)
        with console.status("starting services: " + ", ".join(services)):
            _wait_alive(sup, monitor, list(services), 120)
        timing["startup_s"] = time.monotonic() - t_start
        console.print(f"  up: router {endpoint}, {', '.join(services)} ({timing['startup_s']:.1f} s)")

        # -- observation ------------------------------------------------------------------------
        state["phase"] = "observing"
        replay = DayReplay(bus, HOME, scen.household, monitor, ReplayConfig(
            seed=opts.seed, graph_source="mapping" if "mapping" in optional else "sim"))
        if not replay.wait_for_subscribers(20):
            raise RuntimeError("the services' subscriptions never reached the demo's session")
        t0 = time.monotonic()
        observe = not opts.checkpoint
        with _progress(console) as prog:
            if observe:
                task = prog.add_task("observing", total=len(scen.observe) * scen.household.n_ticks)
                for i, day in enumerate(scen.observe):
                    prog.update(task, description=f"observing {day.label} [{i + 1}/{len(scen.observe)}]")
                    replay.play(day, on_tick=lambda k: (prog.advance(task), _poll(sup, console)))
            fit = prog.add_task(f"predictor: fitting {opts.model}" if observe else "predictor: loading checkpoint",
                                total=None)
            deadline = time.monotonic() + opts.fit_timeout_s
            while not monitor.phase("predictor").startswith("assisting"):
                if time.monotonic() > deadline:
                    raise RuntimeError(f"the predictor did not finish fitting within {opts.fit_timeout_s:g} s "
                                       f"(state: {monitor.phase('predictor')!r}); see {sup.log_path('predictor')}")
                _poll(sup, console)
                time.sleep(0.2)
            prog.update(fit, total=1, completed=1, description=f"predictor: {monitor.phase('predictor')}")
        timing["observe_and_fit_s"] = time.monotonic() - t0
        if replay.late_labels:
            console.print(f"  [yellow]{replay.late_labels} observed ticks had no activity label within "
                          f"{replay.c.label_timeout_s:g} s")

        # -- assistance -------------------------------------------------------------------------
        state["phase"] = "assisting"
        for i, day in enumerate(scen.assist):
            t0 = time.monotonic()
            _live_day(opts, scen, day, i, sup, monitor, common, console)
            timing[f"assist_{day.day.name}_s"] = time.monotonic() - t0
            live = monitor.snapshot()
            console.print(f"  {day.label}: {live.predictions.get(day.epoch_day, 0)} predictions; robot so far: "
                          + ", ".join(f"{k} {v}" for k, v in sorted(live.states.items())))
        state["phase"] = "done"
    except DemoInterrupted as e:
        state["interrupted"] = True
        console.print(f"[yellow]interrupted ({e}): stopping everything")
    except KeyboardInterrupt:
        state["interrupted"] = True
        console.print("[yellow]interrupted: stopping everything")
    except (RuntimeError, scenario_mod.ScenarioError) as e:
        console.print(f"[red]hearth demo: {e}")
        state["error"] = str(e)
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not cut the clean stop short
        try:
            codes = _shutdown(sup, bus, state)
        finally:
            signal.signal(signal.SIGINT, old_int)
            signal.signal(signal.SIGTERM, old_term)
    timing["total_s"] = time.monotonic() - t_start
    bad_exit = {n: c for n, c in codes.items() if c not in (0, "never started")}
    if bad_exit:
        console.print(f"[yellow]exit codes: {bad_exit}")
    if state["interrupted"] or "error" in state:
        console.print(f"logs: {run_dir / 'logs'}; recordings: {run_dir / 'recordings'}")
        return 130 if state["interrupted"] else 1
    from .summary import write_report

    ok = write_report(console, run_dir, scen, opts, sup, monitor, state, timing)
    return 0 if ok and not bad_exit else 1


def _run_dir(out: Path) -> Path:
    """A fresh folder per run: old state or recordings must not leak into this one."""
    stamp = dt.datetime.now(dt.timezone.utc).strftime("%Y%m%d-%H%M%S")
    run = out / stamp
    n = 1
    while run.exists():
        n += 1
        run = out / f"{stamp}-{n}"
    run.mkdir(parents=True)
    return run


def _link_latest(run: Path) -> None:
    latest = run.parent / "latest"
    try:
        if latest.is_symlink() or latest.exists():
            latest.unlink()
        latest.symlink_to(run.name)
    except OSError:  # a file system without symlinks: the printed path is enough
        pass


def _service_args(opts: DemoOptions, scen, run_dir: Path, optional: list[str]) -> dict[str, list[str]]:
    household = str(scen.household_dir)
    graphs = "mapping" if "mapping" in optional else "sim"
    models = {"predictor": opts.model}
    predictor = ["--household", household, "--model", opts.model, "--observe-days", str(len(scen.observe)),
                 "--val-days", "1", "--scene-graph-source", graphs, "--state-dir", str(run_dir / "state" / "predictor")]
    if opts.model_options:
        predictor += ["--model-options", json.dumps(opts.model_options)]
    if opts.checkpoint:
        predictor += ["--checkpoint", opts.checkpoint]
    out = {
        "recorder": ["--out-dir", str(run_dir / "recordings"), "--models", json.dumps(models)],
        "activity": ["--household", household],
        "predictor": predictor,
        "executor": ["--scene-graph-source", graphs, "--threshold", str(opts.threshold),
                     "--lead-window", str(opts.lead_window),
                     "--state-dir", str(run_dir / "state" / "executor")],
    }
    if "dialogue" in optional:  # the predictor asks when a question is worth it; the simulated resident answers
        out["dialogue"] = ["--household", household, "--answerer", "resident"]
        predictor += ["--questions", json.dumps(opts.questions)]
    if "mapping" in optional:  # the known map of the home (no object positions), as a survey would give it
        home_map = run_dir / "home_map.json"
        subprocess.run([sys.executable, "-m", "sim_robot.home_map", household, str(home_map)], check=True,
                       stdout=subprocess.DEVNULL)
        out["mapping"] = ["--map", str(home_map)]
    for name in optional:
        out.setdefault(name, [])
    return out


def _progress(console: Console) -> Progress:
    return Progress(SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
                    console=console)


def _poll(sup: Supervisor, console: Console) -> None:
    _check_interrupt()
    for name in sup.poll():
        console.print(f"  [yellow]{name} had stopped: restarted (pid {sup.children[name].pid})")


def _wait_alive(sup: Supervisor, monitor, names: list[str], timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while True:
        _check_interrupt()
        alive = monitor.alive()
        if set(names) <= alive:
            return
        for n in names:
            child = sup.children[n]
            if not child.running():
                raise RuntimeError(f"{n} exited with {child.proc.returncode} while starting; "
                                   f"{sup.log_path(n)}:\n{sup.tail(n)}")
        if time.monotonic() > deadline:
            raise RuntimeError(f"not alive after {timeout:g} s: {sorted(set(names) - alive)}")
        time.sleep(0.2)


def _live_day(opts: DemoOptions, scen, day, index: int, sup: Supervisor, monitor, common: list[str],
              console: Console) -> None:
    """One assistance day in the simulator, to its last tick; kill/restart faults on the first day."""
    last = scen.household.n_ticks - 1
    args = ["run", "sim", *common, "--household", scen.sim_household, "--day", day.sim_day, "--seed",
            str(opts.seed), "--date", day.date, "--speed", str(opts.speed), "--camera", str(opts.camera).lower(),
            "--room-cameras", str(opts.room_cameras).lower(), "--start-delay-s", "1.0"]
    sup.start("sim", args, restart=False)
    kills = sorted(opts.kills, key=lambda k: k[1]) if index == 0 else []
    start_min = scen.household.start_minute
    deadline = time.monotonic() + opts.day_timeout_s
    with _progress(console) as prog:
        task = prog.add_task(f"living {day.label}", total=last)
        while True:
            live = monitor.snapshot()
            on_day = live.day == day.day.name and live.minute_ns // (1440 * 60_000_000_000) in (
                day.epoch_day, day.epoch_day + 1)
            tick = live.tick if on_day else -1
            minute = start_min + 10 * max(tick, 0)
            done = sum(v for k, v in live.states.items() if k.endswith("done"))
            prog.update(task, completed=max(tick, 0),
                        description=f"living {day.label} {minute // 60:02d}:{minute % 60:02d} | predictions "
                                    f"{live.predictions.get(day.epoch_day, 0)} | tasks {sum(live.tasks.values())} "
                                    f"sent, {done} done")
            while kills and on_day and minute >= kills[0][1]:
                name, _ = kills.pop(0)
                sup.kill(name)
                prog.console.print(f"  [yellow]fault injection: {name} killed (SIGKILL) at "
                                   f"{minute // 60:02d}:{minute % 60:02d}")
            _poll(sup, prog.console)
            if tick >= last:
                break
            if not sup.children["sim"].running():
                raise RuntimeError(f"the simulator exited with {sup.children['sim'].proc.returncode} during "
                                   f"{day.label}; {sup.log_path('sim')}:\n{sup.tail('sim')}")
            if time.monotonic() > deadline:
                raise RuntimeError(f"{day.label} did not finish within {opts.day_timeout_s:g} s")
            time.sleep(0.2)
    time.sleep(1.0)  # the last tick's predictions, tasks and statuses
    _poll(sup, console)
    sup.stop("sim")


def _shutdown(sup: Supervisor, bus, state: dict) -> dict[str, int | str]:
    """Everything but the recorder and the router first, so the recorder keeps their last health."""
    order = [n for n in ("sim", "mapping", "dialogue", "executor", "predictor", "activity") if n in sup.children]
    order += [n for n in reversed(list(sup.children)) if n not in order and n not in ("recorder", "router")]
    codes = sup.stop_many(order)
    if bus is not None:
        state["bus_published"] = bus.stats.snapshot()["published"]
    if "recorder" in sup.children:
        codes["recorder"] = sup.stop("recorder")
    time.sleep(0.3)  # the recorder's STOPPING health reaches the demo's monitor
    if bus is not None:
        bus.close()
    if "router" in sup.children:
        codes["router"] = sup.stop("router")
    return codes
