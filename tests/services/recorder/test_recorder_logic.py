"""The recorder without a network: queue + writer thread, counts, seq-gap detection, and the
service wired on an InMemoryBus through the real service runner."""

from __future__ import annotations

import threading

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.msgs import ActivityObservation, Clock, Header
from hearth.recording import Recording, SessionInfo, WriterConfig, verify
from hearth.runtime import ServiceRunner
from hearth.recording.seq import SeqTracker
from services.recorder.logic import Recorder
from services.recorder.service import RecorderConfig, RecorderService


def _label(seq: int, stamp: int) -> bytes:
    return ActivityObservation(header=Header(stamp_ns=stamp, seq=seq), label="cooking").SerializeToString()


def test_seq_tracker_counts_skipped_messages_and_accepts_restarts():
    t = SeqTracker()
    assert [t.see("a", s) for s in (1, 2, 3, 6, 7)] == [0, 0, 0, 2, 0]
    assert t.see("a", 1) == 0  # publisher restarted
    assert t.see("b", 5) == 0  # first seen mid-stream: nothing known to be missing
    assert t.see("a", 3) == 1


def test_recorder_writes_everything_submitted_from_another_thread(tmp_path):
    rec = Recorder(tmp_path, SessionInfo("h1"), WriterConfig(chunk_bytes=8192))
    n = 5000

    def produce():
        for i in range(1, n + 1):
            rec.submit("hearth/h1/activity/label", _label(i, 1000 + i), "hearth.v1.ActivityObservation")
            if i % 2 == 0:
                rec.submit("hearth/h1/x/raw", b"\x00\x01", None)

    t = threading.Thread(target=produce)
    t.start()
    t.join()
    rec.close()
    assert rec.stats.received == rec.stats.written == n + n // 2
    assert rec.stats.seq_gaps == 0 and rec.stats.write_errors == 0
    (path,) = rec.files
    assert verify(path).ok
    got = list(Recording(path).messages(key="**/label"))
    assert [m.sequence for m in got] == list(range(1, n + 1))
    assert [m.publish_time_ns for m in got] == [1000 + i for i in range(1, n + 1)]
    assert all(m.log_time_ns > 1_700_000_000 * 10**9 for m in got)  # receive time, wall clock
    assert len(list(Recording(path).messages(key="**/raw"))) == n // 2


def test_recorder_counts_gaps_in_a_publishers_sequence(tmp_path):
    rec = Recorder(tmp_path, SessionInfo("h1"))
    for seq in (1, 2, 5, 6, 9):
        rec.submit("hearth/h1/activity/label", _label(seq, seq), "hearth.v1.ActivityObservation")
    rec.close()
    assert rec.stats.seq_gaps == 4 and rec.stats.written == 5


def test_service_records_a_home_through_the_runner(tmp_path):
    net = InMemoryNetwork()
    cfg = RecorderConfig(home="h1", out_dir=str(tmp_path), models={"predictor": "slate_pro"}, flush_interval_s=0.1)
    bus = InMemoryBus("h1", "recorder", net)
    runner = ServiceRunner(RecorderService, cfg, bus)
    runner.start()
    pub = InMemoryBus("h1", "sim", net)
    other_home = InMemoryBus("h2", "sim", net)
    for k in range(50):
        pub.publish(keys.clock("h1"), Clock(header=Header(stamp_ns=10**18 + k), tick=k))
        pub.publish(keys.activity_label("h1"), ActivityObservation(header=Header(stamp_ns=10**18 + k), label="eating"))
        other_home.publish(keys.clock("h2"), Clock(header=Header(stamp_ns=k), tick=k))  # not ours
    runner.publish_health()  # the recorder records its own health like any other message
    svc = runner.service
    svc.recorder.close()  # drain now so the health below reports final counts
    health = runner.health()
    assert health.counters["written"] == health.counters["received"] == 101
    assert "recording hearth/h1/**" in health.detail
    runner.stop()
    bus.close()
    (path,) = svc.recorder.files
    rec = Recording(path)
    counts = {}
    for m in rec.messages():
        counts[m.key] = counts.get(m.key, 0) + 1
    assert counts[keys.clock("h1")] == 50 and counts[keys.activity_label("h1")] == 50
    assert keys.clock("h2") not in counts
    (own_health,) = rec.messages(key="hearth/h1/recorder/health")
    assert own_health.message.service == "recorder" and own_health.schema_name == "hearth.v1.ServiceHealth"
    (session,) = rec.sessions()
    assert session.home == "h1" and session.models == {"predictor": "slate_pro"}
    assert session.config["out_dir"] == str(tmp_path)
    assert verify(path).ok


def test_a_sample_that_cannot_be_written_is_counted_and_the_rest_recorded(tmp_path):
    rec = Recorder(tmp_path, SessionInfo("h1"))
    rec.submit("hearth/h1/activity/label", _label(1, 1), "hearth.v1.ActivityObservation")
    rec.submit("hearth/h1/activity/label", _label(2, 2), "hearth.v1.ActivityObservation", receive_ns=-5)  # bad clock
    rec.submit("hearth/h1/activity/label", _label(3, -7), "hearth.v1.ActivityObservation")  # negative stamp
    rec.submit("hearth/h1/activity/label", b"not protobuf \xff", "hearth.v1.ActivityObservation")
    rec.submit("hearth/h1/activity/label", _label(4, 4), "hearth.v1.ActivityObservation")
    rec.close()
    assert (rec.stats.received, rec.stats.written, rec.stats.write_errors) == (5, 4, 1)
    assert verify(rec.files[0]).ok  # the failed sample left no half-written record behind
    got = list(Recording(rec.files[0]).messages(decode=False))
    assert [m.sequence for m in got] == [1, 3, 0, 4]
    assert got[1].publish_time_ns == got[1].log_time_ns  # the negative stamp was not kept
