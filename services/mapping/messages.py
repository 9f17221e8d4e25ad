"""hearth.v1 sensor messages to arrays, and the scene graph back to a message (no bus here).

Bad input raises `BadMessage` with the reason; the service counts it and drops the message.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from hearth.msgs import CameraFrame, LidarScan, Pose3D, Relation, SceneGraph, SceneNode

from .detection import Frame
from .homemap import HomeMap
from .logic import GraphRelation
from .odometry import planar_points


class BadMessage(ValueError):
    pass


FLOOR_CUT = 0.08  # 3-D scans: points less than this above the floor (m) are floor and are dropped


def scan_points(msg: LidarScan, lidar_height: float = 0.3) -> np.ndarray:
    """Nx3 base-frame points of a planar (ranges) or 3-D (points) scan, flattened to z = 0.

    3-D points are in the lidar frame (origin at the mount, `lidar_height` above the floor)."""
    sp = msg.sensor_pose
    if len(msg.ranges):
        if not msg.angle_increment:
            raise BadMessage("planar scan with angle_increment 0")
        return planar_points(np.asarray(msg.ranges, dtype=np.float64), msg.angle_min, msg.angle_increment,
                             (sp.x, sp.y, sp.yaw), msg.range_min, msg.range_max or math.inf)
    if len(msg.points) % 3:
        raise BadMessage(f"3-D scan with {len(msg.points)} floats (not a multiple of 3)")
    P = np.asarray(msg.points, dtype=np.float64).reshape(-1, 3)
    c, s = math.cos(sp.yaw), math.sin(sp.yaw)
    P = P[np.isfinite(P).all(1)]
    xy = np.stack([sp.x + c * P[:, 0] - s * P[:, 1], sp.y + s * P[:, 0] + c * P[:, 1]], 1)
    keep = P[:, 2] > FLOOR_CUT - lidar_height  # floor removed (FACTS.md: it ruins planar ICP)
    return np.concatenate([xy[keep], np.zeros((int(keep.sum()), 1))], 1)


def pose_matrix(p: Pose3D) -> np.ndarray:
    q = np.array([p.qx, p.qy, p.qz, p.qw], dtype=np.float64)
    n = np.linalg.norm(q)
    if not np.isfinite(n) or n < 1e-9:
        raise BadMessage("camera pose has no valid quaternion")
    x, y, z, w = q / n
    T = np.eye(4)
    T[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    T[:3, 3] = (p.x, p.y, p.z)
    return T


REPEAT = "same"  # image_format of a room camera's repeat: `image` holds the stamp_ns of the frame it repeats


def repeat_of(msg: CameraFrame) -> int:
    """The header.stamp_ns of the full frame a repeat (image_format "same") says is unchanged."""
    try:
        return int(bytes(msg.image).decode("ascii"))
    except (UnicodeDecodeError, ValueError):
        raise BadMessage(f"repeat frame whose image is not a decimal stamp ({len(msg.image)} bytes)") from None


def camera_frame(msg: CameraFrame) -> Frame:
    K = msg.intrinsics
    W, H = int(K.width), int(K.height)
    if W <= 0 or H <= 0 or K.fx <= 0 or K.fy <= 0:
        raise BadMessage("camera frame without intrinsics")
    if msg.image_format not in ("jpeg", "png"):
        raise BadMessage(f"image_format {msg.image_format!r} (jpeg or png)")
    bgr = cv2.imdecode(np.frombuffer(msg.image, np.uint8), cv2.IMREAD_COLOR)
    if bgr is None or bgr.shape[:2] != (H, W):
        raise BadMessage(f"image does not decode to {W}x{H}")
    if msg.depth_format == "u16mm":
        if len(msg.depth) != 2 * W * H:
            raise BadMessage(f"u16mm depth of {len(msg.depth)} bytes for {W}x{H}")
        mm = np.frombuffer(msg.depth, "<u2").reshape(H, W)
    elif msg.depth_format == "png16":
        mm = cv2.imdecode(np.frombuffer(msg.depth, np.uint8), cv2.IMREAD_UNCHANGED)
        if mm is None or mm.shape != (H, W):
            raise BadMessage("png16 depth does not decode to the image size")
    else:
        raise BadMessage(f"depth_format {msg.depth_format!r} (u16mm or png16)")
    depth = mm.astype(np.float32) / 1000.0
    depth[mm == 0] = np.nan  # no return
    return Frame(np.ascontiguousarray(bgr[..., ::-1]), depth, (K.fx, K.fy, K.cx, K.cy), pose_matrix(msg.pose),
                 lossy=msg.image_format == "jpeg")


def scene_graph(home: HomeMap, relations: list[GraphRelation], header) -> SceneGraph:
    g = SceneGraph(header=header)
    g.nodes.extend(SceneNode(name=n.name, class_name=n.cls, category=n.category, movable=n.movable) for n in home.nodes)
    g.relations.extend(Relation(object=r.object, parent=r.parent, confidence=r.confidence,
                                last_seen_ns=int(round(r.last_seen_s * 1e9))) for r in relations)
    return g
