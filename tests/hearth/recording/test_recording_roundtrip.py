"""Write real MCAP files and read them back: with hearth.recording and with the plain mcap reader
(as Foxglove/Lichtblick or any third-party tool would)."""

from __future__ import annotations

import json

from google.protobuf import timestamp_pb2
from google.protobuf.descriptor_pb2 import FileDescriptorSet
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from hearth.msgs import ActivityObservation, Header
from hearth.recording import McapFileWriter, Recording, SessionInfo, SessionWriter, WriterConfig, verify
from hearth.recording.session import SESSION_METADATA, session_files


def test_round_trip_decodes_every_message_in_order(session):
    w, written = session
    got = list(Recording(w.files).messages())
    assert len(got) == len(written) == 150
    for m, (key, msg, log_time) in zip(got, written):
        assert m.key == key
        assert m.schema_name == msg.DESCRIPTOR.full_name
        assert m.log_time_ns == log_time  # receive time
        assert m.publish_time_ns == msg.header.stamp_ns  # household stamp from the Header
        assert m.sequence == msg.header.seq
        assert m.message.SerializeToString() == msg.SerializeToString()


def test_plain_mcap_reader_sees_protobuf_schemas_with_imports(session):
    w, written = session
    with open(w.files[0], "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary.statistics.message_count == len(written)
        topics = {c.topic: c for c in summary.channels.values()}
        assert set(topics) == {"hearth/h1/sim/clock", "hearth/h1/activity/label", "hearth/h1/mapping/scene_graph"}
        label = topics["hearth/h1/activity/label"]
        schema = summary.schemas[label.schema_id]
        assert (schema.encoding, schema.name, label.message_encoding) == ("protobuf", "hearth.v1.ActivityObservation", "protobuf")
        files = [fd.name for fd in FileDescriptorSet.FromString(schema.data).file]
        assert files == ["hearth/v1/header.proto", "hearth/v1/activity.proto"]  # imports first
        decoded = [(c.topic, d) for _, c, _, d in reader.iter_decoded_messages(topics=["hearth/h1/activity/label"])]
    assert [d.label for _, d in decoded] == [m.label for k, m, _ in written if k.endswith("/label")]
    with open(w.files[0], "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert meta[SESSION_METADATA]["home"] == "h1"
    assert json.loads(meta[SESSION_METADATA]["models"]) == {"predictor": "slate_pro"}
    assert meta["hearth.file_end"] == {"messages": "150", "reason": "closed"}


def test_key_glob_and_time_filters(session):
    w, written = session
    rec = Recording(w.files)
    assert {m.key for m in rec.messages(key="hearth/*/activity/**")} == {"hearth/h1/activity/label"}
    assert len(list(rec.messages(key="**/clock"))) == 50
    assert list(rec.messages(key="hearth/h2/**")) == []
    stamps = sorted({msg.header.stamp_ns for _, msg, _ in written})
    lo, hi = stamps[10], stamps[20]
    got = list(rec.messages(key="**/label", household_since_ns=lo, household_until_ns=hi))
    assert [m.message.tick for m in got] == list(range(10, 20))
    log_times = [t for *_, t in written]
    got = list(rec.messages(since_ns=log_times[5], until_ns=log_times[9], decode=False))
    assert [m.log_time_ns for m in got] == log_times[5:9] and all(m.message is None for m in got)
    assert len(list(rec.messages(limit=7))) == 7


def test_rotation_by_size_gives_numbered_files_each_with_session_metadata(make_session, tmp_path):
    cfg = WriterConfig(chunk_bytes=4096, rotate_bytes=20_000)
    w, written = make_session(tmp_path / "rot", n_ticks=200, config=cfg)
    assert len(w.files) >= 3
    assert [p.name[-9:] for p in w.files] == [f"_{i:03d}.mcap" for i in range(len(w.files))]
    assert session_files(w.files[1]) == w.files
    for i, p in enumerate(w.files):
        assert verify(p).ok, verify(p).lines()
        rec = Recording(p)
        (sess,) = rec.sessions()
        assert sess.home == "h1" and sess.id == w.session.id
        meta = dict((name, d) for _, name, d in rec.metadata())
        assert meta[SESSION_METADATA]["file_index"] == str(i)
    got = list(Recording(w.files).messages(decode=False))
    assert [m.log_time_ns for m in got] == [t for *_, t in written]


def test_rotation_by_time(tmp_path, monkeypatch):
    import hearth.recording.writer as writer_mod

    now = [1000.0]
    monkeypatch.setattr(writer_mod.time, "monotonic", lambda: now[0])
    with SessionWriter(tmp_path, SessionInfo("h1"), WriterConfig(rotate_s=60, rotate_bytes=0)) as w:
        for i in range(7):  # one every 25 s: new files before the 4th (75 s) and 7th (150 s)
            w.write_message("hearth/h1/a/b", timestamp_pb2.Timestamp(seconds=i))
            now[0] += 25
    assert [len(list(Recording(p).messages())) for p in w.files] == [3, 3, 1]


def test_small_chunks_and_time_flush_reach_the_disk_before_close(tmp_path, monkeypatch):
    import hearth.recording.writer as writer_mod

    now = [0.0]
    monkeypatch.setattr(writer_mod.time, "monotonic", lambda: now[0])
    w = McapFileWriter(tmp_path / "a.mcap", WriterConfig(chunk_bytes=64 * 1024, flush_interval_s=1.0, compression="none"))
    msg = ActivityObservation(header=Header(stamp_ns=1), label="x" * 900)
    for _ in range(70):  # ~64 KiB of messages: the first chunk closes by size
        w.write_message("hearth/h1/activity/label", msg)
    size_after_chunk = (tmp_path / "a.mcap").stat().st_size
    assert size_after_chunk > 60_000  # written through to the OS, not sitting in a buffer
    w.write_message("hearth/h1/activity/label", msg)
    assert (tmp_path / "a.mcap").stat().st_size == size_after_chunk  # filling the next chunk
    now[0] += 1.5
    w.tick()  # idle flush after flush_interval_s
    assert (tmp_path / "a.mcap").stat().st_size > size_after_chunk
    w.close()
    assert verify(tmp_path / "a.mcap").ok


def test_well_known_types_and_unknown_schemas(tmp_path):
    with McapFileWriter(tmp_path / "a.mcap") as w:
        w.write_message("hearth/h1/x/ts", timestamp_pb2.Timestamp(seconds=5), log_time_ns=10)
        w.write("hearth/h1/x/blob", b"\x01\x02\x03", "vendor.v9.NotLoadedHere", log_time_ns=11)
        w.write("hearth/h1/activity/label", b"\xff\xff not protobuf", "hearth.v1.ActivityObservation", log_time_ns=12)
    got = {m.key: m for m in Recording(tmp_path / "a.mcap").messages(key="hearth/h1/x/**")}
    assert got["hearth/h1/x/ts"].message.seconds == 5
    assert got["hearth/h1/x/ts"].publish_time_ns == 10  # no Header: publish_time = receive time
    blob = got["hearth/h1/x/blob"]
    assert blob.message is None and blob.data == b"\x01\x02\x03" and blob.schema_name == "vendor.v9.NotLoadedHere"
    (bad,) = Recording(tmp_path / "a.mcap").messages(key="**/label")
    assert bad.data.startswith(b"\xff\xff") and bad.publish_time_ns == 12  # kept, unstamped
    assert bad.message is None and "DecodeError" in bad.decode_error  # shown, not fatal
    assert verify(tmp_path / "a.mcap").ok


def test_writer_refuses_to_overwrite_a_recording(tmp_path):
    import pytest

    (tmp_path / "a.mcap").write_bytes(b"precious")
    with pytest.raises(FileExistsError):
        McapFileWriter(tmp_path / "a.mcap")
    assert (tmp_path / "a.mcap").read_bytes() == b"precious"


def test_a_restarted_session_continues_the_numbering(tmp_path):
    info = SessionInfo("h1", session_id="fixed")
    for run in range(2):
        with SessionWriter(tmp_path, info, WriterConfig(rotate_bytes=3000, chunk_bytes=1024, compression="none")) as w:
            for i in range(60):
                w.write_message("hearth/h1/a/b", timestamp_pb2.Timestamp(seconds=run * 100 + i))
        assert len(w.files) >= 2
    names = sorted(p.name for p in tmp_path.glob("fixed_*.mcap"))
    assert names == [f"fixed_{i:03d}.mcap" for i in range(len(names))]
    seconds = [m.message.seconds for m in Recording(sorted(tmp_path.glob("fixed_*.mcap"))).messages()]
    assert seconds == list(range(60)) + list(range(100, 160))
