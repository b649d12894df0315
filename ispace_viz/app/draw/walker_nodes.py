"""Walkers in the 3D view (paper Fig 4): body, heading, moving security ellipse and predicted zone.

:class:`WalkerNodes` owns the viser nodes of a scene's walkers under one root (``/live/walkers``
in the sandbox; the replay view gives its own). Per walker ``i``:

- ``{root}/{i}`` — a frame at the walker's position, turned to its heading; its children move with
  it for free: the body disc (a cylinder of the walker's radius), the heading marker (an arrow on
  the floor), the personal-space security ellipse outline (a along the heading, README §Walkers
  with habits) and a label naming the walker and its habit;
- ``{root}/{i}_predicted`` — the outline of the zone the Intelligent Space presents to the robot
  when it predicts (the predicted-path ellipse, README §Walkers with habits), in room coordinates;
  hidden when there is none.

Colours are by habit (:data:`HABIT_COLORS`). :meth:`build` (re)creates the nodes for a tuple of
walkers; :meth:`update` moves them. Neither takes a lock: the owner calls them holding its own
node lock and inside ``target.atomic()``, in the same batch as the robot. A non-finite position or
heading hides that walker (no NaN reaches the browser).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import viser

from ispace_viz.app.draw import meshes
from ispace_viz.app.draw.colors import HABIT_COLORS
from ispace_viz.app.draw.target import Target
from ispace_viz.core.geometry.ellipse import SecurityEllipse
from ispace_viz.core.walkers import walker_zone
from ispace_viz.core.world import WalkerConfig

Array = np.ndarray

#: Height of a walker's body cylinder, m (the obstacles are 0.4 m; a person reads taller).
BODY_HEIGHT_M = 0.9
#: Heights of the floor outlines, m (the static zones' outlines are at 0.03).
ELLIPSE_Z_M = 0.035
PREDICTED_Z_M = 0.045


def habit_color(habit: str) -> tuple[int, int, int]:
    return HABIT_COLORS.get(habit, (120, 120, 120))


def heading_arrow(radius: float, z: float = 0.05) -> Array:
    """The heading marker in the walker's frame (+x forward): a floor arrow from the body's edge, (3, 2, 3)."""
    r = float(radius)
    tip = r + 0.3
    seg = np.full((3, 2, 3), z, np.float32)
    seg[0, 0, :2], seg[0, 1, :2] = (r, 0.0), (tip, 0.0)
    seg[1, 0, :2], seg[1, 1, :2] = (tip, 0.0), (tip - 0.12, 0.08)
    seg[2, 0, :2], seg[2, 1, :2] = (tip, 0.0), (tip - 0.12, -0.08)
    return seg


def local_ellipse(w: WalkerConfig) -> Array:
    """The walker's security ellipse in its own frame (a along +x) as outline segments."""
    return meshes.ellipse_outline_segments(walker_zone((0.0, 0.0), 0.0, w.axes, w.radius), ELLIPSE_Z_M, 64)


def label_text(i: int, habit: str, guess: str | None = None) -> str:
    text = f"walker {i} · {habit}"
    return text if guess is None else f"{text} (space's guess: {guess})"


@dataclass
class _One:
    frame: viser.FrameHandle
    body: viser.MeshHandle
    ellipse: viser.LineSegmentsHandle
    arrow: viser.LineSegmentsHandle
    label: viser.LabelHandle
    predicted: viser.LineSegmentsHandle
    habit: str
    shown_zone: SecurityEllipse | None = None


