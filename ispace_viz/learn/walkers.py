"""Walkers with habits (paper §2, Fig 3–4): people walking to their goals by a guiding style.

A walker follows the direction field of its habit — one of the paper's basic guiding styles
(:class:`~ispace_viz.learn.teachers.GuidingStyle`: far, close, keep-right, keep-left) with its own
goal — reacting to the room's walls, the static zones and the *moving agents* around it (the other
walkers and the robot, as discs of their bodies plus :data:`AGENT_MARGIN_M`). It moves as the robot
does: the same tricycle kinematics (docs/maths.md §Robot, wheelbase :data:`WALKER_WHEELBASE_M`) and
the same steering law θ = θ₀ sat(σ/ε) on the heading error (S = 0), walking forwards only (β = +1;
at |θ| = π/2 it turns on the spot), slowing near its goal and standing there once arrived.

Many independent *worlds* (trials, observation runs) can share one :class:`Crowd`: a walker sees
only the agents of its own world, so all of them advance in one vectorized step.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ispace_viz.core.control.law import ControllerParams, sliding_surface, speed_profile, steering_angle
from ispace_viz.core.control.robot import tricycle_step
from ispace_viz.core.walkers import TrackBank, disc_zone_distances, walker_zone
from ispace_viz.core.world import Scene, WalkerConfig
from ispace_viz.learn.teachers import GuidingStyle, StyleParams

Array = np.ndarray

#: A walker's "wheelbase": with |θ| ≤ π/2 it turns at up to v/L (2 rad/s at 0.6 m/s), m.
WALKER_WHEELBASE_M = 0.3
#: Comfort gap a walker keeps from another agent's body beyond body contact, m.
AGENT_MARGIN_M = 0.15
#: A walker counts as arrived within this distance of its goal, m.
WALKER_GOAL_TOLERANCE_M = 0.2
#: Slow-down radius before the goal, m, and the slowest walking speed as a share of the walker's.
WALKER_SLOWDOWN_M = 0.5
WALKER_MIN_SPEED_SHARE = 0.1
#: The styles' constants for the agents' terms; None: the style's own (one set of constants for
#: zones, walls and agents). Measured on fig4_two_walkers (one seed), longer agent ranges
#: (near 0.8 m, other 1.5 m) made the walker sidestep earlier and passed at 0.9–1.1 m instead of 0.4–0.8 m.
AGENT_PARAMS: StyleParams | None = None
#: Distance given to agents a walker cannot see (itself, other worlds), m: their terms vanish.
_UNSEEN_M = 1e6


@dataclass
class Others:
    """Agents a crowd reacts to besides its own walkers (the robot, a scripted passer-by).

    Attributes:
        pos: (E, 2) positions, m.
        radius: (E,) body radii, m.
        world: (E,) world index of each.
    """

    pos: Array
    radius: Array
    world: Array

    @staticmethod
    def none() -> Others:
        return Others(np.zeros((0, 2)), np.zeros(0), np.zeros(0, int))


def agent_view(points: Array, own_radius: Array, own_world: Array, own_index: Array, pos: Array, radius: Array,
               world: Array) -> tuple[Array, Array]:
    """Distances (N, M) from points to the agents' comfort discs and their outward normals (N, M, 2).

    The disc of agent m around point n has radius r_m + r_n + :data:`AGENT_MARGIN_M` (distance 0 =
    the comfort gap is used up). Agent ``own_index[n]`` (the walker itself; −1 for none) and agents
    of other worlds get :data:`_UNSEEN_M`.
    """
    d, n = disc_zone_distances(points, pos, radius)  # to the agents' bodies, then the viewer's own disc
    d = d - np.asarray(own_radius)[:, None] - AGENT_MARGIN_M
    unseen = (world[None, :] != np.asarray(own_world)[:, None]) | (np.arange(len(pos))[None, :] ==
                                                                   np.asarray(own_index)[:, None])
    return np.where(unseen, _UNSEEN_M, d), n


def habit_styles(scene: Scene, habits: set[str] | tuple[str, ...]) -> dict[str, GuidingStyle]:
    """One direction field per habit on the scene's static map (goals are passed per point)."""
    return {h: GuidingStyle(h, scene) for h in sorted(set(habits))}


