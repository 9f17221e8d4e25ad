"""Through a real `hearth router` process on 127.0.0.1: pub/sub and request/reply between processes,
liveliness of a service process that is SIGKILLed, clean stops, the CLI, the fork guard."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hearth.bus import BusError, ZenohBus, keys
from hearth.msgs import Clock, HealthStatus, Prediction, PredictionRequest, RawActivityLabel, ServiceHealth

HOME = "it"
PEER = Path(__file__).with_name("echo_peer.py")
VOCAB = "unknown,breakfast,watching_tv"


@pytest.fixture
def echo_peer(zenoh_router):
    proc = subprocess.Popen([sys.executable, str(PEER), zenoh_router.endpoint, HOME], stdout=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout.readline().strip() == "echo ready"
        yield proc
    finally:
        proc.terminate()
        assert proc.wait(timeout=15) == 0  # closes its session cleanly on SIGTERM (no exit hang)


def test_pubsub_and_request_reply_between_processes(zenoh_router, echo_peer, wait_until):
    with ZenohBus(HOME, "tester", router=zenoh_router.endpoint) as bus:
        got = []
        bus.subscribe(keys.topic(HOME, "echo", "clock"), Clock, lambda k, m: got.append(m.tick))
        pub = bus.publisher(keys.clock(HOME), Clock)
        assert pub.wait_for_subscribers(10)
        time.sleep(0.2)
        for t in range(500):
            pub.put(Clock(tick=t))
        assert wait_until(lambda: len(got) == 500), len(got)
        assert got == [t + 1000 for t in range(500)]  # lossless and in order
        reply = bus.request(keys.topic(HOME, "echo", "predict"), PredictionRequest(windows=[1, 2, 3]),
                            Prediction, timeout=5)
        assert reply.model_id == "echo:3" and reply.tick == 6


def test_liveliness_follows_a_service_process(zenoh_router, hearth_process, wait_until):
    with ZenohBus(HOME, "watcher", router=zenoh_router.endpoint) as bus:
        changes, health = [], []
        bus.watch_liveliness(keys.alive(HOME, "activity"), lambda k, a: changes.append(a))
        bus.subscribe(keys.health(HOME, "activity"), ServiceHealth, lambda k, m: health.append(m))
        args = ["run", "activity", "--router", zenoh_router.endpoint, "--home", HOME, "--vocabulary", VOCAB,
                "--health-period-s", "0.2"]
        svc = hearth_process(args)
        assert wait_until(lambda: changes == [True], 20), svc.output
        # garbage on its input keys: logged and counted, the process carries on
        assert bus.publisher(keys.raw_activity(HOME, "junk"), RawActivityLabel).wait_for_subscribers(10)
        assert bus.publisher(keys.clock(HOME), Clock).wait_for_subscribers(10)
        for _ in range(3):
            bus.publish_raw(keys.raw_activity(HOME, "junk"), b"\xff\xfe", "hearth.v1.RawActivityLabel")
            bus.publish_raw(keys.clock(HOME), b"\x0b", "hearth.v1.Clock")
        assert wait_until(lambda: health and health[-1].bad_messages == 6), svc.output
        assert health[-1].status in (HealthStatus.HEALTH_STATUS_DEGRADED, HealthStatus.HEALTH_STATUS_OK)
        assert "dropped bad message" in svc.output and svc.proc.poll() is None
        svc.kill()  # SIGKILL: no goodbye; the router sees the connection drop
        t0 = time.monotonic()
        assert wait_until(lambda: changes == [True, False], 10)
        assert time.monotonic() - t0 < 5
        assert keys.alive(HOME, "activity") not in bus.alive(keys.alive_any(HOME))

        health.clear()
        svc2 = hearth_process(args)
        assert wait_until(lambda: changes == [True, False, True], 20), svc2.output
        assert svc2.stop() == 0  # SIGTERM: clean exit
        assert wait_until(lambda: changes[-1] is False)
        assert wait_until(lambda: health and health[-1].status == HealthStatus.HEALTH_STATUS_STOPPING)


def test_router_stops_cleanly_on_sigint_and_sigterm(router_factory):
    for sig in (signal.SIGINT, signal.SIGTERM):
        r = router_factory()
        assert f"listening on {r.endpoint}" in r.output
        r.proc.send_signal(sig)
        assert r.proc.wait(timeout=15) == 0
        assert "stopping router" in r.output


def test_router_bad_config_is_a_clear_error(hearth_process, tmp_path):
    bad = tmp_path / "bad.json5"
    bad.write_text("{ mode: ")
    p = hearth_process(["router", "--config", str(bad)])
    assert p.proc.wait(timeout=15) == 1
    assert "bad.json5" in p.output


def test_service_without_router_fails_with_a_message(hearth_process, tmp_path):
    cfg = tmp_path / "client.json5"
    cfg.write_text('{ mode: "client", connect: { timeout_ms: 500, exit_on_failure: true } }')
    p = hearth_process(["run", "activity", "--router", "tcp/127.0.0.1:9", "--zenoh-config", str(cfg),
                        "--vocabulary", VOCAB])
    assert p.proc.wait(timeout=30) == 1
    assert "cannot open zenoh session to tcp/127.0.0.1:9" in p.output


def test_cli_lists_and_explains_commands():
    hearth = Path(sys.executable).with_name("hearth")
    out = subprocess.run([str(hearth), "--help"], capture_output=True, text=True, timeout=60).stdout
    for name in ("router", "run", "demo"):
        assert f"  {name} " in out
    for args, text in ((["router", "--help"], "--listen"), (["run", "--help"], "activity"),
                       (["run", "activity", "--help"], "--smoother"), (["run", "--list"], "activity"),
                       (["demo", "--help"], "--assist-days")):
        r = subprocess.run([str(hearth), *args], capture_output=True, text=True, timeout=60)
        assert r.returncode == 0 and text in r.stdout, (args, r.stderr)
    r = subprocess.run([str(hearth), "run", "nope"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "no service 'nope'" in r.stderr


def test_fork_after_open_is_refused_in_the_child(zenoh_router):
    with ZenohBus(HOME, "forker", router=zenoh_router.endpoint) as bus:
        pid = os.fork()
        if pid == 0:  # child: must not touch the session (it would hang); the bus says so instead
            code = 3
            try:
                bus.publish(keys.clock(HOME), Clock())
            except BusError as e:
                code = 0 if "fork" in str(e) else 4
            os._exit(code)
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                break
            time.sleep(0.05)
        else:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            pytest.fail("forked child hung")
        assert os.waitstatus_to_exitcode(status) == 0
        bus.publish(keys.clock(HOME), Clock())  # the parent's session still works


def test_hub_links_to_cloud_with_the_shipped_configs(hearth_process, wait_until):
    """deploy/zenoh: a service on the hub and one on the cloud router see each other's messages."""
    from hearth.runtime.processes import free_port

    cloud_ep, hub_ep = f"tcp/127.0.0.1:{free_port()}", f"tcp/127.0.0.1:{free_port()}"
    cloud = hearth_process(["router", "--config", "deploy/zenoh/cloud.json5", "--listen", cloud_ep])
    cloud.wait_for("router ready")
    hub = hearth_process(["router", "--config", "deploy/zenoh/hub.json5", "--listen", hub_ep,
                          "--connect", cloud_ep])
    hub.wait_for("router ready")
    assert f"linking to {cloud_ep}" in hub.output
    with ZenohBus(HOME, "home", router=hub_ep, config_file="deploy/zenoh/client.json5") as home, \
            ZenohBus(HOME, "trainer", router=cloud_ep, config_file="deploy/zenoh/client.json5") as trainer:
        got = []
        trainer.subscribe(keys.clock(HOME), Clock, lambda k, m: got.append(m.tick))
        pub = home.publisher(keys.clock(HOME), Clock)
        assert pub.wait_for_subscribers(15), "hub never learnt of the cloud-side subscriber"
        for t in range(20):
            pub.put(Clock(tick=t))
        assert wait_until(lambda: len(got) == 20, 10) and got == list(range(20))
        token = trainer.liveliness_token(keys.alive(HOME, "trainer"))
        assert wait_until(lambda: keys.alive(HOME, "trainer") in home.alive(keys.alive_any(HOME)), 10)
        token.close()


def test_run_takes_config_file_env_and_flags(zenoh_router, hearth_process, tmp_path):
    cfg = tmp_path / "activity.yaml"
    cfg.write_text("smoother: passthrough\nwindow: 7\nvocabulary: [unknown, nap]\nhome: from-file\n")
    p = hearth_process(["run", "activity", "--config", str(cfg), "--router", zenoh_router.endpoint,
                        "--window", "5"], env={"HEARTH_ACTIVITY_MIN_CONFIDENCE": "0.6", "HEARTH_HOME": "from-env"})
    p.wait_for("activity ready")
    line = next(x for x in p.output.splitlines() if "activity ready" in x)
    for part in ("home='from-env'", "smoother='passthrough'", "window=5", "min_confidence=0.6",
                 "vocabulary=['unknown', 'nap']"):
        assert part in line
    assert p.stop() == 0
    bad = hearth_process(["run", "activity", "--config", str(cfg), "--smoother", "median"])
    assert bad.proc.wait(timeout=30) == 2 and "unknown smoother 'median'" in bad.output
