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
import viser

from ispace_viz.app.draw.legend import legends_far_edge_m
from ispace_viz.app.draw.target import Target
from ispace_viz.core.world import Scene

#: viser's default vertical field of view, rad (used when the browser has not reported its own).
DEFAULT_FOV = math.radians(75.0)
DEFAULT_ASPECT = 1.6
#: Share of the viewport's width left of the GUI panel at 1280 px (the panel is ~330 px wide).
FREE_WIDTH = 0.7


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


def _project(points: np.ndarray, pos: np.ndarray, look: np.ndarray, fov: float, aspect: float) -> np.ndarray:
    """(N, 2) normalised screen coordinates (−1…1, x right, y up) of world points (N, 3) seen by a
    pinhole camera at ``pos`` looking at ``look`` with +z up."""
    f = look - pos
    f = f / np.linalg.norm(f)
    r = np.cross(f, [0.0, 0.0, 1.0])
    r = r / np.linalg.norm(r)
    u = np.cross(r, f)
    d = points - pos
    z = d @ f
    half = math.tan(fov / 2)
    return np.stack([(d @ r) / (z * half * aspect), (d @ u) / (z * half)], -1)


def box_view(lo: np.ndarray, hi: np.ndarray, fov: float = DEFAULT_FOV, aspect: float = DEFAULT_ASPECT,
             tilt_deg: float = 28.0) -> tuple[np.ndarray, np.ndarray]:
    """(position, look_at) looking down at the floor box lo..hi (world m) from the front, tilted
    ``tilt_deg`` from the vertical, as near as lets the box's picture fill the viewport's free
    width (the left :data:`FREE_WIDTH` of it: the GUI panel covers the right) and at most 85% of
    its height. The box's corners are projected and the distance and aim corrected until they fit
    (a perspective view's near edge is wider than its far one)."""
    fov = fov if math.isfinite(fov) and 0.1 < fov < 3.0 else DEFAULT_FOV
    aspect = aspect if math.isfinite(aspect) and 0.2 < aspect < 5.0 else DEFAULT_ASPECT
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    corners = np.array([[x, y, 0.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])])
    t = math.radians(tilt_deg)
    back = np.array([0.0, -math.sin(t), math.cos(t)])
    half = math.tan(fov / 2)
    look = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.0])
    dist = max(hi[0] - lo[0], hi[1] - lo[1], 1e-3) / (2 * half * FREE_WIDTH)
    x_lo, x_hi = -0.96, 2 * FREE_WIDTH - 1.0 - 0.02  # the free part, with a small margin
    for _ in range(24):
        p = _project(corners, look + dist * back, look, fov, aspect)
        (a, c), (b, d) = p.min(0), p.max(0)
        dist *= max((b - a) / (x_hi - x_lo), (d - c) / 1.7)
        # aim so the picture's centre sits in the free part's centre (screen offsets → world metres)
        look = look + np.array([((a + b) / 2 - (x_lo + x_hi) / 2) * dist * half * aspect,
                                ((c + d) / 2) * dist * half / math.cos(t), 0.0])
    return look + dist * back, look


def fit_cameras(target: Target, lo: np.ndarray, hi: np.ndarray) -> None:
    """Point the target's camera(s) (shared: also new clients') at the box lo..hi (world m) of rooms
    side by side, using the view's width (:func:`box_view` with each browser's own fov and aspect)."""
    for cam in target.cameras():
        pos, look = box_view(lo, hi, *camera_shape(cam))
        cam.position, cam.look_at = tuple(pos), tuple(look)  # position first: viser keeps look_at
        if isinstance(cam, viser.CameraHandle):
            cam.up_direction = (0.0, 0.0, 1.0)
        else:
            cam.up = (0.0, 0.0, 1.0)
