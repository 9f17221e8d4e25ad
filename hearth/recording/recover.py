"""`recover`: salvage a truncated or damaged MCAP file into a new, complete one.

A recorder killed mid-file leaves no summary or footer, and the stock readers give up on it. This
walks the file from the front (as `NonSeekingReader(log_time_order=False)` would, but carrying
metadata along and stepping over a damaged chunk instead of stopping), rewrites every readable
schema, channel, message, metadata record and attachment into `out`, and reports what was saved
and what was lost (the chunk being written when the process died never reached the disk whole).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Chunk, DataEnd, Message, Metadata, Schema
from mcap.writer import Writer as McapWriter

from hearth.recording.scan import ScanResult, open_chunk, scan
from hearth.recording.writer import COMPRESSIONS, LIBRARY

RECOVERED_METADATA = "hearth.recovered"


@dataclass
class RecoverReport:
    source: Path
    out: Path
    source_complete: bool = False  # the source already had its footer
    messages_saved: int = 0
    chunks_saved: int = 0
    chunks_skipped: int = 0  # damaged chunks (CRC, decompression) stepped over
    orphans: int = 0  # messages whose channel definition was lost with a damaged chunk
    metadata_saved: int = 0
    bytes_unread: int = 0  # tail of the source that was not a complete record
    stop_reason: str = ""
    problems: list[str] = field(default_factory=list)

    def lines(self) -> list[str]:
        out = [
            f"{self.source} -> {self.out}",
            f"  saved {self.messages_saved} messages in {self.chunks_saved} chunks, {self.metadata_saved} metadata records",
        ]
        if self.source_complete:
            out.append("  the source was complete (it had a footer)")
        else:
            out.append(f"  source ended early: {self.stop_reason}; {self.bytes_unread} trailing bytes dropped")
        if self.chunks_skipped or self.orphans:
            out.append(f"  skipped {self.chunks_skipped} damaged chunks, {self.orphans} messages without a channel")
        out += [f"  problem: {p}" for p in self.problems]
        return out


class _Rewriter:
    """Re-registers schemas and channels in the new file (ids may change) and copies messages."""

    def __init__(self, writer: McapWriter, report: RecoverReport):
        self.w, self.rep = writer, report
        self.schema_ids: dict[int, int] = {}
        self.channel_ids: dict[int, int] = {}
        self.pending_channels: dict[int, Channel] = {}

    def schema(self, s: Schema) -> None:
        if s.id not in self.schema_ids:
            self.schema_ids[s.id] = self.w.register_schema(s.name, s.encoding, s.data)

    def channel(self, c: Channel) -> None:
        if c.id in self.channel_ids:
            return
        if c.schema_id and c.schema_id not in self.schema_ids:
            self.rep.problems.append(f"channel {c.id} ({c.topic}) names schema {c.schema_id}, never seen")
            return
        schema = self.schema_ids.get(c.schema_id, 0)
        self.channel_ids[c.id] = self.w.register_channel(c.topic, c.message_encoding, schema, dict(c.metadata))

    def message(self, m: Message) -> None:
        channel = self.channel_ids.get(m.channel_id)
        if channel is None:
            self.rep.orphans += 1
            return
        self.w.add_message(channel, m.log_time, m.data, m.publish_time, m.sequence)
        self.rep.messages_saved += 1

    def record(self, r) -> None:
        if isinstance(r, Schema):
            self.schema(r)
        elif isinstance(r, Channel):
            self.channel(r)
        elif isinstance(r, Message):
            self.message(r)


def recover(
    source: str | Path,
    out: str | Path,
    compression: str = "zstd",
    chunk_bytes: int = 64 * 1024,
    overwrite: bool = False,
) -> RecoverReport:
    source, out = Path(source), Path(out)
    if source.resolve() == out.resolve():
        raise ValueError("recover writes a new file: --out must differ from the source")
    if out.exists() and not overwrite:
        raise FileExistsError(f"{out} exists (pass overwrite=True / --force to replace it)")
    rep = RecoverReport(source, out)
    res = ScanResult(source)
    with open(out, "wb") as f:
        writer = McapWriter(f, chunk_size=chunk_bytes, compression=COMPRESSIONS[compression], enable_data_crcs=True)
        writer.start(library=f"{LIBRARY} (recovered)")
        rw = _Rewriter(writer, rep)
        in_summary = False  # after DataEnd: index records, rebuilt by the writer
        for offset, rec in scan(source, res):
            if in_summary:
                continue
            if isinstance(rec, Chunk):
                try:
                    inner = open_chunk(rec)
                except McapError as exc:
                    rep.chunks_skipped += 1
                    rep.problems.append(f"chunk at byte {offset}: {exc}")
                    continue
                rep.chunks_saved += 1
                for r in inner:
                    rw.record(r)
            elif isinstance(rec, (Schema, Channel, Message)):
                rw.record(rec)
            elif isinstance(rec, Metadata):
                writer.add_metadata(rec.name, dict(rec.metadata))
                rep.metadata_saved += 1
            elif isinstance(rec, Attachment):
                writer.add_attachment(rec.create_time, rec.log_time, rec.name, rec.media_type, rec.data)
            elif isinstance(rec, DataEnd):
                in_summary = True
        rep.source_complete = res.complete
        rep.stop_reason = res.stop_reason
        rep.bytes_unread = 0 if rep.source_complete else res.size - res.end_offset
        writer.add_metadata(
            RECOVERED_METADATA,
            {
                "source": str(source),
                "messages_saved": str(rep.messages_saved),
                "chunks_skipped": str(rep.chunks_skipped),
                "stop_reason": rep.stop_reason or "complete",
            },
        )
        writer.finish()
    return rep
