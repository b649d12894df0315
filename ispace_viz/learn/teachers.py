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
- ``keep-right`` / ``keep-left`` — the traffic styles of §3.1: "keep close to the obstacles on
  the right side while staying far from the objects on the left side" (keep-left: the mirror).
  Each obstacle — a zone or a room wall — is weighed by the side of the goal direction it lies on,
  c_k = e_g × (−n_k) (> 0: on the left). On the kept side it gets a short-range push whose
  tangential part circulates so that the obstacle stays on that side (clockwise, −τ_k, for
  keep-right; anticlockwise, +τ_k, for keep-left); on the other side a long-range ``far`` push.
  The blend r_k = (1 ∓ tanh(3 c_k))/2 is smooth, so an obstacle dead ahead is turned round on the
  kept side. :func:`traffic_push` is that rule, used for zones and walls alike.

On a zone's own boundary its push alone gives y·n_k ≥ κ − 1 > 0 for ``far`` (κ = 1.6) and for
``keep-right`` / ``keep-left`` (κ ≥ 2: 2.5 on the kept side, 2.0 on the other; the margin absorbs
the other side's long-range push of a neighbouring zone, and the walls' terms are small there in
the shipped scenes), and ``close`` holds d* > 0 by its pull onto the
offset curve: a test checks that no teacher run on paper_fig9 enters a zone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ispace_viz.core.geometry.ellipse import EllipseArrays, signed_distances
from ispace_viz.core.world import Scene
from ispace_viz.learn.rollout import Controller, sliding_controller, steer_to

Array = np.ndarray

#: Every teacher, in the order the CLI, the GUI and the tables list them (the one list).
TEACHERS = ("sliding", "far", "close", "keep-right", "keep-left")
#: The guiding styles (every teacher but the sliding-mode controller).
STYLES = TEACHERS[1:]
#: Kept side of each traffic style: +1 keeps obstacles on the right, −1 on the left.
TRAFFIC_HAND = {"keep-right": 1.0, "keep-left": -1.0}


@dataclass(frozen=True)
class StyleParams:
    """Constants of the guiding styles (m, dimensionless gains)."""

    far_gain: float = 1.6
    far_range_m: float = 1.0
    close_distance_m: float = 0.2
    close_range_m: float = 0.9
    close_pull: float = 4.0
    near_gain: float = 2.5
    near_range_m: float = 0.3
    near_swirl: float = 1.5
    other_gain: float = 2.0
    other_range_m: float = 1.2
    wall_gain: float = 1.5
    wall_range_m: float = 0.3
    wall_far_range_m: float = 0.6


def _unit(v: Array) -> Array:
    n = np.hypot(v[..., 0], v[..., 1])
    return v / np.where(n > 1e-12, n, 1.0)[..., None]


#: The room walls' normals into the room (x = 0, x = W, y = 0, y = D).
_WALL_NORMALS = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
_WALL_NORMALS.flags.writeable = False


def _perp(n: Array) -> Array:
    """n turned by +90° (anticlockwise)."""
    out = np.empty(np.shape(n))
    np.negative(n[..., 1], out=out[..., 0])
    out[..., 1] = n[..., 0]
    return out


def _smoothstep(u: Array) -> Array:
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def traffic_push(d: Array, n: Array, eg: Array, hand: float, near_gain: float, near_range_m: float, swirl: float,
                 far_gain: float, far_range_m: float, kept: Array | None = None) -> Array:
    """The traffic rule of §3.1 (keep-right: hand = +1, keep-left: −1) summed over obstacles, (N, 2).

    Args:
        d: distances to the obstacles (N, K), m (clipped at 0).
        n: their outward normals at the robot (N, K, 2) (for a wall: its inward normal).
        eg: unit goal directions (N, 2).
        hand: the kept side: +1 right, −1 left.
        near_gain, near_range_m, swirl: push on the kept side, κ e^{−d/ℓ} (n − hand·swirl·τ).
        far_gain, far_range_m: push on the other side, κ e^{−d/ℓ} (n + s τ), s = tanh(3 τ·e_g).
        kept: optional share (N, K) of each obstacle's kept-side term, overriding the side blend
            (1: passed on the kept side wherever it is — an oncoming walker, by habit).
    """
    tau = _perp(n)
    dpos = np.maximum(d, 0.0)
    # c > 0: the obstacle (at −n from the robot) lies on the left of the goal direction.
    c = -(eg[:, None, 0] * n[..., 1] - eg[:, None, 1] * n[..., 0])
    if kept is None:
        kept = 0.5 * (1.0 - hand * np.tanh(3.0 * c))
    near = near_gain * np.exp(-dpos / near_range_m)
    far = far_gain * np.exp(-dpos / far_range_m)
    s = np.tanh(3.0 * np.einsum("nkc,nc->nk", tau, eg))
    kept_side = (kept * near)[..., None] * (n - hand * swirl * tau)
    other_side = ((1.0 - kept) * far)[..., None] * (n + s[..., None] * tau)
    return (kept_side + other_side).sum(axis=1)


