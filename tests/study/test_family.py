"""The seeded scene family: valid scenes only, deterministic per index, infeasible families named."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from ispace_viz.core.geometry.ellipse import EllipseArrays, ellipse_gap, signed_distances
from ispace_viz.core.world import WallConfig
from ispace_viz.scene import parse_scene
from ispace_viz.study.family import FamilyInfeasible, FamilySpec, family_scene, scene_rng

SPEC = FamilySpec(count=40, seed=7, room=(12.0, 9.0), zones=(1, 8), axes=(0.3, 1.5), gap=0.4)


def _bbox_margin(e, W, D) -> float:
    ring = e.outline(512)
    return float(min(ring[:, 0].min(), ring[:, 1].min(), W - ring[:, 0].max(), D - ring[:, 1].max()))


@pytest.mark.parametrize("spec", [SPEC, FamilySpec(count=25, seed=3, room=(6.0, 5.0), zones=(0, 4),
                                                   axes=(0.2, 0.9), gap=0.25)])
@pytest.mark.slow
def test_every_family_scene_is_valid(spec):
    counts = set()
    for i in range(spec.count):
        loaded = parse_scene(family_scene(spec, i), f"family[{i}]")  # the scene loader accepts it
        # no overlap, no zone across a wall, ...; δ (default 0.3 m) is clamped only where gaps are narrower
        clamp_ok = spec.gap < 0.3 / 0.95
        assert all(clamp_ok and "boundary_layer" in w and "clamped" in w for w in loaded.warnings), loaded.warnings
        sc = loaded.scene
        W, D = sc.room
        assert sc.room == spec.room
        k = len(sc.obstacles)
        counts.add(k)
        assert spec.zones[0] <= k <= spec.zones[1]
        for e in sc.obstacles:
            assert spec.axes[0] - 1e-12 <= e.b <= e.a <= spec.axes[1] + 1e-12
            # inside the room, the gap from every wall's margin line (where the field's wall boundary lies)
            assert _bbox_margin(e, W, D) >= WallConfig.margin + spec.gap - 1e-6
        for e1, e2 in itertools.combinations(sc.obstacles, 2):
            assert ellipse_gap(e1, e2) >= spec.gap - 1e-6 and ellipse_gap(e2, e1) >= spec.gap - 1e-6
        pts = np.array([sc.robot.start, sc.goal])
        assert ((pts > 0) & (pts < [W, D])).all()
        if sc.obstacles:
            d, _ = signed_distances(pts, EllipseArrays.of(sc.obstacles))
            assert d.min() >= spec.gap - 1e-9  # start and goal free, with room to spare
        assert math.dist(sc.robot.start, sc.goal) > sc.goal_tolerance
    assert len(counts) > 1  # the zone count really varies over the range


def test_scene_i_depends_only_on_the_seed_and_i():
    a = [family_scene(SPEC, i) for i in range(10)]
    # made alone, in reverse, or as part of a larger family: the same scene
    assert [family_scene(SPEC, i) for i in reversed(range(10))][::-1] == a
    bigger = FamilySpec(count=1000, seed=SPEC.seed, room=SPEC.room, zones=SPEC.zones, axes=SPEC.axes, gap=SPEC.gap)
    assert family_scene(bigger, 9) == a[9]
    # the generator of scene i is the i-th child that SeedSequence.spawn gives
    children = np.random.SeedSequence(SPEC.seed).spawn(10)
    assert np.random.default_rng(children[4]).random(5).tolist() == scene_rng(SPEC.seed, 4).random(5).tolist()
    assert len({repr(s["obstacle"]) for s in a}) == 10  # and the scenes differ
    other = FamilySpec(count=10, seed=SPEC.seed + 1, room=SPEC.room, zones=SPEC.zones, axes=SPEC.axes, gap=SPEC.gap)
    assert family_scene(other, 0) != a[0]


def test_exact_zone_count_and_infeasible_family():
    spec = FamilySpec(count=5, seed=0, room=(12.0, 9.0), zones=(5, 5))
    assert all(len(family_scene(spec, i)["obstacle"]) == 5 for i in range(5))
    tight = FamilySpec(count=1, seed=0, room=(3.0, 3.0), zones=(6, 6), axes=(1.0, 1.4), gap=0.4)
    with pytest.raises(FamilyInfeasible, match="use a larger room"):
        family_scene(tight, 0)
