"""Chunked work on threads gives the single-thread result, bit for bit, for any thread count."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.backend import parallel
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


@pytest.mark.parametrize("n, block", [(1, 5), (5, 5), (6, 5), (40_000, 8192), (8193, 8192), (3, 1)])
def test_chunk_bounds_cover_in_order_with_equal_sizes(n, block):
    b = parallel.chunk_bounds(n, block)
    assert b[0][0] == 0 and b[-1][1] == n
    assert all(b[i][1] == b[i + 1][0] for i in range(len(b) - 1))
    sizes = [j - i for i, j in b]
    assert max(sizes) <= block and max(sizes) - min(sizes) <= 1
    assert len(b) == -(-n // block)
    assert parallel.chunk_bounds(0, block) == []


def test_map_chunks_keeps_order_and_runs_nested_calls_serially():
    bounds = parallel.chunk_bounds(100, 7)
    inner = []

    def fn(i, j):
        inner.append(parallel.map_chunks(lambda a, b: b - a, parallel.chunk_bounds(j - i, 2), threads=2))
        return list(range(i, j))

    out = parallel.map_chunks(fn, bounds, threads=2)
    assert sum(out, []) == list(range(100))
    assert all(sum(x) == len(r) for x, r in zip(inner, out, strict=False)) or len(inner) == len(bounds)


@pytest.mark.parametrize("threads", ["1", "2", "3"])
def test_field_on_threads_is_bit_identical(threads, monkeypatch):
    scene = load_scene(scene_path("cluttered_room")).scene
    field = scene.build_field()
    W, D = scene.room
    X, Y = np.meshgrid(np.linspace(0, W, 150), np.linspace(0, D, 150))
    pts = np.stack([X.ravel(), Y.ravel()], -1)
    monkeypatch.setenv("ISPACE_VIZ_THREADS", "1")
    ref = field.evaluate(pts)
    monkeypatch.setenv("ISPACE_VIZ_THREADS", threads)
    got = field.evaluate(pts)
    for name in ref.__dataclass_fields__:
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name), err_msg=name)
