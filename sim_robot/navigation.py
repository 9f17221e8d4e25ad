"""Occupancy grid over the floor plan, A* paths, and where the robot stands to reach a point."""

from __future__ import annotations

import heapq
import math

import numpy as np

from .layout import Box, Layout


SQRT2 = math.sqrt(2.0)
HEURISTIC_WEIGHT = 1.5


class NoPath(Exception):
    pass


class Grid:
    """Occupancy grid (True = blocked) of walls and pieces, inflated by the robot's radius."""

    def __init__(self, layout: Layout, resolution: float = 0.1, robot_radius: float = 0.25, margin: float = 0.05,
                 extra: list[Box] = ()):
        self.res = resolution
        self.nx = int(math.ceil(layout.width / resolution))
        self.ny = int(math.ceil(layout.depth / resolution))
        self.blocked = np.zeros((self.nx, self.ny), dtype=bool)
        inflate = robot_radius + margin
        obstacles = list(layout.walls) + [p.bounds for p in layout.pieces.values() if p.obstacle] + list(extra)
        cx = (np.arange(self.nx) + 0.5) * resolution
        cy = (np.arange(self.ny) + 0.5) * resolution
        for b in obstacles:
            # blocked where the distance from the cell centre to the box is below the inflation
            dx = np.maximum(np.maximum(b.x0 - cx, cx - b.x1), 0.0)[:, None]
            dy = np.maximum(np.maximum(b.y0 - cy, cy - b.y1), 0.0)[None, :]
            self.blocked |= (dx * dx + dy * dy) < inflate * inflate
        self._reach: np.ndarray | None = None
        self._reach_from: tuple[int, int] | None = None

    def cell(self, x: float, y: float) -> tuple[int, int]:
        return min(max(int(x / self.res), 0), self.nx - 1), min(max(int(y / self.res), 0), self.ny - 1)

    def center(self, c: tuple[int, int]) -> tuple[float, float]:
        return ((c[0] + 0.5) * self.res, (c[1] + 0.5) * self.res)

    def free(self, x: float, y: float) -> bool:
        i, j = self.cell(x, y)
        return not self.blocked[i, j]

    def reachable_from(self, x: float, y: float) -> np.ndarray:
        """Cells connected to (x, y) (flood fill, 8-connected), cached for the last start cell."""
        start = self.cell(x, y)
        if self._reach_from == start and self._reach is not None:
            return self._reach
        seen = np.zeros_like(self.blocked)
        if not self.blocked[start]:
            stack = [start]
            seen[start] = True
            while stack:
                i, j = stack.pop()
                for di in (-1, 0, 1):
                    for dj in (-1, 0, 1):
                        a, b = i + di, j + dj
                        if 0 <= a < self.nx and 0 <= b < self.ny and not seen[a, b] and not self.blocked[a, b]:
                            seen[a, b] = True
                            stack.append((a, b))
        self._reach, self._reach_from = seen, start
        return seen

    def astar(self, start_xy, goal_xy) -> list[tuple[float, float]]:
        """Shortest 8-connected path of cell centres (shortcut by line of sight), start to goal."""
        s, g = self.cell(*start_xy), self.cell(*goal_xy)
        if self.blocked[g]:
            raise NoPath(f"goal {goal_xy[0]:.2f},{goal_xy[1]:.2f} is inside an obstacle")
        if self.blocked[s]:  # started inside an inflated zone (e.g. just after placing): leave it
            s = self._nearest_free(s)
        # A* on flat cell indices; the heuristic is weighted (HEURISTIC_WEIGHT) so long corridor
        # queries expand few cells, at the price of paths at most that factor longer (in practice ~1 %)
        ny = self.ny
        blocked = self.blocked.ravel()
        start, goal = s[0] * ny + s[1], g[0] * ny + g[1]
        gx, gy = g
        came = {start: -1}
        cost = {start: 0.0}
        openq = [(0.0, 0.0, start)]
        steps = [(di, dj, di * ny + dj, SQRT2 if di and dj else 1.0)
                 for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj]
        while openq:
            _, c, cur = heapq.heappop(openq)
            if cur == goal:
                break
            if c > cost[cur]:
                continue
            ci, cj = divmod(cur, ny)
            for di, dj, off, w in steps:
                a, b = ci + di, cj + dj
                if a < 0 or b < 0 or a >= self.nx or b >= ny:
                    continue
                nxt = cur + off
                if blocked[nxt] or (di and dj and (blocked[cur + di * ny] or blocked[cur + dj])):
                    continue  # blocked, or cutting a corner
                nc = c + w
                if nc < cost.get(nxt, math.inf):
                    cost[nxt] = nc
                    came[nxt] = cur
                    dx, dy = abs(gx - a), abs(gy - b)
                    h = (dx + dy) + (SQRT2 - 2.0) * min(dx, dy)  # octile distance
                    heapq.heappush(openq, (nc + HEURISTIC_WEIGHT * h, nc, nxt))
        if goal not in came:
            raise NoPath(f"no path from {start_xy[0]:.2f},{start_xy[1]:.2f} to {goal_xy[0]:.2f},{goal_xy[1]:.2f}")
        flat = [goal]
        while came[flat[-1]] != -1:
            flat.append(came[flat[-1]])
        cells = [divmod(f, ny) for f in reversed(flat)]
        pts = [tuple(start_xy)] + [self.center(c) for c in self._shortcut(cells)[1:-1]] + [tuple(goal_xy)]
        return pts

    def _nearest_free(self, c):
        free = np.argwhere(~self.blocked)
        k = np.argmin(((free - np.array(c)) ** 2).sum(1))
        return tuple(int(v) for v in free[k])

    def _line_free(self, a, b) -> bool:
        n = int(max(abs(b[0] - a[0]), abs(b[1] - a[1])) * 2) + 1
        t = np.linspace(0.0, 1.0, n + 1)
        i = np.rint(a[0] + (b[0] - a[0]) * t).astype(np.int64)
        j = np.rint(a[1] + (b[1] - a[1]) * t).astype(np.int64)
        return not self.blocked[i, j].any()

    def _shortcut(self, cells):
        out = [cells[0]]
        k = 0
        while k < len(cells) - 1:
            j = len(cells) - 1
            while j > k + 1 and not self._line_free(cells[k], cells[j]):
                j -= 1
            out.append(cells[j])
            k = j
        return out


