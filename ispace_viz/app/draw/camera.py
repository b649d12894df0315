"""Camera poses: the sandbox's default framing and view from above, and the framing of rooms side by side.

Every pose aims a little right of the room's centre, because the GUI panel covers the right of
the viewport. Positions and look-at points are world metres (z up). The poses are pure;
:func:`frame_camera` and :func:`fit_cameras` point a target's camera(s).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from ispace_viz.app.draw.legend import legends_far_edge_m
from ispace_viz.app.draw.target import Target
from ispace_viz.core.world import Scene

#: viser's default vertical field of view, rad (used when the browser has not reported its own).
DEFAULT_FOV = math.radians(75.0)
DEFAULT_ASPECT = 1.6


def front_view(room: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """(position, look_at) of the default view: from the front, above, at an angle — the room, and
    nearer the camera the layers legend lying in front of it."""
    W, D = room
    look = np.array([W / 2 + 0.15 * W, D / 2 - 0.08 * D - 0.03 * W, 0.0])
    pos = look + np.array([0.0, -0.9 * D - 0.1 * W, 0.7 * max(W, D) + 1.0])
    return pos, look


def top_view(room: tuple[float, float], fov: float = DEFAULT_FOV,
             aspect: float = DEFAULT_ASPECT) -> tuple[np.ndarray, np.ndarray]:
    """(position, look_at) straight above the room, high enough that the floor with its metre ticks
    and the legend in front of it fills the free part of the viewport (at most 85% of its height,
    55% of its width). A 1% tilt towards −y keeps +z "up" well defined for the orbit controls
    afterwards."""
    W, D = room
    fov = fov if math.isfinite(fov) and 0.1 < fov < 3.0 else DEFAULT_FOV
    aspect = aspect if math.isfinite(aspect) and 0.2 < aspect < 5.0 else DEFAULT_ASPECT
    half = math.tan(fov / 2)
    y0 = legends_far_edge_m(room)
    x0 = -0.7  # the left wall's tick labels
    depth, width = D - y0, W - x0
    height = max(depth / 0.85, width / (0.55 * aspect)) / (2 * half)
    visible_w = 2 * height * half * aspect
    # the framed box's centre at 30% of the viewport's width (the GUI panel covers the right)
    look = np.array([(x0 + W) / 2 + 0.2 * visible_w, (y0 + D) / 2, 0.0])
    return look + np.array([0.0, -0.01 * height, height]), look


def camera_shape(cam: Any) -> tuple[float, float]:
    """(vertical fov rad, aspect) a browser reported for its camera (defaults before it has)."""
    try:
        return float(cam.fov), float(cam.aspect)
    except (AssertionError, AttributeError, TypeError, ValueError):
        return DEFAULT_FOV, DEFAULT_ASPECT


def look_from_above(cameras: Iterable[Any], room: tuple[float, float]) -> None:
    """Put each camera (viser camera handles) straight above the room (:func:`top_view`)."""
    for cam in cameras:
        pos, look = top_view(room, *camera_shape(cam))
        cam.position, cam.look_at = tuple(pos), tuple(look)  # position first: viser keeps look_at


def look_from_front(cameras: Iterable[Any], room: tuple[float, float]) -> None:
    """Put each camera back at the default view (:func:`front_view`)."""
    pos, look = front_view(room)
    for cam in cameras:
        cam.position, cam.look_at = tuple(pos), tuple(look)


def frame_camera(target: Target, scene: Scene) -> None:
    """Look at the room from the front, above, at an angle (also for clients already open)."""
    pos, look = front_view(scene.room)
    target.set_camera(pos, look)


def fit_cameras(target: Target, lo: np.ndarray, hi: np.ndarray) -> None:
    """Point the target's camera(s) (shared: also new clients') at the box lo..hi (world m) of rooms
    side by side."""
    c = (lo + hi) / 2
    span = float(max(hi[0] - lo[0], 2.0 * (hi[1] - lo[1])))
    # Aim a little right of the centre: the GUI panel covers the right of the viewport.
    c = c + np.array([0.17 * (hi[0] - lo[0]), 0.0, 0.0])
    eye = c + np.array([0.0, -0.3 * span, 0.62 * span])
    target.set_camera(eye, c)
