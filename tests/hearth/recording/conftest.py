"""Messages and files the recording tests share (as fixtures: importlib mode has no sibling imports)."""

from __future__ import annotations

from pathlib import Path

import pytest

from hearth.msgs import ActivityObservation, Clock, Header, SceneGraph
from hearth.recording import SessionInfo, SessionWriter, WriterConfig

T0 = 1_772_438_400 * 10**9  # 2026-03-02 08:00:00 UTC, household clock
TICK = 600 * 10**9  # 10 household minutes


def day_messages(n_ticks: int, home: str = "h1"):
    """(key, message) pairs of a small household day: clock, activity label and scene per tick."""
    labels = ["cooking", "eating", "idle", "watching_tv"]
    for k in range(n_ticks):
        st = T0 + k * TICK
        yield f"hearth/{home}/sim/clock", Clock(header=Header(stamp_ns=st, seq=k + 1, source="sim"), tick=k,
                                                minute_of_day=480 + 10 * k, day="000")
        yield f"hearth/{home}/activity/label", ActivityObservation(
            header=Header(stamp_ns=st, seq=k + 1, source="activity"), label=labels[k % 4], tick=k, confidence=0.5)
        g = SceneGraph(header=Header(stamp_ns=st, seq=k + 1, source="mapping"))
        for i in range(20):
            g.relations.add(object=f"mug_{i}", parent="kitchen_counter_1" if (i + k) % 2 else "table_1",
                            confidence=1.0, last_seen_ns=st)
        yield f"hearth/{home}/mapping/scene_graph", g


def write_session(out_dir: Path, n_ticks: int = 50, config: WriterConfig = WriterConfig(), home: str = "h1",
                  log_time_start: int = 1_800_000_000 * 10**9) -> tuple[SessionWriter, list]:
    """A closed session with deterministic receive times (1 ms apart); returns (writer, messages)."""
    written = []
    with SessionWriter(out_dir, SessionInfo(home, {"predictor": "slate_pro"}, {"chunk": config.chunk_bytes},
                                            started_ns=log_time_start), config) as w:
        for i, (key, msg) in enumerate(day_messages(n_ticks, home)):
            log_time = log_time_start + i * 1_000_000
            w.write_message(key, msg, log_time_ns=log_time)
            written.append((key, msg, log_time))
    return w, written


@pytest.fixture
def day():
    return day_messages


@pytest.fixture
def session(tmp_path):
    """A closed 50-tick session in tmp_path/rec (default writer config): (SessionWriter, written)."""
    return write_session(tmp_path / "rec")


@pytest.fixture
def make_session():
    return write_session
