"""Closed-loop runs of many robots at once with the core's tricycle and steering law.

A *controller* maps the state arrays (x, y, φ, β) of N robots to their controls. The sliding-mode
teacher uses :func:`ispace_viz.core.sim.control_step` itself; every other guide (a teacher style,
a learned model) is a direction field turned into a controller by :func:`steer_to`, which applies
the same fold (eq 12), sliding surface (eq 13), steering law θ = φ̃ + θ₀ sat(σ/ε) and speed
profile as the core (SPEC §5), with S taken from the direction field by central differences.
Runs end like :class:`ispace_viz.core.sim.Simulation`: goal, left_room or timeout; each is
recorded as a normal :class:`~ispace_viz.core.sim.Trajectory`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ispace_viz.core.control import sliding_surface, speed_profile, steering_angle
from ispace_viz.core.geometry import EllipseArrays, signed_distances
from ispace_viz.core.robot import tricycle_step, wrap
from ispace_viz.core.sim import Trajectory, control_step
from ispace_viz.core.world import Scene

Array = np.ndarray

#: A direction field: world points (N, 2) → desired headings (N,), rad.
DirectionField = Callable[[Array], Array]

#: Steps between checks of the cancel event.
CANCEL_EVERY = 100


class Cancelled(Exception):
    """The cancel event was set during a rollout."""


@dataclass
class Controls:
    """Controls of N robots for one step (arrays (N,))."""

    theta: Array
    v: Array
    sigma: Array
    beta: Array
    phi_d: Array
    S: Array
    lam: Array


Controller = Callable[[Array, Array, Array, Array], Controls]


def sliding_controller(scene: Scene, field=None) -> Controller:
    """The core's sliding-mode controller (eq 11–19) on the scene's harmonic field."""
    fld = field if field is not None else scene.build_field()

    def ctrl(x: Array, y: Array, phi: Array, beta: Array) -> Controls:
        r = control_step(scene, fld, x, y, phi, beta)
        return Controls(r.theta, r.v, r.sigma, r.beta, r.phi_rho, r.S, r.sample.lam)

    return ctrl


def fd_curvature(direction: DirectionField, points: Array, phi: Array, step_m: float) -> tuple[Array, Array]:
    """Desired heading φ_d and S = ∂φ_d/∂s along the heading by central differences (eq 15).

    All 3N evaluations go through the field in one call.
    """
    n = points.shape[0]
    if step_m <= 0:
        return direction(points), np.zeros(n)
    e = np.stack([np.cos(phi), np.sin(phi)], -1) * step_m
    ang = direction(np.concatenate([points, points + e, points - e]))
    phi_d = ang[:n]
    S = wrap(ang[n:2 * n] - ang[2 * n:]) / (2 * step_m)
    return phi_d, S


def steer_to(scene: Scene, direction: DirectionField, fd_step_m: float = 0.05) -> Controller:
    """A controller that tracks a direction field with the core's sliding-mode steering law.

    Args:
        scene: robot, controller and goal parameters.
        direction: the field to follow.
        fd_step_m: central-difference step for S, m; 0 sets S = 0 (no equivalent control).
    """
    r, c = scene.robot, scene.controller

    def ctrl(x: Array, y: Array, phi: Array, beta: Array) -> Controls:
        phi_d, S = fd_curvature(direction, np.stack([x, y], -1), phi, fd_step_m)
        sigma, _, beta1 = sliding_surface(phi_d, phi, beta, c.refold_margin)
        theta = steering_angle(sigma, S, r.wheelbase, c)
        vmag = speed_profile(scene.goal_distance(x, y), r.speed, r.slowdown_radius, r.min_speed)
        return Controls(theta, beta1 * vmag, sigma, beta1, phi_d, S, np.zeros_like(x))

    return ctrl


def _zone_data(points: Array, ells: EllipseArrays | None) -> tuple[Array, Array, Array]:
    """(clearance d1, zone1, zone2) as the core records them (1e9 / −1 with no zones)."""
    n = points.shape[0]
    if ells is None:
        return np.full(n, 1e9), -np.ones(n, int), -np.ones(n, int)
    d, _ = signed_distances(points, ells)
    order = np.argsort(d, axis=1)
    k1 = order[:, 0]
    k2 = order[:, 1] if d.shape[1] > 1 else -np.ones(n, int)
    return d[np.arange(n), k1], k1, k2


def rollout(scene: Scene, controller: Controller, starts: Array, cancel: threading.Event | None = None,
            progress: Callable[[float], None] | None = None) -> list[Trajectory]:
    """Run N robots from start poses (N, 3) until each ends; one Trajectory per robot.

    ``progress(fraction of the scene's duration)`` is called every :data:`CANCEL_EVERY` steps.

    Raises:
        Cancelled: when ``cancel`` is set (checked every :data:`CANCEL_EVERY` steps).
    """
    starts = np.asarray(starts, dtype=float).reshape(-1, 3)
    n = starts.shape[0]
    dt, L = scene.sim.dt, scene.robot.wheelbase
    max_steps = int(np.ceil(scene.sim.duration / dt)) + 1
    ells = EllipseArrays.of(scene.obstacles) if scene.obstacles else None
    cols = {k: np.zeros((max_steps + 1, n), dtype=int if k.startswith("zone") else float) for k in Trajectory.ARRAYS}
    x, y, phi = starts[:, 0].copy(), starts[:, 1].copy(), starts[:, 2].copy()
    beta = np.zeros(n)
    length = np.zeros(n, dtype=int)
    reason = np.array(["running"] * n, dtype=object)
    active = np.ones(n, dtype=bool)
    t = 0.0
    t_end = np.zeros(n)
    W, D = scene.room

    def record(rows: Array, idx: Array, tt: float, ctl: Controls) -> None:
        vals = dict(t=tt, x=x[idx], y=y[idx], phi=phi[idx], theta=ctl.theta, v=ctl.v, sigma=ctl.sigma,
                    beta=ctl.beta, phi_rho=ctl.phi_d, S=ctl.S, lam=ctl.lam)
        for k, val in vals.items():
            cols[k][rows, idx] = val

    for step in range(max_steps):
        if not active.any():
            break
        if step % CANCEL_EVERY == 0:
            if cancel is not None and cancel.is_set():
                raise Cancelled
            if progress is not None:
                progress(t / scene.sim.duration)
        idx = np.nonzero(active)[0]
        ctl = controller(x[idx], y[idx], phi[idx], beta[idx])
        record(length[idx], idx, t, ctl)
        length[idx] += 1
        beta[idx] = ctl.beta
        x[idx], y[idx], phi[idx] = tricycle_step(x[idx], y[idx], phi[idx], ctl.v, ctl.theta, L, dt)
        t += dt
        at_goal = np.hypot(x[idx] - scene.goal[0], y[idx] - scene.goal[1]) <= scene.goal_tolerance
        out = ~((x[idx] >= 0) & (x[idx] <= W) & (y[idx] >= 0) & (y[idx] <= D))
        timeout = np.full(idx.shape, t >= scene.sim.duration - 1e-9)
        ended = at_goal | out | timeout
        reason[idx[at_goal]] = "goal"
        reason[idx[~at_goal & out]] = "left_room"
        reason[idx[~at_goal & ~out & timeout]] = "timeout"
        active[idx[ended]] = False
        t_end[idx] = t
    # The final state, with the controls the law would apply there (as Simulation.trajectory()).
    idx = np.arange(n)
    record(length, idx, 0.0, controller(x, y, phi, beta))
    cols["t"][length, idx] = t_end
    # Clearance and closest zones do not feed back into the control: one vectorized pass at the end.
    trajs = []
    for i in range(n):
        m = length[i] + 1
        d = {k: cols[k][:m, i].copy() for k in Trajectory.ARRAYS}
        d["clearance"], d["zone1"], d["zone2"] = _zone_data(np.column_stack([d["x"], d["y"]]), ells)
        trajs.append(Trajectory.from_dict(d, str(reason[i])))
    return trajs
