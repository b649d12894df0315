"""The zone gaps that clamp δ (SPEC §4): the pruned search equals sampling every pair, exactly."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.field.navigation import build_field
from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, signed_distance
from ispace_viz.core.geometry.gaps import (
    clearly_overlapping,
    pair_gap,
    separation_bounds,
    zone_gaps,
    zone_gaps_all_pairs,
)
from ispace_viz.core.walkers import path_zone


def _random_zones(rng: np.random.Generator, kind: str) -> list[SecurityEllipse]:
    """Random zones: spread over a room, clustered (many overlaps and near contacts), nested,
    touching (gaps of a few mm), and walker-like path zones (long, thin, side by side)."""
    K = int(rng.integers(2, 14))
    zones: list[SecurityEllipse] = []
    for _ in range(K):
        a, b = rng.uniform(0.05, 1.5, 2)
        ang = float(rng.uniform(-3, 3))
        if not zones or kind == "spread" or (kind == "nested" and rng.uniform() < 0.5):
            c = rng.uniform(0, 10, 2)
        elif kind == "cluster":
            c = np.array(zones[-1].center) + rng.normal(0, 0.8, 2)
        elif kind == "nested":  # inside the previous zone
            big = zones[-1]
            c = np.array(big.center) + rng.uniform(-0.3, 0.3, 2) * big.b
            a, b = big.b * rng.uniform(0.1, 0.6), big.b * rng.uniform(0.1, 0.6)
        elif kind == "touching":  # the next zone's centre along a ray, just beyond the previous boundary
            prev = zones[-1]
            u = rng.normal(size=2)
            u /= np.hypot(*u)
            c = np.array(prev.center) + u * 20.0
            d, _ = signed_distance(c[None, :], prev)
            c = c - u * (d[0] - rng.uniform(1e-4, 0.01) - max(a, b))
            a = b = max(a, b)  # a circle: its own gap along u is exact
        else:  # path zones of walkers side by side, as the walker controller presents them
            start = rng.uniform(0, 10, 2)
            heading = float(rng.uniform(-np.pi, np.pi))
            path = start + np.outer(np.linspace(0, 1.8, 31), [np.cos(heading), np.sin(heading)])
            path[:, 1] += 0.1 * np.sin(np.linspace(0, 3, 31))
            zones.append(path_zone(path, (0.45, 0.3), 0.2, heading))
            continue
        zones.append(SecurityEllipse.make(tuple(c), (a, b), ang))
    return zones


@pytest.mark.parametrize("kind", ["spread", "cluster", "nested", "touching", "paths"])
@pytest.mark.slow
def test_zone_gaps_equal_every_pair_sampled(kind):
    """Smallest gap and the overlapping pairs equal the loop over every pair's sampled gap, bit for
    bit, on 40 random scenes of each kind (so δ = min(δ_requested, 0.95 gap) is the same too)."""
    rng = np.random.default_rng(["spread", "cluster", "nested", "touching", "paths"].index(kind))
    overlaps = finite = 0
    for _ in range(40):
        zones = tuple(_random_zones(rng, kind))
        pair_gap.cache_clear()
        got = zone_gaps(zones)
        pair_gap.cache_clear()
        want = zone_gaps_all_pairs(zones)
        assert got == want
        overlaps += len(want[1])
        finite += np.isfinite(want[0])
    assert finite > 20  # the scenes exercise both outcomes
    if kind != "spread":
        assert overlaps > 20


def test_zone_gaps_sample_few_pairs():
    """On a crowded scene most pairs are decided by the bound or the overlap certificate."""
    rng = np.random.default_rng(11)
    zones = tuple(_random_zones(rng, "paths") + _random_zones(rng, "spread") + _random_zones(rng, "cluster"))
    pair_gap.cache_clear()
    zone_gaps(zones)
    sampled = pair_gap.cache_info().misses
    K = len(zones)
    assert sampled <= 0.25 * K * (K - 1) / 2, (sampled, K)


@pytest.mark.slow
def test_separation_bound_is_below_every_sampled_gap_and_proves_disjoint():
    rng = np.random.default_rng(3)
    for kind in ("spread", "cluster", "paths", "touching"):
        for _ in range(15):
            zones = tuple(_random_zones(rng, kind))
            ells = EllipseArrays.of(zones)
            i, j = np.triu_indices(len(zones), 1)
            bound = separation_bounds(ells, i, j)
            gaps = np.array([pair_gap(zones[p], zones[q]) for p, q in zip(i, j, strict=True)])
            assert np.all(bound <= gaps + 1e-12)
            assert np.all(gaps[bound > 0] > 0)
            # the bound is tight on disjoint pairs (it is the separating-axis distance, sampled)
            far = gaps > 0.05
            if far.any():
                assert np.median(gaps[far] - bound[far]) < 0.05


@pytest.mark.slow
def test_overlap_certificate_implies_a_sampled_overlap():
    rng = np.random.default_rng(5)
    certified = 0
    for _ in range(40):
        zones = tuple(_random_zones(rng, "cluster"))
        ells = EllipseArrays.of(zones)
        i, j = np.triu_indices(len(zones), 1)
        sure = clearly_overlapping(ells, i, j)
        gaps = np.array([pair_gap(zones[p], zones[q]) for p, q in zip(i, j, strict=True)])
        assert np.all(gaps[sure] <= 0)
        # the quick test (every 16th sample) certifies a subset of the full one
        quick = clearly_overlapping(ells, i, j, 16)
        assert not np.any(quick & ~sure)
        certified += int(sure.sum())
        # deep overlaps (a zone's centre inside the other) are certified
        deep = (gaps < -0.05) & (bound_centre_inside(zones, i, j))
        assert np.all(sure[deep])
    assert certified > 20


def bound_centre_inside(zones, i, j) -> np.ndarray:
    """Pairs where either zone's centre lies inside the other."""
    out = []
    for p, q in zip(i, j, strict=True):
        dp = signed_distance(np.array([zones[p].center]), zones[q])[0][0]
        dq = signed_distance(np.array([zones[q].center]), zones[p])[0][0]
        out.append(dp < 0 or dq < 0)
    return np.array(out, bool)


def test_build_field_clamps_delta_to_the_sampled_gap_of_every_pair():
    """δ used, min_gap and the overlap list of build_field are the all-pairs reference's, with and
    without walls (the walls' gaps are closed-form and join the same minimum)."""
    rng = np.random.default_rng(21)
    for s in range(24):
        zones = tuple(_random_zones(rng, ("cluster", "paths", "touching")[s % 3]))
        room = (12.0, 12.0) if s % 2 else None
        f = build_field(zones, (11.0, 11.0), None, 2.0, room, 0.2)
        gap, over = zone_gaps_all_pairs(zones)
        assert f.overlapping == over
        if room is None:
            assert f.min_gap == gap
            assert f.boundary_layer == (min(2.0, 0.95 * gap) if np.isfinite(gap) else 2.0)
        else:
            assert f.min_gap <= gap