class GuidingStyle:
    """A basic guiding style (paper Fig 3) as a direction field of a scene."""

    def __init__(self, name: str, scene: Scene, params: StyleParams | None = None) -> None:
        if name not in STYLES:
            raise ValueError(f"unknown guiding style {name!r} (expected one of {', '.join(STYLES)})")
        self.name = name
        self.scene = scene
        self.params = params or StyleParams()
        self._ells = EllipseArrays.of(scene.obstacles) if scene.obstacles else None

    def _walls(self, p: Array, eg: Array) -> Array:
        """The room walls' push (N, 2): a short-range push, or the traffic rule for keep-right/left."""
        sp = self.params
        W, D = self.scene.room
        d = np.empty((len(p), 4))  # to the walls x = 0, x = W, y = 0, y = D
        d[:, 0], d[:, 2] = p[:, 0], p[:, 1]
        np.subtract(W, p[:, 0], out=d[:, 1])
        np.subtract(D, p[:, 1], out=d[:, 3])
        n = _WALL_NORMALS
        if self.name in TRAFFIC_HAND:
            nn = np.broadcast_to(n, (p.shape[0], 4, 2))
            return traffic_push(d, nn, eg, TRAFFIC_HAND[self.name], sp.wall_gain, sp.wall_range_m, sp.near_swirl,
                                sp.wall_gain, sp.wall_far_range_m)
        return (sp.wall_gain * np.exp(-np.maximum(d, 0.0) / sp.wall_range_m)) @ n

    def vectors(self, points: Array, goals: Array | None = None, agents: tuple[Array, Array] | None = None,
                agent_params: StyleParams | None = None) -> Array:
        """Unit desired directions (N, 2) at world points (N, 2).

        Args:
            points: (N, 2) world points.
            goals: optional (N, 2) goal of each point (walkers have their own); default the scene's.
            agents: optional moving agents seen from each point (other walkers, the robot):
                distances to their zones (N, M), m, and outward normals (N, M, 2). Each style
                treats them as zones, except that the traffic styles pass a moving agent on the
                side opposite the one they keep obstacles on (§3.1: keep-right keeps walls on its
                right and oncoming people on its left), and by habit: on that side wherever the
                agent is (no side blend).
            agent_params: constants for the agents' terms (default: the style's own).
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        sp = self.params
        eg = _unit((np.asarray(self.scene.goal) if goals is None else np.asarray(goals, dtype=float)) - p)
        y = eg + self._walls(p, eg)
        if agents is not None and agents[0].shape[1] == 0:
            agents = None
        if self._ells is None and agents is None:
            return _unit(y)
        d, n = signed_distances(p, self._ells) if self._ells is not None else (np.zeros((len(p), 0)),
                                                                               np.zeros((len(p), 0, 2)))
        if agents is not None and self.name in TRAFFIC_HAND:
            ap = agent_params or sp
            y = y + traffic_push(agents[0], agents[1], eg, -TRAFFIC_HAND[self.name], ap.near_gain, ap.near_range_m,
                                 ap.near_swirl, ap.other_gain, ap.other_range_m, kept=np.ones(agents[0].shape))
        elif agents is not None:
            d, n = np.concatenate([d, agents[0]], axis=1), np.concatenate([n, agents[1]], axis=1)
        tau = _perp(n)
        dpos = np.maximum(d, 0.0)
        if self.name == "far":
            s = np.tanh(3.0 * np.einsum("nkc,nc->nk", tau, eg))
            w = sp.far_gain * np.exp(-dpos / sp.far_range_m)
            y = y + np.einsum("nk,nkc->nc", w, n + s[..., None] * tau)
        elif self.name in TRAFFIC_HAND:
            y = y + traffic_push(d, n, eg, TRAFFIC_HAND[self.name], sp.near_gain, sp.near_range_m, sp.near_swirl,
                                 sp.other_gain, sp.other_range_m)
        elif d.shape[1]:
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


def passing_sides(xy: Array, scene: Scene, near_m: float = 0.8) -> tuple[int, int]:
    """(steps with the nearest zone on the right, on the left) of a traced path (T, 2).

    Only steps within near_m of a zone count. The motion direction is the path's own (central
    difference of the positions, so a reversing robot is judged by where it goes); the side is the
    sign of the cross product of that direction with the vector to the zone's nearest point.
    """
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if not scene.obstacles or len(xy) < 3:
        return 0, 0
    motion = xy[2:] - xy[:-2]
    p = xy[1:-1]
    d, n = signed_distances(p, EllipseArrays.of(scene.obstacles))
    k = np.argmin(d, axis=1)
    rows = np.arange(len(k))
    to_zone = -n[rows, k]
    cross = motion[:, 0] * to_zone[:, 1] - motion[:, 1] * to_zone[:, 0]
    moving = np.hypot(motion[:, 0], motion[:, 1]) > 1e-9
    near = (d[rows, k] < near_m) & moving
    return int(np.count_nonzero(near & (cross < 0))), int(np.count_nonzero(near & (cross > 0)))


def teacher_controller(scene: Scene, name: str, fd_step_m: float = 0.02, field=None) -> Controller:
    """The controller of a teacher: the core's sliding-mode law ("sliding") or a guiding style
    followed with the same steering law (S by central differences of step fd_step_m)."""
    if name == "sliding":
        return sliding_controller(scene, field)
    return steer_to(scene, GuidingStyle(name, scene).direction, fd_step_m)
