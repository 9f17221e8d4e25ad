from hearth.msgs.v1 import header_pb2 as _header_pb2
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class RawActivityLabel(_message.Message):
    __slots__ = ("header", "label", "confidence")
    HEADER_FIELD_NUMBER: _ClassVar[int]
    LABEL_FIELD_NUMBER: _ClassVar[int]
    CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    header: _header_pb2.Header
    label: str
    confidence: float
    def __init__(self, header: _Optional[_Union[_header_pb2.Header, _Mapping]] = ..., label: _Optional[str] = ..., confidence: _Optional[float] = ...) -> None: ...

class ActivityObservation(_message.Message):
    __slots__ = ("header", "label", "confidence", "source", "tick")
    HEADER_FIELD_NUMBER: _ClassVar[int]
    LABEL_FIELD_NUMBER: _ClassVar[int]
    CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    SOURCE_FIELD_NUMBER: _ClassVar[int]
    TICK_FIELD_NUMBER: _ClassVar[int]
    header: _header_pb2.Header
    label: str
    confidence: float
    source: str
    tick: int
    def __init__(self, header: _Optional[_Union[_header_pb2.Header, _Mapping]] = ..., label: _Optional[str] = ..., confidence: _Optional[float] = ..., source: _Optional[str] = ..., tick: _Optional[int] = ...) -> None: ...
