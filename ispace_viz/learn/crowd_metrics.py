"""How crowd navigation is judged: the CrowdNav / SocNavBench metrics of one run among walkers.

All of them come from the per-step record of the run (robot and walker positions at the same
times, body radii) and its outcome (docs/maths.md, "Crowds"):

- **success** — the robot reached its goal with no body overlap and without leaving the room;
- **collision** — a walker's body disc and the robot's overlapped at some recorded step;
- **time_to_goal** — s, of a successful run (None otherwise);
- **min_walker_distance** — m, the smallest body-to-body distance (negative: overlap);
- **discomfort** — the share of the run's time during which some walker's body is within
  :data:`DISCOMFORT_M` of the robot's body (overlaps included);
- **path_length** — m, the robot's path;
- **cpu_per_sim_second** — CPU seconds the run took per simulated second.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

Array = np.ndarray

#: A walker's body within this distance of the robot's (body to body) is "discomfort", m (SocNavBench, CrowdNav).
DISCOMFORT_M = 0.2


@dataclass(frozen=True)
class CrowdMetrics:
    """The metrics of one run (see the module docstring; units m, s)."""

    success: bool
    collision: bool
    time_to_goal: float | None
    min_walker_distance: float | None
    discomfort: float
    path_length: float
    cpu_per_sim_second: float | None

    def as_json(self) -> dict:
        return asdict(self)


def body_gaps_over_time(robot: Array, robot_radius: float, walkers: Array, walker_radius: Array) -> Array:
    """Body-to-body distances (T, W) of W walkers to the robot at T rows, m (< 0: overlap).

    Args:
        robot: (T, 2) robot positions; walkers: (T, W, 2) walker positions at the same rows.
    """
    robot = np.asarray(robot, dtype=float).reshape(-1, 2)
    walkers = np.asarray(walkers, dtype=float).reshape(len(robot), -1, 2)
    d = np.hypot(walkers[..., 0] - robot[:, None, 0], walkers[..., 1] - robot[:, None, 1])
    return d - np.asarray(walker_radius, dtype=float).reshape(1, -1) - float(robot_radius)


def discomfort_share(gaps: Array, threshold_m: float = DISCOMFORT_M) -> float:
    """Share of rows (equal time steps) at which the nearest walker body is within threshold_m of the
    robot's body; gaps (T, W) body-to-body distances. 0 for no rows or no walkers."""
    g = np.asarray(gaps, dtype=float)
    if g.ndim != 2 or g.shape[0] == 0 or g.shape[1] == 0:
        return 0.0
    return float(np.mean(g.min(axis=1) < threshold_m))


def path_length(points: Array) -> float:
    """Length of a polyline (T, 2), m."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    return float(np.sum(np.hypot(*np.diff(p, axis=0).T))) if len(p) > 1 else 0.0


def crowd_metrics(gaps: Array, reached_goal: bool, left_room: bool, end_time: float, length_m: float,
                  cpu_s: float | None = None) -> CrowdMetrics:
    """The metrics of a run from its body gaps (T, W) per recorded row and its outcome.

    Args:
        gaps: body-to-body distances per row (:func:`body_gaps_over_time`).
        reached_goal, left_room: the run's outcome; end_time: when it ended (goal or timeout), s.
        length_m: the robot's path length, m.
        cpu_s: CPU seconds the run took (None: not measured).
    """
    g = np.asarray(gaps, dtype=float)
    has = g.ndim == 2 and g.size > 0
    collision = bool(has and np.any(g < 0))
    success = bool(reached_goal and not collision and not left_room)
    return CrowdMetrics(
        success=success, collision=collision, time_to_goal=float(end_time) if success else None,
        min_walker_distance=float(g.min()) if has else None, discomfort=discomfort_share(g),
        path_length=float(length_m),
        cpu_per_sim_second=(float(cpu_s) / end_time if cpu_s is not None and end_time > 0 else None))


def aggregate(runs: list[CrowdMetrics]) -> dict:
    """Rates and means over runs (the per-mode / per-controller object of a benchmark or ``encounter``)."""
    if not runs:
        return {"runs": 0}
    ttg = [r.time_to_goal for r in runs if r.time_to_goal is not None]
    mins = [r.min_walker_distance for r in runs if r.min_walker_distance is not None]
    cpu = [r.cpu_per_sim_second for r in runs if r.cpu_per_sim_second is not None]
    return {
        "runs": len(runs),
        "success_rate": float(np.mean([r.success for r in runs])),
        "collision_rate": float(np.mean([r.collision for r in runs])),
        "time_to_goal_mean": float(np.mean(ttg)) if ttg else None,
        "min_walker_distance_median": float(np.median(mins)) if mins else None,
        "min_walker_distance_min": float(np.min(mins)) if mins else None,
        "discomfort_mean": float(np.mean([r.discomfort for r in runs])),
        "path_length_mean": float(np.mean([r.path_length for r in runs])),
        "cpu_per_sim_second": float(np.median(cpu)) if cpu else None,
    }


__all__ = ["DISCOMFORT_M", "CrowdMetrics", "aggregate", "body_gaps_over_time", "crowd_metrics", "discomfort_share",
           "path_length"]
