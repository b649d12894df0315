"""Legends and scales drawn *in* the 3D scene (pure numpy + matplotlib's Agg canvas, no viser).

What the view draws explains itself in a screenshot and in Save picture, so the explanations are
scene nodes, not GUI text: metre ticks along the room's front and left edges
(:func:`tick_marks`), and a legend picture lying on the floor in front of the room
(:func:`legend_image` of :func:`layer_rows`: one row per layer shown — the arrows' colour bar with
its quantity, scale and unit, the switching lines, the boundary-layer band, the dashed wall margin,
the zones' outlines, the saddle points, goal and trail). The outcome map adds its own colour bar
beside it (the Map folder builds its rows; :func:`legend_rects` places both).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ispace_viz.app.draw.colors import (
    BAND_COLOR,
    EQ_LINE_COLOR,
    GOAL_COLOR,
    HABIT_COLORS,
    SADDLE_COLOR,
    STREAM_COLOR,
    TRAIL_COLOR,
    WALL_MARGIN_COLOR,
)
from ispace_viz.app.draw.layers import _CMAP, LOG_RHO_RANGE, ZONE_PALETTE
from ispace_viz.app.draw.meshes import WALL_THICKNESS_M
from ispace_viz.core.field.navigation import NavigationField
from ispace_viz.core.world import Scene

Array = np.ndarray
RGB = tuple[int, int, int]

#: Length of a tick mark, m, and the height of its label's text, m.
TICK_LEN_M = 0.15
TICK_TEXT_M = 0.22
#: Free floor between the room's front wall and the legend strip, m (the tick labels sit there).
LEGEND_GAP_M = 0.75
#: Pixel width of a legend picture (as wide as the room); its height follows from the rows.
LEGEND_PX = 1400
_ROW_PX, _HEAD_PX = 56, 60
#: Legend rows the camera framings leave room for (the default scene's layers legend has 9; the
#: outcome map's has 4), and the floor between the two pictures, m.
LAYER_ROWS_FRAMED = 10
MAP_ROWS = 4
BETWEEN_M = 0.2


@dataclass(frozen=True)
class Row:
    """One legend row.

    Attributes:
        kind: the sample drawn before the text: "bar" (a colour bar through ``colors`` with
            ``ticks`` under it), "line", "dashed", "band" (a wide pale line), "dot", "swatch"
            (filled squares, one per colour), "outline" (ellipse outlines, one per colour).
        text: what it means, with units.
        colors: RGB 0–255.
        ticks: labels spread evenly under a colour bar (left to right).
    """

    kind: str
    text: str
    colors: tuple[RGB, ...] = ()
    ticks: tuple[str, ...] = ()


def tick_step(length_m: float) -> float:
    """Metres between two ticks along an edge of ``length_m``: 1, 2 or 5 m (at most ~12 ticks)."""
    for step in (1.0, 2.0, 5.0, 10.0):
        if length_m / step <= 12.0:
            return step
    return float(10 ** math.ceil(math.log10(length_m / 12.0)))


Label = tuple[str, tuple[float, float, float]]


def tick_marks(room: tuple[float, float], z: float = 0.005) -> tuple[Array, list[Label]]:
    """Metre ticks outside the front (y = 0) and left (x = 0) walls.

    Returns:
        segments (M, 2, 3) float32 in m, and (text, position m) of every label: "0 m", "1 m", …
        along x under the front wall and along y left of the left wall.
    """
    W, D = float(room[0]), float(room[1])
    out = WALL_THICKNESS_M + 0.02
    segs, labels = [], []
    for axis, length in ((0, W), (1, D)):
        step = tick_step(max(W, D))
        for v in np.arange(0.0, length + 1e-9, step):
            v = float(v)
            if axis == 0:
                a, b, at = (v, -out), (v, -out - TICK_LEN_M), (v, -out - TICK_LEN_M - 0.05, z)
            else:
                a, b, at = (-out, v), (-out - TICK_LEN_M, v), (-out - TICK_LEN_M - 0.05, v, z)
            segs.append([[*a, z], [*b, z]])
            labels.append((f"{v:g} m", at))
    return np.asarray(segs, np.float32), labels


def legend_depth_m(room: tuple[float, float], rows: int, columns: int = 2) -> float:
    """Floor depth (m, along −y) of a legend picture of ``rows`` rows as wide as the room."""
    return float(room[0]) * _image_height(rows, columns) / LEGEND_PX


def legend_rects(room: tuple[float, float]) -> dict[str, tuple[float, float, float]]:
    """Where the legend pictures lie on the floor in front of the room, as wide as it: key →
    (x_left, y_top, width), m — "layers" first, then "map" (the outcome map's colour bar) beyond
    the room left for :data:`LAYER_ROWS_FRAMED` layer rows."""
    W = float(room[0])
    y_map = -LEGEND_GAP_M - legend_depth_m(room, LAYER_ROWS_FRAMED) - BETWEEN_M
    return {"layers": (0.0, -LEGEND_GAP_M, W), "map": (0.0, y_map, W)}


def legends_far_edge_m(room: tuple[float, float]) -> float:
    """y (m, negative) of the far edge of both legends: what a camera framing includes."""
    _, y_map, _ = legend_rects(room)["map"]
    return y_map - legend_depth_m(room, MAP_ROWS)


def layer_rows(scene: Scene, field: NavigationField, visible: dict[str, bool], color_mode: str) -> tuple[Row, ...]:
    """The rows of the live view's legend: one per layer that is shown and exists in this scene."""
    rows: list[Row] = []
    K = len(scene.obstacles)
    palette = tuple(tuple(int(c) for c in ZONE_PALETTE[k % len(ZONE_PALETTE)]) for k in range(max(K, 1)))
    if visible.get("arrows", False):
        if color_mode == "zone":
            rows.append(Row("swatch", "arrows: ρ's direction; colour = zone k₁ (to k₂ by λ)",
                            palette[:max(K, 1)]))
        else:
            lo, hi = LOG_RHO_RANGE
            rows.append(Row("bar", "arrows: ρ's direction; colour |ρ| (1/m, log)",
                            tuple(tuple(int(c) for c in s) for s in _CMAP),
                            tuple(f"{10 ** e:g}" for e in np.linspace(lo, hi, 3))))
    if visible.get("streamlines", False):
        rows.append(Row("line", "gradient lines of the field (paper Fig 8)", (STREAM_COLOR,)))
    if visible.get("equidistant", False) and field.n_boundaries >= 2:
        which = "zone–zone, zone–wall, corners" if field.walls is not None else "between zones"
        rows.append(Row("line", f"switching lines σ_eq = 0 ({which})", (EQ_LINE_COLOR,)))
        if scene.walkers and scene.field.boundary_layer > 0:
            # the field among walkers is rebuilt as they move and δ narrows near them: the legend
            # says so once instead of being redrawn with every new width
            rows.append(Row("band", f"boundary layer d₂ − d₁ < δ ≤ {scene.field.boundary_layer:.2f} m "
                                    "(less by walkers)", (BAND_COLOR,)))
        elif field.boundary_layer > 0:
            rows.append(Row("band", f"boundary layer: d₂ − d₁ < δ = {field.boundary_layer:.2f} m", (BAND_COLOR,)))
    if field.walls is not None:
        rows.append(Row("dashed", f"wall margin ℓ, {field.walls.margin:.2f} m inside the walls", (WALL_MARGIN_COLOR,)))
    if K:
        rows.append(Row("outline", "security ellipses, zone 0, 1, … (grey: obstacle)", palette[:K]))
        if visible.get("saddles", False):
            rows.append(Row("dot", "saddle point of a zone's field", (SADDLE_COLOR,)))
    habits = tuple(dict.fromkeys(w.habit for w in scene.walkers if w.habit in HABIT_COLORS))
    if scene.walkers:
        named = ", ".join(habits or ("from a file",))
        rows.append(Row("swatch", f"walkers by habit: {named} (ellipse moves along)",
                        tuple(HABIT_COLORS[h] for h in habits) or ((120, 120, 120),)))
    rows.append(Row("swatch", "goal", (GOAL_COLOR,)))
    rows.append(Row("line", "robot's trail (the robot is red inside a zone)", (TRAIL_COLOR,)))
    return tuple(rows)


def _image_height(rows: int, columns: int) -> int:
    return _HEAD_PX + _ROW_PX * max(1, math.ceil(rows / columns)) + 12


_RENDER_LOCK = threading.Lock()


def legend_image(rows: tuple[Row, ...], title: str, columns: int = 2, width_px: int = LEGEND_PX) -> Array:
    """The legend as an RGBA picture (H, width_px, 4) uint8: a title, then the rows in ``columns``
    columns (column by column), each a sample and its text, on a light translucent card.

    Drawn once per distinct legend (cached) and one at a time: sessions that open together (a class
    joining) wait for the first drawing instead of each drawing it (measured: 20 sessions joining at
    once kept the server's core busy ~6 s after their first Status line, mostly drawing this picture).
    The picture is shared: read-only."""
    with _RENDER_LOCK:
        return _legend_image(rows, title, columns, width_px)


@lru_cache(maxsize=32)
def _legend_image(rows: tuple[Row, ...], title: str, columns: int, width_px: int) -> Array:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Ellipse, FancyBboxPatch, Rectangle

    h = _image_height(len(rows), columns)
    fig = Figure(figsize=(width_px / 100, h / 100), dpi=100)
    fig.patch.set_alpha(0.0)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, width_px)
    ax.set_ylim(h, 0)
    ax.axis("off")
    ax.add_patch(FancyBboxPatch((3, 3), width_px - 6, h - 6, boxstyle="round,pad=0,rounding_size=14",
                                fc=(1, 1, 1, 0.88), ec=(0.55, 0.55, 0.6), lw=2))
    ax.text(20, 34, title, fontsize=21, fontweight="bold", va="center", color=(0.15, 0.15, 0.2))
    per = max(1, math.ceil(len(rows) / columns))
    col_w = (width_px - 20) / columns
    for i, row in enumerate(rows):
        x0 = 20 + (i // per) * col_w
        yc = _HEAD_PX + (i % per) * _ROW_PX + _ROW_PX / 2
        cols = [tuple(c / 255 for c in rgb) for rgb in row.colors] or [(0.3, 0.3, 0.3)]
        sx, sw = x0, 120  # the sample's box
        if row.kind == "bar":
            n = 64
            for j in range(n):
                u = j / (n - 1) * (len(cols) - 1)
                k = min(int(u), len(cols) - 2) if len(cols) > 1 else 0
                f = u - k
                c = cols[0] if len(cols) == 1 else tuple((1 - f) * a + f * b
                                                         for a, b in zip(cols[k], cols[k + 1], strict=True))
                ax.add_patch(Rectangle((sx + sw * j / n, yc - 20), sw / n + 0.6, 18, color=c, lw=0))
            for j, t in enumerate(row.ticks):
                tx = sx + sw * (j / max(1, len(row.ticks) - 1))
                ax.text(tx, yc + 12, t, fontsize=13, ha="center", va="center", color=(0.2, 0.2, 0.2))
        elif row.kind in ("line", "dashed", "band"):
            if row.kind == "band":  # its two edges either side of the switching line
                for dy in (-9, 9):
                    ax.plot([sx, sx + sw], [yc + dy, yc + dy], color=cols[0], lw=3)
                ax.plot([sx, sx + sw], [yc, yc], color=EQ_LINE_COLOR_F, lw=2)
            else:
                lw, ls = {"line": (4, "-"), "dashed": (3, (0, (3, 2)))}[row.kind]
                ax.plot([sx, sx + sw], [yc, yc], color=cols[0], lw=lw, ls=ls, solid_capstyle="butt")
        elif row.kind == "dot":
            ax.add_patch(Ellipse((sx + sw / 2, yc), 16, 16, color=cols[0]))
        else:  # swatch / outline: one sample per colour
            k = len(cols)
            step = sw / k
            for j, c in enumerate(cols):
                cx = sx + step * (j + 0.5)
                if row.kind == "outline":
                    ax.add_patch(Ellipse((cx, yc), min(step - 6, 48), 24, fill=False, ec=c, lw=3.5))
                else:
                    ax.add_patch(Rectangle((cx - min(step - 6, 26) / 2, yc - 11), min(step - 6, 26), 22, color=c))
        text = ax.text(sx + sw + 14, yc, row.text, fontsize=17, va="center", color=(0.1, 0.1, 0.12))
        room = col_w - sw - 24  # px for the text before the next column
        wide = text.get_window_extent(canvas.get_renderer()).width
        if wide > room:  # a long row is set smaller rather than run into the next column
            text.set_fontsize(max(9.0, 17 * room / wide))
    canvas.draw()
    # viser's image plane puts pixel row 0 at its −y edge: flipped, the title is the edge nearest
    # the room and the text reads upright from the front and from above
    out = np.ascontiguousarray(np.asarray(canvas.buffer_rgba(), dtype=np.uint8)[::-1])
    out.setflags(write=False)  # cached and shared by every session
    return out


EQ_LINE_COLOR_F = tuple(c / 255 for c in EQ_LINE_COLOR)
