"""Field layers of the sandbox as pure numpy functions (no viser): arrows, gradient lines, σ_eq.

Every function returns plain arrays in the shapes viser's ``add_line_segments`` takes —
points (M, 2, 3) in metres on the floor plane (z up) and colours (M, 2, 3) uint8 — so the
viser layer only copies them into handles, and tests and benchmarks call them directly.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ispace_viz.core.field.navigation import NavigationField, streamlines
from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, signed_distances

Array = np.ndarray

#: Height of the field layers above the floor, m (just above the floor mesh, below the robot).
FIELD_Z_M = 0.02
#: log10 |ρ| range mapped onto the colour map (|ρ| in 1/m; 0.1 … 10 covers a room of ~10 m).
LOG_RHO_RANGE = (-1.0, 1.0)
#: Colour map anchors (dark blue → teal → yellow), uint8 RGB.
_CMAP = np.array([[40, 30, 120], [30, 110, 170], [40, 170, 140], [150, 210, 70], [250, 230, 40]], float)
#: Zone colours for the "zone" colour mode and the outlines (cycled).
ZONE_PALETTE = np.array([[230, 120, 40], [60, 140, 230], [170, 80, 200], [40, 170, 90], [220, 60, 110],
                         [140, 120, 60]], dtype=np.uint8)
COLOR_MODES = ("magnitude", "zone")


def colormap(u: Array) -> Array:
    """u in [0, 1] → (..., 3) uint8 colours by linear interpolation between the anchors."""
    u = np.clip(np.nan_to_num(np.asarray(u, float), nan=0.0), 0.0, 1.0) * (len(_CMAP) - 1)
    i = np.minimum(u.astype(int), len(_CMAP) - 2)
    f = (u - i)[..., None]
    return ((1 - f) * _CMAP[i] + f * _CMAP[i + 1]).astype(np.uint8)


def arrow_grid(room: tuple[float, float], n: int) -> tuple[Array, float]:
    """Centres (n*n, 2) of an n×n grid of cells over the room and the cell size, m."""
    W, D = float(room[0]), float(room[1])
    xs = (np.arange(n) + 0.5) * (W / n)
    ys = (np.arange(n) + 0.5) * (D / n)
    gx, gy = np.meshgrid(xs, ys)
    return np.stack([gx.ravel(), gy.ravel()], -1), min(W, D) / n


@lru_cache(maxsize=16)
def _grid_distances(ellipses: tuple[SecurityEllipse, ...], room: tuple[float, float], n: int) -> tuple[Array, Array]:
    """Signed distances of the arrow grid to the zones, memoised: a q or δ slider keeps the zones."""
    pts, _ = arrow_grid(room, n)
    d, normals = signed_distances(pts, EllipseArrays.of(ellipses))
    d.setflags(write=False)
    normals.setflags(write=False)
    return d, normals


def compute_arrow_segments(field: NavigationField, room: tuple[float, float], n: int,
                           color_mode: str = "magnitude", memo: bool = True) -> tuple[Array, Array]:
    """Arrows of the field direction ρ/|ρ| on an n×n grid, as line segments.

    Each arrow is 3 segments (shaft and two head strokes) of fixed length (0.75 cell), so
    M = 3·n² always; arrows at points inside a security ellipse, at the goal or where ρ is not
    finite collapse to zero length (the segment count stays fixed, which keeps handle updates
    shape-stable).

    Args:
        field: the navigation field.
        room: (W, D) of the floor, m.
        n: arrows per side.
        color_mode: "magnitude" (log10 |ρ| over :data:`LOG_RHO_RANGE`) or "zone" (colour of the
            closest zone k₁, blended towards k₂ by λ inside the boundary layer).
        memo: reuse the grid's distances to the same zones (False for moving zones, whose
            every field is new: they would only crowd the memo).

    Returns:
        points (3n², 2, 3) float32 in m and colours (3n², 2, 3) uint8.
    """
    if color_mode not in COLOR_MODES:
        raise ValueError(f"color_mode must be one of {COLOR_MODES}, got {color_mode!r}")
    room = (float(room[0]), float(room[1]))
    pts, cell = arrow_grid(room, n)
    if field.ellipses and memo:
        d, normals = _grid_distances(field.ellipses, room, int(n))
        s = field.evaluate(pts, distances=(d, normals))
    else:
        s = field.evaluate(pts)
    rho = s.rho
    mag = np.hypot(rho[:, 0], rho[:, 1])
    near_goal = np.hypot(pts[:, 0] - field.goal[0], pts[:, 1] - field.goal[1]) < 0.5 * cell
    show = np.isfinite(mag) & (mag > 0) & ~s.inside & ~near_goal
    u = np.where(show[:, None], rho / np.where(show, mag, 1.0)[:, None], 0.0)
    length = 0.75 * cell * show
    tip = pts + 0.5 * length[:, None] * u
    tail = pts - 0.5 * length[:, None] * u
    head = 0.35 * length[:, None]
    c, sn = np.cos(np.deg2rad(25.0)), np.sin(np.deg2rad(25.0))
    left = tip - head * np.stack([c * u[:, 0] - sn * u[:, 1], sn * u[:, 0] + c * u[:, 1]], -1)
    right = tip - head * np.stack([c * u[:, 0] + sn * u[:, 1], -sn * u[:, 0] + c * u[:, 1]], -1)
    N = pts.shape[0]
    seg = np.empty((N, 3, 2, 3), dtype=np.float32)
    seg[..., 2] = FIELD_Z_M
    seg[:, 0, 0, :2], seg[:, 0, 1, :2] = tail, tip
    seg[:, 1, 0, :2], seg[:, 1, 1, :2] = tip, left
    seg[:, 2, 0, :2], seg[:, 2, 1, :2] = tip, right
    if color_mode == "magnitude":
        lo, hi = LOG_RHO_RANGE
        col = colormap((np.log10(np.where(show, mag, 1.0)) - lo) / (hi - lo))
    else:
        col = zone_colors(s.k1, s.k2, s.lam)
    colors = np.broadcast_to(col[:, None, None, :], (N, 3, 2, 3)).reshape(-1, 2, 3)
    return seg.reshape(-1, 2, 3), np.ascontiguousarray(colors)


def zone_colors(k1: Array, k2: Array, lam: Array) -> Array:
    """(N, 3) uint8: palette colour of k₁ blended towards k₂ by λ (grey where there is no zone)."""
    pal = ZONE_PALETTE.astype(float)
    grey = np.array([150.0, 150.0, 150.0])
    c1 = np.where((k1 >= 0)[:, None], pal[np.maximum(k1, 0) % len(pal)], grey)
    c2 = np.where((k2 >= 0)[:, None], pal[np.maximum(k2, 0) % len(pal)], c1)
    lam = np.clip(np.nan_to_num(lam), 0.0, 1.0)[:, None]
    return ((1 - lam) * c1 + lam * c2).astype(np.uint8)


def polylines_to_segments(paths: Array, lengths: Array, z: float = FIELD_Z_M) -> Array:
    """(S, T, 2) polylines with valid lengths (S,) → (M, 2, 3) segments of consecutive points."""
    S, T, _ = paths.shape
    if S == 0 or T < 2:
        return np.zeros((0, 2, 3), np.float32)
    valid = np.arange(T - 1)[None, :] < (np.asarray(lengths)[:, None] - 1)
    a = paths[:, :-1][valid]
    b = paths[:, 1:][valid]
    ok = np.all(np.isfinite(a), -1) & np.all(np.isfinite(b), -1)
    seg = np.full((int(ok.sum()), 2, 3), z, dtype=np.float32)
    seg[:, 0, :2], seg[:, 1, :2] = a[ok], b[ok]
    return seg


def wall_margin_segments(field: NavigationField, z: float = FIELD_Z_M + 0.004, dash_m: float = 0.15) -> Array:
    """The walls' margin lines ℓ (docs/maths.md §Walls) as dashed (M, 2, 3) segments; empty for the
    open plane."""
    if field.walls is None:
        return np.zeros((0, 2, 3), np.float32)
    out = []
    for i in range(4):
        a, b = (np.array(p, float) for p in field.walls.line(i))
        length = float(np.hypot(*(b - a)))
        n = max(int(length / dash_m), 1)
        t = np.linspace(0.0, 1.0, n + 1)
        starts, ends = t[:-1:2], np.minimum(t[:-1:2] + 1.0 / n, 1.0)
        seg = np.full((starts.size, 2, 3), z, np.float32)
        seg[:, 0, :2] = a + starts[:, None] * (b - a)
        seg[:, 1, :2] = a + ends[:, None] * (b - a)
        out.append(seg)
    return np.concatenate(out, 0)


def streamline_seeds(field: NavigationField, room: tuple[float, float], count: int, inset_m: float = 0.2) -> Array:
    """Seed points spread evenly along the room's walls (inset; inside the margin lines when the
    field has walls), outside every zone (paper Fig 8)."""
    if field.walls is not None:
        inset_m += field.walls.margin
    W, D = float(room[0]), float(room[1])
    w, d = W - 2 * inset_m, D - 2 * inset_m
    per = 2 * (w + d)
    s = (np.arange(count) + 0.5) * per / count
    x = np.select([s < w, s < w + d, s < 2 * w + d], [s, w, 2 * w + d - s], 0.0)
    y = np.select([s < w, s < w + d, s < 2 * w + d], [0.0, s - w, d], per - s)
    seeds = np.stack([x + inset_m, y + inset_m], -1)
    keep = np.hypot(seeds[:, 0] - field.goal[0], seeds[:, 1] - field.goal[1]) > 0.3
    if field.ellipses:
        dist, _ = signed_distances(seeds, field.arrays)
        keep &= np.all(dist > 0.05, axis=1)
    return seeds[keep]


def compute_streamline_segments(field: NavigationField, room: tuple[float, float], count: int = 16,
                                step_m: float = 0.1) -> tuple[Array, Array]:
    """Gradient lines from wall seeds to the goal (RK4, :func:`ispace_viz.core.field.navigation.streamlines`).

    Returns:
        segments (M, 2, 3) float32 and reached (S,) bool per seed line.
    """
    seeds = streamline_seeds(field, room, count)
    if seeds.shape[0] == 0:
        return np.zeros((0, 2, 3), np.float32), np.zeros(0, bool)
    max_steps = int(np.ceil(1.5 * (room[0] + room[1]) / step_m))
    paths, lengths, reached = streamlines(field, seeds, step_m=step_m, max_steps=max_steps,
                                          goal_radius_m=max(field_goal_radius(room), 1.5 * step_m))
    # the open plane's field knows no walls: draw each line only up to where it first leaves the room
    x, y = paths[..., 0], paths[..., 1]
    out = (x < 0) | (x > room[0]) | (y < 0) | (y > room[1])
    first_out = np.where(out.any(axis=1), out.argmax(axis=1), paths.shape[1])
    lengths = np.minimum(lengths, first_out)
    return polylines_to_segments(paths, lengths), reached


def field_goal_radius(room: tuple[float, float]) -> float:
    """Radius around the goal where gradient lines stop, m (ρ is singular at the goal)."""
    return 0.01 * max(room)


def cell_contour(corner_xy: Array, corner_f: Array) -> Array:
    """Marching squares on independent cells: the zero set of f as (M, 2, 2) segments.

    Args:
        corner_xy: (C, 4, 2) corners in counter-clockwise order.
        corner_f: (C, 4) values at the corners (linear interpolation along the edges; a saddle
            cell is resolved by the sign of the mean value at its centre).
    """
    f = np.asarray(corner_f, float)
    pos = f > 0
    a_idx, b_idx = np.arange(4), (np.arange(4) + 1) % 4
    fa, fb = f[:, a_idx], f[:, b_idx]
    cross = pos[:, a_idx] != pos[:, b_idx]
    t = np.where(cross, fa / np.where(cross, fa - fb, 1.0), 0.0)[..., None]
    pa, pb = corner_xy[:, a_idx], corner_xy[:, b_idx]
    p = pa + t * (pb - pa)  # (C, 4 edges, 2)
    count = cross.sum(1)
    two = count == 2
    order = np.argsort(~cross[two], axis=1, kind="stable")[:, :2]
    seg2 = np.take_along_axis(p[two], order[..., None], axis=1)
    four = count == 4
    p4 = p[four]
    same = (f[four].mean(1) > 0) == pos[four, 0]
    first = np.where(same[:, None, None], p4[:, [0, 1]], p4[:, [3, 0]])
    second = np.where(same[:, None, None], p4[:, [2, 3]], p4[:, [1, 2]])
    return np.concatenate([seg2, first, second], 0)


def _grid_cells(room: tuple[float, float], res: int) -> tuple[Array, Array, int, int]:
    W, D = float(room[0]), float(room[1])
    h = max(W, D) / res
    nx, ny = int(np.ceil(W / h)) + 1, int(np.ceil(D / h)) + 1
    xs, ys = np.linspace(0, W, nx), np.linspace(0, D, ny)
    gx, gy = np.meshgrid(xs, ys)
    nodes = np.stack([gx.ravel(), gy.ravel()], -1)
    j, i = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1))
    base = (i * nx + j).ravel()
    cells = np.stack([base, base + 1, base + nx + 1, base + nx], -1)  # counter-clockwise
    return nodes, cells, nx, ny


def equidistant_line_segments(field: NavigationField, room: tuple[float, float], res: int = 120,
                              z: float = FIELD_Z_M + 0.005) -> tuple[Array, Array]:
    """The switching line σ_eq = d₁ − d₂ = 0 and the edges of its boundary layer (docs/maths.md
    §Several zones).

    With walls, their margin lines are boundaries too (docs/maths.md §Walls): the lines between a
    zone and a wall and the corners' diagonals are drawn as well.

    On a grid over the room: the line is the zero set of d_a − d_b in every cell whose corners
    disagree on the closest zone (a, b the two labels met there); the boundary-layer band is
    where d₂ − d₁ < δ (δ the width actually used), its edges the contour d₂ − d₁ = δ. Parts
    inside a security ellipse are dropped.

    Returns:
        (line (M, 2, 3), band_edges (B, 2, 3)) float32; empty with fewer than two zones.
    """
    empty = np.zeros((0, 2, 3), np.float32)
    if field.n_boundaries < 2:
        return empty, empty
    nodes, cells, _, _ = _grid_cells(room, res)
    d = field.boundary_distances(nodes)  # zones, then the wall lines (docs/maths.md §Walls)
    # The core's distance is 0/0 exactly at the centre of a circular zone: that node is inside.
    d = np.where(np.isnan(d), -1.0, d)
    part = np.argsort(d, axis=1)[:, :2]
    k1 = part[:, 0]
    d1 = np.take_along_axis(d, part[:, :1], 1)[:, 0]
    d2 = np.take_along_axis(d, part[:, 1:2], 1)[:, 0]
    outside = np.all(d1[cells] > 0, axis=1)
    lab = k1[cells]
    lo, hi = lab.min(1), lab.max(1)
    # a cell with two labels holds a piece of their line; one where a third boundary is about as
    # close (a junction, a zone near a corner) is left out rather than drawn between a wrong pair
    if d.shape[1] >= 3:
        d3 = np.partition(d, 2, axis=1)[:, 2]
        h = float(np.hypot(*(nodes[cells[0, 2]] - nodes[cells[0, 0]])))
        clear3 = np.all((d3 - d2)[cells] > h, axis=1)
    else:
        clear3 = np.ones(cells.shape[0], bool)
    mixed = outside & (lo != hi) & clear3 & np.all((lab == lo[:, None]) | (lab == hi[:, None]), axis=1)
    a = lo[mixed]
    b = hi[mixed]
    cm = cells[mixed]
    f_line = d[cm, a[:, None]] - d[cm, b[:, None]]
    line2 = cell_contour(nodes[cm], f_line)
    band2 = np.zeros((0, 2, 2))
    if field.boundary_layer > 0:
        cb = cells[outside & clear3]  # where d₂ changes its zone the contour is left out, as above
        band2 = cell_contour(nodes[cb], (d2 - d1)[cb] - field.boundary_layer)

    def lift(s2: Array) -> Array:
        out = np.full((s2.shape[0], 2, 3), z, np.float32)
        out[..., :2] = s2
        return out

    return lift(line2), lift(band2)
