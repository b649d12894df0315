"""PBG, PBG-shared and VFB: linear in their parameters, ridge fits, the forms nest (SPEC §7)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from ispace_viz.core.run.engine import run_episodes
from ispace_viz.learn.models import KINDS, PBG, VFB, PBGShared, goal_bearing, make_model, parse_models
from ispace_viz.learn.rollout import sliding_controller
from ispace_viz.learn.tracing import start_poses, trace
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


@pytest.fixture(scope="module")
def scene():
    return load_scene(scene_path("two_ellipses_passage")).scene


@pytest.fixture(scope="module")
def samples(scene):
    runs = run_episodes(scene, sliding_controller(scene), start_poses(scene, 3, seed=1))
    return trace(runs, scene, Z=16, r_max=3.0, fov_rad=2 * np.pi, interval_s=0.1, noise_m=0.0, seed=1)


def _scans(model, scene, n, seed):
    rng = np.random.default_rng(seed)
    W, D = scene.room
    pts = np.column_stack([rng.uniform(0.3, W - 0.3, n), rng.uniform(0.3, D - 0.3, n)])
    return model.scan(pts, scene)[0]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.slow
def test_fit_recovers_known_parameters(scene, kind):
    """Targets made by a model of the same form: the fit gives back its parameters.

    b_g duplicates the last fuzzy set of the lines (Σ_j μ_j = 1), so the parameters are known
    only up to that null space: with λ → 0 ridge returns the minimum-norm solution, i.e. the
    true parameters projected onto the data's row space, and the same outputs everywhere.
    """
    model = make_model(kind, 16, 5, 3.0)
    truth = np.random.default_rng(7).normal(size=model.n_params)
    train = _scans(model, scene, 600, 1)
    phi = model.features(train)
    A = phi.reshape(-1, model.n_params)
    data = SimpleNamespace(scans=train, targets=phi @ truth)
    model.fit(data, ridge=1e-11)
    projected = np.linalg.pinv(A) @ (A @ truth)
    assert np.max(np.abs(model.params - projected)) < 2e-3 * np.max(np.abs(projected))
    fresh = _scans(model, scene, 300, 2)
    assert np.allclose(model.output(fresh), model.features(fresh) @ truth, atol=1e-5)
    assert np.linalg.matrix_rank(A) < model.n_params  # the documented null space exists


@pytest.mark.slow
def test_vfb_constrained_to_pbg_form_fits_identically(scene, samples):
    pbg = PBG(Z=16, J=5, r_max=3.0).fit(samples, ridge=1e-3)
    vfb = VFB(Z=16, J=5, r_max=3.0)
    T = vfb.pbg_form_basis()
    vfb.fit(samples, ridge=1e-3, basis=T)
    assert np.allclose(vfb.params, T @ pbg.params, atol=1e-10)
    assert np.allclose(vfb.features(samples.scans) @ T, pbg.features(samples.scans), atol=1e-14)
    pts = samples.points[::7]
    assert np.allclose(vfb.direction(pts, scene), pbg.direction(pts, scene), atol=1e-9)


def test_pbg_constrained_to_one_potential_is_pbg_shared(scene, samples):
    """PBG-shared is PBG with the same weights b_j on every line: fitting PBG through that
    constraint gives PBG-shared's parameters and directions."""
    shared = PBGShared(Z=16, J=5, r_max=3.0).fit(samples, ridge=1e-3)
    assert shared.n_params == 1 + 5
    pbg = PBG(Z=16, J=5, r_max=3.0)
    T = pbg.shared_form_basis()
    assert np.allclose(pbg.features(samples.scans) @ T, shared.features(samples.scans), atol=1e-13)
    # (λ → 0: ridge weighs ‖T c‖ ≠ ‖c‖; both give least-squares fits, whose outputs are unique.)
    pbg.fit(samples, ridge=1e-10, basis=T)
    exact = PBGShared(Z=16, J=5, r_max=3.0).fit(samples, ridge=1e-10)
    pts = samples.points[::7]
    assert np.max(np.abs(pbg.direction(pts, scene) - exact.direction(pts, scene))) < 1e-6
    # Without the constraint PBG fits the same data strictly better (it is the freer model).
    free = PBG(Z=16, J=5, r_max=3.0).fit(samples, ridge=1e-3)
    err = {m.kind: np.mean(np.sum((m.output(samples.scans) - samples.targets) ** 2, axis=1)) for m in (shared, free)}
    assert err["pbg"] < err["pbg-shared"]
    # w(x) is the repulsion a line gets at distance x: b_j at the core c_j, linear in between.
    assert np.allclose(shared.potential(shared.cores), shared.params[1:])
    mid = 0.5 * (shared.cores[1] + shared.cores[2])
    assert np.isclose(shared.potential(np.array([mid]))[0], 0.5 * (shared.params[2] + shared.params[3]))


def test_parse_models():
    assert parse_models("pbg,pbg-shared,vfb") == KINDS
    assert parse_models(" vfb ") == ("vfb",)
    for bad, msg in (("pbg,svm", "unknown model 'svm'"), ("vfb,vfb", "twice"), ("", "non-empty")):
        with pytest.raises(ValueError, match=msg):
            parse_models(bad)


def test_vfb_fits_at_least_as_well_as_pbg(samples):
    """PBG's form is a subset of VFB's (T is an isometry), so VFB's ridge objective is ≤ PBG's."""
    lam = 1e-3
    objective = {}
    for kind in ("pbg", "vfb"):
        m = make_model(kind, 16, 5, 3.0).fit(samples, ridge=lam)
        r = m.output(samples.scans) - samples.targets
        objective[kind] = np.sum(r * r) / len(samples) + lam * np.sum(m.params ** 2)
    T = VFB(Z=16, J=5).pbg_form_basis()
    assert np.allclose(T.T @ T, np.eye(T.shape[1]))
    assert objective["vfb"] <= objective["pbg"] + 1e-12


def test_goal_term_alone_points_at_the_goal(scene):
    for model in (PBG(), PBGShared(), VFB()):
        model.params = np.zeros(model.n_params)
        model.params[0] = 1.0
        pts = np.array([[1.0, 1.0], [9.0, 7.0], [2.0, 6.5]])
        assert np.allclose(model.direction(pts, scene), goal_bearing(pts, scene.goal))
    with pytest.raises(RuntimeError):
        PBG().output(np.zeros((1, 16)))
    with pytest.raises(ValueError):
        make_model("svm", 16, 5, 3.0)


def test_model_arrays_round_trip(samples):
    m = VFB(Z=16, J=5, r_max=3.0).fit(samples)
    back = VFB.from_arrays(m.to_arrays("vfb"), "vfb")
    assert np.array_equal(back.params, m.params) and (back.Z, back.J) == (16, 5)
    bad = m.to_arrays("vfb")
    bad["vfb_params"] = bad["vfb_params"][:-1]
    with pytest.raises(ValueError, match="shape"):
        VFB.from_arrays(bad, "vfb")


def test_fast_output_equals_features_times_params(scene, samples):
    for kind in KINDS:
        m = make_model(kind, 16, 5, 3.0).fit(samples)
        assert np.allclose(m.output(samples.scans), m.features(samples.scans) @ m.params, atol=1e-12)
