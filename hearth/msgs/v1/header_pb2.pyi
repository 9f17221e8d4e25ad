from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class Header(_message.Message):
    __slots__ = ("stamp_ns", "seq", "source", "home_id")
    STAMP_NS_FIELD_NUMBER: _ClassVar[int]
    SEQ_FIELD_NUMBER: _ClassVar[int]
    SOURCE_FIELD_NUMBER: _ClassVar[int]
    HOME_ID_FIELD_NUMBER: _ClassVar[int]
    stamp_ns: int
    seq: int
    source: str
    home_id: str
    def __init__(self, stamp_ns: _Optional[int] = ..., seq: _Optional[int] = ..., source: _Optional[str] = ..., home_id: _Optional[str] = ...) -> None: ...

class Clock(_message.Message):
    __slots__ = ("header", "tick", "minute_of_day", "day")
    HEADER_FIELD_NUMBER: _ClassVar[int]
    TICK_FIELD_NUMBER: _ClassVar[int]
    MINUTE_OF_DAY_FIELD_NUMBER: _ClassVar[int]
    DAY_FIELD_NUMBER: _ClassVar[int]
    header: Header
    tick: int
    minute_of_day: int
    day: str
    def __init__(self, header: _Optional[_Union[Header, _Mapping]] = ..., tick: _Optional[int] = ..., minute_of_day: _Optional[int] = ..., day: _Optional[str] = ...) -> None: ...
