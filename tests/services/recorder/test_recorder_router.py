"""The recorder as users run it (`hearth run recorder`) behind a real Zenoh router on loopback:
none lost against what was published, a SIGKILLed recorder still recovers, and `hearth audit
replay` puts the same messages back on the bus."""

from __future__ import annotations

import threading
import time

import pytest

from hearth.bus import ZenohBus, keys
from hearth.msgs import ActivityObservation, Clock, Header, Relation, SceneGraph, ServiceHealth
from hearth.recording import Recording, recover, verify

HOME = "rec"


def _start_recorder(hearth_process, router, out_dir, *extra):
    p = hearth_process(["run", "recorder", "--router", router.endpoint, "--home", HOME, "--out-dir", str(out_dir),
                        "--health-period-s", "0.2", "--models", '{"predictor": "markov"}', *extra])
    p.wait_for("recorder ready", timeout=30)
    return p


def _wait_recorded(bus, n_at_least: int, timeout: float = 30.0) -> ServiceHealth:
    """Wait until the recorder's health says it wrote >= n messages and has no backlog."""
    latest: list[ServiceHealth] = []
    done = threading.Event()

    def on_health(key, msg: ServiceHealth):
        latest[:] = [msg]
        if msg.counters["written"] >= n_at_least and msg.counters["backlog"] == 0:
            done.set()

    h = bus.subscribe(keys.health(HOME, "recorder"), ServiceHealth, on_health)
    try:
        assert done.wait(timeout), f"recorder health: {latest}"
        return latest[0]
    finally:
        h.close()


def _publish_day(bus, ticks: int, burst: int) -> dict[str, int]:
    """A demo-day-like mix: per tick a clock, a label and a ~1 KB scene graph, then a burst of
    scene graphs at full speed. Returns messages published per key."""
    graph = SceneGraph(header=Header())
    for i in range(24):
        graph.relations.append(Relation(object=f"mug_{i}", parent="kitchen_counter_1", confidence=0.9, last_seen_ns=1))
    t0 = 1_772_438_400 * 10**9
    for key, msg_type in ((keys.clock(HOME), Clock), (keys.activity_label(HOME), ActivityObservation),
                          (keys.topic(HOME, "mapping", "scene_graph"), SceneGraph)):
        # a fresh session drops puts until it has learnt of the recorder's subscription
        assert bus.publisher(key, msg_type).wait_for_subscribers(10.0)
    for k in range(ticks):
        stamp = t0 + k * 600 * 10**9
        bus.publish(keys.clock(HOME), Clock(header=Header(stamp_ns=stamp), tick=k, minute_of_day=360 + 10 * k))
        bus.publish(keys.activity_label(HOME), ActivityObservation(header=Header(stamp_ns=stamp), label="cooking", tick=k))
        graph.header.stamp_ns = stamp
        bus.publish(keys.topic(HOME, "mapping", "scene_graph"), graph)
    for _ in range(burst):
        bus.publish(keys.topic(HOME, "mapping", "scene_graph"), graph)
    return {keys.clock(HOME): ticks, keys.activity_label(HOME): ticks,
            keys.topic(HOME, "mapping", "scene_graph"): ticks + burst}


def _counts(path_or_paths) -> dict[str, int]:
    counts: dict[str, int] = {}
    for m in Recording(path_or_paths).messages(decode=False):
        counts[m.key] = counts.get(m.key, 0) + 1
    return counts


@pytest.mark.timeout(120)
def test_recorder_keeps_every_message_of_a_day(zenoh_router, hearth_process, tmp_path):
    rec = _start_recorder(hearth_process, zenoh_router, tmp_path)
    with ZenohBus(HOME, "sim", router=zenoh_router.endpoint) as bus:
        published = _publish_day(bus, ticks=109, burst=5000)
        health = _wait_recorded(bus, sum(published.values()))
    assert health.counters["seq_gaps"] == 0 and health.counters["write_errors"] == 0
    assert rec.stop() == 0
    (path,) = tmp_path.glob("*.mcap")
    assert verify(path).ok, verify(path).lines()
    counts = _counts(path)
    assert {k: counts.get(k, 0) for k in published} == published  # none lost
    seqs = [m.sequence for m in Recording(path).messages(key="**/scene_graph", decode=False)]
    assert seqs == list(range(1, len(seqs) + 1))
    (session,) = Recording(path).sessions()
    assert session.home == HOME and session.models == {"predictor": "markov"}
    assert "recorded" in rec.output  # its shutdown line names the count and the file


@pytest.mark.timeout(120)
def test_sigkilled_recorder_recovers_all_but_the_chunk_in_progress(zenoh_router, hearth_process, tmp_path):
    rec = _start_recorder(hearth_process, zenoh_router, tmp_path, "--flush-interval-s", "0.5")
    with ZenohBus(HOME, "sim", router=zenoh_router.endpoint) as bus:
        first = _publish_day(bus, ticks=50, burst=2000)
        _wait_recorded(bus, sum(first.values()))
        time.sleep(1.0)  # > flush interval: the first part is on disk
        stop = threading.Event()

        def keep_publishing():
            while not stop.is_set():
                bus.publish(keys.activity_label(HOME), ActivityObservation(header=Header(stamp_ns=1), label="x"))

        t = threading.Thread(target=keep_publishing)
        t.start()
        time.sleep(0.5)
        rec.kill()  # SIGKILL mid-stream: no summary, no footer
        stop.set()
        t.join()
    (path,) = tmp_path.glob("*.mcap")
    report = verify(path)
    assert not report.complete
    out = tmp_path / "recovered.mcap.out"
    r = recover(path, out)
    assert verify(out).ok
    counts = _counts(out)
    assert r.messages_saved == sum(counts.values())
    for key, n in first.items():
        if key == keys.activity_label(HOME):
            assert counts[key] >= n  # plus what of the cut stream had reached the disk
        else:
            assert counts[key] == n
    labels = [m.sequence for m in Recording(out).messages(key="**/label", decode=False)]
    assert labels == list(range(1, len(labels) + 1))  # a clean prefix

    again = _start_recorder(hearth_process, zenoh_router, tmp_path)  # restarted: a new file, a warning
    assert "was not closed" in again.output and path.name in again.output
    assert again.stop() == 0
    assert len(list(tmp_path.glob("*.mcap"))) == 2


