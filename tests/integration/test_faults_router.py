"""Routers killed (SIGKILL) and started again on the same port: the service processes and sessions
around them reconnect by themselves, with no restart, and traffic flows again."""

import time

import pytest

from hearth.bus import ZenohBus, keys
from hearth.msgs import ActivityObservation, Clock, RawActivityLabel
from hearth.runtime.processes import free_port

HOME = "rk"
VOCAB = "unknown,breakfast,watching_tv"
pytestmark = pytest.mark.timeout(150)


def _router(spawn, config: str, listen: str, connect: str | None = None):
    args = ["router", "--config", config, "--listen", listen]
    r = spawn(args + (["--connect", connect] if connect else ["--no-connect"]))
    r.wait_for("router ready")
    return r


def _labels_flow(bus: ZenohBus, got: list, tick: int, wait_until) -> bool:
    """Publish a raw label then the clock that closes `tick` (tick + 1's) until the activity service's
    label of `tick` comes back."""
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        bus.publish(keys.raw_activity(HOME, "cam"), RawActivityLabel(label="breakfast", confidence=0.9))
        bus.publish(keys.clock(HOME), Clock(tick=tick + 1))
        if wait_until(lambda: tick in got, 0.5):
            return True
        tick += 1000  # a new tick each try (the service ignores a repeated one)
    return False


def test_service_rides_out_a_hub_router_restart(hearth_process, wait_until):
    ep = f"tcp/127.0.0.1:{free_port()}"
    router = _router(hearth_process, "deploy/zenoh/hub.json5", ep)
    svc = hearth_process(["run", "activity", "--router", ep, "--home", HOME, "--vocabulary", VOCAB,
                          "--smoother", "passthrough", "--min-confidence", "0"])
    with ZenohBus(HOME, "tester", router=ep) as bus:
        got, alive = [], []
        bus.subscribe(keys.activity_label(HOME), ActivityObservation, lambda k, m: got.append(m.tick))
        bus.watch_liveliness(keys.alive(HOME, "activity"), lambda k, a: alive.append(a))
        assert wait_until(lambda: alive == [True], 30), svc.output
        assert _labels_flow(bus, got, 1, wait_until), svc.output
        router.kill()
        time.sleep(1.0)
        router = _router(hearth_process, "deploy/zenoh/hub.json5", ep)
        t0 = time.monotonic()
        assert _labels_flow(bus, got, 2, wait_until), svc.output
        reconnect_s = time.monotonic() - t0
        assert wait_until(lambda: keys.alive(HOME, "activity") in bus.alive(keys.alive_any(HOME)), 10)
        assert svc.proc.poll() is None  # the same process, never restarted
        assert reconnect_s < 20


def test_hub_relinks_after_a_cloud_router_restart(hearth_process, wait_until):
    cloud_ep, hub_ep = f"tcp/127.0.0.1:{free_port()}", f"tcp/127.0.0.1:{free_port()}"
    cloud = _router(hearth_process, "deploy/zenoh/cloud.json5", cloud_ep)
    _router(hearth_process, "deploy/zenoh/hub.json5", hub_ep, connect=cloud_ep)
    with ZenohBus(HOME, "activity", router=hub_ep) as hub, ZenohBus(HOME, "trainer", router=cloud_ep) as trainer:
        got, seen = [], []
        trainer.subscribe(keys.activity_label(HOME), ActivityObservation, lambda k, m: got.append(m.tick))
        trainer.liveliness_token(keys.alive(HOME, "trainer"))
        hub.watch_liveliness(keys.alive(HOME, "trainer"), lambda k, a: seen.append(a))
        pub = hub.publisher(keys.activity_label(HOME), ActivityObservation)
        assert pub.wait_for_subscribers(15)
        pub.put(ActivityObservation(tick=1))
        assert wait_until(lambda: got == [1], 10)
        cloud.kill()
        assert wait_until(lambda: seen[-1:] == [False], 15)  # the hub noticed
        for t in range(2, 5):
            pub.put(ActivityObservation(tick=t))  # the hub goes on; plain subscribers lose these
            # (recovering ones get them back: test_faults_link.py)
        _router(hearth_process, "deploy/zenoh/cloud.json5", cloud_ep)
        # both the trainer's session and the hub's link come back by themselves
        assert pub.wait_for_subscribers(30), "the hub never relinked to the restarted cloud"
        pub.put(ActivityObservation(tick=5))
        assert wait_until(lambda: 5 in got, 30), got  # a loaded box: the subscription re-propagates slowly
        assert got == [1, 5] and wait_until(lambda: seen[-1:] == [True], 10)
