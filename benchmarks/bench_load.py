"""Ten homes through one cloud router: message rate, latency and loss on the hub-cloud links.

    .venv/bin/python benchmarks/bench_load.py                      # 10 homes, 20 s, secured links
    .venv/bin/python benchmarks/bench_load.py --homes 10 --seconds 20 --tick-hz 100
    .venv/bin/python benchmarks/bench_load.py --plain              # tcp, no TLS / ACL

What a home sends the cloud (deploy/contracts.yaml, cloud_link): per household tick a scene graph
(HOMER+ household A, ~100 relations), an activity label and a prediction (6 windows), plus 1 Hz
health from three services. --tick-hz is how many household ticks a second (a tick is 10 minutes
of household time: 10 Hz is a 6000x replay, the rate of a hub catching up after an outage).

Processes, as deployed: the cloud router (`hearth router`, mutual TLS, access control for every
home); per home one process holding that home's hub router (linked to the cloud through TLS) and
three client sessions with their own users (sim, activity, predictor) publishing at the rate; and
this process, with one cloud-side session per home (the home's cloud monitor certificate)
subscribing to what the cloud receives. Latency = receive wall time - send wall time (same
machine clock, carried in Header.stamp_ns for this benchmark only); loss = published - received
per key after a 3 s drain, also checked through Header.seq gaps.
"""

from __future__ import annotations

import argparse
import importlib.util
import multiprocessing as mp
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from hearth.bus import ZenohBus, keys
from hearth.msgs import (ActivityObservation, DestinationProb, Header, ObjectForecast, Prediction, Relation,
                         SceneGraph, ServiceHealth, WindowPrediction)
from hearth.runtime.processes import free_port, spawn_hearth, stop, wait_for_line

REPO = Path(__file__).resolve().parents[1]
HOMER_A = REPO.parent / "shared" / "homer_plus" / "householdA"
KINDS = ("scene_graph", "label", "prediction", "health")


