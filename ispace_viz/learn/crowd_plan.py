"""Where the crowd will stand: the robot's way to its goal around standing people (docs/maths.md, "Crowds").

A walker who has arrived stands, and every walker's destination is known to the space (it predicts
their paths to it). Standing people are fixed obstacles the robot's static field does not know of, and
a ring of them (16 walkers crossing a circle end on the antipodal circle) is a trap for any local
choice: the robot that heads straight at its goal walks into the ring and waits behind it. The space
therefore keeps a *way map*: the length of the shortest way (m) from every cell of a grid over the
room to the goal, around

- the room's walls and the static security zones (never entered: blocked cells),
- the walkers who stand now (blocked: a disc of both bodies plus :data:`STANDING_CLEAR_M`),
- the places where moving walkers will stand (passable at :data:`FUTURE_WEIGHT` × the length: it is
  free now, but crossing the ring's line before it closes is a race).

:class:`WayMap` is rebuilt only when who stands changes; the crowd controller scores its candidate
motions by how much they shorten this way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ispace_viz.core.geometry.ellipse import EllipseArrays, inside
from ispace_viz.core.world import Scene

Array = np.ndarray

#: Grid cell of the way map, m.
CELL_M = 0.1
#: Body-to-body gap the way keeps from a standing walker, m.
STANDING_CLEAR_M = 0.05
#: Cost per metre inside the disc of a place where a moving walker will stand (1 = free), and the
#: body gap that disc keeps, m (wider: where exactly the walker will stop is uncertain).
FUTURE_WEIGHT = 4.0
FUTURE_CLEAR_M = 0.2
#: The grid's moves: 16 neighbours (the knight's moves too), so a way's length is within ~3% of the
#: Euclidean one in every direction (8 neighbours: up to 8%, which bends ways onto the grid's axes).
_MOVES = np.array([(1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1),
                   (2, 1), (1, 2), (-1, 2), (-2, 1), (-2, -1), (-1, -2), (1, -2), (2, -1)])


@dataclass(frozen=True)
class WayMap:
    """The shortest way to the goal from every cell (ny, nx), m (inf: no way), on a grid of cell h.

    Attributes:
        way: (ny, nx) way lengths, m; cell (j, i) has its centre at ((i + ½) h, (j + ½) h).
        h: cell size, m.
    """

    way: Array
    h: float

    def at(self, points: Array) -> Array:
        """Way lengths (N,) at points (N, 2), m: the cell's, plus the distance to the cell's centre
        (so two points of one cell differ); inf outside the room or in a blocked cell."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        ny, nx = self.way.shape
        i = np.floor(p[:, 0] / self.h).astype(int)
        j = np.floor(p[:, 1] / self.h).astype(int)
        ok = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
        w = np.full(len(p), np.inf)
        w[ok] = self.way[j[ok], i[ok]]
        return w

    def at_point(self, x: float, y: float) -> float:
        """:meth:`at` of one point (x, y), m, on Python floats (the same cell and value)."""
        i, j = math.floor(x / self.h), math.floor(y / self.h)
        ny, nx = self.way.shape
        return float(self.way[j, i]) if 0 <= i < nx and 0 <= j < ny else math.inf

    def near(self, point: Array, reach_m: float = 0.3) -> float:
        """The way length at a point, m, or where its cell is blocked (the robot closer to a standing
        walker than the way keeps), the shortest way from a free cell within reach_m plus the distance
        to it (inf if none)."""
        p = np.asarray(point, dtype=float).reshape(2)
        w = self.at_point(float(p[0]), float(p[1]))
        if np.isfinite(w):
            return w
        r = np.arange(self.h, reach_m + 1e-9, self.h)
        ring = p[None, None, :] + r[:, None, None] * np.stack([np.cos(_RING), np.sin(_RING)], -1)[None]
        return float((self.at(ring.reshape(-1, 2)).reshape(len(r), -1) + r[:, None]).min(initial=np.inf))

    def descent(self, point: Array) -> float | None:
        """Direction of the way's steepest descent at a point, rad (None where there is no way)."""
        p = np.asarray(point, dtype=float)
        ring = p[None, :] + 3.0 * self.h * np.stack([np.cos(_RING), np.sin(_RING)], -1)
        w = self.at(ring)
        if not np.isfinite(w).any():
            return None
        return float(_RING[int(np.argmin(w))])


_RING = np.radians(np.arange(0.0, 360.0, 7.5))


