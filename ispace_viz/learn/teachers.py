"""Teachers: the sliding-mode controller and the paper's basic guiding styles (Fig 3).

Each style is a direction field over the floor, followed by the same tricycle with the same
steering law as the sliding-mode robot (:func:`ispace_viz.learn.rollout.steer_to`). With e_g the
unit goal direction, d_k / n_k the distance to / outward normal of security zone k, τ_k = n_k
turned by +90° (anticlockwise round the zone) and wall distances / inward normals d_w / n_w:

- ``far`` — *as far as possible* from obstacles: a long-range push
  y = e_g + Σ_k κ e^{−d_k/ℓ}(n_k + s_k τ_k) + walls, ℓ = 1 m, turning round each zone towards the
  goal side (s_k = tanh(3 τ_k·e_g)).
- ``close`` — *as close as possible*, wall following at a distance d*: where a zone blocks the
  goal, ride its contour at d* (tangent τ plus a proportional pull onto the offset curve), then
  leave for the goal once it no longer blocks.
- ``keep-right`` — an *asymmetric potential*: a short-range push whose tangential part always
  circulates anticlockwise (s_k = +1), so every zone is passed keeping it on the robot's left.

On a zone's own boundary its push alone gives y·n_k ≥ κ − 1 > 0 for ``far`` and ``keep-right``
(κ = 1.6, 1.5; other zones' and the walls' terms are small there in the shipped scenes), and
``close`` holds d* > 0 by its pull onto the offset curve: a test checks that no teacher run on
paper_fig9 enters a zone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ispace_viz.core.geometry import EllipseArrays, signed_distances
from ispace_viz.core.world import Scene
from ispace_viz.learn.rollout import Controller, sliding_controller, steer_to

Array = np.ndarray

TEACHERS = ("sliding", "far", "close", "keep-right")


@dataclass(frozen=True)
class StyleParams:
    """Constants of the guiding styles (m, dimensionless gains)."""

    far_gain: float = 1.6
    far_range_m: float = 1.0
    close_distance_m: float = 0.2
    close_range_m: float = 0.9
    close_pull: float = 4.0
    right_gain: float = 1.5
    right_range_m: float = 0.45
    right_swirl: float = 1.5
    wall_gain: float = 1.5
    wall_range_m: float = 0.3


def _unit(v: Array) -> Array:
    n = np.hypot(v[..., 0], v[..., 1])
    return v / np.where(n > 1e-12, n, 1.0)[..., None]


def _perp(n: Array) -> Array:
    """n turned by +90° (anticlockwise)."""
    return np.stack([-n[..., 1], n[..., 0]], -1)


def _smoothstep(u: Array) -> Array:
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


class GuidingStyle:
    """A basic guiding style (paper Fig 3) as a direction field of a scene."""

    def __init__(self, name: str, scene: Scene, params: StyleParams | None = None) -> None:
        if name not in TEACHERS or name == "sliding":
            raise ValueError(f"unknown guiding style {name!r} (expected far, close or keep-right)")
        self.name = name
        self.scene = scene
        self.params = params or StyleParams()
        self._ells = EllipseArrays.of(scene.obstacles) if scene.obstacles else None

    def _walls(self, p: Array, gain: float, range_m: float) -> Array:
        W, D = self.scene.room
        d = np.stack([p[:, 0], W - p[:, 0], p[:, 1], D - p[:, 1]], -1)
        n = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
        return (gain * np.exp(-np.maximum(d, 0.0) / range_m)) @ n

    def vectors(self, points: Array) -> Array:
        """Unit desired directions (N, 2) at world points (N, 2)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        sp = self.params
        eg = _unit(np.asarray(self.scene.goal) - p)
        y = eg + self._walls(p, sp.wall_gain, sp.wall_range_m)
        if self._ells is None:
            return _unit(y)
        d, n = signed_distances(p, self._ells)  # (N, K), (N, K, 2)
        tau = _perp(n)
        dpos = np.maximum(d, 0.0)
        if self.name == "far":
            s = np.tanh(3.0 * np.einsum("nkc,nc->nk", tau, eg))
            w = sp.far_gain * np.exp(-dpos / sp.far_range_m)
            y = y + np.einsum("nk,nkc->nc", w, n + s[..., None] * tau)
        elif self.name == "keep-right":
            w = sp.right_gain * np.exp(-dpos / sp.right_range_m)
            y = y + np.einsum("nk,nkc->nc", w, n + sp.right_swirl * tau)
        else:
            y = self._close(p, eg, y, d, n, tau)
        return _unit(y)

    def _close(self, p: Array, eg: Array, y: Array, d: Array, n: Array, tau: Array) -> Array:
        sp = self.params
        # Closest zones dominate (soft-min over zones, 0.1 m temperature).
        soft = np.exp(-(d - d.min(axis=1, keepdims=True)) / 0.1)
        soft /= soft.sum(axis=1, keepdims=True)
        blocks = _smoothstep((0.3 - np.einsum("nkc,nc->nk", n, eg)) / 0.6)
        near = _smoothstep((sp.close_range_m - d) / (sp.close_range_m - sp.close_distance_m))
        w = soft * blocks * near  # (N, K), Σ_k ≤ 1
        side = np.tanh(5.0 * np.einsum("nkc,nc->nk", tau, eg))
        side = np.where(np.abs(side) < 1e-3, 1.0, side)
        pull = np.clip(sp.close_pull * (sp.close_distance_m - d), -1.5, 1.5)
        follow = side[..., None] * tau + pull[..., None] * n
        y_follow = np.einsum("nk,nkc->nc", w, _unit(follow))
        return (1.0 - w.sum(axis=1))[:, None] * y + y_follow

    def direction(self, points: Array) -> Array:
        """Desired headings (N,) rad in the world frame."""
        v = self.vectors(points)
        return np.arctan2(v[:, 1], v[:, 0])


def teacher_controller(scene: Scene, name: str, fd_step_m: float = 0.02, field=None) -> Controller:
    """The controller of a teacher: the core's sliding-mode law ("sliding") or a guiding style
    followed with the same steering law (S by central differences of step fd_step_m)."""
    if name == "sliding":
        return sliding_controller(scene, field)
    return steer_to(scene, GuidingStyle(name, scene).direction, fd_step_m)
