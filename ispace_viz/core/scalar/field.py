"""Scalar twin of the navigation field at one point, on Python floats (see :mod:`ispace_viz.core.scalar.step`).

:class:`ScalarField` holds a built ``NavigationField``'s constants as
tables of Python scalars; :func:`field_sample` is the twin of ``NavigationField.evaluate`` at one
point (Eberly's distance, the Joukowski field and Jacobian, the blend, the junction blend, walls),
:func:`closest_local_scalar` the twin of ``eberly._closest_local``. The formulas at one point are
the element functions of :mod:`ispace_viz.core.scalar.elements`; here they are selected, pruned and
summed. Tested one to one against the vectorized functions in tests/core/test_fast.py.

The functions of :data:`STEP_FUNCTIONS` are pure functions of floats and of the field's tables, flat
(zone k's i-th value at ``zones[6k + i]``): Python passes tuples (:class:`ScalarField`), and the
compiled rollout (:mod:`ispace_viz.core.run.compiled`) passes the same tables as 1-D numpy arrays
(:meth:`ScalarField.arrays`) to these very functions compiled by numba: one step, two ways to run it.
(Flat, because a row of a 2-D array is a view that numba reference-counts at every access.)
A division by zero (a focal point, a circle's centre, the goal) raises ``ZeroDivisionError`` in
Python, which :class:`ScalarField` turns into :class:`FastPathUnavailable`; compiled,
:func:`boundary_field` gives NaN there instead, which the inside-a-zone and goal rules replace as the
numpy reference replaces its inf/nan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ispace_viz.core.scalar.elements import (
    GOAL_GUARD_M,
    NEWTON_STOP,
    blend_pair,
    closest_local,
    junction_factor,
    junction_term,
    junction_weight,
    rho_jacobian,
    signed_distance_local,
    wall_field,
    zone_field,
)

_INF = math.inf
#: Rounding allowance of the distance bounds that skip zones and boundaries (m; see field_sample).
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


def zone_distance(zones, k: int, dx: float, dy: float) -> tuple[float, float, float]:
    """Signed distance and world outward normal of the point (dx, dy) from zone k's centre
    (``zones[6k:6k+6]`` = (cx, cy, a, b, cos γ, sin γ)): the one-zone ``geometry.signed_distances``, whose
    per-element form is :func:`~ispace_viz.core.scalar.elements.signed_distance_local` (bit for bit)."""
    co, si = zones[6 * k + 4], zones[6 * k + 5]
    d, nx, ny = signed_distance_local(co * dx + si * dy, co * dy - si * dx, zones[6 * k + 2], zones[6 * k + 3],
                                      NEWTON_STOP)
    return d, co * nx - si * ny, si * nx + co * ny


def boundary_distance(k: int, px: float, py: float, zones, walls) -> float:
    """Signed distance of (px, py) to boundary k: zone k < K, else wall line k − K
    (one column of ``NavigationField.boundary_distances``)."""
    K = len(zones) // 6
    if k < K:
        return zone_distance(zones, k, px - zones[6 * k], py - zones[6 * k + 1])[0]
    i = 3 * (k - K)
    return walls[i] * px + walls[i + 1] * py - walls[i + 2]


def boundary_field_exact(k: int, z: complex, goal: complex, fields) -> tuple[complex, complex]:
    """F, F′ of boundary k at z: zone k's field (``fields[5k:5k+5]`` = (o, e^{−iγ}, c, ζ_g, q)) or, for
    k ≥ K, a wall's, the goal's sink (``NavigationField._boundary_derivatives``); raises
    ZeroDivisionError at a focal point, a circle's centre or the goal."""
    if k < len(fields) // 5:
        i = 5 * k
        F, dF, _, _ = zone_field(z, fields[i], fields[i + 1], fields[i + 2].real, fields[i + 3], fields[i + 4].real)
        return F, dF
    return wall_field(z, goal)


def boundary_field(k: int, z: complex, goal: complex, fields) -> tuple[complex, complex]:
    """:func:`boundary_field_exact` (compiled: NaN where Python raises ZeroDivisionError)."""
    return boundary_field_exact(k, z, goal, fields)


