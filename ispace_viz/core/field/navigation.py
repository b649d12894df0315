"""Harmonic navigation fields of elliptical security zones (paper eq 8–10, Fig 8; docs/maths.md
§One zone's field, §Several zones).

One zone's field (the Joukowski map, equivalent point placement) is :mod:`ispace_viz.core.field.zones`;
the closest-zone switching on σ_eq = d₁ − d₂ with its boundary-layer and junction blends is
:mod:`ispace_viz.core.field.junction`. Here: the scene's field (:class:`NavigationField`, built by
:func:`build_field`, with the room's walls as boundaries, docs/maths.md §Walls) and its gradient lines.
All evaluations are vectorized over arrays of points.
"""

from __future__ import annotations

from dataclasses import dataclass
from dataclasses import fields as dataclass_fields
from functools import cached_property

import numpy as np

from ispace_viz.core.backend import kernels, parallel
from ispace_viz.core.field.junction import blend_closest, boundary_derivatives, merge_walls, smoothstep
from ispace_viz.core.field.walls import WALL_NAMES, RoomWalls, ellipse_line_gaps, room_walls
from ispace_viz.core.field.zones import (
    ZoneParams,
    _zone_derivatives,
    _zone_derivatives_numpy,
    equivalent_point_q,
    joukowski_zeta,
    rho_and_jacobian,
    zone_field,
    zone_params,
    zone_saddle,
)
from ispace_viz.core.geometry.ellipse import (
    EllipseArrays,
    SecurityEllipse,
    signed_distances,
    two_closest,
    two_closest_of,
)
from ispace_viz.core.geometry.gaps import zone_gaps
from ispace_viz.core.scalar.elements import GOAL_GUARD_M as _GOAL_GUARD_M
from ispace_viz.core.scalar.field import ScalarField

__all__ = [  # the zone maths and the blend's smoothstep, re-exported where callers found them
    "EVAL_BLOCK", "GOAL_GUARD_M", "FieldSample", "NavigationField", "ZoneParams", "_zone_derivatives",
    "_zone_derivatives_numpy", "build_field", "equivalent_point_q", "heading_gradient", "joukowski_zeta",
    "rho_and_jacobian", "smoothstep", "streamlines", "zone_field", "zone_params", "zone_saddle",
]

Array = np.ndarray

#: Points per block of :meth:`NavigationField.evaluate` (keeps the (N, K) temporaries in cache).
EVAL_BLOCK = 8192

#: Points closer than this to the goal get ρ = 0, J = 0 (:data:`ispace_viz.core.scalar.elements.GOAL_GUARD_M`).
GOAL_GUARD_M = _GOAL_GUARD_M


@dataclass(frozen=True)
class FieldSample:
    """The blended field at N points, with what the controller, recorder and GUI need.

    Attributes:
        rho: (N, 2) ρ.
        jac: (N, 2, 2) ∂ρ/∂(x, y).
        d1, d2: (N,) signed distances to the closest and second closest zone (d2 = +inf if K < 2).
        k1, k2: (N,) indices of those zones (−1 if absent).
        lam: (N,) blend weight λ of zone k2 (0 outside the boundary layer).
        inside: (N,) point inside a security ellipse (ρ is then the outward normal of k1, J = 0).
        normal1: (N, 2) outward normal of zone k1 at the closest boundary point (for a wall: its
            normal into the room).
        normal2: (N, 2) the same for k2 (zero where there is no k2), or None.
    """

    rho: Array
    jac: Array
    d1: Array
    d2: Array
    k1: Array
    k2: Array
    lam: Array
    inside: Array
    normal1: Array
    normal2: Array | None = None

    @property
    def clearance(self) -> Array:
        return self.d1


_SAMPLE_FIELDS = tuple(f.name for f in dataclass_fields(FieldSample))


def concat_samples(samples: list[FieldSample]) -> FieldSample:
    """Samples of several fields at their own points, stacked in order (each field's boundary
    indices kept as they are; an optional array missing in any sample is None)."""
    cols = {}
    for name in _SAMPLE_FIELDS:
        parts = [getattr(s, name) for s in samples]
        cols[name] = None if any(x is None for x in parts) else np.concatenate(parts)
    return FieldSample(**cols)


def _goal_only(z: Array, goal: complex) -> tuple[Array, Array]:
    u = z - goal
    F = -1.0 / u
    dF = 1.0 / (u * u)
    return F, dF


