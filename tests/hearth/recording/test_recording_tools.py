"""The small pieces: key globs, household time parsing, Header stamps, export, replay timing,
and `hearth audit` end to end on real files."""

from __future__ import annotations

import csv
import io
import json

import pytest

from hearth.commands import audit
from hearth.msgs import ActivityObservation, Header
from hearth.recording import Recording, WriterConfig
from hearth.recording.export import write_csv, write_json
from hearth.recording.keyglob import key_matches
from hearth.recording.replay import rehome, replay
from hearth.recording.schemas import Stamp, stamp_reader
from hearth.recording.times import parse_household_time


@pytest.mark.parametrize("pattern,key,ok", [
    ("hearth/h1/**", "hearth/h1/activity/label", True),
    ("hearth/h1/**", "hearth/h2/activity/label", False),
    ("hearth/*/activity/label", "hearth/h1/activity/label", True),
    ("hearth/*/label", "hearth/h1/activity/label", False),
    ("**/label", "hearth/h1/activity/label", True),
    ("hearth/h1/pred*/**", "hearth/h1/predictor/prediction", True),
    ("hearth/**/label", "hearth/label", True),  # ** may be empty
    ("hearth/h1/activity/label", "hearth/h1/activity/label", True),
])
def test_key_glob(pattern, key, ok):
    assert key_matches(pattern, key) is ok


def test_household_time_forms():
    day = 1_772_438_400 * 10**9 + 5 * 3600 * 10**9  # 2026-03-02 13:00 UTC
    assert parse_household_time("08:30", day) == 1_772_438_400 * 10**9 + 30 * 60 * 10**9
    assert parse_household_time("2026-03-02T08:30:00") == 1_772_438_400 * 10**9 + 30 * 60 * 10**9
    assert parse_household_time("2026-03-02T09:30:00+01:00") == 1_772_438_400 * 10**9 + 30 * 60 * 10**9
    assert parse_household_time("12345") == 12345
    with pytest.raises(ValueError, match="household time"):
        parse_household_time("tomorrow-ish")
    with pytest.raises(ValueError, match="no household stamps"):
        parse_household_time("08:30", None)


def test_stamp_reader_reads_the_header_fast_or_slow_and_never_raises():
    read = stamp_reader("hearth.v1.ActivityObservation")
    msg = ActivityObservation(header=Header(stamp_ns=42, seq=7), label="x" * 300)
    assert read(msg.SerializeToString()) == Stamp(42, 7)
    # header written after another field (legal protobuf): found by the full decode
    header = Header(stamp_ns=5, seq=2).SerializeToString()
    tail_first = ActivityObservation(label="y").SerializeToString() + b"\x0a" + bytes([len(header)]) + header
    assert read(tail_first) == Stamp(5, 2)
    assert read(ActivityObservation(label="no header").SerializeToString()) is None
    assert read(msg.SerializeToString()[:5]) is None  # cut inside the header
    assert read(b"\xff\xff\xff") is None
    assert stamp_reader("google.protobuf.Timestamp")(b"\x08\x01") is None  # a type without Header
    assert stamp_reader("nobody.Knows")(b"\x08\x01") is None


def test_export_csv_and_json(session):
    w, written = session
    rec = Recording(w.files)
    buf = io.StringIO()
    n = write_csv(rec.messages(key="**/label"), buf)
    rows = list(csv.DictReader(io.StringIO(buf.getvalue())))
    assert n == len(rows) == 50
    assert rows[3]["label"] == "watching_tv" and rows[3]["tick"] == "3" and rows[3]["confidence"] == "0.5"
    assert rows[3]["header.stamp_ns"] == rows[3]["household_time_ns"]
    assert rows[0]["household_time"] == "2026-03-02 08:00:00.000"
    buf = io.StringIO()
    assert write_json(rec.messages(key="**/scene_graph", limit=2), buf) == 2
    data = json.loads(buf.getvalue())
    assert data[1]["message"]["relations"][0]["object"] == "mug_0"
    assert isinstance(data[1]["message"]["header"]["stamp_ns"], int)  # numbers stay numbers
    buf = io.StringIO()
    assert write_json(iter(()), buf) == 0 and json.loads(buf.getvalue()) == []


