"""The live trail: the path driven so far, sent as frozen pieces and one growing tail.

The whole trail used to be re-sent with every full push (10 a second, up to 1,500 segments, each
time encoded and compressed by viser): ~0.9% of a core per playing session (measured, issue 23).
Here the record is drawn at a fixed stride of rows; every :data:`PIECE_SEGMENTS` segments become
a piece that is sent once, and only the tail since the last piece is re-sent (in viser a new node
and its removal cost ~0.55 ms, a tail of 25–150 segments 45–60 µs: a piece is 150 segments, 1.5 s
of a run at dt = 0.01 s). When the run gets so long that the trail would pass
:data:`MAX_SEGMENTS`, the stride doubles and the pieces are drawn again (a few times per run at
most). A new run (reset, Loop, a new scene) is recognised by its rows no longer matching the last
piece's end, and starts a new trail.
"""

from __future__ import annotations

import numpy as np
import viser

from ispace_viz.app.draw.meshes import strided_rows

Array = np.ndarray

#: Segments per frozen piece, and of the whole trail at most.
PIECE_SEGMENTS = 150
MAX_SEGMENTS = 1500
#: Height of the trail above the floor, m.
TRAIL_Z_M = 0.025


def trail_segments(xs: Array, ys: Array, z: float = TRAIL_Z_M) -> Array:
    """(n − 1, 2, 3) float32 segments joining consecutive points; one zero segment if n < 2."""
    if len(xs) < 2:
        return np.zeros((1, 2, 3), np.float32)
    p = np.stack([xs, ys], -1)
    seg = np.full((len(xs) - 1, 2, 3), z, np.float32)
    seg[:, 0, :2], seg[:, 1, :2] = p[:-1], p[1:]
    return seg


class Trail:
    """The trail's nodes under one frame (its ``visible`` shows or hides every piece).

    Args:
        scene: the session's scene API (``target.scene``).
        name: the frame's node name; pieces are ``name/0``, ``name/1``, … and the tail ``name/tail``.
        color: RGB.
        visible: shown at first.
    """

    def __init__(self, scene: viser.SceneApi, name: str, color: tuple[int, int, int], visible: bool) -> None:
        self._scene = scene
        self._name = name
        self._color = color
        self.group = scene.add_frame(name, show_axes=False, visible=visible)
        self.tail = self._segments("tail", trail_segments(np.zeros(0), np.zeros(0)))
        self.pieces: list[viser.LineSegmentsHandle] = []
        self.stride = 1
        self._frozen = 0  # record rows [0, _frozen] are drawn by the pieces
        self._mark: tuple[float, float] | None = None  # the point of row _frozen

    def _segments(self, part: str, seg: Array) -> viser.LineSegmentsHandle:
        return self._scene.add_line_segments(f"{self._name}/{part}", seg, self._color, thickness=2.5,
                                             thickness_units="screen")

    @property
    def visible(self) -> bool:
        return bool(self.group.visible)

    @visible.setter
    def visible(self, value: bool) -> None:
        self.group.visible = bool(value)

    @property
    def points(self) -> Array:
        """Every segment the trail shows now, (S, 2, 3) (pieces in order, then the tail)."""
        return np.concatenate([np.asarray(h.points) for h in (*self.pieces, self.tail)])

    def _clear(self) -> None:
        for h in self.pieces:
            h.remove()
        self.pieces, self._frozen, self._mark = [], 0, None

    def update(self, xs: Array, ys: Array) -> None:
        """Show the recorded path (xs, ys in m, one entry per record row since the run started)."""
        n = len(xs)
        if self.pieces and (n <= self._frozen or (float(xs[self._frozen]), float(ys[self._frozen])) != self._mark):
            self._clear()  # another run than the one the pieces show
            self.stride = 1
        stride = self.stride
        while (n - 1) / stride > MAX_SEGMENTS:
            stride *= 2
        if stride != self.stride:
            self._clear()
            self.stride = stride
        span = PIECE_SEGMENTS * stride
        while self._frozen + span < n - 1:  # the tail keeps at least one segment
            rows = np.arange(self._frozen, self._frozen + span + 1, stride)
            self.pieces.append(self._segments(str(len(self.pieces)), trail_segments(xs[rows], ys[rows])))
            self._frozen += span
            self._mark = (float(xs[self._frozen]), float(ys[self._frozen]))
        rows = strided_rows(self._frozen, n, stride)
        self.tail.points = trail_segments(xs[rows], ys[rows])

    def remove(self) -> None:
        self._clear()
        self.tail.remove()
        self.group.remove()