@dataclass(frozen=True)
class NavigationField:
    """The field of a whole scene: K zones around one goal, switched and blended (docs/maths.md §Several zones).

    Build with :func:`build_field`. Immutable: a parameter change builds a new one (cheap).
    """

    ellipses: tuple[SecurityEllipse, ...]
    goal: tuple[float, float]
    zones: ZoneParams
    arrays: EllipseArrays
    boundary_layer: float  # δ actually used, m
    boundary_layer_requested: float
    min_gap: float  # smallest gap between non-overlapping boundaries (zones, margin lines; inf if none)
    overlapping: tuple[tuple[int, int], ...]
    walls: RoomWalls | None = None  # the room's margin lines as boundaries (docs/maths.md §Walls); None: open plane
    wall_overlaps: tuple[tuple[int, int], ...] = ()  # (zone, wall) pairs whose gap is ≤ 0

    @property
    def n_boundaries(self) -> int:
        """Zones of the closest-zone switching: K ellipses, then the 4 walls (if any)."""
        return len(self.ellipses) + (0 if self.walls is None else len(self.walls))

    def boundary_name(self, k: int) -> str:
        """``zone k`` for a security ellipse, ``left wall`` … for boundary K + i, ``none`` for −1."""
        K = len(self.ellipses)
        if k < 0:
            return "none"
        return f"zone {k}" if k < K else f"{WALL_NAMES[k - K]} wall"

    @property
    def q(self) -> tuple[float, ...]:
        return tuple(float(v) for v in self.zones.q)

    @property
    def clamped(self) -> bool:
        return self.boundary_layer < self.boundary_layer_requested

    def boundary_distances(self, points: Array) -> Array:
        """(N, K + 4) signed distances to every boundary: the zones, then the wall lines (if any)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        parts = []
        if self.ellipses:
            with np.errstate(invalid="ignore", divide="ignore"):
                parts.append(signed_distances(p, self.arrays)[0])
        if self.walls is not None:
            parts.append(self.walls.distances(p))
        return np.concatenate(parts, axis=1) if parts else np.zeros((p.shape[0], 0))

    @cached_property
    def saddle_points(self) -> Array:
        """(K, 2) the zones' stagnation points (read-only; :meth:`saddles` as an array)."""
        a = np.array(self.saddles(), dtype=float).reshape(-1, 2)
        a.setflags(write=False)
        return a

    def saddles(self) -> list[tuple[float, float]]:
        return [zone_saddle(self.zones, k) for k in range(len(self.ellipses))]

    def evaluate(self, points: Array, distances: tuple[Array, Array] | None = None) -> FieldSample:
        """Blended ρ, J and switching data at (N, 2) points.

        Args:
            points: (N, 2) floor points, m.
            distances: optional ``signed_distances(points, self.arrays)`` computed earlier for the
                same points and zones (a fixed display grid reuses it while only q or δ change).

        Where the compiled kernels serve the work (:func:`ispace_viz.core.backend.kernels.use_for`:
        large work, or any once numba is loaded), every point is the compiled
        :func:`ispace_viz.core.scalar.field.field_sample` — the field of the compiled robot step —
        on both cores, in one pass (tested against this numpy path, tests/core/test_kernels.py).
        Otherwise large inputs are evaluated in near-equal blocks of at most EVAL_BLOCK points, which
        keeps the (N, K) work arrays in the CPU cache (measured ~20% faster on a 200×200 grid) and
        runs the blocks on both cores (:func:`ispace_viz.core.backend.parallel.map_chunks`). No result
        depends on the number of threads.
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        if distances is None and p.shape[0] and kernels.use_for(p.shape[0]):
            n = p.shape[0]
            out = FieldSample(np.empty((n, 2)), np.empty((n, 2, 2)), np.empty(n), np.empty(n), np.empty(n, np.intp),
                              np.empty(n, np.intp), np.empty(n), np.empty(n, bool), np.empty((n, 2)), np.empty((n, 2)))
            kernels.field_samples(self._compiled_tables, p, tuple(getattr(out, name) for name in _SAMPLE_FIELDS))
            return out
        if p.shape[0] > EVAL_BLOCK:
            kernels.use_for(p.shape[0])  # large work loads the compiled kernels for its blocks

            n = p.shape[0]
            out = FieldSample(np.empty((n, 2)), np.empty((n, 2, 2)), np.empty(n), np.empty(n), np.empty(n, np.intp),
                              np.empty(n, np.intp), np.empty(n), np.empty(n, bool), np.empty((n, 2)), np.empty((n, 2)))

            def block(i: int, j: int) -> None:  # each block writes its rows (no concatenation afterwards)
                s = self._evaluate(p[i:j], None if distances is None else tuple(x[i:j] for x in distances))
                for name in _SAMPLE_FIELDS:
                    getattr(out, name)[i:j] = getattr(s, name)

            parallel.map_chunks(block, parallel.chunk_bounds(n, EVAL_BLOCK))
            return out
        return self._evaluate(p, distances)

    @cached_property
    def _compiled_tables(self) -> tuple:
        """(goal, δ, zones, fields, walls): this field's tables as the compiled field sample reads them."""
        return ScalarField.of(self, saddles=False).arrays()[:5]

    def _evaluate(self, p: Array, distances: tuple[Array, Array] | None = None) -> FieldSample:
        n = p.shape[0]
        z = p[:, 0] + 1j * p[:, 1]
        goal = complex(*self.goal)
        K = len(self.ellipses)
        walls = self.walls
        if K == 0 and walls is None:
            F, dF = _goal_only(z, goal)
            rho, jac = rho_and_jacobian(F, dF)
            inf = np.full(n, np.inf)
            return _guard_goal(
                FieldSample(rho, jac, inf, inf, -np.ones(n, int), -np.ones(n, int), np.zeros(n),
                            np.zeros(n, bool), np.zeros((n, 2)), np.zeros((n, 2))), z, goal)
        if K == 0:
            inf = np.full(n, np.inf)
            d1, d2, k1, k2, n1, n2 = inf, inf, -np.ones(n, int), -np.ones(n, int), np.zeros((n, 2)), np.zeros((n, 2))
        elif distances is not None:
            d1, d2, k1, k2, n1, n2 = two_closest_of(*distances)
        else:
            d1, d2, k1, k2, n1, n2 = two_closest(p, self.arrays)
        third = None
        if walls is not None:
            ke = (k1, k2)
            d1, d2, k1, k2, n1, n2, third = merge_walls(walls.distances(p), walls, K, d1, d2, k1, k2, n1, n2)
            third = (*third, *ke)
        rho, jac, lam = blend_closest(self, p, z, d1, d2, k1, k2, n1, n2, third)
        ins = d1 < 0
        if np.any(ins):
            rho[ins] = n1[ins]
            jac[ins] = 0.0
            lam[ins] = 0.0
        return _guard_goal(FieldSample(rho, jac, d1, d2, k1, k2, lam, ins, n1, n2), z, goal)

    def _boundary_derivatives(self, z: Array, k: Array) -> tuple[Array, Array]:
        """F, F' of boundary k's own field at z (:func:`ispace_viz.core.field.junction.boundary_derivatives`)."""
        return boundary_derivatives(self, z, k)

    def single_zone(self, k: int, points: Array) -> tuple[Array, Array]:
        """ρ and J of zone k's own field alone (no switching), at (N, 2) points."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        F, dF, _ = zone_field(p[:, 0] + 1j * p[:, 1], self.zones.take(np.array([k])))
        return rho_and_jacobian(F, dF)

    def potential(self, k: int, points: Array) -> Array:
        """Ψ = Re W of zone k's field at (N, 2) points."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        _, _, W = zone_field(p[:, 0] + 1j * p[:, 1], self.zones.take(np.array([k])))
        return W.real