def approach_point(grid: Grid, layout: Layout, node: int, target_xy, reach: float,
                   reachable: np.ndarray | None = None) -> tuple[float, float] | None:
    """A free, reachable standing point within `reach` of `target_xy` in front of `node`.

    `node` is the fixed piece or room the target lies on; candidates are spread along the piece's
    front edge (or around the target on a room floor or a rug, which the robot drives over) and the
    closest to the target wins.
    """
    tx, ty = target_xy
    cands = []
    piece = layout.pieces.get(node)
    if piece is not None and piece.obstacle:
        (ax, ay), (bx, by) = piece.front
        fx, fy = piece.facing
        ex, ey = bx - ax, by - ay
        L = math.hypot(ex, ey) or 1.0
        t0 = ((tx - ax) * ex + (ty - ay) * ey) / (L * L)
        for dt in np.arange(-1.0, 1.01, 0.1):
            t = min(max(t0 + dt / L, -0.6 / L), 1.0 + 0.6 / L)  # may stand a bit past either end
            for off in (0.4, 0.5, 0.6, 0.75, 0.9):
                cands.append((ax + ex * t + fx * off, ay + ey * t + fy * off))
    else:
        for r in (0.45, 0.55, 0.7, 0.85):
            for a in np.linspace(0, 2 * math.pi, 16, endpoint=False):
                cands.append((tx + r * math.cos(a), ty + r * math.sin(a)))
    room = layout.rooms.get(layout.room_of(node))
    best = None
    for x, y in cands:
        d = math.hypot(x - tx, y - ty)
        if d > reach or not (0 <= x < layout.width and 0 <= y < layout.depth) or not grid.free(x, y):
            continue
        if room is not None and not (room.box.x0 <= x <= room.box.x1 and room.box.y0 <= y <= room.box.y1):
            continue  # stand in the same room: the arm does not reach through walls
        if reachable is not None and not reachable[grid.cell(x, y)]:
            continue
        if best is None or d < best[0] - 1e-9:
            best = (d, (float(x), float(y)))
    return None if best is None else best[1]