def _ranked(d: float, nx: float, ny: float, k: int, d1: float, d2: float, d3: float, k1: int, k2: int,
            n1x: float, n1y: float, n2x: float, n2y: float) -> tuple:
    """The three smallest distances (with the two closest boundaries and normals) after boundary k."""
    if d < d1:
        return d, d1, d2, k, k1, nx, ny, n1x, n1y
    if d < d2:
        return d1, d, d2, k1, k, n1x, n1y, nx, ny
    if d < d3:
        return d1, d2, d, k1, k2, n1x, n1y, n2x, n2y
    return d1, d2, d3, k1, k2, n1x, n1y, n2x, n2y


def junction_sample(px: float, py: float, goal: complex, delta: float, zones, fields, walls, dmin: float,
                    k2: int, near) -> tuple[float, float, float, float, float, float, float]:
    """The symmetric blend over every boundary (twin of core.junction.junction_blend): (ρ, J, λ).

    ``near`` holds every boundary's (d, n_x, n_y) as :func:`field_sample` measured it (d = +inf for a
    zone it did not measure: one beyond the reach below, see there). Only the *live* boundaries
    (d < d_min + δ) get a weight, and a factor s((d_j − d_k)/δ) of a live weight differs from 1 (its
    s′ from 0) only if d_j < d_min + 2δ: the others multiply by exactly 1 and add exactly 0, so they
    are left out (the same floating-point result, far fewer operations). The live weights are kept
    in ``near``'s second half (w_k, ∇w_k at 3·(n + k), n boundaries) between their sum W and their
    terms: nothing here allocates, which keeps the compiled step free of numba's runtime.
    """
    z = complex(px, py)
    nb = len(zones) // 6 + len(walls) // 3
    reach = dmin + 2.0 * delta + PRUNE_MARGIN_M
    cut = dmin + delta
    W = gWx = gWy = 0.0
    for k in range(nb):
        if near[3 * k] < cut:
            wk, gx, gy = _junction_weight_of(k, nb, near, reach, delta)
            w = 3 * (nb + k)
            near[w], near[w + 1], near[w + 2] = wk, gx, gy
            W += wk
            gWx += gx
            gWy += gy
    rx = ry = j00 = j01 = j10 = j11 = 0.0
    lam = 0.0
    for k in range(nb):
        if not near[3 * k] < cut:
            continue
        w = 3 * (nb + k)
        wk, g0, g1 = near[w], near[w + 1], near[w + 2]
        if not wk > 0:
            continue
        wt, gwx, gwy = junction_weight(wk, g0, g1, W, gWx, gWy)
        F, dF = boundary_field(k, z, goal, fields)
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


def _junction_weight_of(k: int, nb: int, near, reach: float, delta: float) -> tuple[float, float, float]:
    """The live boundary k's unnormalised weight w_k = Π_{j≠k} s((d_j − d_k)/δ) and ∇w_k over the
    boundaries within ``reach``, in boundary order (:func:`junction_sample`)."""
    dk, nkx, nky = near[3 * k], near[3 * k + 1], near[3 * k + 2]
    wk, gx, gy = 1.0, 0.0, 0.0
    for j in range(nb):
        dj = near[3 * j]
        if j != k and dj < reach:
            wk, gx, gy = junction_factor(wk, gx, gy, dj, dk, near[3 * j + 1] - nkx, near[3 * j + 2] - nky, delta)
    return wk, gx, gy


