"""Deterministic floor plan from a household's node list (pure geometry, no pybullet).

Plan: a corridor along y ∈ [0, CORRIDOR] spans the apartment; every room (including `outside`,
which becomes a porch) is a rectangle above it, side by side in node order, with a door in its
front wall. Inside a room, each top-level fixed node (a piece whose parent is the room) is placed
against the back wall, then the left and right walls, in node order; a room widens until its
pieces fit. Fixed nodes standing on a piece (sink on a counter, table on a mat) sit on its top at
its right end; what is left of the top is where objects go. The middle of every room stays free
for the robot; a strip along the front wall left of the door is the room's floor shelf.

Every box is axis-aligned (pieces are rotated only by multiples of 90°), so overlap tests are
exact AABB tests.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hearth.data import Household

from .catalog import FixedSpec, fixed_spec

CORRIDOR = 1.4  # corridor depth (m)
ROOM_DEPTH = 4.6  # room extent along y (m)
MIN_ROOM_WIDTH = 3.4
WALL = 0.1  # wall thickness
WALL_HEIGHT = 2.2
DOOR = 1.0  # door opening width
GAP = 0.1  # gap between pieces along a wall
FRONT_MARGIN = 1.0  # free band along a room's front wall (floor shelf + door)
PANEL = 0.03  # shelf-unit panel thickness
AISLE = 1.0  # free band between back-wall pieces and side-wall pieces (to reach corners)
FLAT_FRONT = 0.5  # band of a rug in front of the furniture standing on it
MAX_SHELF_DEPTH = 0.6  # how deep into a surface objects are put (from its front edge)


@dataclass(frozen=True)
class Box:
    """Axis-aligned box: x/y ranges and z from z0 to z1 (m)."""
    x0: float
    y0: float
    x1: float
    y1: float
    z0: float
    z1: float

    @property
    def center(self) -> tuple[float, float, float]:
        return ((self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2, (self.z0 + self.z1) / 2)

    @property
    def half(self) -> tuple[float, float, float]:
        return ((self.x1 - self.x0) / 2, (self.y1 - self.y0) / 2, (self.z1 - self.z0) / 2)

    def overlaps_xy(self, o: "Box", eps: float = 1e-6) -> bool:
        return self.x0 < o.x1 - eps and o.x0 < self.x1 - eps and self.y0 < o.y1 - eps and o.y0 < self.y1 - eps

    def overlaps(self, o: "Box", eps: float = 1e-6) -> bool:
        return self.overlaps_xy(o, eps) and self.z0 < o.z1 - eps and o.z0 < self.z1 - eps


@dataclass(frozen=True)
class Shelf:
    """A support surface objects can be put on: rectangle at height z, with headroom above."""
    node: int
    x0: float
    y0: float
    x1: float
    y1: float
    z: float
    headroom: float


@dataclass
class Piece:
    """A fixed node as built: its solid boxes, the shelves it offers, and which way it faces."""
    node: int
    room: int  # node index of the room
    spec: FixedSpec
    bounds: Box  # the whole piece
    boxes: list[Box]  # solid parts (one box, or the panels of a shelf unit)
    shelves: list[Shelf]
    facing: tuple[float, float]  # unit vector from the piece into the room
    front: tuple[tuple[float, float], tuple[float, float]]  # the front edge, two xy points

    @property
    def obstacle(self) -> bool:
        return self.spec.kind != "flat"


@dataclass
class Room:
    node: int
    box: Box  # interior (inside the walls)
    door: tuple[float, float]  # x range of the door opening in the front wall
    floor: Shelf


@dataclass
class Layout:
    household: Household
    rooms: dict[int, Room] = field(default_factory=dict)
    pieces: dict[int, Piece] = field(default_factory=dict)
    walls: list[Box] = field(default_factory=list)
    width: float = 0.0
    depth: float = 0.0
    dock: tuple[float, float] = (0.7, CORRIDOR / 2)  # robot's home position in the corridor

    def shelves_of(self, node: int) -> list[Shelf]:
        if node in self.pieces:
            return self.pieces[node].shelves
        if node in self.rooms:
            return [self.rooms[node].floor]
        return []

    def room_of(self, node: int) -> int | None:
        if node in self.rooms:
            return node
        if node in self.pieces:
            return self.pieces[node].room
        return None


class LayoutError(ValueError):
    pass


def _fixed_tree(h: Household, parents: list[int]):
    """Rooms, and for each room its top-level fixed nodes, each with its fixed children."""
    rooms = [i for i, n in enumerate(h.nodes) if n.category == "Rooms"]
    if not rooms:
        raise LayoutError(f"household {h.name}: no node of category 'Rooms'")
    children: dict[int, list[int]] = {}
    for i, n in enumerate(h.nodes):
        if not n.movable and n.category not in ("Rooms", "home"):
            children.setdefault(parents[i], []).append(i)
    return rooms, children


def _world(origin, u, v, a0, a1, b0, b1):
    """Local wall frame rectangle (u range a, v range b) to a world xy rectangle."""
    xs = [origin[0] + u[0] * a + v[0] * b for a in (a0, a1) for b in (b0, b1)]
    ys = [origin[1] + u[1] * a + v[1] * b for a in (a0, a1) for b in (b0, b1)]
    return min(xs), min(ys), max(xs), max(ys)


def _group_width(h: Household, node: int, children: dict[int, list[int]]) -> tuple[float, float]:
    """Width along the wall and depth of a piece with its fixed children on top."""
    spec = fixed_spec(h.nodes[node].cls, h.nodes[node].category)
    kids = [fixed_spec(h.nodes[c].cls, h.nodes[c].category) for c in children.get(node, [])]
    need = sum(k.width for k in kids) + GAP * len(kids) + (0.5 if kids else 0.0)
    depth = max([spec.depth] + [k.depth + (FLAT_FRONT if spec.kind == "flat" else 0.0) for k in kids])
    return max(spec.width, need), depth


def build_layout(h: Household, parents: list[int]) -> Layout:
    """Lay out household `h`; `parents[i]` is node i's parent (a day's first location row)."""
    rooms, children = _fixed_tree(h, parents)
    lay = Layout(h)
    x = WALL
    for r in rooms:
        groups = [(g, *_group_width(h, g, children)) for g in children.get(r, [])]
        width = MIN_ROOM_WIDTH
        while True:
            placed = _assign_walls(groups, width)
            if placed is not None:
                break
            width += 0.5
        room_box = Box(x, CORRIDOR + WALL, x + width, CORRIDOR + WALL + ROOM_DEPTH, 0.0, WALL_HEIGHT)
        door_x = (x + width - DOOR - 0.4, x + width - 0.4)  # door near the right end of the front wall
        floor = Shelf(r, x + 0.15, room_box.y0 + 0.1, door_x[0] - 0.3, room_box.y0 + 0.45, 0.0, 1.0)
        lay.rooms[r] = Room(r, room_box, door_x, floor)
        for wall, g, u0, w, d in placed:
            _place_group(lay, h, children, r, room_box, wall, g, u0, w, d, placed)
        x += width + WALL
    lay.width = x
    lay.depth = CORRIDOR + WALL + ROOM_DEPTH + WALL
    _walls(lay)
    return lay


def _assign_walls(groups, width):
    """Greedy wall assignment: back wall first, then left, then right. None if it doesn't fit."""
    used = {"back": GAP, "left": 0.0, "right": 0.0}  # keep clear of the corner
    out = []
    back_depth = max([d for _, w, d in groups if w <= width] + [0.0])
    for g, w, d in groups:
        for wall in ("back", "left", "right"):
            length = width if wall == "back" else ROOM_DEPTH - FRONT_MARGIN - min(back_depth, 1.0) - AISLE
            if used[wall] + w <= length + 1e-9:
                out.append((wall, g, used[wall], w, d))
                used[wall] += w + GAP
                break
        else:
            return None
    back_depth = max([d for wall, _, _, _, d in out if wall == "back"] + [0.0])
    side_len = ROOM_DEPTH - FRONT_MARGIN - back_depth - AISLE
    side_depth = {wall: max([d for wl, _, _, _, d in out if wl == wall] + [0.0]) for wall in ("left", "right")}
    if any(used[w] - GAP > side_len + 1e-9 for w in ("left", "right")):
        return None
    if width - side_depth["left"] - side_depth["right"] < 1.4:  # keep the middle drivable
        return None
    return out


