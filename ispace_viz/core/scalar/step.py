"""Scalar twins of the one-robot step: the same maths as the vectorized kernel, on Python floats.

For the one live robot, numpy's per-call overhead (~1 µs a call, dozens of calls a step) dominates
the arithmetic (numpy at N = 1: ~3–4k steps/s; this path: ~55k). The vectorized functions stay the
source of truth; each function here mirrors exactly one of them, formula for formula, and is
tested against it one to one (tests/core/test_fast.py):

==================================  ===============================================
scalar twin (this module)           vectorized source of truth
==================================  ===============================================
:func:`wrap_scalar`                 :func:`ispace_viz.core.control.robot.wrap`
:func:`closest_local_scalar`        ``ispace_viz.core.geometry.eberly._closest_local``
:meth:`ScalarField.signed_distance` :func:`ispace_viz.core.geometry.ellipse.signed_distances` (one zone)
:meth:`ScalarField.zone_derivatives` ``ispace_viz.core.field.navigation._zone_derivatives``
:meth:`ScalarField.evaluate`        :meth:`ispace_viz.core.field.navigation.NavigationField.evaluate`
:meth:`ScalarController.control_step` :func:`ispace_viz.core.run.sim.control_step` (eq 12–17)
:func:`tricycle_step_scalar`        :func:`ispace_viz.core.control.robot.tricycle_step`
:func:`end_code_scalar`             :func:`ispace_viz.core.rules.end_code`
==================================  ===============================================

The field's twins live in :mod:`ispace_viz.core.scalar.field` (re-exported here). Also:
:meth:`ScalarField.boundary_derivatives` twins ``NavigationField._boundary_derivatives``
(a zone's or a wall's field, docs/maths.md §Walls), and :mod:`ispace_viz.core.scalar.guard` holds the twins of
the steering guards of :mod:`ispace_viz.core.control.guard` (docs/maths.md §From every start).
The constants are read from a
built :class:`NavigationField` and :class:`Scene`. Anything outside
the generic case (a division by zero at an ellipse centre or a focal point) raises
:class:`FastPathUnavailable`, and the caller computes that step with the vectorized kernel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from ispace_viz.core.control.law import barrier_rate_for, integration_substeps
from ispace_viz.core.control.robot import STRAIGHT_EPS
from ispace_viz.core.rules import GOAL, LEFT_ROOM, RUNNING, TIMEOUT, EpisodeRules
from ispace_viz.core.scalar.field import (  # noqa: F401 - re-exported: the field's scalar twins
    PRUNE_MARGIN_M,
    FastPathUnavailable,
    ScalarField,
    ScalarSample,
    closest_local_scalar,
)
from ispace_viz.core.scalar.guard import barrier_steering_scalar, saddle_escape_scalar, verify_step_scalar
from ispace_viz.core.world import Scene

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi
_INF = math.inf


class ScalarStep(NamedTuple):
    """Controls of one step (the scalar twin of :class:`ispace_viz.core.run.engine.Controls`, λ in the sample)."""

    theta: float
    v: float
    sigma: float
    beta: float
    phi_rho: float
    S: float
    sample: ScalarSample

def wrap_scalar(angle: float) -> float:
    """Map an angle to (−π, π] exactly like :func:`ispace_viz.core.control.robot.wrap`."""
    a = (angle + _PI) % _TWO_PI - _PI
    return a + _TWO_PI if a <= -_PI else a


def _sign(v: float) -> float:
    return 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)

@dataclass(frozen=True)
class ScalarController:
    """Scene constants of the steering law, speed profile and kinematics as Python scalars."""

    wheelbase: float
    speed: float
    slowdown_radius: float
    min_speed: float
    goal_x: float
    goal_y: float
    paper_law: bool
    amplitude: float
    epsilon: float
    refold_margin: float
    guard: bool = False
    barrier_rate: float = 0.0  # γ as applied: capped so that γh ≤ ½ (control.barrier_rate_for)
    escape_ratio: float = 0.0
    step: float = 0.0  # h, the integration step the controls are held for (0: no exact-step check)

    @staticmethod
    def of(scene: Scene) -> ScalarController:
        r, c = scene.robot, scene.controller
        h = scene.sim.dt / integration_substeps(c, r.speed, r.wheelbase, scene.sim.dt)
        return ScalarController(float(r.wheelbase), float(r.speed), float(r.slowdown_radius), float(r.min_speed),
                                float(scene.goal[0]), float(scene.goal[1]), c.law == "paper",
                                float(c.amplitude), float(c.epsilon), float(c.refold_margin), bool(c.guard),
                                float(barrier_rate_for(c, h)), float(c.escape_ratio), float(h))

    def control_step(self, sf: ScalarField, x: float, y: float, phi: float, beta_prev: float) -> ScalarStep:
        """Field, sliding surface (eq 12–13), S (eq 15) and steering (eq 16–17) at one pose.

        Twin of :func:`ispace_viz.core.run.sim.control_step` (fold, sliding_surface,
        path_curvature_term, steering_angle and speed_profile written inline, in their order; the
        guards of :func:`ispace_viz.core.control.law.sliding_mode_law` from :mod:`ispace_viz.core.scalar.guard`).
        """
        s = sf.evaluate(x, y)
        rx, ry = s.rho_x, s.rho_y
        j00, j01, j10, j11 = s.j00, s.j01, s.j10, s.j11
        if self.guard:
            rx, ry, j00, j01, j10, j11 = saddle_escape_scalar(sf, s, x, y, self.escape_ratio)
        phi_rho = math.atan2(ry, rx)
        delta = wrap_scalar(phi_rho - phi)
        if abs(delta) <= _HALF_PI:
            dphi_f, beta_f = delta, 1.0
        else:
            dphi_f, beta_f = delta - _PI * _sign(delta), -1.0
        held = wrap_scalar(delta - _PI) if beta_prev < 0 else delta
        if beta_prev != 0 and abs(held) <= _HALF_PI + self.refold_margin:
            beta, dphi = beta_prev, held
        else:
            beta, dphi = beta_f, dphi_f
        sigma = beta * dphi
        r2 = rx * rx + ry * ry
        den = r2 if r2 > 0 else _INF
        gx = (rx * j10 - ry * j00) / den
        gy = (rx * j11 - ry * j01) / den
        S = gx * math.cos(phi) + gy * math.sin(phi)
        L = self.wheelbase
        if self.paper_law:
            sw = _sign(sigma)
        else:
            # the clips below as min(max(…)) decides them (conditionals cost less than the builtins)
            sw = sigma / self.epsilon
            sw = -1.0 if -1.0 > sw else (1.0 if 1.0 < sw else sw)
        theta = math.atan(S * L) + self.amplitude * sw
        speed = self.speed
        if self.slowdown_radius <= 0:
            vmag = speed
        else:
            dist = math.hypot(x - self.goal_x, y - self.goal_y)
            frac = dist / self.slowdown_radius
            frac = 0.0 if 0.0 > frac else (1.0 if 1.0 < frac else frac)
            floor = speed if speed < self.min_speed else self.min_speed
            vmag = speed * frac
            if floor > vmag:
                vmag = floor
        v = beta * vmag
        if self.guard:
            theta = -_HALF_PI if -_HALF_PI > theta else (_HALF_PI if _HALF_PI < theta else theta)
            if s.k1 >= 0:
                if s.k2 >= 0:
                    theta = barrier_steering_scalar(theta, s.d1, s.n1x, s.n1y, phi, v, self.barrier_rate,
                                                    s.d2, s.n2x, s.n2y)
                else:
                    theta = barrier_steering_scalar(theta, s.d1, s.n1x, s.n1y, phi, v, self.barrier_rate)
                if self.step > 0:
                    h = self.step
                    theta = verify_step_scalar(sf, theta, x, y, phi, v, h, self.barrier_rate, s.d1, s.n1x, s.n1y,
                                               lambda th: tricycle_step_scalar(x, y, phi, v, th, L, h)[:2])
        return ScalarStep(theta, v, sigma, beta, phi_rho, S, s)


def tricycle_step_scalar(x: float, y: float, phi: float, v: float, theta: float, wheelbase: float,
                         dt: float) -> tuple[float, float, float]:
    """Exact constant-(v, θ) arc over dt (twin of :func:`ispace_viz.core.control.robot.tricycle_step`;
    docs/maths.md §Robot)."""
    u = v * math.cos(theta)
    omega = v * math.sin(theta) / wheelbase
    dphi = omega * dt
    phi1 = phi + dphi
    if abs(dphi) < STRAIGHT_EPS:
        return x + u * dt * math.cos(phi), y + u * dt * math.sin(phi), phi1
    r = u / omega
    return x + r * (math.sin(phi1) - math.sin(phi)), y - r * (math.cos(phi1) - math.cos(phi)), phi1


def end_code_scalar(rules: EpisodeRules, x: float, y: float, t: float) -> int:
    """End code of one robot after a step to (x, y) at time t (twin of :func:`ispace_viz.core.rules.end_code`)."""
    if math.hypot(x - rules.goal_x, y - rules.goal_y) <= rules.tolerance:
        return GOAL
    if not (0.0 <= x <= rules.width and 0.0 <= y <= rules.depth):
        return LEFT_ROOM
    return TIMEOUT if t >= rules.t_end else RUNNING
