"""The PBG failure cases of paper §3.1 / Fig 6 on symmetric_pair.toml and long_wall.toml."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.control.robot import wrap
from ispace_viz.figures.fig6_long_wall import MORE, along_wall_numbers
from ispace_viz.learn.models import KINDS, PBG
from ispace_viz.scene import load_scene
from tests.conftest import scene_path
from tests.learn.conftest import learned


def plain_potential(Z: int = 16, J: int = 5, r_max: float = 3.0) -> PBG:
    """Eq 2 with the same repulsion on every line: b_{z,j} = 1 − c_j/R_max (0 when nothing is seen)."""
    m = PBG(Z=Z, J=J, r_max=r_max)
    m.params = np.concatenate([[1.0], np.tile(1.0 - m.cores / r_max, Z)])
    return m


def test_symmetric_pair_eq2_sums_to_zero():
    scene = load_scene(scene_path("symmetric_pair")).scene
    a, b = scene.obstacles
    mid = 0.5 * (np.array(a.center) + np.array(b.center))
    m = plain_potential()
    scans, _ = m.scan(mid[None], scene)
    assert scans.min() < 1.0  # both obstacles are close on either side …
    push = m.features(scans)[:, :, 1:] * m.params[1:]  # each line's own repulsion (1, 2, Z·J)
    assert np.abs(push).sum() > 1.0
    assert np.allclose(m.obstacle_term(scans), 0.0, atol=1e-12)  # … yet eq 2 sums to zero
    # So PBG's output there is the goal term b_g e_g alone, as in free space (e_g = +x here).
    assert np.allclose(m.vectors(mid[None], scene), [[1.0, 0.0]], atol=1e-12)
    # Ahead of the pair, on the symmetry axis, the sum has no lateral part: it can only brake.
    ahead = np.array([[3.4, mid[1]]])
    term = m.obstacle_term(m.scan(ahead, scene)[0])[0]
    assert abs(term[1]) < 1e-12 and term[0] < 0
    # Off the axis it pushes away from the nearer obstacle.
    off = m.obstacle_term(m.scan(np.array([[mid[0], mid[1] + 0.3]]), scene)[0])[0]
    assert off[1] < -0.1


@pytest.mark.slow
def test_symmetric_pair_is_learned():
    r = learned("symmetric_pair")
    for k in ("pbg", "vfb"):
        assert r.metrics[k]["reached_goal"] and not r.metrics[k]["entered_zone"], k


@pytest.mark.slow
def test_long_wall_along_the_wall():
    """Along the wall VFB's direction follows the teacher's more closely than PBG's (per-line), and
    its replay deviates less."""
    r = learned("long_wall", models=KINDS)
    scene, t = r.scene, r.teacher
    wall = scene.obstacles[0]
    along = (t.x > wall.center[0] - wall.a) & (t.x < wall.center[0] + wall.a)
    pts = np.column_stack([t.x[along], t.y[along]])
    resid = {k: np.std(wrap(r.model(k).direction(pts, scene) - t.phi_rho[along])) for k in ("pbg", "vfb")}
    assert resid["vfb"] < resid["pbg"]
    assert r.metrics["vfb"]["mean_deviation"] < r.metrics["pbg"]["mean_deviation"]
    for k in ("pbg", "vfb"):
        assert r.metrics[k]["reached_goal"] and not r.metrics[k]["entered_zone"], k


@pytest.mark.slow
def test_long_wall_the_papers_pbg_fluctuates():
    """Fig 6: the paper's PBG (one potential for every line) fluctuates along the wall more than VFB —
    its learned direction's heading variation beside the wall is > MORE × VFB's and it strays further
    from the teacher's direction. The shared potential is what does it: the same PBG with its own
    weights per line (``pbg``) does not fluctuate more than VFB, so this test would fail for it."""
    r = learned("long_wall", models=KINDS)
    n, _ = along_wall_numbers(r, r.scene.obstacles[0])
    tv = {k: n[k]["heading_variation_rad"] for k in KINDS}
    err = {k: n[k]["max_error_to_teacher_deg"] for k in KINDS}
    assert n["points"] > 500
    assert tv["pbg-shared"] > MORE * tv["vfb"], tv
    assert err["pbg-shared"] > 2 * err["vfb"], err
    # Remove the shared constraint (per-line weights): the fluctuation is gone.
    assert not tv["pbg"] > MORE * tv["vfb"], tv
    assert err["pbg"] < 2 * err["vfb"], err
