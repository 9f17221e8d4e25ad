"""The message contract (proto/hearth/v1) as Python classes.

    from hearth.msgs import Header, SceneGraph, ActivityObservation, Prediction, ...
    MESSAGE_TYPES["hearth.v1.Prediction"]   # full name -> class (what the bus sends as schema)

The modules in hearth/msgs/v1/ are generated (`make proto`); never edit them by hand.
"""

from __future__ import annotations

from google.protobuf.message import Message

from hearth.msgs.v1 import (activity_pb2, dialogue_pb2, header_pb2, health_pb2, prediction_pb2,
                            robot_pb2, scene_pb2, sensors_pb2)
from hearth.msgs.v1.activity_pb2 import ActivityObservation, RawActivityLabel
from hearth.msgs.v1.dialogue_pb2 import Answer, Question, QuestionKind
from hearth.msgs.v1.header_pb2 import Clock, Header
from hearth.msgs.v1.health_pb2 import HealthStatus, ServiceHealth
from hearth.msgs.v1.prediction_pb2 import (ActivityProb, DestinationProb, ObjectForecast, Prediction,
                                           PredictionRequest, Relocation, WindowPrediction)
from hearth.msgs.v1.robot_pb2 import Pose2D, RobotState, RobotTask, TaskAction, TaskState, TaskStatus
from hearth.msgs.v1.scene_pb2 import Relation, SceneGraph, SceneNode
from hearth.msgs.v1.sensors_pb2 import CameraFrame, CameraIntrinsics, LidarScan, Pose3D

_MODULES = (activity_pb2, dialogue_pb2, header_pb2, health_pb2, prediction_pb2, robot_pb2, scene_pb2,
            sensors_pb2)

# Every top-level message of the contract, by full protobuf name.
MESSAGE_TYPES: dict[str, type[Message]] = {
    desc.full_name: getattr(mod, name)
    for mod in _MODULES
    for name, desc in mod.DESCRIPTOR.message_types_by_name.items()
}


def message_type(full_name: str) -> type[Message]:
    """The class for a full message name such as "hearth.v1.Prediction" (KeyError names the known)."""
    try:
        return MESSAGE_TYPES[full_name]
    except KeyError:
        raise KeyError(f"unknown message type {full_name!r}; known: {', '.join(sorted(MESSAGE_TYPES))}") from None


def full_name(msg_or_type: Message | type[Message]) -> str:
    """"hearth.v1.X" for a message instance or class."""
    return msg_or_type.DESCRIPTOR.full_name


__all__ = [
    "MESSAGE_TYPES", "ActivityObservation", "ActivityProb", "Answer", "CameraFrame", "CameraIntrinsics",
    "Clock", "DestinationProb", "Header", "HealthStatus", "LidarScan", "Message", "ObjectForecast", "Pose2D",
    "Pose3D", "Prediction", "PredictionRequest", "Question", "QuestionKind", "RawActivityLabel",
    "Relation", "Relocation", "RobotState", "RobotTask", "SceneGraph", "SceneNode", "ServiceHealth",
    "TaskAction", "TaskState", "TaskStatus", "WindowPrediction", "full_name", "message_type",
]
