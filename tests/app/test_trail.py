"""The live trail in pieces: what it shows is the path driven, and a piece once sent stays as it is."""

from __future__ import annotations

import numpy as np
import pytest
import viser

from ispace_viz.app.draw.meshes import strided_rows
from ispace_viz.app.live.trail import MAX_SEGMENTS, PIECE_SEGMENTS, Trail


@pytest.fixture
def server():
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


def _path(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    heading = np.cumsum(rng.normal(0, 0.05, n))
    return np.cumsum(0.01 * np.cos(heading)), np.cumsum(0.01 * np.sin(heading))


def _continuous_from_to(seg: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> None:
    np.testing.assert_allclose(seg[1:, 0], seg[:-1, 1])  # one polyline, no gaps
    np.testing.assert_allclose(seg[0, 0, :2], (xs[0], ys[0]), atol=1e-6)
    np.testing.assert_allclose(seg[-1, 1, :2], (xs[-1], ys[-1]), atol=1e-6)


def test_a_growing_run_keeps_its_pieces_and_shows_the_whole_path(server):
    trail = Trail(server.scene, "/t", (1, 2, 3), True)
    xs, ys = _path(3000)
    seen: list = []
    stride = trail.stride
    for n in range(2, 3001, 37):
        trail.update(xs[:n], ys[:n])
        if trail.stride == stride:  # earlier pieces are not sent again (until the stride doubles)
            assert all(a is b for a, b in zip(trail.pieces, seen, strict=False)) and len(trail.pieces) >= len(seen)
        stride, seen = trail.stride, list(trail.pieces)
        _continuous_from_to(trail.points, xs[:n], ys[:n])
    assert len(trail.pieces) == (3000 - 2) // (PIECE_SEGMENTS * trail.stride)
    assert len(trail.tail.points) <= PIECE_SEGMENTS  # only the tail is sent again


def test_a_long_run_stays_within_the_segment_limit(server):
    trail = Trail(server.scene, "/t", (1, 2, 3), True)
    xs, ys = _path(20_000, seed=1)
    for n in range(2, 20_001, 997):
        trail.update(xs[:n], ys[:n])
        assert len(trail.points) <= MAX_SEGMENTS
    trail.update(xs, ys)
    assert trail.stride > 1
    _continuous_from_to(trail.points, xs, ys)


def test_a_new_run_starts_a_new_trail(server):
    trail = Trail(server.scene, "/t", (1, 2, 3), True)
    xs, ys = _path(1500)
    trail.update(xs, ys)
    assert trail.pieces
    trail.update(xs[:1], ys[:1])  # reset: one row
    assert not trail.pieces and np.all(trail.points == 0)
    other_x, other_y = _path(1500, seed=2)  # another run as long as the first: its rows differ
    trail.update(xs, ys)
    trail.update(other_x, other_y)
    _continuous_from_to(trail.points, other_x, other_y)
    trail.visible = False
    assert not trail.group.visible


@pytest.mark.parametrize("start", [0, 1, 7])
def test_strided_rows_are_every_stride_th_row_and_the_last_once(start):
    """The rows a trail's tail and a plot draw: start, start + k, … below n, then n − 1 if the stride
    skipped it; never a row twice, never one out of order, none at or past n."""
    for n in range(0, 60):
        for k in range(1, 9):
            rows = strided_rows(start, n, k)
            want = sorted(set(range(start, n, k)) | ({n - 1} if n > start else set()))
            assert rows.tolist() == want, (start, n, k)