def _place_group(lay, h, children, room, rb: Box, wall, node, u0, w, d, placed):
    back_depth = max([dd for wl, _, _, _, dd in placed if wl == "back"] + [0.0])
    if wall == "back":
        origin, u, v = (rb.x0, rb.y1), (1.0, 0.0), (0.0, -1.0)
    elif wall == "left":
        origin, u, v = (rb.x0, rb.y1 - back_depth - AISLE), (0.0, -1.0), (1.0, 0.0)
    else:
        origin, u, v = (rb.x1, rb.y1 - back_depth - AISLE), (0.0, -1.0), (-1.0, 0.0)
    spec = fixed_spec(h.nodes[node].cls, h.nodes[node].category)
    kids = children.get(node, [])
    pdepth = d if spec.kind == "flat" else spec.depth
    piece = _make_piece(lay, node, room, spec, origin, u, v, u0, u0 + w, 0.0, pdepth, 0.0)
    # fixed children on top, from the right end of the piece leftwards
    cu = u0 + w - 0.05
    for c in kids:
        cs = fixed_spec(h.nodes[c].cls, h.nodes[c].category)
        if spec.kind == "flat":
            b0 = 0.05  # at the back of the rug; its front band is where objects go
        else:
            b0 = 0.0
        _make_piece(lay, c, room, cs, origin, u, v, cu - cs.width, cu, b0, b0 + cs.depth, piece.bounds.z1)
        cu -= cs.width + GAP
    if kids and piece.shelves:  # what is left of the parent's top, left of its children
        s = piece.shelves[-1] if spec.kind != "shelves" else None
        if s is not None and spec.kind == "flat":  # rug: the band in front of what stands on it
            x0, y0, x1, y1 = _world(origin, u, v, u0 + 0.05, u0 + w - 0.05, pdepth - FLAT_FRONT + 0.05, pdepth - 0.05)
            piece.shelves[-1] = Shelf(node, x0, y0, x1, y1, s.z, s.headroom)
        elif s is not None:
            x0, y0, x1, y1 = _world(origin, u, v, u0 + 0.03, cu - 0.02, 0.03, pdepth - 0.03)
            piece.shelves[-1] = Shelf(node, x0, y0, x1, y1, s.z, s.headroom)


