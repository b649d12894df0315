"""How the Intelligent Space predicts a walker's path (README §Walkers with habits).

A *predictor* maps walkers' positions, goals and the agents around them to unit walking directions;
:func:`predict_paths` rolls it forward over the horizon at each walker's speed, every
:data:`PREDICT_DT_S` (the space's tracking period), all walkers of all worlds at once, with the
other agents (the robot) extrapolated at constant velocity. Two predictors:

- :func:`traffic_rule_predictor` — the default rule: every walker keeps right (the ``keep-right``
  style, paper §3.1);
- :class:`HabitModel` — a VFB model (eq 3–6) learned from that walker's traced motion
  (:mod:`ispace_viz.learn.habits`). Its scan has two channels of Z lines each, both in the
  goal-aligned frame: the static map (obstacle bodies and walls, :func:`~ispace_viz.learn.scan.range_scan`)
  and the tracked moving agents' bodies (the space knows which objects move). A model seeing both
  alike could not learn the traffic rule, which passes walls and oncoming people on opposite sides.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ispace_viz.core.walkers import path_zone, ray_disc_distance
from ispace_viz.core.world import Scene
from ispace_viz.learn.fuzzy import memberships
from ispace_viz.learn.models import VFB, rotate
from ispace_viz.learn.scan import range_scan, scan_angles
from ispace_viz.learn.walkers import (
    AGENT_MARGIN_M,
    WALKER_GOAL_TOLERANCE_M,
    agent_view,
    habit_styles,
    habit_vectors,
)

Array = np.ndarray

#: The space's tracking and prediction period, s.
PREDICT_DT_S = 0.1


@dataclass
class AgentsAt:
    """Who is where at one instant, for N query points (walkers): the agents (M) and the walkers' own ids.

    Attributes:
        pos, radius, world: (M, 2), (M,), (M,) every agent (walkers first, then others); or
            per query point, (N, M, 2), (N, M), unused: point n sees exactly its own agents (an
            observed situation, each at its own time).
        own_index: (N,) the query walker's own index among the agents (−1: none).
        own_world: (N,) the query walker's world.
        own_radius: (N,) its body radius.
    """

    pos: Array
    radius: Array
    world: Array
    own_index: Array
    own_world: Array
    own_radius: Array

    def view(self, points: Array) -> tuple[Array, Array]:
        """Distances (N, M) to the agents' comfort discs and outward normals (N, M, 2)."""
        if self.pos.ndim == 3:
            p = np.asarray(points, dtype=float).reshape(-1, 1, 2)
            rel = p - self.pos
            r = np.hypot(rel[..., 0], rel[..., 1])
            n = rel / np.where(r > 1e-12, r, 1.0)[..., None]
            return r - self.radius - self.own_radius[:, None] - AGENT_MARGIN_M, n
        return agent_view(points, self.own_radius, self.own_world, self.own_index, self.pos, self.radius, self.world)

    def seen(self) -> Array:
        """(N|1, M) True where query walker n sees agent m (same world, not itself)."""
        if self.pos.ndim == 3:
            return np.ones(self.radius.shape, bool)
        same = self.world[None, :] == self.own_world[:, None]
        return same & (np.arange(len(self.pos))[None, :] != self.own_index[:, None])


#: points (N, 2), goals (N, 2), agents → unit directions (N, 2).
Predictor = Callable[[Array, Array, AgentsAt], Array]


def traffic_rule_predictor(scene: Scene) -> Predictor:
    """The default traffic rule: every walker keeps right (the ``keep-right`` style with agents)."""
    styles = habit_styles(scene, ("keep-right",))

    def predict(points: Array, goals: Array, agents: AgentsAt) -> Array:
        return habit_vectors(styles, ["keep-right"] * len(points), points, goals, _view(agents, points))

    return predict


def _view(agents: AgentsAt, points: Array) -> tuple[Array, Array]:
    """``agents.view(points)``, without measuring anything when there is nobody to see."""
    if len(agents.pos) == 0 or agents.pos.shape[-2:] == (0, 2):
        n = len(points)
        return np.zeros((n, 0)), np.zeros((n, 0, 2))
    return agents.view(points)


