"""Flatten recorded messages into CSV rows or JSON objects (for `audit export`)."""

from __future__ import annotations

import csv
import json
import struct
from typing import IO, Any, Iterable

from google.protobuf.descriptor import FieldDescriptor
from google.protobuf.message import Message

from hearth.recording.reader import RecordedMessage
from hearth.recording.summary import format_ns

_F32 = struct.Struct("<f")
BASE_COLUMNS = ["household_time", "household_time_ns", "log_time_ns", "key", "schema", "sequence"]


def to_plain(msg: Message) -> dict[str, Any]:
    """Every field (defaults included) in declaration order; integers stay numbers (protobuf's
    JSON mapping would write int64 as strings), enums become their names, bytes hex."""
    out: dict[str, Any] = {}
    for f in msg.DESCRIPTOR.fields:
        value = getattr(msg, f.name)
        if f.message_type is not None and f.message_type.GetOptions().map_entry:
            vf = f.message_type.fields_by_name["value"]
            out[f.name] = {str(k): _scalar(vf, v) for k, v in value.items()}
        elif f.is_repeated:
            out[f.name] = [_scalar(f, v) for v in value]
        else:
            out[f.name] = _scalar(f, value)
    return out


def _scalar(f: FieldDescriptor, v: Any) -> Any:
    if f.type == FieldDescriptor.TYPE_MESSAGE:
        return to_plain(v)
    if f.type == FieldDescriptor.TYPE_ENUM:
        ev = f.enum_type.values_by_number.get(v)
        return ev.name if ev is not None else v
    if f.type == FieldDescriptor.TYPE_BYTES:
        return v.hex()
    if f.type == FieldDescriptor.TYPE_FLOAT:
        return _short_float32(v)
    return v


def _short_float32(v: float) -> float:
    """The shortest decimal that is the same float32 (0.8, not 0.800000011920929)."""
    target = _F32.pack(v)
    for digits in range(6, 10):
        short = float(f"{v:.{digits}g}")
        if _F32.pack(short) == target:
            return short
    return v


def as_dict(m: RecordedMessage) -> dict[str, Any]:
    """One message as a JSON-able dict: where/when it was recorded plus its decoded fields."""
    body = to_plain(m.message) if m.message is not None else {"raw_hex": m.data.hex()}
    if m.decode_error:
        body["decode_error"] = m.decode_error
    return {
        "household_time": format_ns(m.publish_time_ns),
        "household_time_ns": m.publish_time_ns,
        "log_time_ns": m.log_time_ns,
        "key": m.key,
        "schema": m.schema_name,
        "sequence": m.sequence,
        "message": body,
    }


def flatten(value: Any, prefix: str, out: dict[str, Any]) -> None:
    """Nested dicts become dotted columns ("header.stamp_ns"); lists stay whole, as JSON text."""
    if isinstance(value, dict):
        for k, v in value.items():
            flatten(v, f"{prefix}.{k}" if prefix else k, out)
    elif isinstance(value, list):
        out[prefix] = json.dumps(value, separators=(",", ":"))
    else:
        out[prefix] = value


def write_json(messages: Iterable[RecordedMessage], out: IO[str]) -> int:
    """A JSON array, one object per message, streamed (constant memory)."""
    n = 0
    out.write("[")
    for m in messages:
        out.write(",\n" if n else "\n")
        json.dump(as_dict(m), out, separators=(",", ":"))
        n += 1
    out.write("\n]\n" if n else "]\n")
    return n


def write_csv(messages: Iterable[RecordedMessage], out: IO[str]) -> int:
    """One row per message: the base columns, then every message field seen (union, first-seen order)."""
    rows: list[dict[str, Any]] = []
    columns: dict[str, None] = dict.fromkeys(BASE_COLUMNS)
    for m in messages:
        d = as_dict(m)
        row = {c: d[c] for c in BASE_COLUMNS}
        fields: dict[str, Any] = {}
        flatten(d["message"], "", fields)
        row.update({f"msg.{k}" if k in row else k: v for k, v in fields.items()})
        columns.update(dict.fromkeys(row))
        rows.append(row)
    writer = csv.DictWriter(out, fieldnames=list(columns), extrasaction="raise")
    writer.writeheader()
    writer.writerows(rows)
    return len(rows)


FORMATS = {"csv": write_csv, "json": write_json}
