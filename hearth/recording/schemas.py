"""Protobuf schemas for MCAP: look a message class up by its full name, build the schema record
Foxglove/Lichtblick expect (encoding `protobuf`, name = full message name, data = a
FileDescriptorSet holding the message's file and every file it imports), and read the household
stamp out of a message's Header without knowing the message type in advance.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, Callable, NamedTuple

from google.protobuf import descriptor_pool, message_factory
from google.protobuf.descriptor import Descriptor, FieldDescriptor
from mcap_protobuf.schema import build_file_descriptor_set

SCHEMA_ENCODING = "protobuf"
MESSAGE_ENCODING = "protobuf"


class UnknownSchema(LookupError):
    """No protobuf message of this full name is loaded in this process."""


@lru_cache(maxsize=None)
def message_class(full_name: str) -> type:
    """The generated class of `full_name` (e.g. "hearth.v1.Prediction") from the default pool.

    The module defining it must have been imported (hearth.msgs imports every Hearth message).
    """
    try:
        desc = descriptor_pool.Default().FindMessageTypeByName(full_name)
    except KeyError:
        raise UnknownSchema(
            f"no protobuf message named {full_name!r} is loaded (import its _pb2 module first)"
        ) from None
    return message_factory.GetMessageClass(desc)


@lru_cache(maxsize=None)
def schema_data(full_name: str) -> bytes:
    """Serialized FileDescriptorSet (with imports) for the message `full_name`."""
    return build_file_descriptor_set(message_class(full_name)).SerializeToString()


class Stamp(NamedTuple):
    """What a message's Header says: household time (ns) and the publisher's sequence number."""

    stamp_ns: int
    seq: int


def _header_field(desc: Descriptor) -> FieldDescriptor | None:
    """The top-level field holding a Header (a message with a `stamp_ns` field), if any."""
    for field in desc.fields:
        if field.type != FieldDescriptor.TYPE_MESSAGE or field.is_repeated:
            continue
        if "stamp_ns" in field.message_type.fields_by_name:
            return field
    return None


@lru_cache(maxsize=None)
def stamp_reader(full_name: str) -> Callable[[bytes], Stamp | None]:
    """A function raw-bytes -> Stamp for messages of `full_name`; it returns None when the type
    has no Header, the header is unset, or the bytes do not parse (a bad message is still
    recorded, only without a household stamp)."""
    try:
        cls = message_class(full_name)
    except UnknownSchema:
        return lambda data: None
    field = _header_field(cls.DESCRIPTOR)
    if field is None:
        return lambda data: None
    name = field.name
    has_seq = "seq" in field.message_type.fields_by_name
    header_cls = message_factory.GetMessageClass(field.message_type)
    # Serializers write fields in number order, so the Header (field 1 by convention) comes
    # first: read just its bytes instead of decoding the whole message (a 1 KB scene graph
    # costs ~5 us to decode, its header ~0.5 us).
    tag = _varint((field.number << 3) | 2)

    def from_header(header: Any) -> Stamp:
        return Stamp(int(header.stamp_ns), int(header.seq) if has_seq else 0)

    def read(data: bytes) -> Stamp | None:
        try:
            if data.startswith(tag):
                start = len(tag)
                length = data[start] if len(data) > start else 0x80
                length, start = (length, start + 1) if length < 0x80 else _read_varint(data, start)
                if start + length <= len(data):
                    return from_header(header_cls.FromString(data[start:start + length]))
            msg: Any = cls.FromString(data)
        except Exception:  # noqa: BLE001 - protobuf raises DecodeError or RuntimeError (upb)
            return None
        return from_header(getattr(msg, name)) if msg.HasField(name) else None

    return read


def _varint(value: int) -> bytes:
    out = bytearray()
    while True:
        byte, value = value & 0x7F, value >> 7
        out.append(byte | (0x80 if value else 0))
        if not value:
            return bytes(out)


def _read_varint(data: bytes, pos: int) -> tuple[int, int]:
    """(value, position after it); ValueError past the end or beyond 10 bytes."""
    value = shift = 0
    for i in range(pos, min(pos + 10, len(data))):
        value |= (data[i] & 0x7F) << shift
        if not data[i] & 0x80:
            return value, i + 1
        shift += 7
    raise ValueError("truncated varint")
