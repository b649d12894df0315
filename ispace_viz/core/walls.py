"""Room walls as security boundaries of the harmonic field (SPEC §8, method of images).

The room is the rectangle [0, W] × [0, D]; its security boundary is the rectangle inset by the
wall margin m: four lines ℓ (left x = m, right x = W − m, bottom y = m, top y = D − m). For one
line, the goal's sink g with its mirror image g' across ℓ,

    W_wall(z) = log(z − g) + log(z − g'),      F = −W' = −1/(z − g) − 1/(z − g'),

has ℓ as a streamline (zero flux through it: the pair is symmetric about ℓ), and every point on
the room's side flows to g. Each wall is one more zone of the closest-zone switching (its signed
distance is the distance to ℓ, positive inside), so the boundary-layer blend and the
95%-of-gap clamp of SPEC §4 apply unchanged. Everything is vectorized over points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ispace_viz.core.geometry import SecurityEllipse

Array = np.ndarray

#: Wall names in index order (zone index K + i for a scene of K security ellipses).
WALL_NAMES = ("left", "right", "bottom", "top")


@dataclass(frozen=True)
class RoomWalls:
    """The four margin lines of a room and their image sinks (struct of arrays over the walls).

    Attributes:
        room: (W, D) of the floor, m.
        margin: m, distance of each line ℓ from its wall.
        normal: (4, 2) unit normals of ℓ pointing into the room.
        offset: (4,) c with d(p) = normal · p − c the signed distance to ℓ (> 0 on the room side).
        image: (4,) complex, the goal mirrored across each line.
    """

    room: tuple[float, float]
    margin: float
    normal: Array
    offset: Array
    image: Array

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


def room_walls(room: tuple[float, float], margin: float, goal: tuple[float, float]) -> RoomWalls:
    """The margin lines of a (W, D) room and the goal's image across each (SPEC §8)."""
    W, D = float(room[0]), float(room[1])
    m = float(margin)
    normal = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    offset = np.array([m, -(W - m), m, -(D - m)])
    g = np.array(goal, dtype=float)
    dg = normal @ g - offset
    img = g[None, :] - 2.0 * dg[:, None] * normal
    return RoomWalls((W, D), m, normal, offset, img[:, 0] + 1j * img[:, 1])


def wall_field(z: Array, goal: complex, image: Array) -> tuple[Array, Array]:
    """F = −W' and F' of the wall field W = log(z − g) + log(z − g') at complex points z.

    ``image`` (g') broadcasts against z. ρ_x + iρ_y = conj(F), as for the zones (SPEC §3).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        u = 1.0 / (z - goal)
        v = 1.0 / (z - image)
        F = -(u + v)
        dF = u * u + v * v
    return F, dF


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
    quarter plane (SPEC §8). Kept to compare against the blend of the two walls' fields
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
