from hearth.msgs.v1 import header_pb2 as _header_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class SceneNode(_message.Message):
    __slots__ = ("name", "class_name", "category", "movable")
    NAME_FIELD_NUMBER: _ClassVar[int]
    CLASS_NAME_FIELD_NUMBER: _ClassVar[int]
    CATEGORY_FIELD_NUMBER: _ClassVar[int]
    MOVABLE_FIELD_NUMBER: _ClassVar[int]
    name: str
    class_name: str
    category: str
    movable: bool
    def __init__(self, name: _Optional[str] = ..., class_name: _Optional[str] = ..., category: _Optional[str] = ..., movable: _Optional[bool] = ...) -> None: ...

class Relation(_message.Message):
    __slots__ = ("object", "parent", "confidence", "last_seen_ns")
    OBJECT_FIELD_NUMBER: _ClassVar[int]
    PARENT_FIELD_NUMBER: _ClassVar[int]
    CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    LAST_SEEN_NS_FIELD_NUMBER: _ClassVar[int]
    object: str
    parent: str
    confidence: float
    last_seen_ns: int
    def __init__(self, object: _Optional[str] = ..., parent: _Optional[str] = ..., confidence: _Optional[float] = ..., last_seen_ns: _Optional[int] = ...) -> None: ...

class SceneGraph(_message.Message):
    __slots__ = ("header", "nodes", "relations")
    HEADER_FIELD_NUMBER: _ClassVar[int]
    NODES_FIELD_NUMBER: _ClassVar[int]
    RELATIONS_FIELD_NUMBER: _ClassVar[int]
    header: _header_pb2.Header
    nodes: _containers.RepeatedCompositeFieldContainer[SceneNode]
    relations: _containers.RepeatedCompositeFieldContainer[Relation]
    def __init__(self, header: _Optional[_Union[_header_pb2.Header, _Mapping]] = ..., nodes: _Optional[_Iterable[_Union[SceneNode, _Mapping]]] = ..., relations: _Optional[_Iterable[_Union[Relation, _Mapping]]] = ...) -> None: ...
