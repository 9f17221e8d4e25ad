"""Hub and cloud predictor: how long a new cloud checkpoint takes to be used on the hub, and the
per-tick latency of cloud inference against the hub's own.

    .venv/bin/python benchmarks/bench_cloud_predictor.py                 # both parts, secured configs
    .venv/bin/python benchmarks/bench_cloud_predictor.py --swaps 6 --poll-s 1 --ticks 60

Everything runs as deployed, on loopback: the cloud router and the hub router of deploy/new_home.py
(mutual TLS link, passwords, access control), `hearth run predictor` on the hub, and this process
standing for the home (sim and activity logins publish a scene graph and a label per tick, the
monitor login hears the predictions).

1. Shipping: this process also stands for the cloud predictor (its certificate), offering a new
   checkpoint every few seconds, alternating two models so each is a new one (lookup / markov,
   tens of kB, the first offered differs from the hub's own lookup; then --neural's shipped checkpoint / markov: ~2 MB). Figures: made → installed on the hub (the hub's
   `checkpoint_lag_ms`) and made → the first prediction with it at the monitor (ticks at --tick-hz).
   The poll period (--poll-s) bounds the wait; the rest is transfer + checks + swap.
2. Inference: a real cloud predictor (`serve_cloud`, lookup) and a hub predictor with
   `inference: cloud`; scene graph published → Prediction received at the monitor, with the cloud
   answering, then with the cloud predictor stopped (every tick predicted on the hub).
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hearth.bus import ZenohBus, keys  # noqa: E402
from hearth.data import load_days, load_household  # noqa: E402
from hearth.model import build  # noqa: E402
from hearth.msgs import ActivityObservation, Header, Prediction, Relation, SceneGraph, ServiceHealth  # noqa: E402
from hearth.msgs.v1.prediction_pb2 import ModelCheckpoint  # noqa: E402
from hearth.runtime.processes import free_port  # noqa: E402
from services.predictor import cloud as link  # noqa: E402
from services.predictor import shipping  # noqa: E402
from services.predictor.logic import TrainJob, names_of, stamp_of  # noqa: E402

HOMER_A = REPO.parent / "shared" / "homer_plus" / "householdA"
HOME = "bench"


class Proc:
    """A `hearth` child with its output in a file (so nothing blocks on a full pipe)."""

    def __init__(self, args: list[str], log: Path):
        self.log = log
        self.proc = subprocess.Popen([sys.executable, "-m", "hearth.cli", *args], stdout=open(log, "w"),
                                     stderr=subprocess.STDOUT)

    def wait_for(self, text: str, timeout: float = 90) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if text in self.log.read_text():
                return
            if self.proc.poll() is not None:
                break
            time.sleep(0.1)
        raise RuntimeError(f"{self.log.name}: no {text!r}:\n{self.log.read_text()[-2000:]}")

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()


class Home:
    def __init__(self, secrets: Path, hub_ep: str):
        def login(user):
            return ZenohBus(HOME, user, router=hub_ep, config_file=secrets / HOME / "clients" / f"{user}.json5")

        self.h = load_household(HOMER_A)
        self.days = load_days(HOMER_A, self.h, names=["061", "062"])
        self.sim, self.activity, self.monitor = login("sim"), login("activity"), login("monitor")
        self.got: list[tuple[int, Prediction]] = []  # (receive wall ns, prediction)
        self.health: dict = {}
        self.monitor.subscribe(keys.prediction(HOME), Prediction, lambda k, m: self.got.append((time.time_ns(), m)))
        self.monitor.subscribe(keys.health(HOME, "predictor"), ServiceHealth, lambda k, m: self.health.update(m.counters))
        self.graphs = self.sim.publisher(keys.scene_graph(HOME, "sim"), SceneGraph)
        self.labels = self.activity.publisher(keys.activity_label(HOME), ActivityObservation)
        self.sent: dict[int, int] = {}  # stamp -> wall ns the graph was published
        self.n = 0

    def tick(self) -> None:
        h, T = self.h, self.h.n_ticks
        dayno, k = divmod(self.n, T)
        day = self.days[dayno % len(self.days)]
        self.n += 1
        if k:
            self.labels.put(ActivityObservation(header=Header(stamp_ns=stamp_of(h, 50_000 + dayno, k - 1)),
                                                label=h.activities[day.activity[k - 1]], tick=k - 1))
        stamp = stamp_of(h, 50_000 + dayno, k)
        graph = SceneGraph(header=Header(stamp_ns=stamp), relations=[
            Relation(object=o, parent=p, confidence=1.0) for o, p in names_of(h, day.location[k]).items() if o != "home"])
        self.sent[stamp] = time.time_ns()
        self.graphs.put(graph)

    def close(self):
        for b in (self.sim, self.activity, self.monitor):
            b.close()


def _pct(xs, q):
    return float(np.percentile(xs, q)) if xs else float("nan")


def shipping_part(secrets, hub_ep, cloud_ep, tmp, args, pair: tuple[str, str], label: str) -> None:
    h = load_household(HOMER_A)
    models = []
    for name in pair:
        if name in ("slatepro", "stot"):  # the shipped checkpoints (hearth/model/checkpoints)
            fitted = build(name, checkpoint=str(REPO / "hearth" / "model" / "checkpoints" / f"{name}_A.pt"))
        else:
            days = load_days(HOMER_A, h, names=["000", "001", "002", "003"])
            fitted = TrainJob(name, {}, h, days[:3], days[3:])()
        models.append(fitted)
    hub = Proc(["run", "predictor", "--router", hub_ep, "--zenoh-config", str(secrets / HOME / "clients" / "predictor.json5"),
                "--home", HOME, "--household", str(HOMER_A), "--scene-graph-source", "sim", "--model", "lookup",
                "--train-folder", str(HOMER_A), "--train-days", "4", "--tune", "false", "--label-wait-s", "0.05",
                "--checkpoint-poll-s", str(args.poll_s), "--health-period-s", "0.2"], tmp / f"hub-{label.replace('/', '-')}.log")
    cloud = ZenohBus(HOME, "cloud-predictor", router=cloud_ep,
                     config_file=secrets / "cloud" / "clients" / f"{HOME}-predictor.json5")
    home = Home(secrets, hub_ep)
    offering: dict = {}
    try:
        hub.wait_for("model lookup installed")
        cloud.serve(link.checkpoint_key(HOME), ModelCheckpoint, lambda req: offering["msg"])
        home.graphs.wait_for_subscribers(15)
        installed, used = {m.name: [] for m in models}, {m.name: [] for m in models}
        period = 1.0 / args.tick_hz
        for i in range(args.swaps):
            model = models[i % 2]
            ck = shipping.make(model, h, time.time_ns(), [], made_ns=time.time_ns())
            offering["msg"] = link.to_message(ck)
            want, before = i + 1, len(home.got)
            deadline = time.monotonic() + args.poll_s + 20
            while time.monotonic() < deadline:
                home.tick()
                time.sleep(period)
                if home.health.get("checkpoints_installed", 0) >= want and any(
                        m.model_id == model.name for _, m in home.got[before:]):
                    break
            else:
                raise RuntimeError(f"swap {i} not seen:\n{hub.log.read_text()[-1500:]}")
            first = next(t for t, m in home.got[before:] if m.model_id == model.name)
            installed[model.name].append(home.health["checkpoint_lag_ms"])
            used[model.name].append((first - ck.made_ns) / 1e6)
            time.sleep(args.poll_s * 0.37)  # offer the next one at another phase of the poll
        for m in models:
            size = len(shipping.encode_model(m)[1]) // 1024
            a, b = installed[m.name], used[m.name]
            print(f"shipping {m.name} ({size} kB), poll {args.poll_s:g} s, ticks {args.tick_hz:g} Hz, n={len(a)}: "
                  f"made -> installed median {np.median(a):.0f} ms (max {max(a):.0f}); "
                  f"made -> first prediction with it median {np.median(b):.0f} ms (max {max(b):.0f})")
    finally:
        home.close()
        cloud.close()
        hub.stop()


def inference_part(secrets, hub_ep, cloud_ep, tmp, args) -> None:
    common = ["--home", HOME, "--household", str(HOMER_A), "--scene-graph-source", "sim", "--model", "lookup",
              "--train-folder", str(HOMER_A), "--train-days", "4", "--tune", "false", "--label-wait-s", "0.05",
              "--health-period-s", "0.3"]
    cloud = Proc(["run", "predictor", "--router", cloud_ep, "--zenoh-config",
                  str(secrets / "cloud" / "clients" / f"{HOME}-predictor.json5"), "--serve-cloud", "true", *common],
                 tmp / "cloud.log")
    hub = Proc(["run", "predictor", "--router", hub_ep, "--zenoh-config", str(secrets / HOME / "clients" / "predictor.json5"),
                "--inference", "cloud", "--cloud-timeout-s", "0.25", "--cloud-retry-s", "3600", *common], tmp / "hub.log")
    home = Home(secrets, hub_ep)
    try:
        cloud.wait_for("model lookup installed")
        hub.wait_for("model lookup installed")
        home.graphs.wait_for_subscribers(15)
        time.sleep(1.0)
        rows = {}
        for phase in ("cloud", "hub"):
            if phase == "hub":
                cloud.stop()
                time.sleep(1.0)
            start = len(home.got)
            for _ in range(args.ticks):
                home.tick()
                time.sleep(1.0 / args.tick_hz)
            time.sleep(1.0)
            got = home.got[start:]
            mine = [(t, m) for t, m in got if m.model_id.startswith("cloud:") == (phase == "cloud")]
            e2e = [(t - home.sent[m.header.stamp_ns]) / 1e6 for t, m in mine if m.header.stamp_ns in home.sent]
            inside = [m.latency_ns / 1e6 for _, m in mine]
            rows[phase] = (len(mine), len(got), e2e, inside)
        for phase, (n, total, e2e, inside) in rows.items():
            print(f"inference by the {phase:5s}: {n}/{total} ticks; graph published -> prediction received "
                  f"p50 {_pct(e2e, 50):.1f} / p99 {_pct(e2e, 99):.1f} / max {max(e2e):.1f} ms; "
                  f"in the hub predictor (input -> published) p50 {_pct(inside, 50):.1f} ms")
        print(f"hub health: { {k: v for k, v in home.health.items() if 'cloud' in k or 'predictions' in k} }")
    finally:
        home.close()
        hub.stop()
        cloud.stop()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--swaps", type=int, default=8, help="checkpoints offered per model pair (default %(default)s)")
    p.add_argument("--poll-s", type=float, default=1.0, help="hub checkpoint_poll_s (default %(default)s)")
    p.add_argument("--tick-hz", type=float, default=10.0, help="household ticks per second (default %(default)s)")
    p.add_argument("--ticks", type=int, default=60, help="ticks per inference phase (default %(default)s)")
    p.add_argument("--part", choices=["all", "shipping", "inference"], default="all")
    p.add_argument("--neural", choices=["stot", "slatepro"], default="stot",
                   help="shipped checkpoint (hearth/model/checkpoints/<it>_A.pt) swapped with markov (default %(default)s)")
    args = p.parse_args(argv)
    spec = importlib.util.spec_from_file_location("hearth_new_home", REPO / "deploy" / "new_home.py")
    new_home = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(new_home)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        secrets = tmp / "secrets"
        new_home.new_home(HOME, secrets)
        cloud_port, hub_ep = free_port(), f"tcp/127.0.0.1:{free_port()}"
        cloud_ep = f"tls/localhost:{cloud_port}"
        routers = [Proc(["router", "--config", str(secrets / "cloud" / "cloud.json5"), "--listen",
                         f"tls/127.0.0.1:{cloud_port}"], tmp / "cloud-router.log")]
        routers[0].wait_for("router ready")
        routers.append(Proc(["router", "--config", str(secrets / HOME / "hub.json5"), "--listen", hub_ep,
                             "--connect", cloud_ep], tmp / "hub-router.log"))
        routers[1].wait_for("router ready")
        try:
            if args.part in ("all", "shipping"):
                shipping_part(secrets, hub_ep, cloud_ep, tmp, args, ("markov", "lookup"), "markov/lookup")
                shipping_part(secrets, hub_ep, cloud_ep, tmp, args, (args.neural, "markov"), f"{args.neural}/markov")
            if args.part in ("all", "inference"):
                inference_part(secrets, hub_ep, cloud_ep, tmp, args)
        finally:
            for r in reversed(routers):
                r.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