@dataclass(frozen=True)
class WayGrid:
    """The room as the way map's graph, built once per scene: cells and the moves between them.

    Attributes:
        centres: (N, 2) cell centres, m (row-major over (ny, nx)).
        free: (N,) cells the robot's centre may occupy: inside the room by its radius (and the walls'
            margin) and outside every static security zone.
        shape: (ny, nx); h: cell size, m; goal: the goal's cell index.
        a, b, length: (E,) every move between two free cells (both ways, sorted by a then b) and its
            length, m; indptr: (N + 1,) where each cell's moves start (the CSR layout of the graph).
    """

    centres: Array
    free: Array
    shape: tuple[int, int]
    h: float
    goal: int
    a: Array
    b: Array
    length: Array
    indptr: Array


def way_grid(scene: Scene, robot_radius: float, h: float = CELL_M) -> WayGrid:
    """The scene's :class:`WayGrid` for a robot of robot_radius, m."""
    W, D = scene.room
    nx, ny = int(np.ceil(W / h)), int(np.ceil(D / h))
    xs, ys = (np.arange(nx) + 0.5) * h, (np.arange(ny) + 0.5) * h
    c = np.stack(np.meshgrid(xs, ys), -1)
    m = max(robot_radius, scene.walls.margin if scene.walls.enabled else 0.0)
    ok = (c[..., 0] >= m) & (c[..., 0] <= W - m) & (c[..., 1] >= m) & (c[..., 1] <= D - m)
    if scene.obstacles:
        ok &= ~inside(c.reshape(-1, 2), EllipseArrays.of(scene.obstacles)).any(axis=1).reshape(ok.shape)
    gi = int(np.clip(np.floor(scene.goal[0] / h), 0, nx - 1))
    gj = int(np.clip(np.floor(scene.goal[1] / h), 0, ny - 1))
    ok[gj, gi] = True  # the goal itself (its cell may touch a margin)
    idx = np.arange(ny * nx).reshape(ny, nx)
    a, b, length = [], [], []
    for di, dj in _MOVES:
        sa = (slice(max(0, -dj), ny - max(0, dj)), slice(max(0, -di), nx - max(0, di)))
        sb = (slice(max(0, dj), ny - max(0, -dj)), slice(max(0, di), nx - max(0, -di)))
        both = ok[sa] & ok[sb]
        a.append(idx[sa][both])
        b.append(idx[sb][both])
        length.append(np.full(int(both.sum()), h * float(np.hypot(di, dj))))
    a, b, length = np.concatenate(a), np.concatenate(b), np.concatenate(length)
    order = np.lexsort((b, a))  # CSR order, so each map only fills in the weights
    a, b, length = a[order], b[order], length[order]
    indptr = np.searchsorted(a, np.arange(ny * nx + 1)).astype(np.int32)
    return WayGrid(c.reshape(-1, 2), ok.reshape(-1), (ny, nx), h, int(idx[gj, gi]), a, b.astype(np.int32), length,
                   indptr)


def way_map(grid: WayGrid, robot_radius: float, standing: Array, standing_radius: Array, future: Array,
            future_radius: Array) -> WayMap:
    """The way map (see the module docstring).

    Args:
        grid: the room's :func:`way_grid`.
        robot_radius: m.
        standing: (S, 2) walkers who stand now, with their radii (S,), m.
        future: (F, 2) where moving walkers will stand, with their radii (F,), m.
    """
    ok = grid.free.copy()
    weight = np.ones(len(ok))
    for pts, rad, hard in ((standing, standing_radius, True), (future, future_radius, False)):
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        if not len(pts):
            continue
        c = grid.centres
        reach = robot_radius + np.asarray(rad, dtype=float) + (STANDING_CLEAR_M if hard else FUTURE_CLEAR_M)
        hit = ((c[:, None, 0] - pts[None, :, 0]) ** 2 + (c[:, None, 1] - pts[None, :, 1]) ** 2
               < reach[None, :] ** 2).any(axis=1)
        if hard:
            ok &= ~hit
        else:
            weight[hit] = FUTURE_WEIGHT
    ok[grid.goal] = True
    half = np.where(ok, 0.5 * weight, np.inf)  # a move into or out of a blocked cell costs inf: no move
    cost = grid.length * (half[grid.a] + half[grid.b])
    n = len(ok)
    from scipy.sparse import csr_matrix  # scipy only when a crowd is planned (serve starts without it)
    from scipy.sparse.csgraph import dijkstra

    g = csr_matrix((cost, grid.b, grid.indptr), shape=(n, n))
    way = dijkstra(g, directed=True, indices=grid.goal)
    return WayMap(np.where(ok, way, np.inf).reshape(grid.shape), grid.h)


__all__ = ["CELL_M", "FUTURE_CLEAR_M", "FUTURE_WEIGHT", "STANDING_CLEAR_M", "WayGrid", "WayMap", "way_grid", "way_map"]
