"""Read a recording (one MCAP file or a session's numbered files) back as decoded messages.

Decoding uses only the schemas stored in the file (as a third-party tool would), so no Hearth
message module needs to be importable. A complete file is read through its index; a truncated
one (writer killed) is read from the front up to its last complete chunk, with a warning.
"""

from __future__ import annotations

import logging
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Iterator

from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Message, Metadata, Schema
from mcap_protobuf.decoder import DecoderFactory

from hearth.recording.keyglob import key_matches
from hearth.recording.scan import MAGIC, ScanResult, open_chunk, scan
from hearth.recording.session import SESSION_METADATA, SessionInfo, expand_paths

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RecordedMessage:
    key: str
    schema_name: str  # full protobuf name ("" for an opaque channel)
    log_time_ns: int  # when the recorder received it (wall clock, unix ns)
    publish_time_ns: int  # household stamp from its Header (= log_time when it had none)
    sequence: int
    data: bytes = field(repr=False)
    message: Any = None  # decoded protobuf message (None if not decoded, opaque or undecodable)
    file: Path | None = None
    decode_error: str = ""  # why the payload did not decode against its schema, if it did not


class _Decoders:
    """Decoder per distinct schema. Keyed by content, not id: ids restart in every file."""

    def __init__(self):
        self._cache: dict[tuple[str, bytes], Any] = {}

    def decode(self, schema: Schema | None, channel: Channel, data: bytes) -> Any:
        if schema is None:
            return None
        key = (schema.name, schema.data)
        decoder = self._cache.get(key)
        if decoder is None:
            decoder = DecoderFactory().decoder_for(channel.message_encoding, schema)
            if decoder is None:
                raise McapError(f"cannot decode {channel.message_encoding!r} messages of schema {schema.name!r}")
            self._cache[key] = decoder
        return decoder(data)


def is_truncated(path: Path) -> bool:
    """True when the file has no readable footer/summary (so its index cannot be used)."""
    with open(path, "rb") as f:
        if path.stat().st_size < 2 * len(MAGIC):
            return True
        f.seek(-len(MAGIC), 2)
        if f.read(len(MAGIC)) != MAGIC:
            return True
        f.seek(0)
        try:
            SeekingReader(f).get_summary()
        except (McapError, struct.error, ValueError, OSError, EOFError):
            return True
    return False


def _scan_messages(path: Path) -> Iterator[tuple[Schema | None, Channel, Message]]:
    """Messages of a file without a usable summary, in file order, up to the damage."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}

    def handle(rec):
        if isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
        elif isinstance(rec, Message) and rec.channel_id in channels:
            ch = channels[rec.channel_id]
            return schemas.get(ch.schema_id), ch, rec
        return None

    res = ScanResult(path)
    for _, rec in scan(path, res):
        records = [rec]
        if isinstance(rec, Chunk):
            try:
                records = open_chunk(rec)
            except McapError as exc:
                log.warning("%s: skipping a damaged chunk: %s", path, exc)
                continue
        for r in records:
            out = handle(r)
            if out is not None:
                yield out
    if res.stop_reason:
        log.warning("%s: %s; read what came before (`hearth audit recover` makes a clean copy)", path, res.stop_reason)


def _patterns(value: str | Iterable[str] | None) -> list[str] | None:
    if value is None:
        return None
    return [value] if isinstance(value, str) else list(value)


class Recording:
    """One or more MCAP files read as one stream, in file order."""

    def __init__(self, paths: Path | str | Iterable[Path | str]):
        if isinstance(paths, (str, Path)):
            paths = [paths]
        self.files = expand_paths(list(paths))
        for p in self.files:
            with open(p, "rb") as f:
                if f.read(len(MAGIC)) != MAGIC:
                    raise McapError(f"{p}: not an MCAP file")

    def _raw(self, path: Path, topics_for, starting_at, ending_before):
        if is_truncated(path):
            for schema, channel, msg in _scan_messages(path):
                if topics_for(channel.topic) and (starting_at is None or msg.log_time >= starting_at) and (
                    ending_before is None or msg.log_time < ending_before
                ):
                    yield schema, channel, msg
            return
        with open(path, "rb") as f:
            reader = SeekingReader(f)
            summary = reader.get_summary()
            topics = None
            if summary is not None:
                topics = [c.topic for c in summary.channels.values() if topics_for(c.topic)]
                if not topics:
                    return
            for schema, channel, msg in reader.iter_messages(
                topics, starting_at=starting_at, ending_before=ending_before
            ):
                if topics_for(channel.topic):
                    yield schema, channel, msg

    def messages(
        self,
        key: str | Iterable[str] | None = None,
        since_ns: int | None = None,
        until_ns: int | None = None,
        household_since_ns: int | None = None,
        household_until_ns: int | None = None,
        decode: bool = True,
        limit: int | None = None,
        exclude: str | Iterable[str] | None = None,
    ) -> Iterator[RecordedMessage]:
        """Messages whose key matches `key` (a key expression or several; None = all) and none of
        `exclude`, received in [since_ns, until_ns) and stamped in household time
        [household_since_ns, household_until_ns)."""
        wanted, unwanted = _patterns(key), _patterns(exclude) or []

        def topics_for(topic: str) -> bool:
            return (wanted is None or any(key_matches(p, topic) for p in wanted)) and not any(
                key_matches(p, topic) for p in unwanted)

        decoders = _Decoders()
        n = 0
        for path in self.files:
            for schema, channel, msg in self._raw(path, topics_for, since_ns, until_ns):
                if household_since_ns is not None and msg.publish_time < household_since_ns:
                    continue
                if household_until_ns is not None and msg.publish_time >= household_until_ns:
                    continue
                if limit is not None and n >= limit:
                    return
                n += 1
                decoded, error = None, ""
                if decode:
                    try:
                        decoded = decoders.decode(schema, channel, msg.data)
                    except McapError:
                        raise  # no decoder for this encoding at all
                    except Exception as exc:  # noqa: BLE001 - a bad payload is shown, not fatal
                        error = f"{type(exc).__name__}: {exc}"
                yield RecordedMessage(
                    key=channel.topic,
                    schema_name=schema.name if schema else channel.metadata.get("schema_name", ""),
                    log_time_ns=msg.log_time,
                    publish_time_ns=msg.publish_time,
                    sequence=msg.sequence,
                    data=msg.data,
                    message=decoded,
                    file=path,
                    decode_error=error,
                )

    def metadata(self) -> Iterator[tuple[Path, str, dict[str, str]]]:
        """(file, record name, key-values) for every metadata record, truncated files included."""
        for path in self.files:
            if is_truncated(path):
                for _, rec in scan(path):
                    if isinstance(rec, Metadata):
                        yield path, rec.name, dict(rec.metadata)
                continue
            with open(path, "rb") as f:
                for rec in SeekingReader(f).iter_metadata():
                    yield path, rec.name, dict(rec.metadata)

    def sessions(self) -> list[SessionInfo]:
        seen: dict[str, SessionInfo] = {}
        for _, name, data in self.metadata():
            if name == SESSION_METADATA:
                info = SessionInfo.from_metadata(data)
                seen.setdefault(info.id, info)
        return list(seen.values())

    def truncated_files(self) -> list[Path]:
        return [p for p in self.files if is_truncated(p)]