def test_replay_keeps_the_recorded_rhythm_divided_by_speed(session):
    w, written = session
    now = [0.0]
    sleeps = []

    def sleep(s):
        sleeps.append(s)
        now[0] += s

    sent = []
    rep = replay(Recording(w.files).messages(decode=False), lambda k, p, s: sent.append((k, p, s)), speed=10,
                 home="again", clock=lambda: now[0], sleep=sleep)
    assert rep.published == len(sent) == len(written)
    assert sent[0][0] == "hearth/again/sim/clock" and sent[0][2] == "hearth.v1.Clock"
    assert [p for _, p, _ in sent] == [m.SerializeToString() for _, m, _ in written]
    # messages were received 1 ms apart: at 10x, 0.1 ms apart
    assert rep.recorded_span_s == pytest.approx((len(written) - 1) * 1e-3)
    assert now[0] == pytest.approx(rep.recorded_span_s / 10)
    assert rehome("hearth/h1/a/b", None) == "hearth/h1/a/b" and rehome("other/x", "h2") == "other/x"
    with pytest.raises(ValueError):
        replay([], lambda *a: None, speed=-1)


def test_audit_commands_on_real_files(make_session, tmp_path, capsys):
    w, written = make_session(tmp_path / "rec", n_ticks=40, config=WriterConfig(chunk_bytes=8192))
    path = str(w.files[0])
    assert audit.main(["info", path]) == 0
    out = capsys.readouterr().out
    assert "120 messages on 3 channels" in out and "hearth/h1/activity/label" in out and "complete" in out

    assert audit.main(["show", path, "--key", "**/label", "--since", "08:30", "--until", "09:00"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3 and all("hearth/h1/activity/label" in line for line in lines)
    assert lines[0].startswith("2026-03-02 08:30:00.000") and 'label: "watching_tv"' in lines[0]

    assert audit.main(["show", path, "--key", "**/label", "--key", "**/clock", "--exclude", "**/sim/**",
                       "--limit", "0"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 40 and all("/activity/label" in line for line in lines)

    assert audit.main(["verify", path]) == 0
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(w.files[0].read_bytes()[: w.files[0].stat().st_size // 2])
    assert audit.main(["verify", str(cut)]) == 1
    assert "truncated" in capsys.readouterr().out
    assert audit.main(["info", str(cut)]) == 0
    assert "truncated" in capsys.readouterr().out
    assert audit.main(["recover", str(cut), "--out", str(tmp_path / "fixed.mcap")]) == 0
    assert "saved" in capsys.readouterr().out
    assert audit.main(["verify", str(tmp_path / "fixed.mcap")]) == 0

    out_csv = tmp_path / "labels.csv"
    assert audit.main(["export", path, "--key", "**/label", "--format", "csv", "--out", str(out_csv)]) == 0
    assert len(list(csv.DictReader(open(out_csv)))) == 40

    assert audit.main(["show", str(tmp_path / "missing.mcap")]) == 2
    (tmp_path / "not.mcap").write_text("hello")
    assert audit.main(["show", str(tmp_path / "not.mcap")]) == 2
    assert "not an MCAP file" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        audit.main(["export", path, "--format", "csv", "--out", "x"])  # --key is required


def test_audit_session_flag_reads_every_numbered_file(make_session, tmp_path, capsys):
    w, written = make_session(tmp_path / "rot", n_ticks=100, config=WriterConfig(chunk_bytes=4096, rotate_bytes=15_000))
    assert len(w.files) >= 2
    assert audit.main(["info", str(w.files[1]), "--session"]) == 0
    assert f"{len(written)} messages on 3 channels" in capsys.readouterr().out
    assert audit.main(["info", str(tmp_path / "rot")]) == 0  # a directory = its files
    assert f"{len(written)} messages" in capsys.readouterr().out


def test_summary_counts_messages_missing_from_the_seq_sequence(tmp_path, capsys):
    from hearth.recording import McapFileWriter
    from hearth.recording.summary import summarize

    with McapFileWriter(tmp_path / "gaps.mcap") as w:
        for seq in (1, 2, 5, 6, 1, 2):  # 3 and 4 lost; then the publisher restarted
            w.write_message("hearth/h1/activity/label", ActivityObservation(header=Header(stamp_ns=seq, seq=seq)))
        for seq in (4, 5):  # this one was publishing before the recording started
            w.write_message("hearth/h1/sim/clock", ActivityObservation(header=Header(stamp_ns=seq, seq=seq)))
    s = summarize(Recording(tmp_path / "gaps.mcap"))
    assert s.messages == 8 and s.missing == 2
    assert audit.main(["info", str(tmp_path / "gaps.mcap")]) == 0
    out = capsys.readouterr().out
    assert "missing: 2 messages" in out and "hearth/h1/sim/clock (from seq 4)" in out


def test_audit_plot_draws_a_timeline(session, tmp_path, capsys):
    w, written = session
    out = tmp_path / "timeline.png"
    assert audit.main(["plot", str(w.files[0]), "--out", str(out), "--exclude", "**/clock"]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "100 messages on 2 channels" in capsys.readouterr().out
    assert audit.main(["plot", str(w.files[0]), "--out", str(out), "--key", "hearth/nobody/**"]) == 2
    assert "no messages to plot" in capsys.readouterr().err
