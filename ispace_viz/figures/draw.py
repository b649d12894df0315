"""Shared drawing of a scene on a matplotlib Axes: room, security zones, bodies, goal, paths."""

from __future__ import annotations

import numpy as np

from ispace_viz.core.world import Scene

#: One colour per run kind, the same in every figure (the replay view's where they exist).
COLORS = {"teacher": "#2563eb", "sliding": "#2563eb", "pbg": "#ea580c", "pbg-shared": "#9333ea",
          "vfb": "#16a34a", "far": "#0891b2", "close": "#db2777", "keep-right": "#ca8a04", "keep-left": "#4f46e5",
          "delta0": "#dc2626", "delta": "#2563eb"}


def draw_scene(ax, scene: Scene, zoom: tuple[float, float, float, float] | None = None, goal: bool = True,
               start: bool = True) -> None:
    """Room outline, each security zone (dashed) with its physical body (grey), goal and start.

    Args:
        zoom: (x0, x1, y0, y1) limits, m; None shows the whole room.
    """
    W, D = scene.room
    ax.plot([0, W, W, 0, 0], [0, 0, D, D, 0], color="#404040", lw=2.0)
    for o in scene.obstacles:
        zone = np.vstack([o.outline(160), o.outline(160)[:1]])
        body = o.body().outline(160)
        ax.fill(body[:, 0], body[:, 1], color="#a3a3a3", zorder=2)
        ax.plot(zone[:, 0], zone[:, 1], ls="--", color="#737373", lw=1.2, zorder=2)
    if goal:
        ax.plot(*scene.goal, marker="*", ms=18, color="#facc15", mec="#854d0e", zorder=6, ls="none", label="goal")
    if start:
        r = scene.robot
        ax.plot(*r.start, marker="o", ms=8, color="white", mec="black", zorder=6, ls="none")
    ax.set_aspect("equal")
    if zoom is None:
        ax.set_xlim(-0.2, W + 0.2)
        ax.set_ylim(-0.2, D + 0.2)
    else:
        ax.set_xlim(zoom[0], zoom[1])
        ax.set_ylim(zoom[2], zoom[3])
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, color="#e5e5e5", lw=0.6)


def draw_path(ax, x, y, key: str, label: str, lw: float = 2.2, **kw) -> None:
    ax.plot(x, y, color=kw.pop("color", COLORS.get(key, "black")), lw=lw, label=label, zorder=kw.pop("zorder", 4),
            **kw)


def label_panel(ax, xlabel: str, ylabel: str, title: str, legend_size: float | None = 9) -> None:
    """Axis labels, the panel title, the light grid and (``legend_size``) the legend of a plot panel."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, color="#e5e5e5")
    if legend_size is not None:
        ax.legend(fontsize=legend_size)


def fmt(v, spec: str = ".2f") -> str:
    """A number for a caption ("-" for None)."""
    return "-" if v is None else format(v, spec)
