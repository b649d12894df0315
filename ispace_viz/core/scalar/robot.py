"""Scalar twins of the tricycle's kinematics, the angle wrap and np.hypot (Python floats; docs/maths.md §Robot)."""

from __future__ import annotations

import math

from ispace_viz.core.control.robot import STRAIGHT_EPS

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_FOUR_PI = 4.0 * math.pi


def hypot_c(x: float, y: float) -> float:
    """√(x² + y²) as the C library's hypot computes it: numpy's ``np.hypot`` (the vectorized reference),
    CPython's ``abs(complex)`` and numba's ``math.hypot`` and ``abs`` all call it, while CPython's own
    ``math.hypot`` rounds differently in the last bit (so the step would not be the same compiled)."""
    return abs(complex(x, y))


def chord_length(dx: float, dy: float) -> float:
    """√(dx² + dy²) of one integration step's displacement: the path length's increment in every
    engine (the vectorized stepper writes the same expression on arrays, so the bits agree). A step
    is millimetres, far from where hypot's scaling matters, and libm's hypot cost ~7% of a compiled
    rollout (measured with perf, issue 23)."""
    return math.sqrt(dx * dx + dy * dy)


def wrap_scalar(angle: float) -> float:
    """Map an angle to (−π, π] exactly like :func:`ispace_viz.core.control.robot.wrap`.

    ``s % 2π`` is Python's (and numpy's) floored remainder: fmod(s, 2π), plus 2π where the signs
    differ. For |s| < 4π that is s itself, s − 2π (exact: Sterbenz) or s + 2π, written out here so
    that the compiled step makes no library call for it (measured: 4% of a rollout); the same bits.
    """
    s = angle + _PI
    if 0.0 <= s < _TWO_PI:
        m = s
    elif _TWO_PI <= s < _FOUR_PI:
        m = s - _TWO_PI
    elif -_TWO_PI < s < 0.0:
        m = s + _TWO_PI
    else:
        m = s % _TWO_PI
    a = m - _PI
    return a + _TWO_PI if a <= -_PI else a


def tricycle_step_scalar(x: float, y: float, phi: float, v: float, theta: float, wheelbase: float,
                         dt: float) -> tuple[float, float, float]:
    """Exact constant-(v, θ) arc over dt (twin of :func:`ispace_viz.core.control.robot.tricycle_step`;
    docs/maths.md §Robot)."""
    x1, y1, phi1, _, _ = arc_step(x, y, phi, math.cos(phi), math.sin(phi), v, theta, wheelbase, dt)
    return x1, y1, phi1


def arc_step(x: float, y: float, phi: float, cos_phi: float, sin_phi: float, v: float, theta: float,
             wheelbase: float, dt: float) -> tuple[float, float, float, float, float]:
    """:func:`tricycle_step_scalar` given cos φ and sin φ, returning cos φ₁ and sin φ₁ too:
    (x₁, y₁, φ₁, cos φ₁, sin φ₁) (the compiled rollout carries them into the next step)."""
    u = v * math.cos(theta)
    omega = v * math.sin(theta) / wheelbase
    dphi = omega * dt
    phi1 = phi + dphi
    c1, s1 = math.cos(phi1), math.sin(phi1)
    if abs(dphi) < STRAIGHT_EPS:
        return x + u * dt * cos_phi, y + u * dt * sin_phi, phi1, c1, s1
    r = u / omega
    return x + r * (s1 - sin_phi), y - r * (c1 - cos_phi), phi1, c1, s1


#: The functions the compiled step calls (:mod:`ispace_viz.core.run.compiled`).
STEP_FUNCTIONS = (hypot_c, chord_length, wrap_scalar, tricycle_step_scalar, arc_step)