def _make_piece(lay, node, room, spec: FixedSpec, origin, u, v, a0, a1, b0, b1, z0) -> Piece:
    x0, y0, x1, y1 = _world(origin, u, v, a0, a1, b0, b1)
    z1 = z0 + spec.height
    bounds = Box(x0, y0, x1, y1, z0, z1)
    front = ((origin[0] + u[0] * a0 + v[0] * b1, origin[1] + u[1] * a0 + v[1] * b1),
             (origin[0] + u[0] * a1 + v[0] * b1, origin[1] + u[1] * a1 + v[1] * b1))
    boxes: list[Box] = []
    shelves: list[Shelf] = []
    if spec.kind == "shelves":
        # open-front unit: back, two sides, top, bottom and shelf boards; the front is open
        def part(pa0, pa1, pb0, pb1, pz0, pz1):
            qx0, qy0, qx1, qy1 = _world(origin, u, v, pa0, pa1, pb0, pb1)
            return Box(qx0, qy0, qx1, qy1, pz0, pz1)
        boxes += [part(a0, a1, b0, b0 + PANEL, z0, z1), part(a0, a0 + PANEL, b0, b1, z0, z1),
                  part(a1 - PANEL, a1, b0, b1, z0, z1), part(a0, a1, b0, b1, z1 - PANEL, z1)]
        n = max(1, spec.shelves)
        pitch = (spec.height - PANEL) / n
        for j in range(n):
            zb = z0 + j * pitch
            boxes.append(part(a0 + PANEL, a1 - PANEL, b0 + PANEL, b1, zb, zb + PANEL))
            sx0, sy0, sx1, sy1 = _world(origin, u, v, a0 + PANEL + 0.02, a1 - PANEL - 0.02, b0 + PANEL + 0.02, b1 - 0.04)
            shelves.append(Shelf(node, sx0, sy0, sx1, sy1, zb + PANEL, pitch - PANEL - 0.02))
    else:
        boxes.append(bounds)
        if spec.kind == "flat":
            shelves.append(Shelf(node, x0 + 0.05, y0 + 0.05, x1 - 0.05, y1 - 0.05, z1, 1.0))
        else:  # only the front band of a deep piece (a bed) is used: the arm reaches no further
            fx0, fy0, fx1, fy1 = _world(origin, u, v, a0 + 0.03, a1 - 0.03, max(b0 + 0.03, b1 - MAX_SHELF_DEPTH), b1 - 0.03)
            shelves.append(Shelf(node, fx0, fy0, fx1, fy1, z1, 0.6))
    facing = (v[0], v[1])  # into the room
    piece = Piece(node, room, spec, bounds, boxes, shelves, facing, front)
    lay.pieces[node] = piece
    return piece


def _walls(lay: Layout) -> None:
    W, D, t = lay.width, lay.depth, WALL
    top = CORRIDOR + WALL + ROOM_DEPTH
    walls = [Box(0, 0, W, t, 0, WALL_HEIGHT),  # outer walls (corridor front, back, ends)
             Box(0, top, W, top + t, 0, WALL_HEIGHT),
             Box(0, 0, t, top + t, 0, WALL_HEIGHT),
             Box(W - t, 0, W, top + t, 0, WALL_HEIGHT)]
    y0 = CORRIDOR
    for room in lay.rooms.values():
        b = room.box
        walls.append(Box(b.x0 - t, y0, room.door[0], y0 + t, 0, WALL_HEIGHT))  # front wall, left of door
        walls.append(Box(room.door[1], y0, b.x1 + t, y0 + t, 0, WALL_HEIGHT))
        if b.x1 + t < W - 1e-6:
            walls.append(Box(b.x1, y0, b.x1 + t, top, 0, WALL_HEIGHT))  # partition to the next room
    lay.walls = walls