def scratch_size(zones, walls) -> int:
    """Floats of the ``near`` table: 3 per boundary (zones, then walls) for the distances and normals
    :func:`field_sample` writes, and 3 more per boundary for the weights :func:`junction_sample` keeps."""
    return 2 * (len(zones) // 2 + len(walls))


def scratch(zones, walls) -> list[float]:
    """The ``near`` table of :func:`field_sample` (Python's; the compiled kernels make it as an array
    of :func:`scratch_size` floats once per call)."""
    return [0.0] * scratch_size(zones, walls)


def field_sample(px: float, py: float, goal: complex, delta: float, zones, fields, walls, near) -> tuple:
    """Blended ρ, J and switching data at one point, the fields of :class:`ScalarSample` in order
    (twin of NavigationField.evaluate); ``near`` (:func:`scratch`) gets each boundary's (d, n_x, n_y),
    which the junction blend reads.

    Eberly's iteration runs only for the zones that can matter: with r = |p − o|, every zone
    has r − a ≤ d ≤ r − b, and the walls' distances are exact, so U₁ ≤ U₂, the two smallest
    of the walls' distances and the zones' r − b, bound d₁ and d₂ from above. A zone with
    r − a > max(U₂, U₁ + 2δ) can be neither of the two closest nor within δ of the second
    (the junction test) nor within 2δ of the closest (the junction's weights): it is skipped,
    and the sample is the same, bit for bit. Such a zone's d in ``near`` is +inf: its true d is at
    least the junction's reach (d₁ + 2δ, with U₁ ≥ d₁), where a factor is exactly 1 either way.
    """
    z = complex(px, py)
    K, nw = len(zones) // 6, len(walls) // 3
    if K == 0 and nw == 0:
        u = z - goal
        if abs(u) < GOAL_GUARD_M:
            return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, _INF, _INF, -1, -1, 0.0, False, 0.0, 0.0, 0.0, 0.0
        F, dF = -1.0 / u, 1.0 / (u * u)  # the goal's own sink: the open plane's field (navigation._goal_only)
        return (F.real, -F.imag, dF.real, -dF.imag, -dF.imag, -dF.real, _INF, _INF, -1, -1, 0.0, False,
                0.0, 0.0, 0.0, 0.0)
    blend = delta > 0 and K + nw >= 2
    d1 = d2 = d3 = _INF
    k1 = k2 = -1
    n1x = n1y = n2x = n2y = 0.0
    reach = _INF  # every zone is measured unless the bounds below rule it out
    if K > 1 or (K and nw):
        u1 = u2 = _INF
        for i in range(nw):
            d = walls[3 * i] * px + walls[3 * i + 1] * py - walls[3 * i + 2]
            if d < u1:
                u1, u2 = d, u1
            elif d < u2:
                u2 = d
        for k in range(K):
            dx, dy = px - zones[6 * k], py - zones[6 * k + 1]
            d = math.sqrt(dx * dx + dy * dy) - zones[6 * k + 3]
            if d < u1:
                u1, u2 = d, u1
            elif d < u2:
                u2 = d
        reach = u1 + 2.0 * delta if blend else u2
        if u2 > reach:
            reach = u2
        reach += PRUNE_MARGIN_M
    for k in range(K):  # zones, then walls: index order (ties go to the lower index)
        dx, dy = px - zones[6 * k], py - zones[6 * k + 1]
        if K > 1 or nw:
            if not math.sqrt(dx * dx + dy * dy) - zones[6 * k + 2] <= reach:
                near[3 * k] = _INF
                continue
        d, nx, ny = zone_distance(zones, k, dx, dy)
        near[3 * k], near[3 * k + 1], near[3 * k + 2] = d, nx, ny
        if d < d3:  # (_ranked keeps everything otherwise; a test here spares Python the call)
            d1, d2, d3, k1, k2, n1x, n1y, n2x, n2y = _ranked(d, nx, ny, k, d1, d2, d3, k1, k2, n1x, n1y, n2x, n2y)
    for i in range(nw):
        wx, wy = walls[3 * i], walls[3 * i + 1]
        d = wx * px + wy * py - walls[3 * i + 2]
        j = 3 * (K + i)
        near[j], near[j + 1], near[j + 2] = d, wx, wy
        if d < d3:
            d1, d2, d3, k1, k2, n1x, n1y, n2x, n2y = _ranked(d, wx, wy, K + i, d1, d2, d3, k1, k2, n1x, n1y, n2x,
                                                             n2y)
    F1, dF1 = boundary_field(k1, z, goal, fields)
    rx, ry, j00, j01, j10, j11 = rho_jacobian(F1, dF1)
    lam = 0.0
    if blend:
        uu = (d1 - d2) / delta
        if uu > -1.0 and d3 - d2 < delta:
            rx, ry, j00, j01, j10, j11, lam = junction_sample(px, py, goal, delta, zones, fields, walls, d1, k2, near)
        elif uu > -1.0:
            F2, dF2 = boundary_field(k2, z, goal, fields)
            rx, ry, j00, j01, j10, j11, lam = blend_pair(F1, dF1, F2, dF2, uu, delta, n1x - n2x, n1y - n2y)
    ins = d1 < 0
    if ins:
        rx, ry = n1x, n1y
        j00 = j01 = j10 = j11 = 0.0
        lam = 0.0
    # |z − goal| ≥ max of its coordinates' sizes: only a point that close measures it (the same test)
    if abs(px - goal.real) < GOAL_GUARD_M and abs(py - goal.imag) < GOAL_GUARD_M and abs(z - goal) < GOAL_GUARD_M:
        rx = ry = j00 = j01 = j10 = j11 = 0.0
    return rx, ry, j00, j01, j10, j11, d1, d2, k1, k2, lam, ins, n1x, n1y, n2x, n2y


@dataclass(frozen=True)
class ScalarField:
    """A :class:`NavigationField`'s constants as flat tables of Python scalars (rebuilt per field)."""

    goal: complex
    delta: float
    zones: tuple[float, ...]  # (cx, cy, a, b, cos γ, sin γ) per zone, 6K values
    fields: tuple[complex | float, ...]  # (o, e^{−iγ}, c, ζ_g, q) per zone, 5K values
    walls: tuple[float, ...] = ()  # (n_x, n_y, c) per margin line
    saddles: tuple[float, ...] = ()  # (x, y) of each zone's stagnation point (the saddle escape)

    @staticmethod
    def of(field: Any, saddles: bool = True) -> ScalarField:
        """The tables of a built :class:`~ispace_viz.core.field.navigation.NavigationField` (read by its
        attributes: this module sits below the field package, which evaluates large work with the
        compiled :func:`field_sample`); ``saddles=False`` leaves the saddle escape's table empty (the
        field alone does not need it)."""
        e, zp = field.arrays, field.zones
        zones = tuple(float(v[k]) for k in range(len(e)) for v in (e.cx, e.cy, e.a, e.b, e.cos, e.sin))
        fields = tuple(f(v[k]) for k in range(len(e)) for f, v in ((complex, zp.center), (complex, zp.rot),
                                                                   (float, zp.c), (complex, zp.zeta_goal),
                                                                   (float, zp.q)))
        walls = ()
        if field.walls is not None:
            w = field.walls
            walls = tuple(float(v) for i in range(len(w)) for v in (w.normal[i, 0], w.normal[i, 1], w.offset[i]))
        points = tuple(float(c) for p in field.saddles() for c in p) if saddles else ()
        return ScalarField(complex(*field.goal), float(field.boundary_layer), zones, fields, walls, points)

    @property
    def n_zones(self) -> int:
        return len(self.zones) // 6

    def arrays(self) -> tuple[complex, float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(goal, δ, zones, fields (complex), walls, saddles): the same flat tables as 1-D numpy arrays,
        for the compiled step (each value the same float)."""
        return (self.goal, self.delta, np.array(self.zones, float), np.array(self.fields, complex),
                np.array(self.walls, float), np.array(self.saddles, float))

    def signed_distance(self, k: int, px: float, py: float) -> tuple[float, float, float]:
        """Signed distance to zone k and the world outward normal (twin of geometry.signed_distances)."""
        return self._exact(zone_distance, self.zones, k, px - self.zones[6 * k], py - self.zones[6 * k + 1])

    def boundary_distances(self, px: float, py: float) -> list[float]:
        """Signed distances to every boundary, zones then walls (twin of NavigationField.boundary_distances)."""
        return [self._exact(boundary_distance, k, px, py, self.zones, self.walls)
                for k in range(self.n_zones + len(self.walls) // 3)]

    def zone_derivatives(self, k: int, z: complex) -> tuple[complex, complex]:
        """F and F' of zone k's own field at z (twin of field._zone_derivatives: elements.zone_field)."""
        return self._exact(boundary_field_exact, k, z, self.goal, self.fields)

    def boundary_derivatives(self, k: int, z: complex) -> tuple[complex, complex]:
        """F, F' of boundary k: zone k < K or wall k − K (twin of NavigationField._boundary_derivatives)."""
        return self._exact(boundary_field_exact, k, z, self.goal, self.fields)

    def evaluate(self, px: float, py: float) -> ScalarSample:
        """Blended ρ, J and switching data at one point (:func:`field_sample`; twin of NavigationField.evaluate)."""
        return ScalarSample(*self._exact(field_sample, px, py, self.goal, self.delta, self.zones, self.fields,
                                         self.walls, scratch(self.zones, self.walls)))

    @staticmethod
    def _exact(fn, *args):
        try:
            return fn(*args)
        except ZeroDivisionError as e:
            raise FastPathUnavailable("a focal point, an ellipse centre or the goal") from e


#: The field's functions the compiled step calls (:mod:`ispace_viz.core.run.compiled` compiles them;
#: :func:`boundary_field` gets its compiled form there).
STEP_FUNCTIONS = (zone_distance, boundary_distance, boundary_field_exact, _ranked, _junction_weight_of,
                  junction_sample, scratch_size, field_sample)
