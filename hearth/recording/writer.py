"""Write protobuf messages to MCAP so a crash loses little and Foxglove/Lichtblick can read it.

- One channel per key expression (MCAP topic = the Zenoh key), schema = the protobuf message.
- log_time = when the recorder received the message (wall clock, unix ns); publish_time = the
  household stamp from the message's Header (log_time when it has none); sequence = Header.seq.
- Small chunks (64 KiB) plus a time-based flush (1 s): what a SIGKILL loses is the chunk being
  filled, i.e. at most ~64 KiB or ~1 s of messages. Each finished chunk goes straight to the OS
  (no user-space buffer to lose); `fsync` only matters for power loss and is optional.
- `SessionWriter` rotates into numbered files (by size or duration); each file is a complete MCAP
  with its own schemas, channels and the session's metadata record.
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from hearth.recording.schemas import (
    MESSAGE_ENCODING,
    SCHEMA_ENCODING,
    UnknownSchema,
    schema_data,
    stamp_reader,
)
from hearth.recording.session import FILE_END_METADATA, SESSION_METADATA, SessionInfo, file_path

log = logging.getLogger(__name__)

# Messages whose type this process cannot resolve are kept as opaque bytes on a schemaless channel.
OPAQUE_ENCODING = "application/octet-stream"
LIBRARY = "hearth.recording"
_U64 = 1 << 64
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}


@dataclass(frozen=True)
class WriterConfig:
    chunk_bytes: int = 64 * 1024  # a crash loses at most the chunk being filled
    flush_interval_s: float = 1.0  # ...and at most this much time of a slow stream (0 = off)
    compression: str = "zstd"  # zstd | lz4 | none
    fsync: bool = False  # fsync each finished chunk (power-loss safety; costs throughput)
    rotate_bytes: int = 256 * 1024 * 1024  # start a new numbered file past this size (0 = never)
    rotate_s: float = 3600.0  # ...or after this long (0 = never)

    def __post_init__(self):
        if self.compression not in COMPRESSIONS:
            raise ValueError(f"compression must be one of {sorted(COMPRESSIONS)}, not {self.compression!r}")
        if self.chunk_bytes < 1024:
            raise ValueError(f"chunk_bytes must be at least 1024, not {self.chunk_bytes}")


class _WriteThrough:
    """A file whose writes go to the OS at once: nothing waits in a user-space buffer, so each
    chunk the mcap writer has finished survives the process being killed right after."""

    def __init__(self, path: Path, fsync: bool):
        self._file = open(path, "xb", buffering=0)  # "x": never clobber an existing recording
        self._pos = 0
        self._fsync = fsync

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            view = view[self._file.write(view):]
        self._pos += len(data)
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        if self._fsync:
            os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()


class McapFileWriter:
    """One MCAP file. `write()` takes raw protobuf bytes and the full message name, so a recorder
    never has to decode what it only stores; `write_message()` takes a message object."""

    def __init__(self, path: str | Path, config: WriterConfig = WriterConfig(), profile: str = ""):
        self.path = Path(path)
        self.config = config
        self._stream = _WriteThrough(self.path, config.fsync)
        self._mcap = McapWriter(
            self._stream,
            chunk_size=config.chunk_bytes,
            compression=COMPRESSIONS[config.compression],
            enable_crcs=True,
            enable_data_crcs=True,
        )
        self._mcap.start(profile=profile, library=LIBRARY)
        self._schemas: dict[str, int] = {}  # full name -> schema id (0 = opaque)
        self._channels: dict[tuple[str, str], int] = {}  # (key, full name) -> channel id
        self._pending_since = 0.0  # monotonic time the oldest message of the open chunk came
        self._pending = 0  # messages in the chunk being filled
        self._flushed_pos = self._stream.tell()  # file size after the last finished chunk
        self.messages = 0
        self.opened_monotonic = time.monotonic()
        self.closed = False

    @property
    def bytes_written(self) -> int:
        return self._stream.tell()

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self._mcap.add_metadata(name, data)
        self._flushed_pos = self._stream.tell()

    def _channel(self, key: str, schema_name: str) -> int:
        channel = self._channels.get((key, schema_name))
        if channel is not None:
            return channel
        if len(self._channels) >= 0xFFFE:  # MCAP channel ids are uint16
            raise ValueError(f"{self.path}: too many channels (65534); not recording {key}")
        schema_id = self._schemas.get(schema_name)
        if schema_id is None:
            try:
                schema_id = self._mcap.register_schema(schema_name, SCHEMA_ENCODING, schema_data(schema_name))
            except UnknownSchema as exc:
                log.warning("%s: recording %s as opaque bytes", exc, key)
                schema_id = 0
            self._schemas[schema_name] = schema_id
        encoding = MESSAGE_ENCODING if schema_id else OPAQUE_ENCODING
        metadata = {} if schema_id else {"schema_name": schema_name}
        channel = self._mcap.register_channel(key, encoding, schema_id, metadata)
        self._channels[(key, schema_name)] = channel
        return channel

    def write(
        self,
        key: str,
        data: bytes,
        schema_name: str,
        log_time_ns: int | None = None,
        publish_time_ns: int | None = None,
        sequence: int | None = None,
    ) -> None:
        """Record one message. Household stamp and sequence come from its Header unless given."""
        if self.closed:
            raise ValueError(f"{self.path}: writer is closed")
        log_time = time.time_ns() if log_time_ns is None else log_time_ns
        if not 0 <= log_time < _U64:  # checked before the mcap writer starts a record it cannot finish
            raise ValueError(f"log time {log_time} is not a uint64 nanosecond count")
        channel = self._channel(key, schema_name)
        if publish_time_ns is None or sequence is None:
            stamp = stamp_reader(schema_name)(data)
            if publish_time_ns is None:
                publish_time_ns = stamp.stamp_ns if stamp else log_time
            if sequence is None:
                sequence = stamp.seq if stamp else 0
        if not 0 <= publish_time_ns < _U64:  # a publisher's bogus (e.g. negative) household stamp
            publish_time_ns = log_time
        self._mcap.add_message(channel, log_time, data, publish_time_ns, sequence & 0xFFFFFFFF)
        self.messages += 1
        if not self._pending:
            self._pending_since = time.monotonic()
        self._pending += 1
        if self._stream.tell() != self._flushed_pos:
            self._chunk_done()  # the mcap writer closed a full chunk by itself
        else:
            self.tick()

    def write_message(self, key: str, message: Any, **kw) -> None:
        self.write(key, message.SerializeToString(), type(message).DESCRIPTOR.full_name, **kw)

    def _chunk_done(self) -> None:
        self._flushed_pos = self._stream.tell()
        self._pending = 0
        self._stream.flush()

    def flush(self) -> None:
        """Close the chunk being filled and hand it to the OS (a no-op when it is empty)."""
        if self._pending:
            self._mcap.flush()
        self._chunk_done()

    def tick(self) -> None:
        """Flush the open chunk once its oldest message has waited flush_interval_s (call it when
        idle too: a quiet stream must not keep its last messages in memory)."""
        if self._pending and self.config.flush_interval_s and (
            time.monotonic() - self._pending_since >= self.config.flush_interval_s
        ):
            self.flush()

    def close(self, end_metadata: dict[str, str] | None = None) -> None:
        """Write the summary (index, statistics) and footer; the file is then complete."""
        if self.closed:
            return
        if end_metadata is not None:
            self._mcap.add_metadata(FILE_END_METADATA, end_metadata)
        self._mcap.finish()
        self._stream.flush()
        self._stream.close()
        self.closed = True

    def __enter__(self) -> "McapFileWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass
class SessionWriter:
    """A session's recording as numbered MCAP files `<session>_000.mcap`, `_001`, ... in out_dir.

    Each file starts with the `hearth.session` metadata and ends with `hearth.file_end` (messages
    in the file and why it ended), so every file stands alone.
    """

    out_dir: Path
    session: SessionInfo
    config: WriterConfig = field(default_factory=WriterConfig)
    files: list[Path] = field(default_factory=list)
    messages: int = 0
    _current: McapFileWriter | None = None

    def __post_init__(self):
        self.out_dir = Path(self.out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self._open()

    @property
    def current_path(self) -> Path:
        assert self._current is not None
        return self._current.path

    def _open(self) -> None:
        # continue the numbering after files already there (a restarted recorder with a fixed
        # session id appends _002, _003, ... and never overwrites)
        index = int(self.files[-1].stem.rsplit("_", 1)[1]) + 1 if self.files else 0
        while file_path(self.out_dir, self.session.id, index).exists():
            index += 1
        path = file_path(self.out_dir, self.session.id, index)
        self._current = McapFileWriter(path, self.config)
        self._current.add_metadata(SESSION_METADATA, self.session.metadata(index))
        self.files.append(path)
        log.info("recording to %s", path)

    def _close_current(self, reason: str) -> None:
        if self._current is not None:
            self._current.close({"messages": str(self._current.messages), "reason": reason})

    def _rotate_due(self) -> str | None:
        cur = self._current
        if self.config.rotate_bytes and cur.bytes_written >= self.config.rotate_bytes:
            return "size"
        if self.config.rotate_s and time.monotonic() - cur.opened_monotonic >= self.config.rotate_s:
            return "time"
        return None

    def write(self, key: str, data: bytes, schema_name: str, **kw) -> None:
        reason = self._rotate_due()
        if reason:
            self._close_current(f"rotated ({reason})")
            self._open()
        self._current.write(key, data, schema_name, **kw)
        self.messages += 1

    def write_message(self, key: str, message: Any, **kw) -> None:
        self.write(key, message.SerializeToString(), type(message).DESCRIPTOR.full_name, **kw)

    def tick(self) -> None:
        self._current.tick()
        reason = self._rotate_due() if self._current.messages else None
        if reason:
            self._close_current(f"rotated ({reason})")
            self._open()

    def flush(self) -> None:
        self._current.flush()

    def close(self) -> None:
        self._close_current("closed")
        self._current = None

    def __enter__(self) -> "SessionWriter":
        return self

    def __exit__(self, *exc) -> None:
        if self._current is not None:
            self.close()
