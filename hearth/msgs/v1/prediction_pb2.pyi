from hearth.msgs.v1 import header_pb2 as _header_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class DestinationProb(_message.Message):
    __slots__ = ("parent", "prob")
    PARENT_FIELD_NUMBER: _ClassVar[int]
    PROB_FIELD_NUMBER: _ClassVar[int]
    parent: str
    prob: float
    def __init__(self, parent: _Optional[str] = ..., prob: _Optional[float] = ...) -> None: ...

class ObjectForecast(_message.Message):
    __slots__ = ("object", "move_prob", "destinations")
    OBJECT_FIELD_NUMBER: _ClassVar[int]
    MOVE_PROB_FIELD_NUMBER: _ClassVar[int]
    DESTINATIONS_FIELD_NUMBER: _ClassVar[int]
    object: str
    move_prob: float
    destinations: _containers.RepeatedCompositeFieldContainer[DestinationProb]
    def __init__(self, object: _Optional[str] = ..., move_prob: _Optional[float] = ..., destinations: _Optional[_Iterable[_Union[DestinationProb, _Mapping]]] = ...) -> None: ...

class Relocation(_message.Message):
    __slots__ = ("object", "destination", "prob")
    OBJECT_FIELD_NUMBER: _ClassVar[int]
    DESTINATION_FIELD_NUMBER: _ClassVar[int]
    PROB_FIELD_NUMBER: _ClassVar[int]
    object: str
    destination: str
    prob: float
    def __init__(self, object: _Optional[str] = ..., destination: _Optional[str] = ..., prob: _Optional[float] = ...) -> None: ...

class WindowPrediction(_message.Message):
    __slots__ = ("window", "objects", "relocations")
    WINDOW_FIELD_NUMBER: _ClassVar[int]
    OBJECTS_FIELD_NUMBER: _ClassVar[int]
    RELOCATIONS_FIELD_NUMBER: _ClassVar[int]
    window: int
    objects: _containers.RepeatedCompositeFieldContainer[ObjectForecast]
    relocations: _containers.RepeatedCompositeFieldContainer[Relocation]
    def __init__(self, window: _Optional[int] = ..., objects: _Optional[_Iterable[_Union[ObjectForecast, _Mapping]]] = ..., relocations: _Optional[_Iterable[_Union[Relocation, _Mapping]]] = ...) -> None: ...

class ActivityProb(_message.Message):
    __slots__ = ("label", "prob")
    LABEL_FIELD_NUMBER: _ClassVar[int]
    PROB_FIELD_NUMBER: _ClassVar[int]
    label: str
    prob: float
    def __init__(self, label: _Optional[str] = ..., prob: _Optional[float] = ...) -> None: ...

class Prediction(_message.Message):
    __slots__ = ("header", "model_id", "tick", "windows", "next_activity", "latency_ns")
    HEADER_FIELD_NUMBER: _ClassVar[int]
    MODEL_ID_FIELD_NUMBER: _ClassVar[int]
    TICK_FIELD_NUMBER: _ClassVar[int]
    WINDOWS_FIELD_NUMBER: _ClassVar[int]
    NEXT_ACTIVITY_FIELD_NUMBER: _ClassVar[int]
    LATENCY_NS_FIELD_NUMBER: _ClassVar[int]
    header: _header_pb2.Header
    model_id: str
    tick: int
    windows: _containers.RepeatedCompositeFieldContainer[WindowPrediction]
    next_activity: _containers.RepeatedCompositeFieldContainer[ActivityProb]
    latency_ns: int
    def __init__(self, header: _Optional[_Union[_header_pb2.Header, _Mapping]] = ..., model_id: _Optional[str] = ..., tick: _Optional[int] = ..., windows: _Optional[_Iterable[_Union[WindowPrediction, _Mapping]]] = ..., next_activity: _Optional[_Iterable[_Union[ActivityProb, _Mapping]]] = ..., latency_ns: _Optional[int] = ...) -> None: ...

class PredictionRequest(_message.Message):
    __slots__ = ("header", "windows")
    HEADER_FIELD_NUMBER: _ClassVar[int]
    WINDOWS_FIELD_NUMBER: _ClassVar[int]
    header: _header_pb2.Header
    windows: _containers.RepeatedScalarFieldContainer[int]
    def __init__(self, header: _Optional[_Union[_header_pb2.Header, _Mapping]] = ..., windows: _Optional[_Iterable[int]] = ...) -> None: ...

class ModelCheckpoint(_message.Message):
    __slots__ = ("header", "schema", "model", "version", "sha256", "format", "vocabulary", "trained_on", "payload")
    HEADER_FIELD_NUMBER: _ClassVar[int]
    SCHEMA_FIELD_NUMBER: _ClassVar[int]
    MODEL_FIELD_NUMBER: _ClassVar[int]
    VERSION_FIELD_NUMBER: _ClassVar[int]
    SHA256_FIELD_NUMBER: _ClassVar[int]
    FORMAT_FIELD_NUMBER: _ClassVar[int]
    VOCABULARY_FIELD_NUMBER: _ClassVar[int]
    TRAINED_ON_FIELD_NUMBER: _ClassVar[int]
    PAYLOAD_FIELD_NUMBER: _ClassVar[int]
    header: _header_pb2.Header
    schema: int
    model: str
    version: int
    sha256: str
    format: str
    vocabulary: str
    trained_on: _containers.RepeatedScalarFieldContainer[str]
    payload: bytes
    def __init__(self, header: _Optional[_Union[_header_pb2.Header, _Mapping]] = ..., schema: _Optional[int] = ..., model: _Optional[str] = ..., version: _Optional[int] = ..., sha256: _Optional[str] = ..., format: _Optional[str] = ..., vocabulary: _Optional[str] = ..., trained_on: _Optional[_Iterable[str]] = ..., payload: _Optional[bytes] = ...) -> None: ...
