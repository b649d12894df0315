"""Room walls as security boundaries of the harmonic field (docs/maths.md, "Walls").

The room is the rectangle [0, W] × [0, D]; its security boundary is the rectangle inset by the
wall margin m: four lines ℓ (left x = m, right x = W − m, bottom y = m, top y = D − m). Each
line's field is the goal's own sink,

    W_wall(z) = log(z − g),      F = −W' = −1/(z − g),      ρ = −(p − g)/|p − g|²,

which points strictly into the room at every point of ℓ (the room is convex and the goal inside
the margin rectangle, so (g − p)·n_in = d(g) > 0 on ℓ: inflow, not merely zero flux), has no
stagnation point, and away from the zones is exactly the field of the open plane (no bend toward
the wall). Each wall is one more zone of the closest-zone switching (its signed distance is the
distance to ℓ, positive inside), so the boundary-layer blend and the 95%-of-gap clamp apply
unchanged. Everything is vectorized over points.

(The first version used the method of images, log(z − g) + log(z − g′) with g′ the goal mirrored
across ℓ: ℓ a streamline, but the field near every wall ran parallel to it and bent paths toward
the goal's foot on the wall — paper_fig9's path 10.88 m against 9.77 m on the open plane.
:func:`image_wall_field` keeps it for the regression test and the study that measured it.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ispace_viz.core.geometry.ellipse import SecurityEllipse

Array = np.ndarray

#: Wall names in index order (zone index K + i for a scene of K security ellipses).
WALL_NAMES = ("left", "right", "bottom", "top")


@dataclass(frozen=True)
class RoomWalls:
    """The four margin lines of a room (struct of arrays over the walls).

    Attributes:
        room: (W, D) of the floor, m.
        margin: m, distance of each line ℓ from its wall.
        normal: (4, 2) unit normals of ℓ pointing into the room.
        offset: (4,) c with d(p) = normal · p − c the signed distance to ℓ (> 0 on the room side).
    """

    room: tuple[float, float]
    margin: float
    normal: Array
    offset: Array

    def __len__(self) -> int:
        return 4

    def distances(self, points: Array) -> Array:
        """(N, 4) signed distances of (N, 2) points to the four lines (negative beyond ℓ)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        return p @ self.normal.T - self.offset

    def line(self, i: int) -> tuple[tuple[float, float], tuple[float, float]]:
        """End points of margin line i (between the two perpendicular lines)."""
        W, D = self.room
        m = self.margin
        return (((m, m), (m, D - m)), ((W - m, m), (W - m, D - m)),
                ((m, m), (W - m, m)), ((m, D - m), (W - m, D - m)))[i]


def room_walls(room: tuple[float, float], margin: float, goal: tuple[float, float] | None = None) -> RoomWalls:
    """The margin lines of a (W, D) room. (``goal`` is not needed: a wall's field is the goal's sink,
    which the field takes from its own goal; accepted so that callers need not change.)"""
    W, D = float(room[0]), float(room[1])
    m = float(margin)
    normal = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    offset = np.array([m, -(W - m), m, -(D - m)])
    return RoomWalls((W, D), m, normal, offset)


def wall_field(z: Array, goal: complex) -> tuple[Array, Array]:
    """F = −W' and F' of a wall's field W = log(z − g), the goal's own sink, at complex points z.

    ρ_x + iρ_y = conj(F), as for the zones (docs/maths.md).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        u = 1.0 / (z - goal)
        F = -u
        dF = u * u
    return F, dF


def goal_image(walls: RoomWalls, goal: tuple[float, float]) -> Array:
    """(4,) complex: the goal mirrored across each margin line (the old image construction only)."""
    g = np.array(goal, dtype=float)
    dg = walls.normal @ g - walls.offset
    img = g[None, :] - 2.0 * dg[:, None] * walls.normal
    return img[:, 0] + 1j * img[:, 1]


def image_wall_field(z: Array, goal: complex, image: Array) -> tuple[Array, Array]:
    """The superseded wall field log(z − g) + log(z − g′) (g′ = :func:`goal_image`): F and F′.

    Kept to measure what it cost (tests/core/test_walls.py, scripts/wall_sweeps.py); the field
    uses :func:`wall_field`.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        u = 1.0 / (z - goal)
        v = 1.0 / (z - image)
    return -(u + v), u * u + v * v


def ellipse_line_gaps(ellipses: tuple[SecurityEllipse, ...], walls: RoomWalls) -> Array:
    """(K, 4) distance from each security ellipse to each margin line (≤ 0: it reaches past ℓ).

    For the line n·p = c and an ellipse with centre o, semi-axes a, b along u, v, the gap is
    (n·o − c) − √(a²(n·u)² + b²(n·v)²) (the support function of the ellipse in direction −n).
    """
    out = np.empty((len(ellipses), 4))
    for k, e in enumerate(ellipses):
        u = np.array([np.cos(e.angle), np.sin(e.angle)])
        v = np.array([-u[1], u[0]])
        support = np.sqrt((e.a * (walls.normal @ u)) ** 2 + (e.b * (walls.normal @ v)) ** 2)
        out[k] = walls.normal @ np.array(e.center) - walls.offset - support
    return out


def corner_field(z: Array, goal: complex, corner: complex) -> tuple[Array, Array]:
    """The four-sink field of a right-angle corner with axis-parallel lines through ``corner``.

    W = log(z − g) + log(z − g_x) + log(z − g_y) + log(z − g_xy), with g mirrored across the
    vertical line, the horizontal line and the corner: both lines are streamlines, exact for the
    quarter plane (docs/maths.md §Walls). Kept to compare against the blend of the two walls' fields
    (scripts/wall_corners.py); the field uses the blend.
    """
    gx = 2 * corner.real - goal.real + 1j * goal.imag
    gy = goal.real + 1j * (2 * corner.imag - goal.imag)
    gxy = 2 * corner - goal
    F = np.zeros(np.shape(z), complex)
    dF = np.zeros(np.shape(z), complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        for s in (goal, gx, gy, gxy):
            u = 1.0 / (z - s)
            F -= u
            dF += u * u
    return F, dF
