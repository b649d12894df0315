"""A manual q between its two bounds (docs/maths.md §One zone's field, "A manual q"): raised to the
equivalent-point value below it, lowered where the zone's saddle would leave the near half of the
free space behind the zone — the q at which the blend of neighbouring fields has stable zeros."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.field.navigation import NavigationField, back_gaps, build_field
from ispace_viz.core.field.zones import SADDLE_SHARE, q_bound_notes, zone_params, zone_saddle
from ispace_viz.core.geometry.ellipse import signed_distance
from ispace_viz.core.run.batch import rollout, start_grid
from ispace_viz.scene import load_scene
from tests.conftest import scene_path
from tests.core.hard_starts import random_scene, stagnation_points


def stable_zeros(field, room, step=0.05):
    """Zeros of ρ where both eigenvalues of J have negative real part: attractors of the flow."""
    pts, _ = stagnation_points(field, room, step)
    return [p for p in pts if np.all(np.linalg.eigvals(field.evaluate(np.asarray(p)[None]).jac[0]).real < 0)]


def uncapped(field: NavigationField, q: float) -> NavigationField:
    """The same field with q raised only, never lowered (the field before the upper bound)."""
    from dataclasses import replace
    return replace(field, zones=zone_params(field.ellipses, field.goal, q, room_gap=None))


def test_saddle_sits_at_the_share_of_the_back_gap():
    sc = load_scene(scene_path("cluttered_room"), ["field.q=0.99"]).scene
    f = sc.build_field()
    gaps = back_gaps(f.ellipses, f.goal, f.walls)
    auto = build_field(f.ellipses, f.goal, None, room=sc.room, wall_margin=sc.walls.margin)
    assert np.all(np.array(f.q) < 0.99) and np.all(np.array(f.q) > np.array(auto.q))
    for k, e in enumerate(f.ellipses):
        d, _ = signed_distance(np.array([zone_saddle(f.zones, k)]), e)
        assert d[0] == pytest.approx(SADDLE_SHARE * gaps[k], abs=1e-6)
    # below both bounds nothing changes; between them the manual q is used as given
    mid = build_field(f.ellipses, f.goal, 0.5 * (auto.q[1] + f.q[1]), room=sc.room, wall_margin=sc.walls.margin)
    assert mid.q[1] == pytest.approx(0.5 * (auto.q[1] + f.q[1]))


def test_bound_notes_name_the_zones_and_the_loader_warns():
    ls = load_scene(scene_path("cluttered_room"), ["field.q=0.99"])
    notes = q_bound_notes(ls.scene.build_field().q, 0.99)
    assert [n[0] for n in notes] == ["lowered"] and notes[0][1] == tuple(range(len(ls.scene.obstacles)))
    assert any("field.q: 0.99 lowered for obstacle[0]" in w for w in ls.warnings)
    ls = load_scene(scene_path("long_wall"), ["field.q=0.01"])
    assert any("field.q: 0.01 raised for obstacle[0]" in w for w in ls.warnings)
    assert q_bound_notes((0.3, 0.4), None) == []


def test_a_single_zone_in_the_open_plane_keeps_any_q():
    """No neighbour, no blend to trap in: one zone's harmonic field has only its saddle."""
    sc = load_scene(scene_path("single_ellipse"), ["room.walls=false", "field.q=0.95"]).scene
    assert sc.build_field().q == (0.95,)


@pytest.mark.slow  # ~15 s: two stagnation scans of a 12 × 10 m room
def test_the_upper_bound_removes_the_traps_it_is_there_for():
    """cluttered_room at q = 0.99: raised only, the blend has stable zeros (robots end there);
    with the bound it has none, and every start arrives."""
    sc = load_scene(scene_path("cluttered_room"), ["field.q=0.99"]).scene
    f = sc.build_field()
    assert len(stable_zeros(uncapped(f, 0.99), sc.room)) >= 1
    assert stable_zeros(f, sc.room) == []
    r = rollout(sc, start_grid(sc, 8, 4, f).starts, f)
    assert r.reached.all() and not r.entered_zone.any()


@pytest.mark.slow  # ~20 s: 6 rooms × ~100 starts at the slider's top
@pytest.mark.parametrize("seed", [1, 4, 9])
def test_random_rooms_at_the_sliders_top_arrive(seed):
    from dataclasses import replace
    sc = random_scene(seed)
    sc = replace(sc, field=replace(sc.field, q=0.99))
    f = sc.build_field()
    assert stable_zeros(f, sc.room, 0.08) == []
    r = rollout(sc, start_grid(sc, 6, 3, f).starts, f)
    assert r.reached.mean() >= 0.98 and not r.entered_zone.any()
