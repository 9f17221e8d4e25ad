"""The colour detector on real pybullet renders of householdA's room cameras, scored with the
renderer's segmentation mask and the physics poses."""

import time

import cv2
import numpy as np
import pytest

from services.mapping.detection import Frame, build_detector
from services.mapping.logic import MappingLogic
from sim_robot.home_map import SHADES


def frame_of(cam, f, rgb=None, lossy=False):
    K = (f.intrinsics.fx, f.intrinsics.fy, f.intrinsics.cx, f.intrinsics.cy)
    return Frame(f.rgb if rgb is None else rgb, f.depth, K, cam.T_world_cam, lossy)


@pytest.fixture(scope="module")
def captured(sim_home):
    sim, cams, home = sim_home
    return [(c, c.capture(0.0)) for c in cams[:12]]  # half the home's cameras: enough, and renders are slow


def test_faces_show_the_albedo_times_a_shade(sim_home, captured):
    """The detector's colour model: every object pixel is its colour times one of SHADES."""
    sim, _, _ = sim_home
    w = sim.world
    worst = 0.0
    for _, f in captured[:6]:
        for i, body in w.object_body.items():
            m = f.segmentation == body
            if m.sum() < 20:
                continue
            ref = np.asarray(w.object_color[i]) * 255.0
            px = f.rgb[m].astype(float)
            err = np.min([np.linalg.norm(px - s * ref, axis=1) for s in SHADES], axis=0)
            worst = max(worst, float(np.percentile(err, 95)))
    assert worst < 6.0, f"95th percentile colour error {worst:.1f} (shades no longer match the renderer?)"


def test_every_visible_object_found_where_it_is(sim_home, captured):
    sim, _, home = sim_home
    w = sim.world
    det = build_detector("colour", home)
    names = {w.h.nodes[i].name: b for i, b in w.object_body.items()}
    visible = found = 0
    cpu, errors = [], []
    for cam, f in captured:
        t = time.thread_time()
        dets = {d.name: d for d in det.detect(frame_of(cam, f))}
        cpu.append(time.thread_time() - t)
        ids, counts = np.unique(f.segmentation, return_counts=True)
        for body, n in zip(ids, counts):
            node = w.body_node.get(int(body))
            if node is None or not w.h.nodes[node].movable or n < 30:
                continue
            visible += 1
            found += w.h.nodes[node].name in dets
        for name, d in dets.items():
            (x0, y0, _), (x1, y1, z1) = w.p.getAABB(names[name])
            err = float(np.hypot(d.x - (x0 + x1) / 2, d.y - (y0 + y1) / 2))
            assert err < 0.2, (cam.name, d)  # right identity: no object found where another one is
            errors.append(err)
            assert abs(d.top - z1) < 0.06, (cam.name, d)
    assert visible > 40 and found == visible
    # partial views (near edge hidden) place an object roughly; most views place it well
    assert np.median(errors) < 0.02 and np.percentile(errors, 90) < 0.06
    assert np.median(cpu) < 0.1, f"median {1000 * np.median(cpu):.0f} ms CPU per 640x480 frame"


def test_jpeg_and_blind_frames(sim_home, captured):
    _, _, home = sim_home
    cam, f = captured[0]
    ok, buf = cv2.imencode(".jpg", f.rgb[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 90])
    jpeg = cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1].copy()
    logic = MappingLogic(home)
    logic.on_camera(frame_of(cam, f), 0.0)
    before = logic.memory.relations(0.0)
    assert before
    # a blinded camera is no evidence: nothing missed, nothing moved, counted
    logic.on_camera(frame_of(cam, f, np.zeros_like(f.rgb)), 10.0)
    assert logic.counts["frames_blind"] == 1 and logic.memory.counts.get("misses", 0) == 0
    assert {k: v[0] for k, v in logic.memory.relations(10.0).items()} == {k: v[0] for k, v in before.items()}
    dets = build_detector("colour", home).detect(frame_of(cam, f, jpeg, lossy=True))
    assert len(dets) >= 0.7 * len(before)