def _guard_goal(fs: FieldSample, z: Array, goal: complex) -> FieldSample:
    at_goal = np.abs(z - goal) < GOAL_GUARD_M
    if np.any(at_goal):
        fs.rho[at_goal] = 0.0
        fs.jac[at_goal] = 0.0
    return fs


def back_gaps(ellipses: tuple[SecurityEllipse, ...], goal: tuple[float, float], walls: RoomWalls | None) -> Array:
    """(K,) m from each zone's back point (its saddle at the equivalent-point q, the side away from the
    goal) to the nearest other boundary: another zone or a wall's margin line (+inf: none).

    The free space a manual q may give the zone's saddle (:func:`zone_params`)."""
    K = len(ellipses)
    if K == 0:
        return np.zeros(0)
    zp = zone_params(ellipses, goal, None)
    back = np.array([zone_saddle(zp, k) for k in range(K)])
    d, _ = signed_distances(back, EllipseArrays.of(ellipses))  # (K, K)
    d[np.arange(K), np.arange(K)] = np.inf
    gap = d.min(axis=1)
    if walls is not None:
        gap = np.minimum(gap, walls.distances(back).min(axis=1))
    return np.maximum(gap, 0.0)


def build_field(
    ellipses: tuple[SecurityEllipse, ...] | list[SecurityEllipse],
    goal: tuple[float, float],
    q: float | None = None,
    boundary_layer: float = 0.0,
    room: tuple[float, float] | None = None,
    wall_margin: float = 0.0,
) -> NavigationField:
    """Assemble the scene field; δ is clamped to 95% of the smallest gap between boundaries.

    Args:
        ellipses, goal, q, boundary_layer: the zones, the goal, q (None: equivalent point
            placement per zone) and the requested δ, m.
        room: (W, D) to bound the field by the room's walls (docs/maths.md §Walls); None: the open plane.
        wall_margin: m, the walls' security distance (their boundary lines are this far inside).

    The gaps that clamp δ are zone–zone, zone–wall line and between opposite wall lines; two
    adjacent walls meet at a corner, where both fields flow into the room across the other's
    line, so their blend needs no clamp (docs/maths.md).
    """
    ellipses = tuple(ellipses)
    goal = (float(goal[0]), float(goal[1]))
    walls = room_walls(room, wall_margin, goal) if room is not None else None
    zp = zone_params(ellipses, goal, q, None if q is None else back_gaps(ellipses, goal, walls))
    min_gap, overlapping = zone_gaps(ellipses)  # sampled zone–zone gaps (core/gaps.py)
    wall_overlaps: list[tuple[int, int]] = []
    if walls is not None:
        W, D = walls.room
        min_gap = min(min_gap, W - 2 * walls.margin, D - 2 * walls.margin)
        if ellipses:
            gaps = ellipse_line_gaps(ellipses, walls)
            wall_overlaps = [(int(k), int(w)) for k, w in zip(*np.nonzero(gaps <= 0), strict=True)]
            if np.any(gaps > 0):
                min_gap = min(min_gap, float(gaps[gaps > 0].min()))
    delta = max(0.0, float(boundary_layer))
    used = min(delta, 0.95 * min_gap) if np.isfinite(min_gap) else delta
    return NavigationField(ellipses, goal, zp, EllipseArrays.of(ellipses), float(max(used, 0.0)), delta,
                           float(min_gap), overlapping, walls, tuple(wall_overlaps))


