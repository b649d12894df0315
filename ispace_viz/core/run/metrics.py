"""A run's metrics, computed from its record (one function per concept).

:func:`run_metrics` is the one place that turns a :class:`~ispace_viz.core.run.record.Trajectory` into
its outcome numbers (reached, entered, clearance, path length, heading TV, β flips, …);
:func:`summarize` (``ispace-viz run --json``) and the learner's replay metrics are built on it.
"""

from __future__ import annotations

import numpy as np

from ispace_viz.core.control.law import reaching_time_bound, switching_term
from ispace_viz.core.control.robot import wrap
from ispace_viz.core.field.navigation import NavigationField
from ispace_viz.core.rules import zone_clearance
from ispace_viz.core.run.record import Trajectory
from ispace_viz.core.world import Scene

Array = np.ndarray

#: |σ| below which the sliding surface counts as reached (for reaching_time), rad (1°).
REACHED_SIGMA = np.deg2rad(1.0)
#: |σ| below this counts as zero in switch_count, rad.
SIGMA_ROUNDOFF = 1e-9


def switch_count(sigma: Array, law_params) -> int:
    """Sign changes of the switching term after σ first reached zero (a crossing or |σ| ≤ 1e-9)."""
    sig = np.asarray(sigma, dtype=float)
    # |σ| below SIGMA_ROUNDOFF is round-off, not a switch (a symmetric run sits at σ ≈ 1e-16)
    sw = np.where(np.abs(sig) > SIGMA_ROUNDOFF, np.sign(switching_term(sig, law_params)), 0.0)
    if sw.size < 2:
        return 0
    first = np.nonzero(sw[1:] * sw[:-1] <= 0)[0]
    if first.size == 0:
        return 0
    nz = sw[first[0] + 1 :]
    nz = nz[nz != 0]
    return int(np.count_nonzero(nz[1:] != nz[:-1]))


def heading_total_variation(phi: Array) -> float:
    """Σ |wrap(φ_{k+1} − φ_k)|, rad."""
    return float(np.sum(np.abs(wrap(np.diff(phi))))) if len(phi) > 1 else 0.0


def reaching(traj: Trajectory, scene: Scene) -> tuple[float | None, float]:
    """(measured reaching time or None, its bound) — docs/maths.md §Sliding-mode tracking."""
    s = np.abs(traj.sigma)
    hit = np.nonzero(s <= REACHED_SIGMA)[0]
    t_r = None
    if hit.size:
        k = int(hit[0])
        t_r = float(traj.t[k])
        if k > 0 and s[k - 1] > s[k]:
            # σ is sampled once a step: interpolate the crossing of 1° inside the last step.
            frac = (s[k - 1] - REACHED_SIGMA) / (s[k - 1] - s[k])
            t_r = float(traj.t[k - 1] + frac * (traj.t[k] - traj.t[k - 1]))
    upto = hit[0] + 1 if hit.size else len(s)
    v_min = float(np.min(np.abs(traj.v[:upto]))) if upto else scene.robot.speed
    v_min = max(v_min, 1e-9)
    bound = reaching_time_bound(float(s[0]), scene.robot.wheelbase, v_min, scene.controller, REACHED_SIGMA)
    return t_r, bound


def path_length(x: Array, y: Array) -> float:
    """Σ |p_{k+1} − p_k| over the recorded positions, m."""
    return float(np.sum(np.hypot(np.diff(x), np.diff(y))))


def detour(length: Array | float, start: Array, goal: tuple[float, float], tolerance: float = 0.0) -> Array | float:
    """Path quality: path length over the shortest possible one, the straight line from the start to
    the goal's tolerance circle, |start − goal| − tolerance (1 = straight; a run ends on that circle).

    ``start`` is (2,) or (N, 2); NaN where the start is within the tolerance.
    """
    st = np.asarray(start, dtype=float)
    straight = np.hypot(st[..., 0] - goal[0], st[..., 1] - goal[1]) - tolerance
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(straight > 0, np.asarray(length, dtype=float) / np.where(straight > 0, straight, 1.0), np.nan)
    return float(out) if out.ndim == 0 else out


def beta_flips(beta: Array) -> int:
    """Changes of the driving direction β between consecutive rows."""
    return int(np.count_nonzero(np.diff(beta) != 0))


def run_metrics(traj: Trajectory) -> dict:
    """The outcome of one run from its record (strict-JSON-safe): the metrics every summary shares.

    Keys: reached_goal, time_to_goal (s, None unless reached), entered_zone, min_clearance (m, over
    every row; None without zones), left_room, end_reason, steps, duration (s), path_length (m),
    heading_tv (rad), beta_flips, final_pose [x, y, φ].
    """
    reached = traj.end_reason == "goal"
    clearance = traj.clearance
    min_c = float(np.min(clearance)) if len(clearance) else 0.0
    return {
        "reached_goal": bool(reached),
        "time_to_goal": float(traj.t[-1]) if reached else None,
        "entered_zone": bool(np.any(clearance < 0)),
        "min_clearance": zone_clearance(min_c),
        "left_room": traj.end_reason == "left_room",
        "end_reason": traj.end_reason,
        "steps": int(len(traj) - 1),
        "duration": float(traj.t[-1]),
        "path_length": path_length(traj.x, traj.y),
        "heading_tv": heading_total_variation(traj.phi),
        "beta_flips": beta_flips(traj.beta),
        "final_pose": [float(traj.x[-1]), float(traj.y[-1]), float(traj.phi[-1])],
    }


def summarize(traj: Trajectory, scene: Scene, field: NavigationField | None = None) -> dict:
    """The run summary of ``ispace-viz run --json``: :func:`run_metrics` plus the switching and
    reaching measures and the field's q and δ (strict-JSON-safe values only)."""
    field = field if field is not None else scene.build_field()
    t_r, bound = reaching(traj, scene)
    m = run_metrics(traj)
    d = detour(m["path_length"], np.array([traj.x[0], traj.y[0]]), scene.goal, scene.goal_tolerance)
    return {
        "scene": scene.name,
        **m,
        "detour": None if not np.isfinite(d) else float(d),
        "switch_count": switch_count(traj.sigma, scene.controller),
        "reaching_time": t_r,
        "reaching_time_bound": float(bound),
        "q": list(field.q),
        "boundary_layer_used": float(field.boundary_layer),
    }


__all__ = ["run_metrics", "summarize", "switch_count", "heading_total_variation", "reaching", "path_length", "detour",
           "beta_flips", "REACHED_SIGMA", "SIGMA_ROUNDOFF"]
