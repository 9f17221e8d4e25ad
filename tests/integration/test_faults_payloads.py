"""Malformed payloads on every input topic of every service, through a real router to the running
service processes (tests/hearth/bus/test_bus_garbage.py covers the bus alone): each one that is not
a valid message is counted in that service's health, valid-but-nonsense ones reach the handlers,
and no process dies or stops reporting."""

import subprocess
import time
from pathlib import Path

import pytest
from google.protobuf.message import DecodeError
from hypothesis import HealthCheck, Phase, given, settings, strategies as st

from hearth.bus import ZenohBus, keys, schema_of
from hearth.runtime.processes import spawn_hearth, stop
from hearth.msgs import (ActivityObservation, Clock, Prediction, RawActivityLabel, SceneGraph, ServiceHealth,
                         TaskStatus)

HOME = "fz"
pytestmark = pytest.mark.timeout(300)

# the input keys of each service (their README contracts) and the type each expects there
INPUTS = {
    keys.raw_activity(HOME, "cam"): RawActivityLabel,
    keys.clock(HOME): Clock,
    keys.activity_label(HOME): ActivityObservation,
    keys.scene_graph(HOME): SceneGraph,
    keys.prediction(HOME): Prediction,
    keys.task_status(HOME): TaskStatus,
}
READS = {
    "activity": [keys.raw_activity(HOME, "cam"), keys.clock(HOME)],
    "predictor": [keys.scene_graph(HOME), keys.activity_label(HOME)],
    "executor": [keys.prediction(HOME), keys.scene_graph(HOME), keys.clock(HOME), keys.activity_label(HOME),
                 keys.task_status(HOME)],
    "recorder": [],  # records every payload undecoded: nothing to refuse
}


class Service:
    """A `hearth run` child writing its output to a file (nothing to drain, nothing to block on)."""

    def __init__(self, args: list[str], log: Path):
        self.log = log
        with open(log, "w") as out:
            self.proc = spawn_hearth(args, stdout=out, stderr=subprocess.STDOUT)

    @property
    def output(self) -> str:
        return self.log.read_text()

    def stop(self) -> None:
        stop(self.proc)


def parses(msg_type, data: bytes) -> bool:
    try:
        msg_type.FromString(data)
        return True
    except DecodeError:
        return False


@pytest.fixture(scope="module")
def system(zenoh_router, tmp_path_factory):
    common = ["--router", zenoh_router.endpoint, "--home", HOME, "--health-period-s", "0.2"]
    extra = {"activity": ["--vocabulary", "unknown,breakfast"], "recorder": ["--out-dir", str(tmp_path_factory.mktemp("rec"))],
             "predictor": [], "executor": []}
    logs = tmp_path_factory.mktemp("logs")
    procs = {name: Service(["run", name, *common, *extra[name]], logs / f"{name}.log") for name in READS}
    try:
        with ZenohBus(HOME, "fuzzer", router=zenoh_router.endpoint) as bus:
            health: dict[str, ServiceHealth] = {}
            bus.subscribe(keys.health_any(HOME), ServiceHealth, lambda k, m: health.__setitem__(m.service, m))
            deadline = time.monotonic() + 90
            while set(health) != set(READS) and time.monotonic() < deadline:
                time.sleep(0.1)
            assert set(health) == set(READS), {n: p.output[-800:] for n, p in procs.items()}
            for key, t in INPUTS.items():
                assert bus.publisher(key, t).wait_for_subscribers(10), key
            yield bus, health, procs
    finally:
        for p in procs.values():
            p.stop()


def _settle(health, expect: dict[str, int], timeout: float = 15.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if all(health[s].bad_messages == n for s, n in expect.items()):
            return True
        time.sleep(0.05)
    return False


@settings(max_examples=4, deadline=None, phases=[Phase.generate], derandomize=True,  # no shrinking: each example costs seconds
          suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                 HealthCheck.too_slow])
@given(batch=st.lists(st.tuples(st.sampled_from(sorted(INPUTS)), st.binary(max_size=96)), min_size=20, max_size=60))
def test_fuzzed_payloads_are_counted_and_survived(system, batch):
    bus, health, procs = system
    before = {s: health[s].bad_messages for s in READS}
    recorded = health["recorder"].counters["received"]
    expect = dict(before)
    for key, payload in batch:
        bus.publish_raw(key, payload, schema_of(INPUTS[key]))
        for service, reads in READS.items():
            if key in reads and not parses(INPUTS[key], payload):
                expect[service] += 1
    # and a payload labelled with another schema, on every key: refused by every reader
    for key in INPUTS:
        bus.publish_raw(key, b"\x08\x01", "hearth.v1.NotThisType")
        for service, reads in READS.items():
            expect[service] += key in reads
    assert _settle(health, expect), ({s: health[s].bad_messages for s in READS}, expect)
    assert all(p.proc.poll() is None for p in procs.values()), {n: p.output[-2000:] for n, p in procs.items()}
    n = recorded + len(batch) + len(INPUTS)  # the recorder keeps every payload, good or bad
    deadline = time.monotonic() + 10
    while health["recorder"].counters["received"] < n and time.monotonic() < deadline:
        time.sleep(0.05)
    assert health["recorder"].counters["received"] >= n  # (plus the services' own health and labels)


def test_services_still_report_after_the_fuzzing(system):
    bus, health, procs = system
    stamp = {s: health[s].header.seq for s in READS}
    time.sleep(1.0)
    assert all(health[s].header.seq > stamp[s] for s in READS)  # health keeps coming from each
    assert all(p.proc.poll() is None for p in procs.values())
    for name, p in procs.items():
        assert "dropped bad message" in p.output or name == "recorder", name