def style_predictor(scene: Scene, style: str) -> Predictor:
    """Any guiding style as a predictor (the observation phase compares the learned model to each)."""
    styles = habit_styles(scene, (style,))

    def predict(points: Array, goals: Array, agents: AgentsAt) -> Array:
        return habit_vectors(styles, [style] * len(points), points, goals, _view(agents, points))

    return predict


def agent_scan(points: Array, frame: Array, centers: Array, radii: Array, seen: Array, Z: int, r_max: float) -> Array:
    """Goal-frame scan (N, Z) of moving agents' bodies, clipped to r_max.

    ``centers`` (N|1, M, 2), ``radii`` (N|1, M) and ``seen`` (N|1, M): each point may see its own
    agents (an observation sample sees the agents where they were at its own time).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    ang = frame[:, None] + scan_angles(Z)[None, :]
    dirs = np.stack([np.cos(ang), np.sin(ang)], -1)
    origins = np.broadcast_to(p[:, None, :], dirs.shape)
    t = ray_disc_distance(origins, dirs, np.asarray(centers)[:, None], np.asarray(radii)[:, None])  # (N, Z, M)
    t = np.where(np.asarray(seen)[:, None, :], t, np.inf)
    return np.minimum(t.min(axis=-1, initial=np.inf), r_max)


def two_channel_scan(points: Array, goals: Array, scene: Scene, agents: AgentsAt, Z: int, r_max: float
                     ) -> tuple[Array, Array]:
    """Goal-frame scans (N, 2Z) — static map lines then agent lines — and the frame angles (N,)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    frame = np.arctan2(goals[:, 1] - p[:, 1], goals[:, 0] - p[:, 0])
    static = range_scan(np.column_stack([p, frame]), scene, Z, r_max)
    per_point = agents.pos.ndim == 3
    moving = agent_scan(p, frame, agents.pos if per_point else agents.pos[None],
                        agents.radius if per_point else agents.radius[None], agents.seen(), Z, r_max)
    return np.concatenate([static, moving], axis=1), frame


@dataclass
class HabitModel:
    """A walker's learned habit: VFB over the two-channel scan (2Z lines, J sets each).

    Attributes:
        vfb: the fitted model (its Z is 2 × :attr:`Z`).
        Z: lines per channel.
        scene: the static map the space scans.
    """

    vfb: VFB
    Z: int
    scene: Scene

    def vectors(self, points: Array, goals: Array, agents: AgentsAt) -> Array:
        """Unit walking directions (N, 2) in the world frame."""
        scans, frame = two_channel_scan(points, goals, self.scene, agents, self.Z, self.vfb.r_max)
        y = rotate(self.vfb.output(scans), frame)
        n = np.hypot(y[:, 0], y[:, 1])
        return y / np.where(n > 1e-12, n, 1.0)[:, None]

    __call__ = vectors


class HabitBank:
    """Many walkers' habit models as one predictor: walker i (its ``own_index`` among the agents,
    walkers first) uses model i. One scan and one membership evaluation for all of them."""

    def __init__(self, models: list[HabitModel]) -> None:
        if not models:
            raise ValueError("no habit models")
        m0 = models[0]
        if any((m.Z, m.vfb.J, m.vfb.r_max) != (m0.Z, m0.vfb.J, m0.vfb.r_max) for m in models):
            raise ValueError("habit models of one bank must share Z, J and r_max")
        self.models = list(models)
        self.scene, self.Z, self.r_max, self.cores = m0.scene, m0.Z, m0.vfb.r_max, m0.vfb.cores
        self.M = np.stack([m.vfb.line_vectors_of_sets() for m in models])  # (K, 2Z·J, 2)
        self.bg = np.array([m.vfb.params[0] for m in models])

    def __call__(self, points: Array, goals: Array, agents: AgentsAt) -> Array:
        scans, frame = two_channel_scan(points, goals, self.scene, agents, self.Z, self.r_max)
        k = np.asarray(agents.own_index)
        mu = memberships(scans, self.cores).reshape(len(scans), -1)
        y = np.einsum("nj,njc->nc", mu, self.M[k])
        y[:, 0] += self.bg[k]
        y = rotate(y, frame)
        n = np.hypot(y[:, 0], y[:, 1])
        return y / np.where(n > 1e-12, n, 1.0)[:, None]


