"""The field cache the sessions share: keyed by what the field depends on, computed once, read-only."""

from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np
import pytest

from ispace_viz.app.draw import layers
from ispace_viz.app.live.field_cache import FieldCache, field_key
from ispace_viz.app.panels.params import with_field_config
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


@pytest.fixture(scope="module")
def scene():
    return load_scene(scene_path("two_ellipses_passage")).scene


def test_the_key_is_what_the_field_depends_on(scene):
    moved_robot = scene.with_start(2.0, 2.0, 1.0)
    renamed = dataclasses.replace(scene, name="other", controller=dataclasses.replace(scene.controller, epsilon=0.2))
    assert field_key(moved_robot) == field_key(scene) == field_key(renamed)
    assert field_key(with_field_config(scene, boundary_layer=0.1)) != field_key(scene)
    assert field_key(dataclasses.replace(scene, goal=(8.0, 3.0))) != field_key(scene)
    assert field_key(dataclasses.replace(scene, obstacles=scene.obstacles[:1])) != field_key(scene)


def test_sessions_on_the_same_settings_share_one_field_and_its_layers(scene):
    cache = FieldCache()
    f1 = cache.field(scene)
    assert cache.field(scene.with_start(2.0, 2.0, 0.5)) is f1
    assert cache.field(with_field_config(scene, boundary_layer=0.1)) is not f1
    pts, cols = cache.arrows(scene, f1, 20, "magnitude")
    ref_pts, ref_cols = layers.compute_arrow_segments(scene.build_field(), scene.room, 20, "magnitude")
    assert np.array_equal(pts, ref_pts) and np.array_equal(cols, ref_cols)
    assert cache.arrows(scene, f1, 20, "magnitude")[0] is pts
    assert cache.arrows(scene, f1, 21, "magnitude")[0].shape != pts.shape
    seg, reached = cache.streamlines(scene, f1)
    assert reached.any() and cache.streamlines(scene, f1)[0] is seg
    # Read-only: no session can change what another draws or steps on.
    for arr in (pts, cols, seg, reached, f1.zones.q):
        with pytest.raises(ValueError):
            arr[...] = 0
    assert cache.stats()["hits"] >= 3


def test_an_entry_is_computed_once_however_many_ask_at_once():
    cache = FieldCache()
    calls = []

    def slow():
        calls.append(1)
        time.sleep(0.2)
        return np.arange(3.0)

    results = []
    threads = [threading.Thread(target=lambda: results.append(cache._get("k", "same", slow))) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1 and len(results) == 8
    assert all(r is results[0] for r in results)


def test_bounded_and_errors_are_not_cached():
    cache = FieldCache(max_entries=3)
    for i in range(10):
        cache._get("k", i, lambda i=i: i)
    assert cache.stats()["k_entries"] == 3
    assert cache._get("k", 9, lambda: -1) == 9  # the newest stayed

    def bad():
        raise ValueError("no field here")

    with pytest.raises(ValueError):
        cache._get("k", "bad", bad)
    assert cache._get("k", "bad", lambda: "fine") == "fine"