def habit_vectors(styles: dict[str, GuidingStyle], habits: list[str] | tuple[str, ...], points: Array, goals: Array,
                  agents: tuple[Array, Array]) -> Array:
    """Unit desired directions (N, 2) of walkers with the given habits at points, seeing agents."""
    if len(styles) == 1 and len(habits):
        (name, style), = styles.items()
        if all(h == name for h in habits):  # one habit for all (a predictor): no selection to make
            return style.vectors(points, goals, agents, AGENT_PARAMS)
    out = np.zeros((len(habits), 2))
    h = np.asarray(habits)
    for name, style in styles.items():
        idx = np.flatnonzero(h == name)
        if idx.size:
            out[idx] = style.vectors(points[idx], goals[idx], (agents[0][idx], agents[1][idx]), AGENT_PARAMS)
    return out


class Crowd:
    """The walkers of one or many worlds: their state and their vectorized step.

    Args:
        scene: the room and the static zones (the walkers' goals are their own).
        walkers: the walkers (default: the scene's).
        world: (W,) world index per walker (default: all in world 0).
    """

    def __init__(self, scene: Scene, walkers: tuple[WalkerConfig, ...] | None = None, world: Array | None = None):
        self.scene = scene
        self.configs = tuple(scene.walkers if walkers is None else walkers)
        n = len(self.configs)
        self.n = n
        self.final_goal = np.array([w.goal for w in self.configs], dtype=float).reshape(n, 2)
        self.routes = [np.array(w.route, dtype=float).reshape(-1, 2) for w in self.configs]
        self.scripted = np.array([w.scripted for w in self.configs], dtype=bool)
        self.reactive = np.array([w.reactive and not w.scripted for w in self.configs], dtype=bool)
        self.tracks = [w.track for w in self.configs]
        self._gen = np.flatnonzero(~self.scripted)
        self._file = np.flatnonzero(self.scripted)
        self._bank = TrackBank([self.tracks[i] for i in self._file])
        self.nominal_speed = np.array([w.speed for w in self.configs], dtype=float)
        self.radius = np.array([w.radius for w in self.configs], dtype=float)
        self.axes = np.array([w.axes for w in self.configs], dtype=float).reshape(n, 2)
        self.habits = [w.habit for w in self.configs]
        self.world = np.zeros(n, int) if world is None else np.asarray(world, dtype=int)
        self.styles = habit_styles(scene, self.habits)
        self.reset()

    def reset(self) -> None:
        start = np.array([w.start for w in self.configs], dtype=float).reshape(self.n, 2)
        self.x, self.y = start[:, 0].copy(), start[:, 1].copy()
        self.leg = np.zeros(self.n, int)  # index of the route point each walker walks to
        self.goal = np.array([r[0] for r in self.routes], dtype=float).reshape(self.n, 2)
        self.speed = self.nominal_speed.copy()
        to_goal = self.goal - start
        self.phi = np.arctan2(to_goal[:, 1], to_goal[:, 0])
        self.v = np.zeros(self.n)
        self.arrived = np.zeros(self.n, bool)
        self.t = 0.0
        self._place_scripted(0.0)

    def _place_scripted(self, t: float) -> None:
        """File walkers at time t: position, heading and speed from their tracks; arrived after the end.

        The space's goal of a file walker is its track's last point (it knows where each walker goes,
        as it knows a generated walker's goal); its speed for predictions the current one."""
        if not self._file.size:
            return
        pos, heading, speed, arrived = self._bank.at(t)
        f = self._file
        self.x[f], self.y[f], self.phi[f] = pos[:, 0], pos[:, 1], heading
        self.v[f] = speed
        self.speed[f] = speed
        self.arrived[f] = arrived

    def top_speed(self) -> Array:
        """(W,) the fastest each walker walks, m/s: a generated one its speed, a file walker its track's
        fastest segment."""
        top = self.nominal_speed.copy()
        top[self._file] = self._bank.top_speed
        return top

    @property
    def pos(self) -> Array:
        """(W, 2) current positions, m."""
        return np.column_stack([self.x, self.y])

    @property
    def velocity(self) -> Array:
        """(W, 2) current velocities (of the last step), m/s."""
        return np.column_stack([self.v * np.cos(self.phi), self.v * np.sin(self.phi)])

    def agents(self, others: Others) -> tuple[Array, Array, Array]:
        """Everyone the walkers may see: positions (M, 2), radii (M,), worlds (M,) — walkers first."""
        return (np.concatenate([self.pos, others.pos]), np.concatenate([self.radius, others.radius]),
                np.concatenate([self.world, others.world]))

    def desired(self, others: Others, idx: Array | None = None) -> Array:
        """Desired headings (len(idx),) of the generated walkers idx (default all) by their habits, rad.

        A walker with ``reactive = False`` does not see the others (the robot): only the walkers."""
        idx = np.arange(self.n) if idx is None else np.asarray(idx, dtype=int)
        pos, rad, world = self.agents(others)
        p = self.pos[idx]
        d, nrm = agent_view(p, self.radius[idx], self.world[idx], idx, pos, rad, world)
        blind = ~self.reactive[idx]
        if blind.any() and len(pos) > self.n:
            d[np.ix_(blind, np.arange(self.n, len(pos)))] = _UNSEEN_M
        v = habit_vectors(self.styles, [self.habits[i] for i in idx], p, self.goal[idx], (d, nrm))
        return np.arctan2(v[:, 1], v[:, 0])

    def step(self, dt: float, others: Others | None = None) -> None:
        """Advance every walker by dt (arrived walkers stand still; file walkers go to their track's
        point at the new time)."""
        if self.n == 0:
            self.t += dt
            return
        others = others or Others.none()
        g = self._gen
        if g.size:
            phi_d = self.desired(others, g)
            # Forwards only: β held at +1 with an always-hold margin, so σ is the wrapped heading error.
            sigma, _, _ = sliding_surface(phi_d, self.phi[g], np.ones(g.size), np.pi)
            params = walker_controller(self.scene.controller, self.speed[g], dt)
            theta = steering_angle(sigma, np.zeros(g.size), WALKER_WHEELBASE_M, params)
            last_leg = self.leg[g] == np.array([len(self.routes[i]) - 1 for i in g], dtype=int)
            dist = np.hypot(self.goal[g, 0] - self.x[g], self.goal[g, 1] - self.y[g])
            # slow down before the goal only: a waypoint is passed at full speed
            v = self.speed[g] * np.where(last_leg, speed_profile(dist, 1.0, WALKER_SLOWDOWN_M,
                                                                  WALKER_MIN_SPEED_SHARE), 1.0)
            v = np.where(self.arrived[g], 0.0, v)
            x, y, phi = tricycle_step(self.x[g], self.y[g], self.phi[g], v, theta, WALKER_WHEELBASE_M, dt)
            self.x[g], self.y[g], self.phi[g] = x, y, phi
            self.v[g] = v * np.cos(theta)
            near = np.hypot(self.goal[g, 0] - x, self.goal[g, 1] - y) <= WALKER_GOAL_TOLERANCE_M
            for j in np.flatnonzero(near):  # a waypoint reached: on to the next; the goal: arrived
                i = g[j]
                if self.leg[i] < len(self.routes[i]) - 1:
                    self.leg[i] += 1
                    self.goal[i] = self.routes[i][self.leg[i]]
                else:
                    self.arrived[i] = True
        self.t += dt
        self._place_scripted(self.t)

    def zones(self, idx: Array | None = None) -> list:
        """Current personal-space ellipses (a along the heading) of the walkers idx (default all)."""
        idx = np.arange(self.n) if idx is None else np.asarray(idx, dtype=int)
        return [walker_zone((float(self.x[i]), float(self.y[i])), float(self.phi[i]), tuple(self.axes[i]),
                            float(self.radius[i])) for i in idx]


def walker_controller(params: ControllerParams, speed: Array, dt: float) -> ControllerParams:
    """The scene's steering law for walkers, ε widened per walker to ≥ 1.5 θ₀ v dt / L
    (docs/maths.md §Sliding-mode tracking: a monotone loop); ``epsilon`` is then an array over the
    walkers (each its own, so worlds sharing a crowd stay independent)."""
    need = 1.5 * params.amplitude * np.asarray(speed, dtype=float) * dt / WALKER_WHEELBASE_M
    return replace(params, law="saturated", epsilon=np.maximum(params.epsilon, need))
