"""Every key expression Hearth uses, built and validated in one place.

    hearth/<home>/<service>/<topic>      data topics, e.g. hearth/h1/activity/label
    hearth/<home>/alive/<service>        liveliness token of a running service
    hearth/<home>/predictor/predict      queryables use the same shape
    hearth/<home>/**                     everything of one home (the recorder)

A segment is 1-64 characters of [A-Za-z0-9_-], starting with a letter or digit: no '/', no
wildcards, no spaces. Wildcards appear only in the *_any() patterns built here.
"""

from __future__ import annotations

import re
from typing import NamedTuple

ROOT = "hearth"
ALIVE = "alive"  # reserved: no service may be called "alive"
_SEGMENT = re.compile(r"[A-Za-z0-9][A-Za-z0-9_\-]{0,63}")


class InvalidKey(ValueError):
    """A key segment or key expression that Hearth does not accept."""


def segment(value: str, what: str = "segment") -> str:
    """`value` if it is a valid key segment, else InvalidKey saying which part and why."""
    if not isinstance(value, str):
        raise InvalidKey(f"{what} must be a string, got {type(value).__name__}")
    if not _SEGMENT.fullmatch(value):
        why = ("is empty" if not value else "contains '/'" if "/" in value
               else "contains a wildcard" if "*" in value or "$" in value
               else "is longer than 64 characters" if len(value) > 64
               else "must be letters, digits, '_' or '-', starting with a letter or digit")
        raise InvalidKey(f"{what} {value!r} {why}")
    return value


def _service(service: str) -> str:
    segment(service, "service")
    if service == ALIVE:
        raise InvalidKey(f"service name {ALIVE!r} is reserved for liveliness tokens")
    return service


def topic(home: str, service: str, name: str) -> str:
    """hearth/<home>/<service>/<name>: a data topic or a queryable."""
    return f"{ROOT}/{segment(home, 'home')}/{_service(service)}/{segment(name, 'topic')}"


def home_all(home: str) -> str:
    """hearth/<home>/**: every key of one home."""
    return f"{ROOT}/{segment(home, 'home')}/**"


def topic_any(home: str, name: str) -> str:
    """hearth/<home>/*/<name>: one topic from every service that publishes it."""
    return f"{ROOT}/{segment(home, 'home')}/*/{segment(name, 'topic')}"


def alive(home: str, service: str) -> str:
    """Liveliness token key of a running service."""
    return f"{ROOT}/{segment(home, 'home')}/{ALIVE}/{_service(service)}"


def alive_any(home: str) -> str:
    return f"{ROOT}/{segment(home, 'home')}/{ALIVE}/*"


class Key(NamedTuple):
    home: str
    service: str
    name: str  # topic name, or the service name for a liveliness key (service == "alive")


def parse(key: str) -> Key:
    """Split a concrete Hearth key into (home, service, topic); InvalidKey if it is not one."""
    parts = key.split("/")
    if len(parts) != 4 or parts[0] != ROOT:
        raise InvalidKey(f"{key!r} is not of the form {ROOT}/<home>/<service>/<topic>")
    _, home, service, name = parts
    segment(home, "home"), segment(service, "service"), segment(name, "topic")
    return Key(home, service, name)


# Well-known keys (the contract in services/*/README.md). Keep them here so a rename is one edit.
def health(home: str, service: str) -> str:
    return topic(home, service, "health")


def health_any(home: str) -> str:
    return topic_any(home, "health")


def clock(home: str, source: str = "sim") -> str:
    """Household tick (hearth.v1.Clock), published by the clock owner (the simulator by default)."""
    return topic(home, source, "clock")


def raw_activity(home: str, recogniser: str) -> str:
    """Where one recogniser publishes hearth.v1.RawActivityLabel."""
    return topic(home, recogniser, "raw_activity")


def raw_activity_any(home: str) -> str:
    return topic_any(home, "raw_activity")


def activity_label(home: str) -> str:
    """The household's smoothed activity label per tick (hearth.v1.ActivityObservation)."""
    return topic(home, "activity", "label")


def predict(home: str) -> str:
    """Queryable: hearth.v1.PredictionRequest -> hearth.v1.Prediction."""
    return topic(home, "predictor", "predict")


def ask(home: str) -> str:
    """Queryable: hearth.v1.Question -> hearth.v1.Answer."""
    return topic(home, "dialogue", "ask")


def scene_graph(home: str, source: str = "mapping") -> str:
    """The home's scene graph (hearth.v1.SceneGraph), from the mapping service (or a stand-in)."""
    return topic(home, source, "scene_graph")


def room_camera(home: str, camera: str) -> str:
    """hearth.v1.CameraFrame of one fixed room camera (lossless PNG, calibrated pose)."""
    return topic(home, "roomcam", segment(camera, "camera"))


def room_camera_any(home: str) -> str:
    return f"{ROOT}/{segment(home, 'home')}/roomcam/*"


def robot_pose(home: str, source: str = "mapping") -> str:
    """The robot's localised pose (hearth.v1.RobotState, pose field) from the mapping service."""
    return topic(home, source, "pose")


def prediction(home: str) -> str:
    """The predictor's per-tick hearth.v1.Prediction."""
    return topic(home, "predictor", "prediction")


def robot_task(home: str, robot: str = "robot") -> str:
    """hearth.v1.RobotTask from the executor to one robot."""
    return topic(home, "executor", f"task_{segment(robot, 'robot')}")


def task_status(home: str, robot: str = "robot") -> str:
    """hearth.v1.TaskStatus published by a robot about the tasks it was sent."""
    return topic(home, robot, "task_status")


def matches(pattern: str, key: str) -> bool:
    """Whether a concrete key matches a key expression with '*' (one segment) and '**' (any number)."""
    return _match(pattern.split("/"), key.split("/"))


def _match(p: list[str], k: list[str]) -> bool:
    if not p:
        return not k
    if p[0] == "**":
        return any(_match(p[1:], k[i:]) for i in range(len(k) + 1))
    if not k:
        return False
    return (p[0] == "*" or p[0] == k[0]) and _match(p[1:], k[1:])
