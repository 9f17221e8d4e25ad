"""What a recording holds: files, sessions, channels, counts and time spans (for `audit info`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from hearth.recording.reader import Recording
from hearth.recording.seq import SeqTracker
from hearth.recording.session import SessionInfo


def format_ns(ns: int | None) -> str:
    """Unix ns -> "2026-03-02 08:30:00.000" (UTC); "-" for None."""
    if ns is None:
        return "-"
    return datetime.fromtimestamp(ns / 1e9, tz=timezone.utc).strftime("%Y-%m-%d %H:%M:%S.%f")[:-3]


@dataclass
class ChannelSummary:
    key: str
    schema: str
    count: int = 0
    bytes: int = 0
    first_household_ns: int | None = None
    last_household_ns: int | None = None
    missing: int = 0  # messages absent from the Header.seq sequence (lost before recording)
    first_seq: int = 0  # first Header.seq seen (> 1: the publisher started before the recording)

    def add(self, publish_ns: int, size: int) -> None:
        self.count += 1
        self.bytes += size
        if self.first_household_ns is None or publish_ns < self.first_household_ns:
            self.first_household_ns = publish_ns
        if self.last_household_ns is None or publish_ns > self.last_household_ns:
            self.last_household_ns = publish_ns


@dataclass
class RecordingSummary:
    files: list[Path]
    truncated: list[Path]
    sessions: list[SessionInfo]
    channels: dict[tuple[str, str], ChannelSummary] = field(default_factory=dict)
    first_log_ns: int | None = None
    last_log_ns: int | None = None

    @property
    def messages(self) -> int:
        return sum(c.count for c in self.channels.values())

    @property
    def household_span(self) -> tuple[int | None, int | None]:
        firsts = [c.first_household_ns for c in self.channels.values() if c.first_household_ns is not None]
        lasts = [c.last_household_ns for c in self.channels.values() if c.last_household_ns is not None]
        return (min(firsts) if firsts else None, max(lasts) if lasts else None)

    @property
    def missing(self) -> int:
        return sum(c.missing for c in self.channels.values())


def summarize(recording: Recording, key: str | None = None) -> RecordingSummary:
    """Counts every message (undecoded) of the recording, truncated files up to their damage,
    and the messages missing from each channel's Header.seq sequence."""
    out = RecordingSummary(recording.files, recording.truncated_files(), recording.sessions())
    seqs = SeqTracker()
    for m in recording.messages(key=key, decode=False):
        ch = out.channels.get((m.key, m.schema_name))
        if ch is None:
            ch = out.channels[(m.key, m.schema_name)] = ChannelSummary(m.key, m.schema_name)
        ch.add(m.publish_time_ns, len(m.data))
        ch.missing += seqs.see(m.key, m.sequence)
        if not ch.first_seq:
            ch.first_seq = m.sequence
        if out.first_log_ns is None or m.log_time_ns < out.first_log_ns:
            out.first_log_ns = m.log_time_ns
        if out.last_log_ns is None or m.log_time_ns > out.last_log_ns:
            out.last_log_ns = m.log_time_ns
    return out
