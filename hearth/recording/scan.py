"""Walk an MCAP file record by record from the front, trusting nothing at its end.

The stock readers either seek to the footer (absent when the writer was killed) or stop with an
exception at the first bad byte. `scan()` instead yields every complete top-level record with
its offset, notes where and why the walk stopped, and leaves chunk decoding to `open_chunk()` so a
caller can skip one bad chunk and go on. `verify` and `recover` are built on it.
"""

from __future__ import annotations

import io
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Message,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.stream_reader import CRCValidationError, get_chunk_data_stream

MAGIC = bytes([137, 77, 67, 65, 80, 48, 13, 10])
_PREFIX = struct.Struct("<BQ")  # opcode, record length

_READERS = {
    Opcode.ATTACHMENT: Attachment.read,
    Opcode.ATTACHMENT_INDEX: AttachmentIndex.read,
    Opcode.CHANNEL: Channel.read,
    Opcode.CHUNK: Chunk.read,
    Opcode.CHUNK_INDEX: ChunkIndex.read,
    Opcode.DATA_END: DataEnd.read,
    Opcode.FOOTER: Footer.read,
    Opcode.HEADER: Header.read,
    Opcode.MESSAGE_INDEX: MessageIndex.read,
    Opcode.METADATA: Metadata.read,
    Opcode.METADATA_INDEX: MetadataIndex.read,
    Opcode.SCHEMA: Schema.read,
    Opcode.STATISTICS: Statistics.read,
    Opcode.SUMMARY_OFFSET: SummaryOffset.read,
}


@dataclass
class ScanResult:
    """Filled in as `scan()` runs; final once its iterator is exhausted."""

    path: Path
    size: int = 0
    end_offset: int = 0  # where the last complete record (or the closing magic) ends
    complete: bool = False  # closing magic found after the footer
    stop_reason: str = ""  # why the walk ended early ("" when complete)
    data_crc: int = 0  # CRC32 of bytes [0, DataEnd offset), for checking DataEnd
    problems: list[str] = field(default_factory=list)


def _parse(opcode: int, body: bytes) -> McapRecord | None:
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.MESSAGE:
        return Message.read(stream, len(body))
    reader = _READERS.get(opcode)
    return reader(stream) if reader else None  # unknown opcodes are skipped, as the spec says


def scan(path: str | Path, result: ScanResult | None = None) -> Iterator[tuple[int, McapRecord]]:
    """Yield (offset, record) for each complete top-level record; fill `result` meanwhile."""
    path = Path(path)
    res = result if result is not None else ScanResult(path)
    res.size = path.stat().st_size
    with open(path, "rb") as f:
        magic = f.read(len(MAGIC))
        if magic != MAGIC:
            res.stop_reason = "not an MCAP file (bad magic at offset 0)" if len(magic) == 8 else "file too short"
            return
        crc = zlib.crc32(magic)
        offset = len(MAGIC)
        res.end_offset = offset
        while True:
            prefix = f.read(_PREFIX.size)
            if not prefix:
                res.stop_reason = f"file ends at byte {offset} without a footer (truncated)"
                return
            if len(prefix) < _PREFIX.size:
                res.stop_reason = f"truncated record header at byte {offset}"
                return
            opcode, length = _PREFIX.unpack(prefix)
            if length > res.size - offset - _PREFIX.size:
                res.stop_reason = (
                    f"record at byte {offset} (opcode 0x{opcode:02x}) claims {length} bytes, "
                    f"only {res.size - offset - _PREFIX.size} remain (truncated)"
                )
                return
            body = f.read(length)
            try:
                record = _parse(opcode, body)
            except (McapError, struct.error, UnicodeDecodeError, ValueError) as exc:
                res.stop_reason = f"unreadable record at byte {offset} (opcode 0x{opcode:02x}): {exc}"
                return
            if isinstance(record, DataEnd):
                res.data_crc = crc
            crc = zlib.crc32(body, zlib.crc32(prefix, crc))
            start, offset = offset, offset + _PREFIX.size + length
            res.end_offset = offset
            if record is not None:
                yield start, record
            if isinstance(record, Footer):
                tail = f.read(len(MAGIC))
                if tail == MAGIC:
                    res.end_offset = offset + len(MAGIC)
                    res.complete = True
                    if f.read(1):
                        res.problems.append(f"bytes after the closing magic at {res.end_offset}")
                else:
                    res.stop_reason = "footer not followed by the closing magic"
                return


def open_chunk(chunk: Chunk) -> list[McapRecord]:
    """The records inside a chunk, after decompressing it and checking its CRC.

    Raises McapError with a readable reason when the chunk is damaged.
    """
    try:
        stream, length = get_chunk_data_stream(chunk, validate_crc=True)
    except CRCValidationError as exc:
        raise McapError(f"chunk CRC mismatch (stored {exc.expected:#010x}, computed {exc.actual:#010x})") from exc
    except McapError:
        raise
    except Exception as exc:  # noqa: BLE001 - zstd/lz4 raise their own error types
        raise McapError(f"cannot decompress {chunk.compression or 'uncompressed'} chunk: {exc}") from exc
    if length != chunk.uncompressed_size:
        raise McapError(f"chunk decompressed to {length} bytes, header says {chunk.uncompressed_size}")
    records: list[McapRecord] = []
    try:
        while stream.count < length:
            opcode = stream.read1()
            size = stream.read8()
            if opcode == Opcode.MESSAGE:
                records.append(Message.read(stream, size))
            elif opcode == Opcode.SCHEMA:
                records.append(Schema.read(stream))
            elif opcode == Opcode.CHANNEL:
                records.append(Channel.read(stream))
            else:
                stream.read(size)
    except (struct.error, UnicodeDecodeError, McapError) as exc:
        raise McapError(f"malformed record inside chunk: {exc}") from exc
    return records


def summary_crc(path: str | Path, footer_offset: int, footer: Footer) -> int:
    """CRC32 of the summary section plus the footer up to its summary_crc field (per the spec)."""
    start = footer.summary_start or footer_offset
    with open(path, "rb") as f:
        f.seek(start)
        data = f.read(footer_offset + _PREFIX.size + 16 - start)
    return zlib.crc32(data)
