from hearth.msgs.v1 import header_pb2 as _header_pb2
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class QuestionKind(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    QUESTION_KIND_UNSPECIFIED: _ClassVar[QuestionKind]
    QUESTION_KIND_ACTIVITY: _ClassVar[QuestionKind]
    QUESTION_KIND_OBJECT: _ClassVar[QuestionKind]
QUESTION_KIND_UNSPECIFIED: QuestionKind
QUESTION_KIND_ACTIVITY: QuestionKind
QUESTION_KIND_OBJECT: QuestionKind

class Question(_message.Message):
    __slots__ = ("header", "id", "kind", "text", "about", "window", "expected_gain", "timeout_s")
    HEADER_FIELD_NUMBER: _ClassVar[int]
    ID_FIELD_NUMBER: _ClassVar[int]
    KIND_FIELD_NUMBER: _ClassVar[int]
    TEXT_FIELD_NUMBER: _ClassVar[int]
    ABOUT_FIELD_NUMBER: _ClassVar[int]
    WINDOW_FIELD_NUMBER: _ClassVar[int]
    EXPECTED_GAIN_FIELD_NUMBER: _ClassVar[int]
    TIMEOUT_S_FIELD_NUMBER: _ClassVar[int]
    header: _header_pb2.Header
    id: int
    kind: QuestionKind
    text: str
    about: str
    window: int
    expected_gain: float
    timeout_s: float
    def __init__(self, header: _Optional[_Union[_header_pb2.Header, _Mapping]] = ..., id: _Optional[int] = ..., kind: _Optional[_Union[QuestionKind, str]] = ..., text: _Optional[str] = ..., about: _Optional[str] = ..., window: _Optional[int] = ..., expected_gain: _Optional[float] = ..., timeout_s: _Optional[float] = ...) -> None: ...

class Answer(_message.Message):
    __slots__ = ("header", "question_id", "kind", "answer", "answered", "timeout")
    HEADER_FIELD_NUMBER: _ClassVar[int]
    QUESTION_ID_FIELD_NUMBER: _ClassVar[int]
    KIND_FIELD_NUMBER: _ClassVar[int]
    ANSWER_FIELD_NUMBER: _ClassVar[int]
    ANSWERED_FIELD_NUMBER: _ClassVar[int]
    TIMEOUT_FIELD_NUMBER: _ClassVar[int]
    header: _header_pb2.Header
    question_id: int
    kind: QuestionKind
    answer: str
    answered: bool
    timeout: bool
    def __init__(self, header: _Optional[_Union[_header_pb2.Header, _Mapping]] = ..., question_id: _Optional[int] = ..., kind: _Optional[_Union[QuestionKind, str]] = ..., answer: _Optional[str] = ..., answered: _Optional[bool] = ..., timeout: _Optional[bool] = ...) -> None: ...
