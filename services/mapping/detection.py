"""Object detection in RGB-D frames, lifted to the map frame (detectors register by name).

`colour` (the default): every object has its own colour (sim_robot/catalog.py), and under the
home's light a face of an object shows its colour times one of a few brightness factors
(`HomeMap.shades`). A lookup table over quantised RGB assigns each pixel to the nearest of
(object × shade) and (background × shade) colours, or to nothing when it is far from all; an
object's pixels are cleaned to their largest connected component (OpenCV) and lifted with depth,
intrinsics and the camera pose. Identity comes from the colour, so "which cup is which" needs no
guessing; a JPEG frame is median-filtered first (its chroma noise otherwise scatters pixels).

A detection reports its top (the highest lifted point: the top face, or the top edge of the front
face when seen from the side) and the bottom the object's known height then implies; relations.py
decides what it rests on.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import cv2
import numpy as np

from .homemap import HomeMap

BITS = 6  # LUT resolution per channel (64 levels, 4 grey levels a bin)


@dataclass(frozen=True)
class Detection:
    name: str  # object name
    pixels: int
    x: float  # centre of the lifted points, map frame (m)
    y: float
    top: float  # highest lifted point (m)
    bottom: float  # top - the object's height
    low: float  # lowest lifted point: the object rests on nothing above it
    hx: float  # half extents along the map's x and y (known size; turned 90° when the view says so)
    hy: float
    range_m: float  # distance from the camera


@dataclass
class Frame:
    """One RGB-D frame, decoded: what a detector needs."""
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32 metres along the optical axis; 0 or inf = no return
    K: tuple[float, float, float, float]  # fx, fy, cx, cy
    T_world_cam: np.ndarray  # (4, 4)
    lossy: bool = False  # JPEG-compressed colour


def lift(us: np.ndarray, vs: np.ndarray, z: np.ndarray, K, T: np.ndarray) -> np.ndarray:
    """Pixels (u, v) with depth z (optical axis) to Nx3 map-frame points (pixel centres at +0.5)."""
    fx, fy, cx, cy = K
    x = (us + 0.5 - cx) * z / fx
    y = (vs + 0.5 - cy) * z / fy
    P = np.stack([x, y, z], 1)
    return P @ T[:3, :3].T + T[:3, 3]


class ColourDetector:
    """Identity by calibrated colour; see the module docstring."""

    def __init__(self, home: HomeMap, max_dist: float = 14.0, min_pixels: int = 12, max_range: float = 7.5,
                 shades: tuple[float, ...] | None = None):
        self.objects = list(home.objects)
        self.min_pixels, self.max_range = min_pixels, max_range
        shades = np.asarray(shades or home.shades, dtype=np.float64)
        obj = np.asarray([o.rgb for o in self.objects], dtype=np.float64) * 255.0
        bg = np.asarray(home.background_rgb or [(0.5, 0.5, 0.5)], dtype=np.float64) * 255.0
        refs = np.concatenate([(obj[:, None] * shades[None, :, None]).reshape(-1, 3),
                               (bg[:, None] * shades[None, :, None]).reshape(-1, 3)])
        owner = np.concatenate([np.repeat(np.arange(len(obj)), len(shades)), np.full(len(bg) * len(shades), -1)])
        self.lut = self._table(refs, owner, max_dist)
        self.sizes = np.asarray([o.size for o in self.objects], dtype=np.float64)

    @staticmethod
    def _table(refs: np.ndarray, owner: np.ndarray, max_dist: float) -> np.ndarray:
        n = 1 << BITS
        step = 256 // n
        c = (np.arange(n) * step + step / 2.0)
        grid = np.stack(np.meshgrid(c, c, c, indexing="ij"), -1).reshape(-1, 3)
        out = np.full(len(grid), -1, dtype=np.int16)
        for k in range(0, len(grid), 32768):
            g = grid[k:k + 32768]
            d2 = ((g[:, None, :] - refs[None, :, :]) ** 2).sum(-1)
            best = d2.argmin(1)
            ok = d2[np.arange(len(g)), best] <= max_dist ** 2
            out[k:k + 32768] = np.where(ok, owner[best], -1)
        return out

    def labels(self, rgb: np.ndarray) -> np.ndarray:
        """(H, W) object index per pixel, -1 for none."""
        q = (rgb >> (8 - BITS)).astype(np.int32)
        return self.lut[(q[..., 0] << (2 * BITS)) | (q[..., 1] << BITS) | q[..., 2]]

    def detect(self, frame: Frame) -> list[Detection]:
        rgb = cv2.medianBlur(frame.rgb, 3) if frame.lossy else frame.rgb
        lab = self.labels(rgb)
        depth = frame.depth
        valid = np.isfinite(depth) & (depth > 0.05) & (depth < self.max_range)
        lab = np.where(valid, lab, -1)
        flat = lab.ravel()
        idx = np.flatnonzero(flat >= 0)
        if len(idx) == 0:
            return []
        ids = flat[idx]
        order = np.argsort(ids, kind="stable")
        idx, ids = idx[order], ids[order]
        starts = np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]])
        ends = np.r_[starts[1:], len(ids)]
        W = lab.shape[1]
        T = frame.T_world_cam
        out = []
        for s, e in zip(starts, ends):
            if e - s < self.min_pixels:
                continue
            j = int(ids[s])
            vs, us = np.divmod(idx[s:e], W)
            vs, us = self._largest_component(vs, us, frame.lossy)
            if len(vs) < self.min_pixels:
                continue
            z = depth[vs, us].astype(np.float64)
            P = lift(us.astype(np.float64), vs.astype(np.float64), z, frame.K, T)
            top = float(np.percentile(P[:, 2], 98))
            x, y, hx, hy = self._footprint(P, self.sizes[j], T[:2, 3])
            out.append(Detection(self.objects[j].name, len(vs), x, y, top, top - float(self.sizes[j][2]),
                                 float(np.percentile(P[:, 2], 2)), hx, hy, float(np.median(z))))
        return out

    @staticmethod
    def _footprint(P: np.ndarray, size, cam_xy: np.ndarray) -> tuple[float, float, float, float]:
        """Centre and half extents (map x, y) of a box of known size from its visible points.

        Across the line of sight the visible points span the whole box; along it only the near
        face is sure to be seen, so the centre lies half a size behind the nearest points. The
        size across the view also tells whether the box lies turned by 90°.
        """
        lo, hi = np.percentile(P[:, :2], 3, axis=0), np.percentile(P[:, :2], 97, axis=0)
        view = np.median(P[:, :2], axis=0) - cam_xy
        a = 0 if abs(view[0]) >= abs(view[1]) else 1  # axis most along the line of sight
        b = 1 - a
        sx, sy = float(size[0]), float(size[1])
        across = hi[b] - lo[b]
        s_b = sx if b == 0 else sy  # as modelled, and turned
        s_a = sy if b == 0 else sx
        if abs(across - s_a) < abs(across - s_b):
            s_a, s_b = s_b, s_a
        centre = np.empty(2)
        centre[b] = (lo[b] + hi[b]) / 2
        sign = 1.0 if view[a] > 0 else -1.0
        near = lo[a] if sign > 0 else hi[a]
        centre[a] = near + sign * s_a / 2
        half = np.empty(2)
        half[a], half[b] = s_a / 2, s_b / 2
        return float(centre[0]), float(centre[1]), float(half[0]), float(half[1])

    @staticmethod
    def _largest_component(vs: np.ndarray, us: np.ndarray, lossy: bool):
        """The pixels of the largest 8-connected blob; in JPEG frames after a 3x3 opening, which
        removes the one-pixel fringes that compression leaves along colour edges."""
        v0, u0 = vs.min(), us.min()
        mask = np.zeros((vs.max() - v0 + 3, us.max() - u0 + 3), np.uint8)
        mask[vs - v0 + 1, us - u0 + 1] = 1
        if lossy:
            mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
        n, comp, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n <= 1:
            return vs[:0], us[:0]
        if n == 2 and not lossy:
            return vs, us
        keep = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        sel = comp[vs - v0 + 1, us - u0 + 1] == keep
        return vs[sel], us[sel]


DETECTORS: dict[str, Callable[..., ColourDetector]] = {"colour": ColourDetector}


def build_detector(name: str, home: HomeMap, **kwargs):
    """The detector registered under `name`, built for `home`."""
    try:
        factory = DETECTORS[name]
    except KeyError:
        raise ValueError(f"unknown detector {name!r} (registered: {', '.join(sorted(DETECTORS))})") from None
    return factory(home, **kwargs)
