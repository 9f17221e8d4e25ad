"""The pybullet home: static floor plan bodies, one dynamic body per movable object.

Objects are put on a free spot of their parent's shelves (or on top of a parent object) and left
to physics; every body sleeps when at rest. The ground-truth scene graph is read back from the
physics poses (`scene_graph()`), not from bookkeeping, so a test that compares it with a day's
`location` rows checks the placement for real.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pybullet as pb
from pybullet_utils.bullet_client import BulletClient

from hearth.data import Household

from .catalog import object_colors, object_size
from .layout import Box, Layout, Shelf, build_layout

log = logging.getLogger(__name__)

HELD = -1  # scene_graph() parent of an object in the robot's gripper
NO_SUPPORT = -2  # scene_graph() parent of an object resting on nothing known
PHYSICS_HZ = 120
SETTLE_S = 1.0  # physics keeps stepping this long after something was put down (then it sleeps)
COMPOUND_MAX = 12  # boxes per compound body (pybullet 3.2.7 segfaults on visual arrays above ~16)
SUPPORT_TOL = 0.04  # an object rests on a surface if its bottom is within this of the surface


@dataclass
class Placement:
    parent: int
    shelf: Shelf | None  # None when on top of another object
    x: float
    y: float
    size: tuple[float, float, float]


class World:
    """One isolated pybullet DIRECT client holding a household's home."""

    def __init__(self, household: Household, initial_parents, layout: Layout | None = None):
        self.h = household
        initial = [int(v) for v in initial_parents]
        self._initial_fixed = list(initial)  # fixed nodes never change parent
        self.layout = layout or build_layout(household, initial)
        self.p = BulletClient(connection_mode=pb.DIRECT)
        self.p.setGravity(0, 0, -9.81)
        self.p.setTimeStep(1.0 / PHYSICS_HZ)
        self.p.setPhysicsEngineParameter(numSolverIterations=20, deterministicOverlappingPairs=1)
        self.body_node: dict[int, int] = {}  # pybullet body id -> node index (fixed and movable)
        self.object_body: dict[int, int] = {}  # movable node index -> body id
        self.placement: dict[int, Placement] = {}
        self.held: set[int] = set()
        self.awake_until = 0.0  # household time of the last wake-up + SETTLE_S
        self._settle_left = 0.0  # physics seconds still to run before everything is at rest
        self.physics_steps = 0
        self._build_static()
        self._build_objects()
        self._shelf_table = self._make_shelf_table()
        self.apply_row(initial, now_s=0.0)
        self.settle()

    # ---------------------------------------------------------------- building
    def _box_body(self, b: Box, rgba, mass=0.0, node: int | None = None) -> int:
        half = b.half
        col = self.p.createCollisionShape(pb.GEOM_BOX, halfExtents=half)
        vis = self.p.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=rgba)
        body = self.p.createMultiBody(mass, col, vis, basePosition=b.center)
        if node is not None:
            self.body_node[body] = node
        return body

    def _build_static(self) -> None:
        lay = self.layout
        self.floor = self._box_body(Box(0, 0, lay.width, lay.depth, -0.02, 0.0), (0.8, 0.8, 0.78, 1))
        for k in range(0, len(lay.walls), COMPOUND_MAX):
            self._compound_body(list(lay.walls[k:k + COMPOUND_MAX]), (0.95, 0.94, 0.9, 1))
        for piece in lay.pieces.values():  # one body per piece (its panels as one compound shape)
            body = self._compound_body(piece.boxes, (*piece.spec.color, 1.0))
            self.body_node[body] = piece.node
            self.p.changeDynamics(body, -1, lateralFriction=1.0)

    def _compound_body(self, boxes: list[Box], rgba) -> int:
        assert len(boxes) <= COMPOUND_MAX, "pybullet crashes on larger visual shape arrays"
        if len(boxes) == 1:
            return self._box_body(boxes[0], rgba)
        cx, cy, cz = boxes[0].center
        n = len(boxes)
        halves = [list(b.half) for b in boxes]
        offsets = [[b.center[0] - cx, b.center[1] - cy, b.center[2] - cz] for b in boxes]
        col = self.p.createCollisionShapeArray([pb.GEOM_BOX] * n, halfExtents=halves, collisionFramePositions=offsets)
        vis = self.p.createVisualShapeArray([pb.GEOM_BOX] * n, halfExtents=halves, visualFramePositions=offsets,
                                            rgbaColors=[list(rgba)] * n)
        return self.p.createMultiBody(0.0, col, vis, basePosition=[cx, cy, cz])

    def _build_objects(self) -> None:
        colors = object_colors(len(self.h.movable))
        self.object_color: dict[int, tuple[float, float, float]] = {}
        for k, i in enumerate(self.h.movable):
            i = int(i)
            size = object_size(self.h.nodes[i].cls)
            body = self._box_body(Box(-size[0] / 2, -size[1] / 2, size[0] / 2, size[1] / 2, 0, size[2]),
                                  (*colors[k], 1.0), mass=0.2, node=i)
            # placed below the floor until apply_row puts it somewhere
            self.p.resetBasePositionAndOrientation(body, (0.5 + 0.3 * k, -5.0, 0.1), (0, 0, 0, 1))
            self.p.changeDynamics(body, -1, lateralFriction=1.0, spinningFriction=0.01,
                                  activationState=pb.ACTIVATION_STATE_ENABLE_SLEEPING)
            self.object_body[i] = body
            self.object_color[i] = colors[k]

    def _make_shelf_table(self) -> np.ndarray:
        rows = []
        for piece in self.layout.pieces.values():
            for s in piece.shelves:
                rows.append((s.x0, s.y0, s.x1, s.y1, s.z, s.node))
        for room in self.layout.rooms.values():  # anywhere on a room's floor counts as in the room
            b = room.box
            rows.append((b.x0, b.y0, b.x1, b.y1, 0.0, room.node))
        return np.array(rows, dtype=np.float64)

    # ---------------------------------------------------------------- placing
    def receptacle_ok(self, node: int) -> str | None:
        """Why `node` cannot take objects (None if it can)."""
        if not 0 <= node < self.h.n_nodes:
            return f"no node {node}"
        if self.h.nodes[node].movable:
            return None if node in self.placement else f"{self.h.nodes[node].name} is not in the home"
        if not self.layout.shelves_of(node):
            return f"{self.h.nodes[node].name} has no surface to put things on"
        return None

    def _occupants(self, shelf: Shelf | None, parent: int, exclude: int):
        for j, pl in self.placement.items():
            if j != exclude and j not in self.held and pl.parent == parent and (shelf is None or pl.shelf == shelf):
                yield pl

    def _free_spot(self, node: int, size, exclude: int):
        """(shelf, x, y, z) for an object of `size` on `node`; None if nothing fits."""
        hx, hy = size[0] / 2 + 0.01, size[1] / 2 + 0.01
        if self.h.nodes[node].movable:  # on top of another object: centre, then along its long side
            pp = self.placement[node]
            top = self.object_top(node)
            px, py = self.object_xy(node)
            along = 0 if pp.size[0] >= pp.size[1] else 1
            taken = [(o.x, o.y, o.size) for o in self._occupants(None, node, exclude)]
            for off in (0.0, 0.05, -0.05, 0.1, -0.1, 0.15, -0.15):
                x, y = (px + off, py) if along == 0 else (px, py + off)
                if all(abs(x - ox) >= hx + osz[0] / 2 or abs(y - oy) >= hy + osz[1] / 2 for ox, oy, osz in taken):
                    return None, x, y, top, False
            return None, px, py, top, False
        surface = self.layout.pieces[node].spec.kind != "shelves" if node in self.layout.pieces else True
        for rot in (False, True):  # as is, then turned 90°
            ex, ey = (hy, hx) if rot else (hx, hy)
            # on open surfaces an object may overhang the edge a little (its centre stays on it)
            mx, my = (0.35 * ex, 0.35 * ey) if surface else (0.0, 0.0)
            piece = self.layout.pieces.get(node)
            fx, fy = piece.facing if piece is not None else (0.0, 1.0)
            for shelf in self.layout.shelves_of(node):
                taken = [(o.x, o.y, o.size) for o in self._occupants(shelf, node, exclude)]
                xs = np.arange(shelf.x0 + ex - mx, shelf.x1 - ex + mx + 1e-9, 0.04)
                ys = np.arange(shelf.y0 + ey - my, shelf.y1 - ey + my + 1e-9, 0.04)
                # fill from the open front backwards, so that what is on a shelf is seen from the room
                if fx:
                    order = ((x, y) for x in (xs[::-1] if fx > 0 else xs) for y in ys)
                else:
                    order = ((x, y) for y in (ys[::-1] if fy > 0 else ys) for x in xs)
                for x, y in order:
                    if all(abs(x - ox) >= ex + osz[0] / 2 or abs(y - oy) >= ey + osz[1] / 2 for ox, oy, osz in taken):
                        return shelf, float(x), float(y), shelf.z, rot
        return None

    def place(self, obj: int, parent: int, now_s: float) -> bool:
        """Put movable `obj` on/in `parent` (a free spot); False if there is no room there."""
        size = object_size(self.h.nodes[obj].cls)
        spot = self._free_spot(parent, size, exclude=obj)
        if spot is None:
            return False
        shelf, x, y, z, rot = spot
        body = self.object_body[obj]
        quat = (0, 0, 0.7071067811865476, 0.7071067811865476) if rot else (0, 0, 0, 1)
        if rot:
            size = (size[1], size[0], size[2])
        self.p.resetBasePositionAndOrientation(body, (x, y, z + size[2] / 2 + 0.002), quat)
        self.p.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0))
        self.p.changeDynamics(body, -1, activationState=pb.ACTIVATION_STATE_WAKE_UP)
        self.placement[obj] = Placement(parent, shelf, x, y, size)
        self._wake(now_s)
        return True

    def apply_row(self, parents, now_s: float) -> list[int]:
        """Move every object whose parent differs from `parents` (a location row) there."""
        targets = {int(i): int(parents[i]) for i in self.h.movable
                   if int(i) not in self.held and (int(i) not in self.placement or self.placement[int(i)].parent != parents[i])}
        return self.move(targets, now_s)

    def move(self, targets: dict[int, int], now_s: float) -> list[int]:
        """Put each object of `targets` on its new parent; what sits on a moved object goes along.

        Parents are placed before what goes on them; returns every object moved, in order.
        """
        todo = dict(targets)
        grew = True
        while grew:  # carry along what rests on a moved object (it keeps its parent)
            grew = False
            for i, pl in self.placement.items():
                if i not in todo and i not in self.held and pl.parent in todo:
                    todo[i] = pl.parent
                    grew = True
        order = sorted(todo, key=lambda i: (self._depth(i, todo), i))
        for i in order:
            if not self.place(i, todo[i], now_s):
                log.warning("no room for %s on %s", self.h.nodes[i].name, self.h.nodes[todo[i]].name)
                self._force_place(i, todo[i], now_s)
        return order

    def _wake(self, now_s: float) -> None:
        self.awake_until = max(self.awake_until, now_s + SETTLE_S)
        self._settle_left = SETTLE_S

    def _force_place(self, obj: int, parent: int, now_s: float) -> None:
        """Last resort when a parent is full: its first shelf's centre, raised above the rest."""
        shelves = self.layout.shelves_of(parent)
        s = shelves[0]
        size = object_size(self.h.nodes[obj].cls)
        x, y = (s.x0 + s.x1) / 2, (s.y0 + s.y1) / 2
        body = self.object_body[obj]
        self.p.resetBasePositionAndOrientation(body, (x, y, s.z + size[2] / 2 + 0.002), (0, 0, 0, 1))
        self.placement[obj] = Placement(parent, s, x, y, size)
        self._wake(now_s)

    def _depth(self, i: int, todo: dict[int, int]) -> int:
        """How many objects down the chain under object i (after the move) reaches a fixed node."""
        d = 0
        while d < 10:
            parent = todo.get(i, self.placement[i].parent if i in self.placement else None)
            if parent is None or not self.h.nodes[parent].movable:
                break
            i, d = parent, d + 1
        return d

    def root_of(self, obj: int) -> int:
        """The fixed node (piece or room) at the bottom of the stack object `obj` is in."""
        node, n = obj, 0
        while self.h.nodes[node].movable and node in self.placement and n < 10:
            node, n = self.placement[node].parent, n + 1
        return node

    # ---------------------------------------------------------------- physics
    def step_physics(self, now_s: float, dt_s: float) -> int:
        """Run physics for up to dt_s, while something woken recently may still be settling
        (SETTLE_S after the last wake-up); at rest every body sleeps and nothing is stepped."""
        n = int(round(min(dt_s, self._settle_left) * PHYSICS_HZ))
        for _ in range(n):
            self.p.stepSimulation()
        self._settle_left = max(0.0, self._settle_left - dt_s)
        self.physics_steps += n
        return n

    def settle(self) -> None:
        self.step_physics(0.0, SETTLE_S)

    # ---------------------------------------------------------------- reading back
    def object_xy(self, obj: int) -> tuple[float, float]:
        pos, _ = self.p.getBasePositionAndOrientation(self.object_body[obj])
        return pos[0], pos[1]

    def object_top(self, obj: int) -> float:
        return self.p.getAABB(self.object_body[obj])[1][2]

    def scene_graph(self) -> np.ndarray:
        """Parent of every node read from the physics poses (fixed nodes: their fixed parent).

        An object's parent is the highest support under its centre whose surface is within
        SUPPORT_TOL of the object's bottom: another object's top, a piece's shelf, or a room's floor.
        Objects in the gripper get HELD.
        """
        parents = np.array(self._fixed_parents, dtype=np.int64)
        mov = [int(i) for i in self.h.movable]
        aabbs = {i: self.p.getAABB(self.object_body[i]) for i in mov}
        S = self._shelf_table
        for i in mov:
            if i in self.held:
                parents[i] = HELD
                continue
            (x0, y0, z0), (x1, y1, _) = aabbs[i]
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            best_z, best = -1.0, NO_SUPPORT
            inside = (S[:, 0] <= cx) & (cx <= S[:, 2]) & (S[:, 1] <= cy) & (cy <= S[:, 3]) & (np.abs(z0 - S[:, 4]) <= SUPPORT_TOL)
            for k in np.flatnonzero(inside):
                if S[k, 4] > best_z:
                    best_z, best = S[k, 4], int(S[k, 5])
            for j in mov:
                if j == i or j in self.held:
                    continue
                (a0, b0, _), (a1, b1, top) = aabbs[j]
                if a0 <= cx <= a1 and b0 <= cy <= b1 and abs(z0 - top) <= SUPPORT_TOL and top > best_z:
                    best_z, best = top, j
            parents[i] = best  # NO_SUPPORT if it rests on nothing known (fell, or floats)
        return parents

    @property
    def _fixed_parents(self) -> list[int]:
        return self._initial_fixed

    def initial_parent(self, node: int) -> int:
        """Where node was at the start of the day (a return task's default destination)."""
        return self._initial_fixed[node]

    def body_names(self) -> dict[int, str]:
        """pybullet body id -> node name, for reading segmentation images."""
        return {b: self.h.nodes[n].name for b, n in self.body_node.items()}

    def close(self) -> None:
        try:
            self.p.disconnect()
        except pb.error:
            pass