def predict_paths(predictors: list[Predictor] | Predictor, pos: Array, goals: Array, speed: Array, radius: Array,
                  world: Array, arrived: Array, others_pos: Array, others_vel: Array, others_radius: Array,
                  others_world: Array, horizon_s: float, dt: float = PREDICT_DT_S) -> Array:
    """Predicted paths (W, T+1, 2) of W walkers over horizon_s, T = ⌈horizon/dt⌉ (row 0 = now).

    ``predictors`` is one predictor for every walker or one per walker (a learned model each).
    Walkers move together at their speeds (arrived ones stand); the others at constant velocity.
    """
    n = len(pos)
    steps = int(np.ceil(horizon_s / dt - 1e-9)) if horizon_s > 0 else 0
    out = np.zeros((n, steps + 1, 2))
    p = np.asarray(pos, dtype=float).copy()
    out[:, 0] = p
    if n == 0 or steps == 0:
        return out
    preds = predictors if isinstance(predictors, list) else [predictors] * n
    groups: dict[int, list[int]] = {}
    for i, f in enumerate(preds):
        groups.setdefault(id(f), []).append(i)
    op = np.asarray(others_pos, dtype=float).reshape(-1, 2).copy()
    all_radius = np.concatenate([radius, others_radius])
    all_world = np.concatenate([world, others_world])
    order = [(preds[g[0]], np.array(g), *_seen_columns(np.array(g), all_world)) for g in groups.values()]
    stand = np.asarray(arrived, dtype=bool).copy()
    ov = dt * np.asarray(others_vel, dtype=float).reshape(-1, 2)
    stride = speed[:, None] * dt
    for k in range(1, steps + 1):
        if stand.all():  # nobody walks on: the rest of every path is where it stands
            out[:, k:] = p[:, None]
            break
        agents_pos = np.concatenate([p, op])
        u = np.zeros((n, 2))
        for f, idx, cols, own in order:
            walking = ~stand[idx]  # a standing walker's direction is not used (it stays)
            rows, own_rows = idx[walking], own[walking]
            if rows.size:
                ag = AgentsAt(agents_pos[cols], all_radius[cols], all_world[cols], own_rows, world[rows], radius[rows])
                u[rows] = f(p[rows], goals[rows], ag)
        p = p + np.where(stand[:, None], 0.0, stride * u)
        gx, gy = goals[:, 0] - p[:, 0], goals[:, 1] - p[:, 1]
        stand |= np.hypot(gx, gy) <= WALKER_GOAL_TOLERANCE_M
        op = op + ov
        out[:, k] = p
    return out


def _seen_columns(idx: Array, all_world: Array) -> tuple[Array, Array]:
    """The agents (columns of walkers then others) some walker of idx can see (its world, not
    itself), and each walker's own column among them (−1: not among them). An agent nobody sees adds
    nothing to any prediction (its distance is :data:`~ispace_viz.learn.walkers._UNSEEN_M`): leaving
    it out gives the same directions."""
    m = np.arange(len(all_world))
    seen = (all_world[None, :] == all_world[idx][:, None]) & (m[None, :] != idx[:, None])
    cols = np.flatnonzero(seen.any(axis=0))
    where = np.full(len(all_world), -1)
    where[cols] = np.arange(len(cols))
    return cols, where[idx]


def predicted_zones(paths: Array, axes: Array, radius: Array, heading: Array) -> list:
    """One predicted-path zone per path (:func:`ispace_viz.core.walkers.path_zone`)."""
    return [path_zone(paths[i], tuple(axes[i]), float(radius[i]), float(heading[i])) for i in range(len(paths))]


__all__ = ["AgentsAt", "HabitBank", "HabitModel", "PREDICT_DT_S", "Predictor", "predict_paths",
           "predicted_zones", "style_predictor", "traffic_rule_predictor", "two_channel_scan"]