@pytest.mark.timeout(120)
def test_replay_publishes_the_same_messages(zenoh_router, hearth_process, tmp_path):
    rec = _start_recorder(hearth_process, zenoh_router, tmp_path / "orig")
    with ZenohBus(HOME, "sim", router=zenoh_router.endpoint) as bus:
        published = _publish_day(bus, ticks=30, burst=0)
        _wait_recorded(bus, sum(published.values()))
    rec.stop()
    (path,) = (tmp_path / "orig").glob("*.mcap")
    original = [(m.key, m.data) for m in Recording(path).messages(decode=False)
                if m.key.split("/")[2] in ("sim", "activity", "mapping")]

    got: list[tuple[str, bytes, str | None]] = []
    with ZenohBus("other", "listener", router=zenoh_router.endpoint) as listener:
        listener.subscribe_raw("hearth/again/**", lambda s: got.append((s.key, s.payload, s.schema)))
        replayer = hearth_process(["audit", "replay", str(path), "--router", zenoh_router.endpoint,
                                   "--key", "hearth/rec/**", "--home", "again", "--speed", "50"])
        assert replayer.proc.wait(60) == 0, replayer.output
        deadline = time.monotonic() + 10
        while len(got) < len(original) and time.monotonic() < deadline:
            time.sleep(0.05)
    got_ours = [(k, p) for k, p, _ in got if k.split("/")[2] in ("sim", "activity", "mapping")]
    assert got_ours == [(k.replace("hearth/rec/", "hearth/again/"), p) for k, p in original]
    schemas = {k.split("/")[3]: s for k, _, s in got}
    assert schemas["clock"] == "hearth.v1.Clock" and schemas["label"] == "hearth.v1.ActivityObservation"
    assert "published" in replayer.output


@pytest.mark.timeout(180)
def test_a_service_rerun_on_a_replayed_session_gives_the_same_outputs(zenoh_router, hearth_process, tmp_path):
    """Record the activity service at work, replay only its inputs into a fresh one under another
    home, and get the same labels: the point of `audit replay`."""
    from hearth.msgs import RawActivityLabel

    activity_args = ["run", "activity", "--router", zenoh_router.endpoint, "--vocabulary", "unknown,cooking,eating,idle",
                     "--smoother", "majority", "--window", "3"]
    rec = _start_recorder(hearth_process, zenoh_router, tmp_path)
    first = hearth_process([*activity_args, "--home", HOME])
    first.wait_for("activity ready", timeout=30)
    words = ["Cooking", "cooking", "eating", "Cooking", "idle", "idle", "eating", "eating", "tv", "idle"] * 3
    with ZenohBus(HOME, "sim", router=zenoh_router.endpoint) as bus:
        raw = bus.publisher(keys.raw_activity(HOME, "cam"), RawActivityLabel)
        clock = bus.publisher(keys.clock(HOME), Clock)
        assert raw.wait_for_subscribers(10) and clock.wait_for_subscribers(10)
        for k, word in enumerate(words):
            raw.put(RawActivityLabel(header=Header(stamp_ns=10**18 + k), label=word, confidence=0.9))
            clock.put(Clock(header=Header(stamp_ns=10**18 + k), tick=k))
            time.sleep(0.02)
        # the clock of tick k closes tick k-1: one more closes the last word's tick
        clock.put(Clock(header=Header(stamp_ns=10**18 + len(words)), tick=len(words)))
        _wait_recorded(bus, 3 * len(words))
    first.stop()
    rec.stop()
    (path,) = tmp_path.glob("*.mcap")
    recorded = [(m.message.tick, m.message.label) for m in Recording(path).messages(key=keys.activity_label(HOME))]
    assert len(recorded) == len(words)

    second = hearth_process([*activity_args, "--home", "again"])
    second.wait_for("activity ready", timeout=30)
    got: list[tuple[int, str]] = []
    with ZenohBus("again", "listener", router=zenoh_router.endpoint) as listener:
        listener.subscribe(keys.activity_label("again"), ActivityObservation, lambda k, m: got.append((m.tick, m.label)))
        replayer = hearth_process(["audit", "replay", str(path), "--router", zenoh_router.endpoint, "--home", "again",
                                   "--key", "hearth/*/cam/**", "--key", "hearth/*/sim/clock", "--speed", "2"])
        assert replayer.proc.wait(60) == 0, replayer.output
        deadline = time.monotonic() + 10
        while len(got) < len(recorded) and time.monotonic() < deadline:
            time.sleep(0.05)
    assert got == recorded
