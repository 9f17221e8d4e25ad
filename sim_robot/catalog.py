"""Sizes and shapes of things by class, so any household's node list can be built as a world.

Furniture and appliances are boxes; containers (cupboards, fridges, shelves, cabinets) are
open-front shelf units, so the camera sees what is inside from the front (there are no doors:
that is the stated simplification). Movable objects are small boxes, each with its own colour.
A class not listed here gets the default of its category.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass


@dataclass(frozen=True)
class FixedSpec:
    width: float  # along the wall (m)
    depth: float  # away from the wall (m)
    height: float  # top surface height above what it stands on (m)
    kind: str  # "surface" (things go on top), "shelves" (open-front unit), "flat" (rug: drivable)
    shelves: int = 0  # for "shelves": number of shelf boards inside (the top is a surface too)
    color: tuple[float, float, float] = (0.6, 0.5, 0.4)


WOOD, WHITE, STEEL, FABRIC, DARK = (0.55, 0.4, 0.25), (0.92, 0.92, 0.9), (0.7, 0.72, 0.75), (0.35, 0.4, 0.55), (0.2, 0.2, 0.22)

FIXED: dict[str, FixedSpec] = {
    # kitchen / dining
    "kitchen_counter": FixedSpec(1.6, 0.6, 0.9, "surface", color=WHITE),
    "counter": FixedSpec(1.6, 0.6, 0.9, "surface", color=WHITE),
    "sink": FixedSpec(0.8, 0.55, 0.05, "surface", color=STEEL),
    "stove": FixedSpec(0.75, 0.55, 0.04, "surface", color=DARK),
    "cooktop": FixedSpec(0.6, 0.55, 0.04, "surface", color=DARK),
    "coffe_maker": FixedSpec(0.3, 0.3, 0.35, "surface", color=DARK),
    "coffee_machine": FixedSpec(0.3, 0.3, 0.35, "surface", color=DARK),
    "kettle_base": FixedSpec(0.25, 0.25, 0.05, "surface", color=DARK),
    "microwave": FixedSpec(0.5, 0.4, 0.3, "shelves", 1, STEEL),
    "toaster": FixedSpec(0.3, 0.2, 0.2, "surface", color=STEEL),
    "fridge": FixedSpec(0.8, 0.7, 1.8, "shelves", 3, WHITE),
    "cupboard": FixedSpec(1.6, 0.45, 1.9, "shelves", 4, WOOD),
    "kitchen_cabinet": FixedSpec(1.0, 0.45, 1.5, "shelves", 3, WOOD),
    "pantry": FixedSpec(1.0, 0.45, 1.9, "shelves", 4, WOOD),
    "table": FixedSpec(1.4, 0.8, 0.75, "surface", color=WOOD),
    "dining_table": FixedSpec(1.4, 0.8, 0.75, "surface", color=WOOD),
    "coffee_table": FixedSpec(1.0, 0.5, 0.45, "surface", color=WOOD),
    "mat": FixedSpec(2.0, 1.3, 0.01, "flat", color=(0.6, 0.2, 0.2)),
    "rug": FixedSpec(2.0, 1.3, 0.01, "flat", color=(0.6, 0.2, 0.2)),
    # living / office / bedroom
    "sofa": FixedSpec(2.0, 0.9, 0.45, "surface", color=FABRIC),
    "armchair": FixedSpec(0.9, 0.85, 0.45, "surface", color=FABRIC),
    "chair": FixedSpec(0.5, 0.5, 0.45, "surface", color=WOOD),
    "desk": FixedSpec(1.4, 0.7, 0.75, "surface", color=WOOD),
    "tvstand": FixedSpec(1.6, 0.45, 0.5, "surface", color=DARK),
    "tv_stand": FixedSpec(1.6, 0.45, 0.5, "surface", color=DARK),
    "bookshelf": FixedSpec(1.0, 0.42, 1.8, "shelves", 4, WOOD),
    "filing_cabinet": FixedSpec(0.5, 0.6, 1.1, "shelves", 2, STEEL),
    "dresser": FixedSpec(1.2, 0.5, 0.9, "shelves", 2, WOOD),
    "wardrobe": FixedSpec(1.2, 0.6, 1.9, "shelves", 3, WOOD),
    "bed": FixedSpec(2.0, 1.6, 0.5, "surface", color=FABRIC),
    "nightstand": FixedSpec(0.5, 0.45, 0.55, "surface", color=WOOD),
    "side_table": FixedSpec(0.5, 0.45, 0.55, "surface", color=WOOD),
    "bathroom_cabinet": FixedSpec(0.8, 0.35, 1.6, "shelves", 3, WHITE),
    "bathroom_counter": FixedSpec(1.2, 0.55, 0.85, "surface", color=WHITE),
    "washbasin": FixedSpec(0.5, 0.4, 0.05, "surface", color=WHITE),
    "shower": FixedSpec(0.9, 0.9, 0.05, "surface", color=WHITE),
    "laundry_basket": FixedSpec(0.5, 0.4, 0.5, "surface", color=FABRIC),
    "shoe_rack": FixedSpec(1.0, 0.35, 0.5, "shelves", 1, WOOD),
    "coat_rack": FixedSpec(0.6, 0.35, 1.2, "shelves", 1, WOOD),
    "bin": FixedSpec(0.5, 0.4, 0.6, "surface", color=DARK),
    "porch_bench": FixedSpec(1.2, 0.45, 0.45, "surface", color=WOOD),
}

FIXED_DEFAULT: dict[str, FixedSpec] = {
    "Furniture": FixedSpec(1.0, 0.5, 0.75, "surface", color=WOOD),
    "Appliances": FixedSpec(0.5, 0.45, 0.4, "surface", color=STEEL),
    "Decor": FixedSpec(1.0, 0.6, 0.01, "flat", color=(0.5, 0.3, 0.3)),
}


@dataclass(frozen=True)
class ObjectSpec:
    size: tuple[float, float, float]  # x, y, z (m)


# Wide, flat or hollow things others go on/in get a wide footprint; small tools a narrow one.
OBJECT_SIZES: dict[str, tuple[float, float, float]] = {
    "plate": (0.22, 0.22, 0.025), "bowl": (0.16, 0.16, 0.07), "cutting_board": (0.3, 0.2, 0.02),
    "cookingpot": (0.24, 0.24, 0.14), "fryingpan": (0.26, 0.26, 0.05), "trashcan": (0.3, 0.3, 0.4),
    "trashbag": (0.22, 0.22, 0.25), "toothbrush_holder": (0.12, 0.08, 0.1), "knifeblock": (0.14, 0.1, 0.2),
    "cd_player": (0.25, 0.2, 0.08), "tray": (0.35, 0.25, 0.02), "laptop": (0.32, 0.22, 0.02),
    "instrument_guitar": (0.35, 0.12, 0.22), "chessboard": (0.3, 0.3, 0.03), "book": (0.15, 0.2, 0.04),
    "notebook": (0.15, 0.2, 0.02), "toothbrush": (0.03, 0.12, 0.02), "tooth_paste": (0.04, 0.14, 0.04),
    "spoon": (0.03, 0.14, 0.015), "fork": (0.03, 0.14, 0.015), "knife": (0.03, 0.16, 0.015),
    "pen": (0.02, 0.12, 0.015), "razor": (0.03, 0.12, 0.03), "cd": (0.12, 0.12, 0.01),
}
OBJECT_DEFAULT = (0.08, 0.08, 0.12)


def fixed_spec(cls: str, category: str) -> FixedSpec:
    return FIXED.get(cls) or FIXED_DEFAULT.get(category, FIXED_DEFAULT["Furniture"])


def object_size(cls: str) -> tuple[float, float, float]:
    return OBJECT_SIZES.get(cls, OBJECT_DEFAULT)


def object_colors(n: int) -> list[tuple[float, float, float]]:
    """n distinct saturated colours (golden-ratio hue steps over two brightness levels).

    Distinct colours are how objects are told apart in camera images (our choice over ArUco tags:
    primitives cannot carry a per-face texture); the exact identity of every pixel is in the
    segmentation image for scoring a detector.
    """
    out = []
    for i in range(n):
        hue = (i * 0.618033988749895) % 1.0
        value = 0.95 if i % 2 == 0 else 0.7
        sat = 0.9 if (i // 2) % 2 == 0 else 0.65
        out.append(colorsys.hsv_to_rgb(hue, sat, value))
    return out
