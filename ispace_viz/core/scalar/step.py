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

The step itself is pure functions (:func:`control_at`, :func:`end_code_at`, the field's
:func:`~ispace_viz.core.scalar.field.field_sample`, the guards, the arc): Python runs them on
floats and tuples for the one live robot, and :mod:`ispace_viz.core.run.compiled` compiles the same
functions with numba into the batch's rollout kernel (the tables as arrays).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import cached_property
from typing import NamedTuple

from ispace_viz.core.control.law import barrier_rate_for, integration_substeps
from ispace_viz.core.rules import GOAL, LEFT_ROOM, RUNNING, TIMEOUT, EpisodeRules
from ispace_viz.core.scalar.field import (  # noqa: F401 - re-exported: the field's scalar twins
    PRUNE_MARGIN_M,
    FastPathUnavailable,
    ScalarField,
    ScalarSample,
    closest_local_scalar,
    field_sample,
    scratch,
)
from ispace_viz.core.scalar.guard import barrier_steering_scalar, saddle_escape_scalar, verify_step_scalar
from ispace_viz.core.scalar.robot import hypot_c, tricycle_step_scalar, wrap_scalar  # noqa: F401 - re-exported
from ispace_viz.core.world import Scene

_PI = math.pi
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


def _sign(v: float) -> float:
    return 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)


@dataclass(frozen=True)
class ScalarController:
    """Scene constants of the steering law, speed profile and kinematics as Python scalars.

    :attr:`table` is the same values as a tuple in field order (the ``ctl`` argument of
    :func:`control_at`; the compiled step passes it as a float array).
    """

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

    @cached_property
    def table(self) -> tuple:
        return tuple(getattr(self, f.name) for f in fields(self))

    def control_step(self, sf: ScalarField, x: float, y: float, phi: float, beta_prev: float) -> ScalarStep:
        """Field, sliding surface (eq 12–13), S (eq 15) and steering (eq 16–17) at one pose (:func:`control_at`)."""
        try:
            th, v, sigma, beta, phi_rho, S, s = control_at(x, y, phi, math.cos(phi), math.sin(phi), beta_prev,
                                                           sf.goal, sf.delta, sf.zones, sf.fields, sf.walls,
                                                           sf.saddles, self.table, scratch(sf.zones, sf.walls))
        except ZeroDivisionError as e:
            raise FastPathUnavailable("a focal point, an ellipse centre or the goal") from e
        return ScalarStep(th, v, sigma, beta, phi_rho, S, ScalarSample(*s))


# Positions in ScalarController.table (the fields' order).
(C_WHEELBASE, C_SPEED, C_SLOWDOWN, C_MIN_SPEED, C_GOAL_X, C_GOAL_Y, C_PAPER, C_AMPLITUDE, C_EPSILON, C_REFOLD,
 C_GUARD, C_RATE, C_ESCAPE, C_STEP) = range(14)