class WalkerNodes:
    """The nodes of one scene's walkers (see the module docstring).

    Args:
        target: where the nodes go.
        root: scene-tree path of the walkers' nodes.
    """

    def __init__(self, target: Target, root: str = "/live/walkers") -> None:
        self.target = target
        self.root = root
        self.walkers: tuple[WalkerConfig, ...] = ()
        self._nodes: list[_One] = []
        self._visible = True
        self._predicted_visible = True

    def __len__(self) -> int:
        return len(self._nodes)

    def build(self, walkers: Sequence[WalkerConfig]) -> None:
        """(Re)create the nodes of these walkers at their starts (none for an empty tuple)."""
        self.remove()
        sc = self.target.scene
        self.walkers = tuple(walkers)
        for i, w in enumerate(self.walkers):
            color = habit_color(w.habit)
            to_goal = math.atan2(w.goal[1] - w.start[1], w.goal[0] - w.start[0])
            p = f"{self.root}/{i}"
            frame = sc.add_frame(p, show_axes=False, position=(*w.start, 0.0), wxyz=meshes.yaw_wxyz(to_goal),
                                 visible=self._visible)
            body = sc.add_cylinder(f"{p}/body", radius=w.radius, height=BODY_HEIGHT_M, color=color,
                                   position=(0.0, 0.0, 0.5 * BODY_HEIGHT_M), cast_shadow=False)
            ellipse = sc.add_line_segments(f"{p}/ellipse", local_ellipse(w), color, thickness=2.5,
                                           thickness_units="screen")
            arrow = sc.add_line_segments(f"{p}/heading", heading_arrow(w.radius), (30, 30, 30), thickness=3.0,
                                         thickness_units="screen")
            label = sc.add_label(f"{p}/label", label_text(i, w.habit), position=(0.0, 0.0, BODY_HEIGHT_M + 0.15),
                                 anchor="bottom-center", font_screen_scale=0.8)
            predicted = sc.add_line_segments(f"{self.root}/{i}_predicted", np.full((1, 2, 3), -1.0, np.float32),
                                             color, thickness=1.5, thickness_units="screen", visible=False)
            self._nodes.append(_One(frame, body, ellipse, arrow, label, predicted, w.habit))

    def remove(self) -> None:
        for n in self._nodes:
            for h in (n.frame, n.predicted):
                h.remove()
        self._nodes = []
        self.walkers = ()

    def update(self, pos: Array, heading: Array, predicted: Sequence[SecurityEllipse] | None = None,
               habits: Sequence[str] | None = None, guesses: Sequence[str | None] | None = None) -> None:
        """Move the walkers: positions (W, 2), headings (W,) rad; the predicted zones (one per walker,
        None: no prediction shown); habits / the space's guesses change colours and labels."""
        pos = np.asarray(pos, dtype=float).reshape(-1, 2)
        heading = np.asarray(heading, dtype=float).reshape(-1)
        for i, n in enumerate(self._nodes[: len(pos)]):
            x, y, h = float(pos[i, 0]), float(pos[i, 1]), float(heading[i])
            ok = math.isfinite(x) and math.isfinite(y) and math.isfinite(h)
            if ok:
                n.frame.position = (x, y, 0.0)
                n.frame.wxyz = meshes.yaw_wxyz(h)
            n.frame.visible = self._visible and ok
            if habits is not None and i < len(habits) and habits[i] != n.habit:
                n.habit = str(habits[i])
                color = habit_color(n.habit)
                n.body.color = color
                n.ellipse.colors = np.broadcast_to(np.array(color, np.uint8), n.ellipse.colors.shape).copy()
                n.predicted.colors = np.broadcast_to(np.array(color, np.uint8), n.predicted.colors.shape).copy()
            if habits is not None or guesses is not None:
                g = guesses[i] if guesses is not None and i < len(guesses) else None
                text = label_text(i, n.habit, g)
                if n.label.text != text:
                    n.label.text = text
            zone = predicted[i] if predicted is not None and i < len(predicted) else None
            shown = zone is not None and ok and _finite_zone(zone)
            if shown and zone != n.shown_zone:
                n.predicted.points = meshes.ellipse_outline_segments(zone, PREDICTED_Z_M, 64)
                n.shown_zone = zone
            want = shown and self._visible and self._predicted_visible
            if n.predicted.visible != want:
                n.predicted.visible = want

    def set_visible(self, visible: bool, predicted: bool | None = None) -> None:
        """Show/hide every walker node (and, if given, the predicted zones alone)."""
        self._visible = bool(visible)
        if predicted is not None:
            self._predicted_visible = bool(predicted)
        for n in self._nodes:
            n.frame.visible = self._visible
            if not (self._visible and self._predicted_visible):
                n.predicted.visible = False


def _finite_zone(z: SecurityEllipse) -> bool:
    return all(math.isfinite(v) for v in (z.center[0], z.center[1], z.a, z.b, z.angle))


__all__ = ["BODY_HEIGHT_M", "HABIT_COLORS", "WalkerNodes", "habit_color", "heading_arrow", "label_text",
           "local_ellipse"]
