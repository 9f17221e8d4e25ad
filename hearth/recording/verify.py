"""`verify`: read every record of an MCAP file and report what is wrong with it.

Checks: magic at both ends, Header first, every record parses, every chunk decompresses and
matches its CRC, every message names a known channel and every channel a known schema, message
times lie inside their chunk's range, the DataEnd CRC of the data section, the summary CRC, the
summary's statistics and chunk indexes against what the data section really holds, and (as a
warning) the presence of Hearth's session metadata.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, Message, Metadata, Schema, Statistics

from hearth.recording.scan import ScanResult, open_chunk, scan, summary_crc
from hearth.recording.session import SESSION_METADATA


@dataclass
class VerifyReport:
    path: Path
    size: int = 0
    complete: bool = False  # footer and closing magic present
    messages: int = 0  # messages readable in the data section
    chunks: int = 0
    bad_chunks: int = 0
    schemas: int = 0
    channels: int = 0
    metadata: int = 0
    problems: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems

    def lines(self) -> list[str]:
        head = "OK" if self.ok else f"{len(self.problems)} problem(s)"
        out = [
            f"{self.path}: {head}",
            f"  {self.size} bytes, {self.chunks} chunks ({self.bad_chunks} bad), {self.messages} messages, "
            f"{self.channels} channels, {self.schemas} schemas, {self.metadata} metadata records",
        ]
        out += [f"  problem: {p}" for p in self.problems]
        out += [f"  warning: {w}" for w in self.warnings]
        if not self.complete and self.chunks:
            out.append(f"  -> `hearth audit recover {self.path} --out FILE` salvages the complete chunks")
        return out


def _register(rec, schemas: dict, channels: dict, problems: list[str], where: str) -> None:
    table = schemas if isinstance(rec, Schema) else channels
    old = table.get(rec.id)
    if old is not None and old != rec:
        problems.append(f"{where}: {type(rec).__name__.lower()} {rec.id} redefined differently")
    table[rec.id] = rec
    if isinstance(rec, Channel) and rec.schema_id and rec.schema_id not in schemas:
        problems.append(f"{where}: channel {rec.id} ({rec.topic}) names unknown schema {rec.schema_id}")


def verify(path: str | Path) -> VerifyReport:
    path = Path(path)
    rep = VerifyReport(path)
    res = ScanResult(path)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    counts: Counter[int] = Counter()
    chunk_offsets: dict[int, Chunk] = {}
    log_times: list[int] = []
    stats: Statistics | None = None
    indexes: list[ChunkIndex] = []
    in_summary = False
    first = True
    has_session = False

    def message(msg: Message, where: str) -> None:
        if msg.channel_id not in channels:
            rep.problems.append(f"{where}: message on unknown channel {msg.channel_id}")
            return
        counts[msg.channel_id] += 1
        log_times.append(msg.log_time)

    for offset, rec in scan(path, res):
        where = f"byte {offset}"
        if first and not isinstance(rec, Header):
            rep.problems.append(f"first record is {type(rec).__name__}, not Header")
        first = False
        if isinstance(rec, Chunk):
            rep.chunks += 1
            chunk_offsets[offset] = rec
            try:
                inner = open_chunk(rec)
            except McapError as exc:
                rep.bad_chunks += 1
                rep.problems.append(f"chunk at {where}: {exc}")
                continue
            for r in inner:
                if isinstance(r, (Schema, Channel)):
                    _register(r, schemas, channels, rep.problems, f"chunk at {where}")
                elif isinstance(r, Message):
                    message(r, f"chunk at {where}")
                    if not rec.message_start_time <= r.log_time <= rec.message_end_time:
                        rep.problems.append(f"chunk at {where}: message log_time outside the chunk's range")
        elif isinstance(rec, (Schema, Channel)):
            if in_summary:
                known = (schemas if isinstance(rec, Schema) else channels).get(rec.id)
                if known is not None and known != rec:
                    rep.problems.append(f"summary {type(rec).__name__.lower()} {rec.id} differs from the data section's")
            else:
                _register(rec, schemas, channels, rep.problems, where)
        elif isinstance(rec, Message):
            message(rec, where)
        elif isinstance(rec, Metadata):
            rep.metadata += 1
            if rec.name == SESSION_METADATA:
                has_session = True
                if not rec.metadata.get("session"):
                    rep.warnings.append(f"{where}: {SESSION_METADATA} record without a session id")
        elif isinstance(rec, DataEnd):
            in_summary = True
            if rec.data_section_crc and rec.data_section_crc != res.data_crc:
                rep.problems.append(
                    f"data section CRC mismatch (stored {rec.data_section_crc:#010x}, computed {res.data_crc:#010x})"
                )
        elif isinstance(rec, Statistics):
            stats = rec
        elif isinstance(rec, ChunkIndex):
            indexes.append(rec)
        elif isinstance(rec, Footer) and rec.summary_crc:
            actual = summary_crc(path, offset, rec)
            if actual != rec.summary_crc:
                rep.problems.append(f"summary CRC mismatch (stored {rec.summary_crc:#010x}, computed {actual:#010x})")

    rep.size, rep.complete = res.size, res.complete
    rep.messages = sum(counts.values())
    rep.schemas, rep.channels = len(schemas), len(channels)
    rep.problems += res.problems
    if res.stop_reason:
        rep.problems.append(res.stop_reason)
    if rep.complete:
        _check_summary(rep, stats, indexes, chunk_offsets, counts, log_times)
    if not has_session:
        rep.warnings.append(f"no {SESSION_METADATA} metadata (not written by the Hearth recorder?)")
    return rep


def _check_summary(rep, stats, indexes, chunk_offsets, counts, log_times) -> None:
    if stats is None:
        rep.warnings.append("no Statistics record in the summary")
    else:
        if stats.message_count != rep.messages:
            rep.problems.append(f"statistics say {stats.message_count} messages, the data section holds {rep.messages}")
        if dict(stats.channel_message_counts) != {k: v for k, v in counts.items() if v}:
            rep.problems.append("statistics' per-channel message counts differ from the data section")
        if stats.chunk_count != rep.chunks:
            rep.problems.append(f"statistics say {stats.chunk_count} chunks, the data section holds {rep.chunks}")
        if log_times and (stats.message_start_time, stats.message_end_time) != (min(log_times), max(log_times)):
            rep.problems.append("statistics' message time range differs from the messages'")
    if indexes or chunk_offsets:
        for idx in indexes:
            chunk = chunk_offsets.get(idx.chunk_start_offset)
            if chunk is None:
                rep.problems.append(f"chunk index points at byte {idx.chunk_start_offset}, where no chunk starts")
            elif (idx.message_start_time, idx.message_end_time) != (chunk.message_start_time, chunk.message_end_time):
                rep.problems.append(f"chunk index for byte {idx.chunk_start_offset} has the wrong time range")
        if len(indexes) != len(chunk_offsets):
            rep.problems.append(f"{len(indexes)} chunk indexes for {len(chunk_offsets)} chunks")
