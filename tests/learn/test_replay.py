"""Replay: the optional safety layer only ever removes the inward part near a zone."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.geometry.ellipse import EllipseArrays, signed_distances
from ispace_viz.learn.replay import SAFETY_MARGIN_M, safety_layer
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


def test_safety_layer_removes_only_the_inward_part_near_zones():
    scene = load_scene(scene_path("single_ellipse")).scene
    zone = scene.obstacles[0]
    toward_centre = lambda p: np.arctan2(zone.center[1] - p[:, 1], zone.center[0] - p[:, 0])  # noqa: E731
    safe = safety_layer(scene, toward_centre)
    ring = zone.outline(64)
    ells = EllipseArrays.of(scene.obstacles)
    d, n = signed_distances(ring, ells)
    near = ring + 0.5 * SAFETY_MARGIN_M * n[:, 0]  # just outside the zone, inside the margin
    u = np.stack([np.cos(safe(near)), np.sin(safe(near))], -1)
    n_near = signed_distances(near, ells)[1][:, 0]
    assert np.all(np.einsum("nc,nc->n", u, n_near) > -1e-9)  # no longer points into the zone
    far = near + 2.0 * n_near
    far = far[(far[:, 0] > 0) & (far[:, 1] > 0)]
    assert np.allclose(safe(far), toward_centre(far))  # untouched outside the margin


@pytest.mark.slow
def test_no_hidden_safety_layer():
    """A model that just heads for the goal drives through paper_fig9's first zone, and it is
    reported; only the optional layer keeps it out."""
    from ispace_viz.learn.models import PBG
    from ispace_viz.learn.replay import replay

    scene = load_scene(scene_path("paper_fig9")).scene
    goal_only = PBG()
    goal_only.params = np.zeros(goal_only.n_params)
    goal_only.params[0] = 1.0
    bare = replay(goal_only, scene)[0]
    guarded = replay(goal_only, scene, safety=True)[0]
    assert bare.end_reason == guarded.end_reason == "goal"
    assert bare.clearance.min() < -0.1
    assert guarded.clearance.min() > 0.0


@pytest.mark.slow
def test_point_to_path_is_exact():
    """The pruned search equals brute force over every segment."""
    from ispace_viz.learn.metrics import point_to_path

    rng = np.random.default_rng(2)
    s = np.linspace(0, 6, 800)
    path = np.column_stack([s, np.sin(s)])
    pts = np.column_stack([rng.uniform(-1, 7, 3000), rng.uniform(-2, 2, 3000)])
    a, e = path[:-1], np.diff(path, axis=0)
    t = np.clip(np.einsum("msc,sc->ms", pts[:, None] - a, e) / np.einsum("sc,sc->s", e, e), 0, 1)
    brute = np.sqrt(np.min(np.sum((pts[:, None] - (a + t[..., None] * e)) ** 2, -1), 1))
    assert np.allclose(point_to_path(pts, path, spacing_m=1e-6), brute, atol=1e-12)
