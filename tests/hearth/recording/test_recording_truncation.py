"""Truncated and damaged files: verify says what is wrong, the reader reads what is whole,
recover salvages every complete chunk into a new valid file (and only loses the last chunk)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap

import pytest
from mcap.reader import NonSeekingReader, make_reader
from mcap_protobuf.decoder import DecoderFactory

from hearth.recording import Recording, WriterConfig, recover, verify


def _chunk_ends(path):
    """(end offset, messages in it) for each chunk, from the complete file's index."""
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    out = []
    with open(path, "rb") as f:
        reader = make_reader(f)
        for idx in summary.chunk_indexes:
            n = sum(1 for _ in _messages_between(reader, idx))
            out.append((idx.chunk_start_offset + idx.chunk_length, n))
    return out


def _messages_between(reader, idx):
    return reader.iter_messages(starting_at=idx.message_start_time, ending_before=idx.message_end_time + 1)


@pytest.mark.parametrize("where", [0.3, 0.6, 0.995, "summary"])
def test_cut_file_is_reported_read_and_recovered_up_to_its_last_whole_chunk(make_session, tmp_path, where):
    w, written = make_session(tmp_path / "rec", n_ticks=120, config=WriterConfig(chunk_bytes=16 * 1024))
    full = w.files[0]
    data = full.read_bytes()
    ends = _chunk_ends(full)
    data_end = ends[-1][0]
    cut_at = data_end + 30 if where == "summary" else int(data_end * where)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:cut_at])
    # messages are written 1 ms apart, so chunk time ranges do not overlap and count exactly
    expected = sum(n for end, n in ends if end <= cut_at)
    if where == "summary":
        assert expected == len(written)
    elif where == 0.995:  # cut inside the last chunk: all but that chunk survive
        assert expected == len(written) - ends[-1][1]
    else:
        assert 0 < expected < len(written)

    rep = verify(cut)
    assert not rep.ok and not rep.complete
    assert any("truncated" in p or "without a footer" in p for p in rep.problems), rep.problems
    assert rep.messages == expected

    with pytest.raises(Exception):  # the stock seeking reader gives up on it
        with open(cut, "rb") as f:
            list(make_reader(f).iter_messages())
    assert len(list(Recording(cut).messages())) == expected  # ours reads what is whole

    stock = 0  # what the stock streaming reader gets out before it hits the cut (FACTS' recipe)
    with open(cut, "rb") as f:
        try:
            for _ in NonSeekingReader(f).iter_messages(log_time_order=False):
                stock += 1
        except Exception:
            pass
    assert stock == expected

    out = tmp_path / "recovered.mcap"
    r = recover(cut, out)
    assert r.messages_saved == expected and not r.source_complete and r.bytes_unread > 0
    assert verify(out).ok, verify(out).lines()
    with open(out, "rb") as f:  # a third-party reader accepts the recovered file
        got = [d for *_, d in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()]
    assert [g.SerializeToString() for g in got] == [m.SerializeToString() for _, m, _ in written[:expected]]
    assert Recording(out).sessions()[0].home == "h1"  # session metadata carried over


def test_damaged_chunk_is_reported_and_stepped_over(make_session, tmp_path):
    w, written = make_session(tmp_path / "rec", n_ticks=120, config=WriterConfig(chunk_bytes=16 * 1024))
    full = w.files[0]
    ends = _chunk_ends(full)
    assert len(ends) >= 4
    data = bytearray(full.read_bytes())
    data[ends[1][0] - 40] ^= 0x55  # inside chunk 1's compressed data
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    rep = verify(bad)
    assert not rep.ok and rep.bad_chunks == 1 and rep.complete
    assert any("chunk at byte" in p for p in rep.problems)
    r = recover(bad, tmp_path / "fixed.mcap")
    assert r.chunks_skipped == 1 and r.source_complete
    assert r.messages_saved == len(written) - ends[1][1]
    assert verify(tmp_path / "fixed.mcap").ok


def test_intact_file_verifies_and_a_wrong_statistic_is_caught(session, tmp_path):
    w, written = session
    assert verify(w.files[0]).ok
    data = w.files[0].read_bytes()
    for offset in (-45, -100, -200):  # inside the summary section, which its CRC covers
        bad = bytearray(data)
        bad[offset] ^= 0x01
        path = tmp_path / f"summary{offset}.mcap"
        path.write_bytes(bytes(bad))
        assert any("summary CRC" in p for p in verify(path).problems), offset


def test_recover_refuses_to_overwrite(session, tmp_path):
    w, _ = session
    with pytest.raises(ValueError):
        recover(w.files[0], w.files[0])
    (tmp_path / "exists.mcap").write_bytes(b"x")
    with pytest.raises(FileExistsError):
        recover(w.files[0], tmp_path / "exists.mcap")


WRITER_CHILD = textwrap.dedent("""
    import sys, time
    from hearth.msgs import ActivityObservation, Header
    from hearth.recording import SessionInfo, SessionWriter, WriterConfig
    w = SessionWriter(sys.argv[1], SessionInfo("h1"), WriterConfig(chunk_bytes=8 * 1024, flush_interval_s=0.05))
    i = 0
    while True:
        i += 1
        w.write_message("hearth/h1/activity/label",
                        ActivityObservation(header=Header(stamp_ns=i, seq=i), label="cooking", tick=i))
        if w._current._pending == 0:  # a chunk just went to the OS: everything so far is durable
            print(i, flush=True)
        time.sleep(0.0002)
""")


def test_writer_killed_with_sigkill_loses_only_the_chunk_in_progress(tmp_path):
    proc = subprocess.Popen([sys.executable, "-c", WRITER_CHILD, str(tmp_path)], stdout=subprocess.PIPE, text=True)
    try:
        durable = 0
        while durable < 2000:
            line = proc.stdout.readline()
            assert line, "writer child died"
            durable = int(line)
        os.kill(proc.pid, signal.SIGKILL)
        for line in proc.stdout:  # chunks that completed between our read and the kill
            durable = int(line)
    finally:
        proc.kill()
        proc.wait(10)
    (path,) = tmp_path.glob("*.mcap")
    rep = verify(path)
    assert not rep.complete
    r = recover(path, tmp_path / "recovered.out")
    assert r.messages_saved >= durable
    seqs = [m.message.header.seq for m in Recording(tmp_path / "recovered.out").messages()]
    assert seqs == list(range(1, len(seqs) + 1))  # a clean prefix, nothing garbled