def control_at(x: float, y: float, phi: float, ex: float, ey: float, beta_prev: float, goal: complex, delta: float,
               zones, fields_, walls, saddles, ctl, near) -> tuple:
    """Field, sliding surface (eq 12–13), S (eq 15) and steering (eq 16–17) at one pose, (ex, ey) =
    (cos φ, sin φ): (θ, v, σ, β, φ_ρ, S, the field sample's values).

    Twin of :func:`ispace_viz.core.run.sim.control_step` (fold, sliding_surface,
    path_curvature_term, steering_angle and speed_profile written inline, in their order; the
    guards of :func:`ispace_viz.core.control.law.sliding_mode_law` from :mod:`ispace_viz.core.scalar.guard`).
    The field's tables are :class:`ScalarField`'s, ``ctl`` is :attr:`ScalarController.table`, ``near``
    the field sample's scratch table (:func:`~ispace_viz.core.scalar.field.scratch`).
    """
    s = field_sample(x, y, goal, delta, zones, fields_, walls, near)
    rx, ry, j00, j01, j10, j11 = s[0], s[1], s[2], s[3], s[4], s[5]
    d1, d2, k1, k2, lam, n1x, n1y, n2x, n2y = s[6], s[7], s[8], s[9], s[10], s[12], s[13], s[14], s[15]
    guard = ctl[C_GUARD]
    if guard:
        rx, ry, j00, j01, j10, j11 = saddle_escape_scalar(x, y, goal, rx, ry, j00, j01, j10, j11, lam, n1x, n1y,
                                                          n2x, n2y, k1, k2, saddles, ctl[C_ESCAPE])
    phi_rho = math.atan2(ry, rx)
    delta_h = wrap_scalar(phi_rho - phi)
    if abs(delta_h) <= _HALF_PI:
        dphi_f, beta_f = delta_h, 1.0
    else:
        dphi_f, beta_f = delta_h - _PI * _sign(delta_h), -1.0
    held = wrap_scalar(delta_h - _PI) if beta_prev < 0 else delta_h
    if beta_prev != 0 and abs(held) <= _HALF_PI + ctl[C_REFOLD]:
        beta, dphi = beta_prev, held
    else:
        beta, dphi = beta_f, dphi_f
    sigma = beta * dphi
    r2 = rx * rx + ry * ry
    den = r2 if r2 > 0 else _INF
    gx = (rx * j10 - ry * j00) / den
    gy = (rx * j11 - ry * j01) / den
    S = gx * ex + gy * ey
    L = ctl[C_WHEELBASE]
    if ctl[C_PAPER]:
        sw = _sign(sigma)
    else:
        # the clips below as min(max(…)) decides them (conditionals cost less than the builtins)
        sw = sigma / ctl[C_EPSILON]
        sw = -1.0 if -1.0 > sw else (1.0 if 1.0 < sw else sw)
    theta = math.atan(S * L) + ctl[C_AMPLITUDE] * sw
    speed = ctl[C_SPEED]
    slowdown = ctl[C_SLOWDOWN]
    if slowdown <= 0:
        vmag = speed
    else:
        dx, dy = x - ctl[C_GOAL_X], y - ctl[C_GOAL_Y]
        if abs(dx) >= slowdown or abs(dy) >= slowdown:  # hypot ≥ max(|dx|, |dy|): the clip gives 1
            frac = 1.0
        else:
            frac = hypot_c(dx, dy) / slowdown
            frac = 0.0 if 0.0 > frac else (1.0 if 1.0 < frac else frac)
        floor = speed if speed < ctl[C_MIN_SPEED] else ctl[C_MIN_SPEED]
        vmag = speed * frac
        if floor > vmag:
            vmag = floor
    v = beta * vmag
    if guard:
        theta = -_HALF_PI if -_HALF_PI > theta else (_HALF_PI if _HALF_PI < theta else theta)
        if k1 >= 0:
            rate = ctl[C_RATE]
            theta = barrier_steering_scalar(theta, d1, n1x, n1y, ex, ey, v, rate, d2, n2x, n2y)
            h = ctl[C_STEP]
            if h > 0:
                theta = verify_step_scalar(theta, x, y, phi, ex, ey, v, L, h, rate, d1, n1x, n1y, zones, walls)
    return theta, v, sigma, beta, phi_rho, S, s


def end_code_scalar(rules: EpisodeRules, x: float, y: float, t: float) -> int:
    """End code of one robot after a step to (x, y) at time t (twin of :func:`ispace_viz.core.rules.end_code`)."""
    return end_code_at(x, y, t, rules.goal_x, rules.goal_y, rules.tolerance, rules.width, rules.depth, rules.t_end)


def end_code_at(x: float, y: float, t: float, goal_x: float, goal_y: float, tolerance: float, width: float,
                depth: float, t_end: float) -> int:
    """The run rules after a step to (x, y) at time t: goal, else left the room, else timeout, else running."""
    dx, dy = x - goal_x, y - goal_y
    # hypot ≥ max(|dx|, |dy|): a coordinate beyond the tolerance decides without the library call
    if abs(dx) <= tolerance and abs(dy) <= tolerance and hypot_c(dx, dy) <= tolerance:
        return GOAL
    if not (0.0 <= x <= width and 0.0 <= y <= depth):
        return LEFT_ROOM
    return TIMEOUT if t >= t_end else RUNNING


#: The step's functions the compiled rollout calls (:mod:`ispace_viz.core.run.compiled`).
STEP_FUNCTIONS = (_sign, control_at, end_code_at)
