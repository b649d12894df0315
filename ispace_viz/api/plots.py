"""Matplotlib pictures of the API's results (imported only when one is drawn).

Each ``plot_*`` draws on a given Axes or on a new one, and returns the Axes. A new figure comes
from pyplot when pyplot is already imported (a notebook, an interactive session: the figure shows
there) and otherwise is a plain :class:`matplotlib.figure.Figure` on the Agg canvas (a script or a
server: no display needed, no global pyplot state). The scene is drawn by
:func:`ispace_viz.figures.draw.draw_scene`, the paper figures' own drawing.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from ispace_viz.figures.draw import COLORS, draw_path, draw_scene

# The results' modules import this one when they draw; it takes their objects as they are (no
# import back): a RunResult, a SweepResult, a LearnRun of ispace_viz.api.
RunResult = SweepResult = LearnRun = Any

#: Size of a new figure, inches.
FIGSIZE_IN = (7.0, 5.6)
#: Seeds of the gradient lines: this many points on a ring just inside the room's edge.
FIELD_LINE_SEEDS = 28


def new_axes(ax: Any = None) -> Any:
    """``ax`` itself, or the Axes of a new figure (pyplot's if pyplot is imported, else Agg)."""
    if ax is not None:
        return ax
    if "matplotlib.pyplot" in sys.modules:
        import matplotlib.pyplot as plt

        return plt.figure(figsize=FIGSIZE_IN).add_subplot()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIGSIZE_IN)
    FigureCanvasAgg(fig)
    return fig.add_subplot()


def _field_lines(ax: Any, result: RunResult) -> None:
    """Gradient lines of the run's field (grey) from seeds on a ring inside the room."""
    from ispace_viz.core.field.navigation import streamlines

    W, D = result.scene.scene.room
    a = np.linspace(0.0, 2 * np.pi, FIELD_LINE_SEEDS, endpoint=False)
    seeds = np.stack([W / 2 + 0.45 * W * np.cos(a), D / 2 + 0.45 * D * np.sin(a)], -1)
    f = result.field
    if f.ellipses:
        seeds = seeds[f.evaluate(seeds).d1 > 0]
    paths, lengths, _ = streamlines(f, seeds, step_m=0.05, max_steps=800)
    for p, n in zip(paths, lengths, strict=True):
        ax.plot(p[:n, 0], p[:n, 1], color="#a3a3a3", lw=0.7, zorder=1)


def plot_run(result: RunResult, ax: Any = None, field_lines: bool = True) -> Any:
    """The room, zones and goal, the field's gradient lines and the robot's path (blue)."""
    ax = new_axes(ax)
    s, tr = result.summary, result.trajectory
    draw_scene(ax, result.scene.scene)
    if field_lines:
        _field_lines(ax, result)
    end = f"goal at {s['time_to_goal']:.2f} s" if s["reached_goal"] else s["end_reason"]
    draw_path(ax, tr.x, tr.y, "sliding", f"robot path: {end}, {s['switch_count']} switches")
    ax.set_title(f"{s['scene']}: min clearance {s['min_clearance']:.3f} m, δ used {s['boundary_layer_used']:.3g} m")
    ax.legend(loc="upper left", fontsize=9)
    return ax


def plot_sweep(result: SweepResult, ax: Any = None) -> Any:
    """Each free cell coloured by the median time to goal of its headings that reached it (s);
    cells where a heading entered a zone outlined in red, where one did not reach the goal
    (timeout, left the room) outlined in black."""
    ax = new_axes(ax)
    g, b = result.grid, result.batch
    n = g.xs.size
    times = np.full((n, n), np.nan)
    for i, j in zip(*np.nonzero(g.free), strict=True):
        here = (g.index[:, 0] == i) & (g.index[:, 1] == j) & b.reached
        if here.any():
            times[i, j] = np.median(b.time[here])
    reached, entered = result.cell_shares()
    W, D = result.scene.scene.room
    img = ax.imshow(np.ma.masked_invalid(times.T), origin="lower", extent=(0, W, 0, D), cmap="viridis_r",
                    interpolation="nearest", zorder=0)
    ax.figure.colorbar(img, ax=ax, shrink=0.8, label="median time to goal (s)")
    dx, dy = W / n, D / n
    for bad, color in ((np.nan_to_num(reached, nan=1.0) < 1, "black"), (np.nan_to_num(entered) > 0, "#dc2626")):
        for i, j in zip(*np.nonzero(bad), strict=True):
            ax.add_patch(_rect(g.xs[i] - dx / 2, g.ys[j] - dy / 2, dx, dy, color))
    draw_scene(ax, result.scene.scene, start=False)
    s = result.summary
    pct = lambda v: 100 * (v or 0)  # noqa: E731
    ax.set_title(f"{s['scene']}: {s['starts']} starts ({s['grid']}×{s['grid']} × {s['headings']} headings), "
                 f"{pct(s['reached_share']):.0f}% reached, {pct(s['entered_share']):.0f}% entered", fontsize=10)
    return ax


def _rect(x: float, y: float, w: float, h: float, color: str) -> Any:
    from matplotlib.patches import Rectangle

    return Rectangle((x, y), w, h, fill=False, edgecolor=color, lw=1.5, zorder=3)


def plot_learn(run: LearnRun, ax: Any = None) -> Any:
    """The teacher's path (wide, translucent) and each model's replay from the scene's start."""
    from ispace_viz.learn.models import LABELS

    ax = new_axes(ax)
    r, m = run.result, run.metrics
    draw_scene(ax, r.scene)
    draw_path(ax, r.teacher.x, r.teacher.y, "teacher", f"{r.config.teacher} (teacher)", lw=4.0, alpha=0.55)
    for kind in r.config.models:
        tr = r.replays[kind]
        draw_path(ax, tr.x, tr.y, kind, f"{LABELS[kind]} replay: mean deviation {m[kind]['mean_deviation']:.3f} m",
                  lw=1.8, color=COLORS.get(kind, "black"))
    ax.set_title(f"{r.scene.name}: learned from {m['teacher']['starts']} traced runs", fontsize=10)
    ax.legend(loc="upper left", fontsize=9)
    return ax