def _new_home_module():
    spec = importlib.util.spec_from_file_location("hearth_new_home", REPO / "deploy" / "new_home.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def sample_messages() -> tuple[SceneGraph, Prediction]:
    """A real-sized scene graph (household A's first state) and a 6-window prediction."""
    from hearth.data import load_days, load_household
    from services.predictor.logic import names_of

    h = load_household(HOMER_A)
    day = load_days(HOMER_A, h, names=["000"])[0]
    rels = [Relation(object=o, parent=p, confidence=1.0) for o, p in names_of(h, day.location[0]).items() if o != "home"]
    objects = [ObjectForecast(object=r.object, move_prob=0.3, destinations=[DestinationProb(parent=r.parent, prob=0.3)])
               for r in rels[:12]]
    return SceneGraph(relations=rels), Prediction(model_id="lookup", windows=[
        WindowPrediction(window=w, objects=objects) for w in range(1, 7)])


def home_process(home: str, conf: dict, tick_hz: float, seconds: float, ready, go, results) -> None:
    """One home: its hub router (linked to the cloud) and its publishers, until `seconds` pass."""
    from hearth.bus import Router

    graph, pred = sample_messages()
    with Router(conf["hub"], listen=[conf["hub_ep"]], connect=[conf["cloud_link"]]):
        buses = {u: ZenohBus(home, u, router=conf["hub_ep"], config_file=conf["clients"].get(u))
                 for u in ("sim", "activity", "predictor")}
        try:
            pubs = {"scene_graph": buses["sim"].publisher(keys.scene_graph(home, "sim"), SceneGraph),
                    "label": buses["activity"].publisher(keys.activity_label(home), ActivityObservation),
                    "prediction": buses["predictor"].publisher(keys.prediction(home), Prediction)}
            health = {u: buses[u].publisher(keys.health(home, u), ServiceHealth) for u in buses}
            linked = all(p.wait_for_subscribers(30) for p in [*pubs.values(), *health.values()])
            ready.put((home, linked))
            go.wait(120)
            sent = defaultdict(int)
            t0 = time.monotonic()
            tick, next_health = 0, t0
            while (now := time.monotonic()) - t0 < seconds:
                stamp = time.time_ns()
                graph.header.stamp_ns, pred.header.stamp_ns, pred.tick = stamp, stamp, tick
                pubs["scene_graph"].put(graph)
                pubs["label"].put(ActivityObservation(header=Header(stamp_ns=stamp), tick=tick, label="breakfast"))
                pubs["prediction"].put(pred)
                sent["scene_graph"] += 1; sent["label"] += 1; sent["prediction"] += 1
                if now >= next_health:
                    for u, p in health.items():
                        p.put(ServiceHealth(header=Header(stamp_ns=time.time_ns()), service=u))
                        sent["health"] += 1
                    next_health += 1.0
                tick += 1
                time.sleep(max(0.0, t0 + tick / tick_hz - time.monotonic()))
            results.put((home, dict(sent)))
            time.sleep(5)  # keep the router up while the cloud drains
        finally:
            for b in buses.values():
                b.close()


class CloudSide:
    """Cloud-side sessions (one per home) counting what arrives, its latency and Header.seq gaps."""

    def __init__(self, homes, cloud_ep, clients: dict[str, Path | None]):
        self.got = defaultdict(int)
        self.lat_ms = defaultdict(list)
        self.last_seq: dict[tuple, int] = {}
        self.gaps = 0
        self.counting = False
        self.buses = []
        for home in homes:
            bus = ZenohBus(home, "cloud-monitor", router=cloud_ep, config_file=clients[home])
            self.buses.append(bus)
            for kind, key, t in (("scene_graph", keys.scene_graph(home, "sim"), SceneGraph),
                                 ("label", keys.activity_label(home), ActivityObservation),
                                 ("prediction", keys.prediction(home), Prediction),
                                 ("health", keys.health_any(home), ServiceHealth)):
                bus.subscribe(key, t, lambda k, m, kind=kind: self.on(kind, k, m))

    def on(self, kind, key, msg) -> None:
        if not self.counting:
            return
        now = time.time_ns()
        self.got[kind] += 1
        self.lat_ms[kind].append((now - msg.header.stamp_ns) / 1e6)
        last = self.last_seq.get(key)
        if last is not None and msg.header.seq > last + 1:
            self.gaps += msg.header.seq - last - 1
        self.last_seq[key] = msg.header.seq

    def close(self):
        for b in self.buses:
            b.close()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--homes", type=int, default=10)
    p.add_argument("--seconds", type=float, default=20.0, help="publishing time (default: %(default)s)")
    p.add_argument("--tick-hz", type=float, default=10.0, help="household ticks per second per home (default: %(default)s)")
    p.add_argument("--plain", action="store_true", help="plain tcp links, no TLS, passwords or access control")
    args = p.parse_args(argv)
    if not HOMER_A.is_dir():
        print(f"needs HOMER+ household A at {HOMER_A}", file=sys.stderr)
        return 2
    homes = [f"home{i:02d}" for i in range(args.homes)]
    tmp = tempfile.TemporaryDirectory(prefix="bench_load_")
    root = Path(tmp.name)
    cloud_port = free_port()
    if args.plain:
        cloud_conf, cloud_listen, cloud_dial = REPO / "deploy/zenoh/cloud.json5", f"tcp/127.0.0.1:{cloud_port}", \
            f"tcp/127.0.0.1:{cloud_port}"
        confs = {h: {"hub": REPO / "deploy/zenoh/hub.json5", "clients": {}} for h in homes}
        cloud_clients = {h: None for h in homes}
    else:
        nh = _new_home_module()
        print(f"making certificates and configs for {len(homes)} homes ...", flush=True)
        for h in homes:
            nh.new_home(h, root)
        cloud_conf, cloud_listen, cloud_dial = root / "cloud/cloud.json5", f"tls/127.0.0.1:{cloud_port}", \
            f"tls/localhost:{cloud_port}"
        confs = {h: {"hub": root / h / "hub.json5",
                     "clients": {u: root / h / "clients" / f"{u}.json5" for u in ("sim", "activity", "predictor")}}
                 for h in homes}
        cloud_clients = {h: root / "cloud" / "clients" / f"{h}-monitor.json5" for h in homes}
    for h in homes:
        confs[h] |= {"hub_ep": f"tcp/127.0.0.1:{free_port()}", "cloud_link": cloud_dial}

    cloud = spawn_hearth(["router", "--config", str(cloud_conf), "--listen", cloud_listen, "--log-level", "WARNING"])
    ctx = mp.get_context("spawn")
    ready, results, go = ctx.Queue(), ctx.Queue(), ctx.Event()
    workers, side = [], None
    try:
        wait_for_line(cloud, "router ready", 30)
        side = CloudSide(homes, cloud_dial, cloud_clients)
        for h in homes:
            w = ctx.Process(target=home_process, args=(h, confs[h], args.tick_hz, args.seconds, ready, go, results))
            w.start()
            workers.append(w)
        linked = dict(ready.get(timeout=120) for _ in homes)
        if not all(linked.values()):
            print(f"not linked to the cloud: {[h for h, ok in linked.items() if not ok]}", file=sys.stderr)
            return 1
        side.counting = True
        print(f"{len(homes)} homes linked ({'plain tcp' if args.plain else 'mutual TLS + access control'}); "
              f"publishing {args.seconds:g} s at {args.tick_hz:g} ticks/s per home ...", flush=True)
        go.set()
        sent = defaultdict(int)
        for _ in homes:
            _, s = results.get(timeout=args.seconds + 60)
            for k, v in s.items():
                sent[k] += v
        time.sleep(3.0)  # drain
        side.counting = False
    finally:
        for w in workers:
            w.join(timeout=20)
            if w.is_alive():
                w.kill()
        if side:
            side.close()
        stop(cloud)
        tmp.cleanup()

    total_sent, total_got = sum(sent.values()), sum(side.got.values())
    print(f"\n{'kind':12s} {'sent':>8s} {'received':>9s} {'lost':>6s} {'p50 ms':>8s} {'p99 ms':>8s} {'max ms':>8s}")
    for kind in KINDS:
        lat = np.array(side.lat_ms[kind]) if side.lat_ms[kind] else np.array([np.nan])
        print(f"{kind:12s} {sent[kind]:8d} {side.got[kind]:9d} {sent[kind] - side.got[kind]:6d} "
              f"{np.percentile(lat, 50):8.2f} {np.percentile(lat, 99):8.2f} {lat.max():8.2f}")
    all_lat = np.concatenate([np.array(v) for v in side.lat_ms.values() if v])
    print(f"\n{len(homes)} homes, {args.seconds:g} s: {total_sent / args.seconds:.0f} msg/s into the cloud router, "
          f"{total_got}/{total_sent} received ({total_sent - total_got} lost, {side.gaps} seq gaps), "
          f"latency p50 {np.percentile(all_lat, 50):.2f} ms, p99 {np.percentile(all_lat, 99):.2f} ms")
    return 0 if total_got == total_sent else 1


if __name__ == "__main__":
    sys.exit(main())
