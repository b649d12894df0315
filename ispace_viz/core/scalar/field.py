"""Scalar twin of the navigation field at one point, on Python floats (see :mod:`ispace_viz.core.scalar.step`).

:class:`ScalarField` holds a built :class:`~ispace_viz.core.field.navigation.NavigationField`'s constants as
Python scalars; :meth:`ScalarField.evaluate` is the twin of ``NavigationField.evaluate`` at one
point (Eberly's distance, the Joukowski field and Jacobian, the blend, the junction blend, walls),
:func:`closest_local_scalar` the twin of ``eberly._closest_local``. The formulas at one point are
the element functions of :mod:`ispace_viz.core.scalar.elements` (the compiled kernels call the same
functions); here they are selected, pruned and summed. Tested one to one against the vectorized
functions in tests/core/test_fast.py.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from ispace_viz.core.field.navigation import GOAL_GUARD_M, NavigationField
from ispace_viz.core.geometry.eberly import NEWTON_STOP
from ispace_viz.core.scalar.elements import (
    blend_pair,
    closest_local,
    junction_factor,
    junction_term,
    junction_weight,
    rho_jacobian,
    wall_field,
    zone_field,
)

_INF = math.inf
#: Rounding allowance of the distance bounds that skip zones and boundaries (m; see evaluate).
PRUNE_MARGIN_M = 1e-9


class FastPathUnavailable(ArithmeticError):
    """The scalar path met a non-generic case; use the vectorized kernel for this step."""


class ScalarSample(NamedTuple):
    """The blended field at one point (the scalar twin of ``FieldSample`` for N = 1)."""

    rho_x: float
    rho_y: float
    j00: float
    j01: float
    j10: float
    j11: float
    d1: float
    d2: float
    k1: int
    k2: int
    lam: float
    inside: bool
    n1x: float
    n1y: float
    n2x: float = 0.0
    n2y: float = 0.0

def closest_local_scalar(x0: float, y0: float, a: float, b: float) -> tuple[float, float]:
    """Eberly's closest boundary point for x0, y0 ≥ 0 (scalar twin of eberly._closest_local:
    :func:`ispace_viz.core.scalar.elements.closest_local` with NEWTON_STOP)."""
    try:
        return closest_local(x0, y0, a, b, NEWTON_STOP)
    except ZeroDivisionError as e:
        raise FastPathUnavailable("ellipse centre") from e

@dataclass(frozen=True)
class ScalarField:
    """Per-zone constants of a :class:`NavigationField` as Python scalars (rebuilt per field)."""

    goal: complex
    delta: float
    zones: tuple[tuple[float, ...], ...]  # (cx, cy, a, b, cos, sin) per zone
    fields: tuple[tuple[complex, complex, float, complex, float], ...]  # (center, rot, c, ζ_g, q)
    walls: tuple[tuple[float, float, float], ...] = ()  # (n_x, n_y, c) per margin line
    saddles: tuple[tuple[float, float], ...] = ()  # the zones' stagnation points (the saddle escape)

    @staticmethod
    def of(field: NavigationField) -> ScalarField:
        e, zp = field.arrays, field.zones
        zones = tuple(
            (float(e.cx[k]), float(e.cy[k]), float(e.a[k]), float(e.b[k]), float(e.cos[k]), float(e.sin[k]))
            for k in range(len(e))
        )
        fields = tuple(
            (complex(zp.center[k]), complex(zp.rot[k]), float(zp.c[k]), complex(zp.zeta_goal[k]), float(zp.q[k]))
            for k in range(len(zones))
        )
        walls = ()
        if field.walls is not None:
            w = field.walls
            walls = tuple((float(w.normal[i, 0]), float(w.normal[i, 1]), float(w.offset[i])) for i in range(len(w)))
        saddles = tuple((float(x), float(y)) for x, y in field.saddles())
        return ScalarField(complex(*field.goal), float(field.boundary_layer), zones, fields, walls, saddles)

    def signed_distance(self, k: int, px: float, py: float) -> tuple[float, float, float]:
        """Signed distance to zone k and the world outward normal (twin of geometry.signed_distances)."""
        zone = self.zones[k]
        return _zone_distance(zone, px - zone[0], py - zone[1])

    def boundary_distances(self, px: float, py: float) -> list[float]:
        """Signed distances to every boundary, zones then walls (twin of NavigationField.boundary_distances)."""
        out = [self.signed_distance(k, px, py)[0] for k in range(len(self.zones))]
        out.extend(wx * px + wy * py - wc for wx, wy, wc in self.walls)
        return out

    def zone_derivatives(self, k: int, z: complex) -> tuple[complex, complex]:
        """F and F' of zone k's own field at z (twin of field._zone_derivatives: elements.zone_field)."""
        center, rot, c, zg, q = self.fields[k]  # (a call with *fields costs ~0.1 µs more)
        try:
            F, dF, _, _ = zone_field(z, center, rot, c, zg, q)
        except ZeroDivisionError as e:
            raise FastPathUnavailable("focal point or goal image") from e
        return F, dF

    def boundary_derivatives(self, k: int, z: complex) -> tuple[complex, complex]:
        """F, F' of boundary k: zone k < K or wall k − K (twin of NavigationField._boundary_derivatives)."""
        if k < len(self.zones):
            center, rot, c, zg, q = self.fields[k]
            try:
                F, dF, _, _ = zone_field(z, center, rot, c, zg, q)
            except ZeroDivisionError as e:
                raise FastPathUnavailable("focal point or goal image") from e
            return F, dF
        try:
            return wall_field(z, self.goal)
        except ZeroDivisionError as e:
            raise FastPathUnavailable("goal") from e

    def _junction(self, z: complex, every: list, k2: int) -> tuple[float, ...]:
        """The symmetric blend over every boundary (twin of core.junction.junction_blend).

        ``every``: (d, n_x, n_y, index) of the boundaries whose distance is known, in index order
        (at least all within 2δ of the closest, see :meth:`evaluate`). Only the *live* boundaries
        (d < d_min + δ) get a weight, and a factor s((d_j − d_k)/δ) of a live weight differs from
        1 (its s' from 0) only if d_j < d_min + 2δ: the others multiply by exactly 1 and add
        exactly 0, so they are left out (the same floating-point result, far fewer operations).
        """
        delta = self.delta
        dmin = _INF
        for e in every:
            if e[0] < dmin:
                dmin = e[0]
        reach = dmin + 2.0 * delta + PRUNE_MARGIN_M
        near = [e for e in every if e[0] < reach]
        cut = dmin + delta
        w, grad, live = [], [], []
        for dk, nkx, nky, k in near:
            if not dk < cut:
                continue
            wk, gx, gy = 1.0, 0.0, 0.0
            for dj, njx, njy, j in near:
                if j != k:
                    wk, gx, gy = junction_factor(wk, gx, gy, dj, dk, njx - nkx, njy - nky, delta)
            w.append(wk)
            grad.append((gx, gy))
            live.append(k)
        W = sum(w)
        gWx, gWy = sum(g[0] for g in grad), sum(g[1] for g in grad)
        rx = ry = j00 = j01 = j10 = j11 = 0.0
        lam = 0.0
        for wk, (g0, g1), k in zip(w, grad, live, strict=True):
            if not wk > 0:
                continue
            wt, gwx, gwy = junction_weight(wk, g0, g1, W, gWx, gWy)
            F, dF = self.boundary_derivatives(k, z)
            tx, ty, t00, t01, t10, t11 = junction_term(F, dF, wt, gwx, gwy)
            rx += tx
            ry += ty
            j00 += t00
            j01 += t01
            j10 += t10
            j11 += t11
            if k == k2:
                lam = wt
        return rx, ry, j00, j01, j10, j11, lam

    def evaluate(self, px: float, py: float) -> ScalarSample:
        """Blended ρ, J and switching data at one point (twin of NavigationField.evaluate).

        Eberly's iteration runs only for the zones that can matter: with r = |p − o|, every zone
        has r − a ≤ d ≤ r − b, and the walls' distances are exact, so U₁ ≤ U₂, the two smallest
        of the walls' distances and the zones' r − b, bound d₁ and d₂ from above. A zone with
        r − a > max(U₂, U₁ + 2δ) can be neither of the two closest nor within δ of the second
        (the junction test) nor within 2δ of the closest (the junction's weights): it is skipped,
        and the sample is the same, bit for bit.
        """
        z = complex(px, py)
        zones, walls = self.zones, self.walls
        K = len(zones)
        if K == 0 and not walls:
            u = z - self.goal
            if abs(u) < GOAL_GUARD_M:
                return ScalarSample(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, _INF, _INF, -1, -1, 0.0, False, 0.0, 0.0)
            F, dF = -1.0 / u, 1.0 / (u * u)
            return ScalarSample(F.real, -F.imag, dF.real, -dF.imag, -dF.imag, -dF.real,
                                _INF, _INF, -1, -1, 0.0, False, 0.0, 0.0)
        delta = self.delta
        blend = delta > 0 and K + len(walls) >= 2
        # (d, n_x, n_y, index) of the walls (their normals are the gradients of their distances)
        wall_e = [(wx * px + wy * py - wc, wx, wy, K + i) for i, (wx, wy, wc) in enumerate(walls)]
        every = []  # (d, n_x, n_y, index) of every boundary computed, in index order
        if K > 1 or (K and walls):
            u1 = u2 = _INF
            for d, _, _, _ in wall_e:
                if d < u1:
                    u1, u2 = d, u1
                elif d < u2:
                    u2 = d
            rel = []
            for zone in zones:
                dx, dy = px - zone[0], py - zone[1]
                r = math.sqrt(dx * dx + dy * dy)
                rel.append((dx, dy, r))
                d = r - zone[3]
                if d < u1:
                    u1, u2 = d, u1
                elif d < u2:
                    u2 = d
            reach = u1 + 2.0 * delta if blend else u2
            if u2 > reach:
                reach = u2
            reach += PRUNE_MARGIN_M
            for k in range(K):
                zone = zones[k]
                dx, dy, r = rel[k]
                if r - zone[2] <= reach:
                    every.append((*_zone_distance(zone, dx, dy), k))
        elif K:
            zone = zones[0]
            every.append((*_zone_distance(zone, px - zone[0], py - zone[1]), 0))
        every += wall_e
        d1 = d2 = d3 = _INF
        k1 = k2 = -1
        n1x = n1y = n2x = n2y = 0.0
        for d, nx, ny, k in every:
            if d < d1:
                d3 = d2
                d2, k2, n2x, n2y = d1, k1, n1x, n1y
                d1, k1, n1x, n1y = d, k, nx, ny
            elif d < d2:
                d3 = d2
                d2, k2, n2x, n2y = d, k, nx, ny
            elif d < d3:
                d3 = d
        F1, dF1 = self.boundary_derivatives(k1, z)
        rx, ry, j00, j01, j10, j11 = rho_jacobian(F1, dF1)
        lam = 0.0
        if blend:
            uu = (d1 - d2) / delta
            if uu > -1.0 and d3 - d2 < delta:
                rx, ry, j00, j01, j10, j11, lam = self._junction(z, every, k2)
            elif uu > -1.0:
                F2, dF2 = self.boundary_derivatives(k2, z)
                rx, ry, j00, j01, j10, j11, lam = blend_pair(F1, dF1, F2, dF2, uu, delta, n1x - n2x, n1y - n2y)
        ins = d1 < 0
        if ins:
            rx, ry = n1x, n1y
            j00 = j01 = j10 = j11 = 0.0
            lam = 0.0
        if abs(z - self.goal) < GOAL_GUARD_M:
            rx = ry = j00 = j01 = j10 = j11 = 0.0
        return ScalarSample(rx, ry, j00, j01, j10, j11, d1, d2, k1, k2, lam, ins, n1x, n1y, n2x, n2y)


def _zone_distance(zone: tuple[float, ...], dx: float, dy: float) -> tuple[float, float, float]:
    """Signed distance and world outward normal of the point at (dx, dy) from a zone's centre
    (``zone`` = (cx, cy, a, b, cos γ, sin γ); :meth:`ScalarField.signed_distance`)."""
    _, _, a, b, co, si = zone
    lx = co * dx + si * dy
    ly = -si * dx + co * dy
    x0, y0 = abs(lx), abs(ly)
    try:
        xc, yc = closest_local(x0, y0, a, b, NEWTON_STOP)
    except ZeroDivisionError as e:
        raise FastPathUnavailable("ellipse centre") from e
    qa, qb = x0 / a, y0 / b
    dist = math.hypot(x0 - xc, y0 - yc)
    d = -dist if qa * qa + qb * qb < 1.0 else dist
    nx, ny = xc / (a * a), yc / (b * b)
    norm = math.hypot(nx, ny)
    if not norm > 0:
        norm = 1.0
    nx = (-nx if lx < 0 else nx) / norm
    ny = (-ny if ly < 0 else ny) / norm
    return d, co * nx - si * ny, si * nx + co * ny
