"""Room cameras on the bus: full frames only for views that changed, repeats for the others,
a keyframe every hour (sim_robot/room_camera_bridge.py)."""

import cv2
import numpy as np

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.msgs import CameraFrame, Header
from sim_robot.room_camera_bridge import SAME, RoomCameraPublisher
from sim_robot.sim import HomeSim

BASE_NS = 1_767_571_200_000_000_000


def _round(pub, got, now_s):
    got.clear()
    pub.publish_round(now_s)
    return {k.rsplit("/", 1)[1]: m for k, m in got}


def test_repeats_for_unchanged_views_full_frames_where_something_moved(homer_folder):
    sim = HomeSim.from_folder(homer_folder("A"), "000")
    try:
        net, home = InMemoryNetwork(), "t"
        got = []
        InMemoryBus(home, "probe", net).subscribe(keys.room_camera_any(home), CameraFrame,
                                                  lambda k, m: got.append((k, m)))
        r = sim.robot
        pub = RoomCameraPublisher(InMemoryBus(home, "sim", net), home, sim.world,
                                  lambda s: Header(stamp_ns=BASE_NS + int(s * 1e9)), lambda: (r.x, r.y, r.yaw))
        first = _round(pub, got, 100.0)
        assert set(first) == {c.name for c in pub.cams}
        for m in first.values():  # full frames: PNG colour and png16 depth that decode to the image size
            assert m.image_format == "png" and m.depth_format == "png16"
            depth = cv2.imdecode(np.frombuffer(m.depth, np.uint8), cv2.IMREAD_UNCHANGED)
            assert depth.shape == (m.intrinsics.height, m.intrinsics.width) and depth.max() > 0
            assert m.ByteSize() < 150_000

        second = _round(pub, got, 700.0)
        assert all(m.image_format == SAME and m.image == str(first[n].header.stamp_ns).encode()
                   and m.ByteSize() < 500 for n, m in second.items())
        assert pub.views.renders == len(pub.cams)  # nothing moved: nothing rendered again

        h, w = sim.h, sim.world
        obj = next(int(i) for i in h.movable if not h.nodes[w.root_of(int(i))].movable)
        old_xy = w.object_xy(obj)
        room_of = {c.name: c.room for c in pub.cams}
        target = next(c for c in pub.cams if c.name.endswith("_floor0") and c.room != h.nodes[w.root_of(obj)].name)
        floor = h.node_index[target.room]
        assert w.move({obj: floor}, 1000.0)
        w.settle()
        new_xy = w.object_xy(obj)
        third = _round(pub, got, 1300.0)
        full = {n for n, m in third.items() if m.image_format == "png"}
        near = {n for n in full for xy in (old_xy, new_xy)
                if (b := pub.views.box[n]).x0 - 0.3 <= xy[0] <= b.x1 + 0.3 and b.y0 - 0.3 <= xy[1] <= b.y1 + 0.3}
        assert full and full == near, (full, near)  # only the views of the two rooms involved, each in full
        assert target.room in {room_of[n] for n in full}

        fourth = _round(pub, got, 1900.0)  # the changed views are repeats of their new full frame now
        assert all(fourth[n].image == str(third[n].header.stamp_ns).encode() for n in full)

        hour = _round(pub, got, 100.0 + 3600.0)
        # an hour after their last full frame views are sent in full again (re-encoded, not rendered)
        assert all((m.image_format == SAME) == (n in full) for n, m in hour.items())
        assert pub.full + pub.repeats == pub.published == 5 * len(pub.cams)
    finally:
        sim.close()
