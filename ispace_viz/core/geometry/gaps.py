"""Gaps between security zones: what clamps the boundary layer δ (docs/maths.md §Several zones) and flags overlaps.

:func:`ispace_viz.core.field.navigation.build_field` clamps δ to 95% of the smallest gap between two zones'
boundaries and lists the pairs that overlap (gap ≤ 0). The gap of a pair is *sampled*
(:func:`pair_gap`: 1,024 points of each boundary, both ways, ~0.5 ms), and a field with walkers is
rebuilt every step: K(K − 1)/2 sampled gaps a step (20 walkers: ~90 ms). :func:`zone_gaps` gives
exactly the all-pairs result (:func:`zone_gaps_all_pairs`, the reference) while sampling only the
pairs that can decide it:

- **a lower bound on every pair's distance** (separating axes): for a unit direction u the
  projections of two ellipses are at least u·(o₂ − o₁) − h₁(u) − h₂(u) apart, h the support
  function √(a²(u·e_a)² + b²(u·e_b)²); every u gives a lower bound of the distance between the
  two regions, hence of every sampled boundary point's distance to the other zone, hence of the
  sampled gap. The largest over :data:`BOUND_DIRECTIONS` directions around the centre line is
  taken (a positive one proves the pair disjoint).
- **a certificate of overlap**: a boundary sample of one zone inside the other (by a clear
  margin, so rounding cannot flip it) makes the sampled gap ≤ 0 — the pair overlaps.
- the rest in increasing order of their bound, sampled exactly (memoised: static pairs, and every
  pair a slider or a drag leaves alone, are sampled once), until the next bound exceeds the best
  gap found: no later pair can be smaller, nor overlap.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, ellipse_gap

Array = np.ndarray

#: Directions of the separating-axis bound, spread over the half circle facing the other zone.
BOUND_DIRECTIONS = 32
#: Rounding allowance, m: a pair is skipped only if its bound beats the best gap by this much.
BOUND_MARGIN_M = 1e-7
#: A sample certifies an overlap only when (x/a)² + (y/b)² < 1 − this (rounding cannot flip it).
INSIDE_MARGIN = 1e-6
#: Boundary samples of :func:`pair_gap` (``ellipse_gap``'s default), and every how many of them
#: the quick overlap test looks at before the full one.
SAMPLES = 1024
QUICK_STRIDE = 16

_T = np.linspace(0.0, 2 * np.pi, SAMPLES, endpoint=False)
_COS_T, _SIN_T = np.cos(_T), np.sin(_T)
_OFFSETS = np.linspace(-0.5 * np.pi, 0.5 * np.pi, BOUND_DIRECTIONS)


@lru_cache(maxsize=4096)
def pair_gap(e1: SecurityEllipse, e2: SecurityEllipse) -> float:
    """The sampled gap between two zones (both directions; ≤ 0 when they overlap), memoised."""
    return float(min(ellipse_gap(e1, e2), ellipse_gap(e2, e1)))


def zone_gaps_all_pairs(ellipses: tuple[SecurityEllipse, ...]) -> tuple[float, tuple[tuple[int, int], ...]]:
    """(smallest positive gap, overlapping pairs (i, j), i < j) from :func:`pair_gap` of every pair.

    The reference of :func:`zone_gaps` (equal to it, tested); inf and () for fewer than two zones.
    """
    min_gap = np.inf
    overlapping = []
    for i in range(len(ellipses)):
        for j in range(i + 1, len(ellipses)):
            g = pair_gap(ellipses[i], ellipses[j])
            if g <= 0:
                overlapping.append((i, j))
            else:
                min_gap = min(min_gap, g)
    return float(min_gap), tuple(overlapping)


def separation_bounds(ells: EllipseArrays, i: Array, j: Array) -> Array:
    """Lower bounds (P,) on the distance between zones i[p] and j[p] (separating axes, see above).

    ≤ the true distance between the two regions (≤ 0 when they overlap); > 0 proves them disjoint.
    """
    dx = ells.cx[j] - ells.cx[i]
    dy = ells.cy[j] - ells.cy[i]
    th = np.arctan2(dy, dx)[:, None] + _OFFSETS
    ux, uy = np.cos(th), np.sin(th)
    gap = ux * dx[:, None] + uy * dy[:, None]
    for k in (i, j):
        c, s = ells.cos[k][:, None], ells.sin[k][:, None]
        pa = ells.a[k][:, None] * (ux * c + uy * s)
        pb = ells.b[k][:, None] * (uy * c - ux * s)
        gap -= np.sqrt(pa * pa + pb * pb)
    return gap.max(axis=1)


def clearly_overlapping(ells: EllipseArrays, i: Array, j: Array, stride: int = 1) -> Array:
    """(P,) True where a boundary sample of zone i[p] lies inside zone j[p] by a clear margin, or
    one of j[p] inside i[p] (every ``stride``-th of :func:`pair_gap`'s samples): those pairs'
    sampled gap is certainly ≤ 0."""
    ct, st = _COS_T[::stride], _SIN_T[::stride]
    out = np.zeros(len(i), bool)
    for src, dst in ((i, j), (j, i)):
        c, s = ells.cos[src][:, None], ells.sin[src][:, None]
        lx0 = ells.a[src][:, None] * ct
        ly0 = ells.b[src][:, None] * st
        dx = c * lx0 - s * ly0 + (ells.cx[src] - ells.cx[dst])[:, None]
        dy = s * lx0 + c * ly0 + (ells.cy[src] - ells.cy[dst])[:, None]
        cd, sd = ells.cos[dst][:, None], ells.sin[dst][:, None]
        qx = (cd * dx + sd * dy) / ells.a[dst][:, None]
        qy = (cd * dy - sd * dx) / ells.b[dst][:, None]
        out |= (qx * qx + qy * qy < 1.0 - INSIDE_MARGIN).any(axis=1)
    return out


def zone_gaps(ellipses: tuple[SecurityEllipse, ...] | list[SecurityEllipse]
              ) -> tuple[float, tuple[tuple[int, int], ...]]:
    """(smallest positive gap, overlapping pairs), exactly :func:`zone_gaps_all_pairs`, sampling few pairs."""
    ellipses = tuple(ellipses)
    K = len(ellipses)
    if K < 2:
        return float(np.inf), ()
    ells = EllipseArrays.of(ellipses)
    i, j = np.triu_indices(K, 1)
    bound = separation_bounds(ells, i, j)
    over = np.zeros(len(i), bool)
    maybe = np.flatnonzero(bound <= BOUND_MARGIN_M)
    for stride in (QUICK_STRIDE, 1):
        if maybe.size:
            hit = clearly_overlapping(ells, i[maybe], j[maybe], stride)
            over[maybe[hit]] = True
            maybe = maybe[~hit]
    overlapping = [(int(i[p]), int(j[p])) for p in np.flatnonzero(over)]
    best = np.inf
    rest = np.flatnonzero(~over)
    for p in rest[np.argsort(bound[rest], kind="stable")]:
        if bound[p] > best + BOUND_MARGIN_M:
            break  # every later pair is farther apart than the best gap, so neither smaller nor overlapping
        g = pair_gap(ellipses[i[p]], ellipses[j[p]])
        if g <= 0:
            overlapping.append((int(i[p]), int(j[p])))
        else:
            best = min(best, g)
    return float(best), tuple(sorted(overlapping))


def overlap_message(i: int, j: int, kind: str = "zone") -> str:
    """The one line that refuses two overlapping security zones (the scene loader and the GUI say the same).

    Where two zones overlap, the boundary-layer clamp cannot keep each boundary to its own field
    (λ ≠ 0 on a boundary) and the field may point into a zone: no-entry is not guaranteed there.
    """
    return (f"the security ellipses of {kind}[{i}] and {kind}[{j}] overlap; the field cannot keep a robot out "
            "of overlapping zones (docs/maths.md, 'Several zones'): move them apart or make one smaller")

