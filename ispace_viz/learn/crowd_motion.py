"""The crowd controller's candidate motions (:mod:`ispace_viz.learn.crowd_nav`, docs/maths.md "Crowds"):
which directions and speeds, how far ahead, and where each takes the robot.

A candidate turns on the spot to its direction ψ at the full rate |v|/L (θ = ±π/2; the fold of eq 12
drives backwards when ψ is behind) and then drives straight at its speed, stopping at the goal.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

Array = np.ndarray

#: The shortest look-ahead of the candidate motions against the predicted walkers that move, s
#: (:func:`look_ahead_s`).
SAFETY_HORIZON_S = 1.5
#: Candidate directions relative to the field's direction φ_ρ, deg (and the heading, its reverse).
OFFSETS_DEG = (0, 15, -15, 30, -30, 50, -50, 75, -75, 100, -100, 135, -135, 180)
#: Candidate speeds as shares of the robot's |v| (0 = wait is added once).
SPEED_SHARES = (1.0, 0.6, 0.3)
#: Sample period of the candidate roll-outs, s: every ROLL_DT_S for the first second, then every
#: ROLL_LATE_S to the horizon (a near conflict needs the fine grid, a far one is uncertain anyway).
ROLL_DT_S = 0.1
ROLL_LATE_S = 0.25


def look_ahead_s(speed: float, wheelbase: float, robot_radius: float, predicting: bool = True) -> float:
    """How far ahead the candidate motions are checked against the walkers that move, s.

    Long enough to get out of a walker's way: a quarter turn on the spot at |v|/L, then the robot's
    diameter sideways at |v|, (π/2·L + 2r)/|v| (shorter, a head-on walker shows a conflict only when
    the one safe motion left is straight back along its path, where a faster walker catches it). At
    least :data:`SAFETY_HORIZON_S`, rounded up to :data:`ROLL_LATE_S` (|v| 1 m/s, L 0.5, r 0.3: 1.5 s;
    0.5 m/s: 3 s). Without predictions (``predicting`` False, ``predict = "none"``: the walkers stand
    where they are) :data:`SAFETY_HORIZON_S` — a frozen crowd is not trusted for longer.

    Args:
        speed: the robot's top speed |v|, m/s; wheelbase: L, m; robot_radius: r, m.
        predicting: whether the walkers' motion is predicted.
    """
    if not predicting or speed <= 0:
        return SAFETY_HORIZON_S
    leave = (0.5 * np.pi * wheelbase + 2.0 * robot_radius) / speed
    return max(SAFETY_HORIZON_S, float(np.ceil(leave / ROLL_LATE_S - 1e-9)) * ROLL_LATE_S)


def roll_times(horizon_s: float = SAFETY_HORIZON_S) -> Array:
    """The roll-out times (T,) up to horizon_s (a multiple of :data:`ROLL_LATE_S`, ≥ 1 s), s (read-only:
    one array per horizon, made once)."""
    return _roll_times(float(horizon_s))


@lru_cache(maxsize=16)
def _roll_times(horizon_s: float) -> Array:
    near = ROLL_DT_S * np.arange(1, int(round(1.0 / ROLL_DT_S)) + 1)
    late = np.arange(1.0 + ROLL_LATE_S, horizon_s + 1e-9, ROLL_LATE_S)
    out = np.concatenate([near, late])
    out.flags.writeable = False
    return out


def candidate_set(phi_ref: float, phi: float, speed: float, prev_psi: float | None = None) -> tuple[Array, Array]:
    """Directions (C,) rad and speeds (C,) m/s: every offset around φ_ρ, the heading and its reverse,
    the previous choice, at every speed share, and waiting (speed 0, last)."""
    extra = [phi, phi + np.pi] + ([] if prev_psi is None else [prev_psi])
    dirs = np.concatenate([phi_ref + _OFFSETS_RAD, extra])
    psi = np.concatenate([np.repeat(dirs, len(_SHARES)), [phi]])
    s = np.concatenate([np.broadcast_to(_SHARES * speed, (len(dirs), len(_SHARES))).ravel(), [0.0]])
    return psi, s


_OFFSETS_RAD = np.radians(OFFSETS_DEG)
_SHARES = np.asarray(SPEED_SHARES)


def folded_turn(psi: Array, phi: float) -> Array:
    """How far the tricycle turns to drive along ψ, rad: the heading error folded as eq 12 does
    (backwards if ψ is behind)."""
    d = np.abs(np.angle(np.exp(1j * (np.asarray(psi) - phi))))
    return np.where(d > np.pi / 2, np.pi - d, d)


def roll_candidates(p0: Array, phi: float, psi: Array, s: Array, wheelbase: float, times: Array,
                    stop_m: float = np.inf, turn_speed: float | None = None) -> Array:
    """Robot positions (C, T, 2) of each candidate at the times (T,): it turns to ψ on the spot at
    turn_speed/L rad/s (θ = ±π/2: the controller turns at the full speed), then drives straight at s,
    at most stop_m (it stops at its goal)."""
    turn = folded_turn(psi, phi)
    rate = (turn_speed if turn_speed else np.maximum(s, 1e-9)) / wheelbase
    tau = np.where(s > 0, turn / rate, 0.0)
    run = np.minimum(np.maximum(times[None, :] - tau[:, None], 0.0) * s[:, None], stop_m)  # (C, T) driven
    return p0[None, None, :] + run[..., None] * unit_vectors(psi)[:, None, :]


def unit_vectors(psi: Array) -> Array:
    """(C, 2) unit vectors of the directions psi (C,), rad."""
    u = np.empty((len(psi), 2))
    np.cos(psi, out=u[:, 0])
    np.sin(psi, out=u[:, 1])
    return u


__all__ = ["OFFSETS_DEG", "ROLL_DT_S", "ROLL_LATE_S", "SAFETY_HORIZON_S", "SPEED_SHARES", "candidate_set",
           "folded_turn", "look_ahead_s", "roll_candidates", "roll_times", "unit_vectors"]