def heading_gradient(rho: Array, jac: Array) -> Array:
    """∇φ_ρ = (ρ_x ∇ρ_y − ρ_y ∇ρ_x)/|ρ|² (eq 15), (N, 2); zero where ρ = 0."""
    r2 = rho[:, 0] ** 2 + rho[:, 1] ** 2
    num = rho[:, 0:1] * jac[:, 1, :] - rho[:, 1:2] * jac[:, 0, :]
    return num / np.where(r2 > 0, r2, np.inf)[:, None]


def streamlines(
    field: NavigationField,
    seeds: Array,
    step_m: float = 0.02,
    max_steps: int = 4000,
    goal_radius_m: float = 0.05,
) -> tuple[Array, Array, Array]:
    """Gradient lines dp/ds = ρ/|ρ| from seeds by RK4, vectorized over seeds (paper Fig 8).

    Returns:
        (paths, lengths, reached): paths (S, max_steps+1, 2) with rows after a line's end
        repeating its last point; lengths (S,) number of valid points; reached (S,) bool.
    """
    p = np.asarray(seeds, dtype=float).reshape(-1, 2).copy()
    S = p.shape[0]
    goal = np.array(field.goal)
    paths = np.empty((S, max_steps + 1, 2))
    paths[:, 0] = p
    alive = np.ones(S, bool)
    reached = np.zeros(S, bool)
    lengths = np.ones(S, int)

    def direction(x: Array) -> Array:
        r = field.evaluate(x).rho
        nrm = np.hypot(r[:, 0], r[:, 1])
        return r / np.where(nrm > 0, nrm, 1.0)[:, None]

    for i in range(1, max_steps + 1):
        if not alive.any():
            paths[:, i:] = paths[:, i - 1 : i]
            break
        idx = np.nonzero(alive)[0]
        x = p[idx]
        k1 = direction(x)
        k2 = direction(x + 0.5 * step_m * k1)
        k3 = direction(x + 0.5 * step_m * k2)
        k4 = direction(x + step_m * k3)
        x = x + step_m / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        p[idx] = x
        paths[:, i] = p
        lengths[idx] += 1
        done = np.hypot(*(x - goal).T) < goal_radius_m
        reached[idx[done]] = True
        alive[idx[done]] = False
    return paths, lengths, reached
