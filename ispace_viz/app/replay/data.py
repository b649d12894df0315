"""Numbers behind the replay view: poses at a time t, distance to the teacher path, staleness.

No viser here: the replay view and its tests compute on the same functions.

* :func:`pose_at` puts a recorded run at any time t of the shared timeline — linear between
  recorded rows (the heading along the shorter arc), the last recorded pose after the run ended.
* :func:`deviation_curve` gives a replay's distance to the teacher's path over time (the uPlot
  of the replay panel), with the learner's own ``point_to_path`` (the metric of its
  ``mean_deviation`` / ``max_deviation``).
* :func:`scene_fingerprint` / :func:`changed_parts` tell whether the live scene still is the one
  the models were learned on (a moved zone makes the replay stale).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ispace_viz.core.control.robot import wrap
from ispace_viz.core.run.sim import Trajectory, summarize
from ispace_viz.core.world import Scene
from ispace_viz.learn.metrics import point_to_path

Array = np.ndarray

#: The three runs of a replay, in display order: (key, room label).
RUNS: tuple[tuple[str, str], ...] = (("teacher", "Sliding mode"), ("pbg", "PBG"), ("vfb", "VFB"))

#: Scene parts a replay depends on. The teacher's path depends on all of them (the sliding-mode
#: field is built from zones, goal and field settings; the replays use the same steering law),
#: so a change of any one makes the recorded runs stale. ``sim`` (dt, duration) is left out: it
#: is the integration resolution, not the behaviour.
FINGERPRINT_PARTS: tuple[str, ...] = ("room", "zones", "goal", "start", "robot", "field", "controller")

#: Absolute tolerance when comparing fingerprints (scene files store floats in decimal form).
FINGERPRINT_TOL = 1e-7


@dataclass(frozen=True)
class ReplayRuns:
    """What the replay view shows: a scene and the teacher / PBG / VFB runs recorded in it.

    Attributes:
        scene: the scene the runs were recorded in (the rooms are drawn from it).
        teacher: the teacher's run from the scene's start.
        pbg: the PBG model's closed-loop replay from the same start.
        vfb: the VFB model's closed-loop replay from the same start.
        metrics: ``{"scene", "teacher", "pbg", "vfb"}`` — the object of ``ispace-viz learn --json``.
        source: where the runs came from ("learned in the GUI", a folder path, ...).
    """

    scene: Scene
    teacher: Trajectory
    pbg: Trajectory
    vfb: Trajectory
    metrics: dict
    source: str = ""
    fingerprint_parts: tuple[str, ...] = FINGERPRINT_PARTS
    #: The lanes the view lays side by side, (key, label) in display order.
    lanes: tuple[tuple[str, str], ...] = RUNS

    def run(self, key: str) -> Trajectory:
        return getattr(self, key)

    def walkers_at(self, key: str, t_s: float) -> None:
        """A learn replay has no walkers."""
        return None

    def overlapping(self, key: str, row: int) -> bool:
        """At this row the run is inside a security ellipse (its recorded clearance < 0)."""
        return bool(self.run(key).clearance[row] < 0)

    @functools.cached_property
    def row_deviation(self) -> dict[str, Array]:
        """Each recorded row's distance to the teacher's path (what mean/max_deviation average)."""
        teacher_xy = np.stack([self.teacher.x, self.teacher.y], -1)
        return {k: point_to_path(np.stack([self.run(k).x, self.run(k).y], -1), teacher_xy) for k in ("pbg", "vfb")}

    def lane_note(self, key: str, t_s: float) -> str:
        """At the last recorded row at or before t: a model's distance to the teacher's path."""
        if key not in self.row_deviation:
            return ""
        return f"{self.row_deviation[key][row_at(self.run(key), t_s)]:.3f} m from the teacher's path"

    def curves(self, n_samples: int = 400) -> tuple[str, Array, dict[str, Array]]:
        """(title, t, {model: distance to the teacher path}) — :func:`deviation_curve`."""
        t, c = deviation_curve(self, n_samples)
        return "Distance to the teacher path (m)", t, c

    @property
    def duration_s(self) -> float:
        """Length of the shared timeline: the longest of the three runs, s."""
        return float(max(self.run(k).t[-1] for k, _ in RUNS))

    @staticmethod
    def of(result: Any, source: str = "") -> ReplayRuns:
        """From a learn result (anything with scene, teacher, pbg, vfb and metrics)."""
        return ReplayRuns(result.scene, result.teacher, result.pbg, result.vfb, dict(result.metrics), source)

    @staticmethod
    def from_runs(scene: Scene, teacher: Trajectory, pbg: Trajectory, vfb: Trajectory, source: str = "") -> ReplayRuns:
        """Three recorded runs compared without a learner: run summaries plus deviations."""
        field = scene.build_field()
        metrics: dict[str, Any] = {"scene": scene.name, "teacher": summarize(teacher, scene, field)}
        for key, traj in (("pbg", pbg), ("vfb", vfb)):
            d = point_to_path(np.stack([traj.x, traj.y], -1), np.stack([teacher.x, teacher.y], -1))
            metrics[key] = {**summarize(traj, scene, field), "mean_deviation": float(d.mean()),
                            "max_deviation": float(d.max())}
        return ReplayRuns(scene, teacher, pbg, vfb, metrics, source)


def pose_at(traj: Trajectory, t_s: Array | float) -> tuple[Array, Array, Array]:
    """Pose (x m, y m, heading rad) of a recorded run at times t_s.

    Between recorded rows the position is linear and the heading turns along the shorter arc; at
    a recorded time the recorded row is returned exactly; before the start the first row, after
    the end the last row (a finished run holds its final pose).
    """
    q = np.atleast_1d(np.asarray(t_s, dtype=float))
    t = np.asarray(traj.t, dtype=float)
    if t.size == 1:
        n = q.shape
        return np.full(n, traj.x[0], float), np.full(n, traj.y[0], float), np.full(n, traj.phi[0], float)
    i = np.clip(np.searchsorted(t, q, side="right") - 1, 0, t.size - 2)
    span = t[i + 1] - t[i]
    frac = np.clip(np.divide(q - t[i], span, out=np.zeros_like(q), where=span > 0), 0.0, 1.0)
    j = np.where(frac >= 1.0, i + 1, i)  # at (or past) a recorded row: that row, exactly

    def lerp(col: Array) -> Array:
        return np.where((frac > 0) & (frac < 1), col[i] + frac * (col[i + 1] - col[i]), col[j])

    phi = np.where((frac > 0) & (frac < 1), wrap(traj.phi[i] + frac * wrap(traj.phi[i + 1] - traj.phi[i])), traj.phi[j])
    x, y = lerp(traj.x), lerp(traj.y)
    return x, y, phi


def row_at(traj: Trajectory, t_s: float) -> int:
    """Index of the last recorded row at or before t_s (clipped to the run)."""
    return int(np.clip(np.searchsorted(traj.t, t_s, side="right") - 1, 0, len(traj) - 1))


def deviation_curve(runs: ReplayRuns, n_samples: int = 400) -> tuple[Array, dict[str, Array]]:
    """Each model's distance to the teacher path on the shared timeline.

    Returns:
        (t_s (n,), {"pbg": d_m (n,), "vfb": d_m (n,)}); a finished run holds its final pose.
    """
    t = np.linspace(0.0, runs.duration_s, max(int(n_samples), 2))
    teacher_xy = np.stack([runs.teacher.x, runs.teacher.y], -1)
    curves = {}
    for key in ("pbg", "vfb"):
        x, y, _ = pose_at(runs.run(key), t)
        curves[key] = point_to_path(np.stack([x, y], -1), teacher_xy)
    return t, curves


def _flat(obj: Any) -> tuple:
    """A dataclass / tuple / number tree as a flat tuple of floats and strings."""
    if dataclasses.is_dataclass(obj):
        return sum((_flat(getattr(obj, f.name)) for f in dataclasses.fields(obj)), ())
    if isinstance(obj, (tuple, list)):
        return sum((_flat(v) for v in obj), ("[", str(len(obj))))
    if obj is None or isinstance(obj, str):
        return (str(obj),)
    return (float(obj),)


def scene_fingerprint(scene: Scene) -> dict[str, tuple]:
    """The scene parts of :data:`FINGERPRINT_PARTS` (and the walkers and ``[space]``, which an
    encounter replay depends on), each as a flat tuple (compare with :func:`changed_parts`)."""
    r = scene.robot
    return {
        "room": _flat(scene.room),
        "zones": _flat(scene.obstacles),
        "goal": _flat((scene.goal, scene.goal_tolerance)),
        "start": _flat((r.start, r.heading)),
        "robot": _flat((r.wheelbase, r.speed, r.slowdown_radius, r.min_speed)),
        "field": _flat(scene.field),
        "controller": _flat(scene.controller),
        "walkers": _flat(scene.walkers),
        "space": _flat(scene.space),
    }


def changed_parts(a: dict[str, tuple], b: dict[str, tuple], tol: float = FINGERPRINT_TOL,
                  parts: tuple[str, ...] = FINGERPRINT_PARTS) -> list[str]:
    """Names of the fingerprint parts (of ``parts``) that differ between a and b (numbers within
    tol agree)."""
    out = []
    for part in parts:
        x, y = a.get(part, ()), b.get(part, ())
        same = len(x) == len(y) and all(
            (p == q) if isinstance(p, str) or isinstance(q, str) else math.isclose(p, q, rel_tol=0, abs_tol=tol)
            for p, q in zip(x, y, strict=True)
        )
        if not same:
            out.append(part)
    return out


#: Rows of the metrics table: (label, keys in each run's metrics object; several keys show as "a / b").
METRIC_ROWS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("Mean deviation (m)", ("mean_deviation",)),
    ("Max deviation (m)", ("max_deviation",)),
    ("Reached goal", ("reached_goal",)),
    ("Time to goal (s)", ("time_to_goal",)),
    ("Entered a zone", ("entered_zone",)),
    ("Min clearance (m)", ("min_clearance",)),
    ("Heading TV (rad)", ("heading_tv",)),
    ("Path length (m)", ("path_length",)),
    ("Angle error train, median / p90 (°)", ("train_angle_error_deg", "train_angle_error_p90_deg")),
    ("Angle error held-out, median / p90 (°)", ("test_angle_error_deg", "test_angle_error_p90_deg")),
    ("Parameters", ("n_params",)),
    ("Fit time (s)", ("fit_seconds",)),
)


def _cell(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, dict):
        return " / ".join(_cell(x) for x in v.values())
    if isinstance(v, (list, tuple)):
        return " / ".join(_cell(x) for x in v)
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if not np.isfinite(f):
            return "—"
        return f"{f:.3g}" if abs(f) < 1000 else f"{f:.0f}"
    return str(v)


def metrics_markdown(metrics: dict, note: str = "") -> str:
    """The replay metrics as a markdown table: one column per run (Sliding mode / PBG / VFB).

    A value the learner did not report for a run (e.g. the teacher's angle error) shows "—".
    """
    head = "| | " + " | ".join(label for _, label in RUNS) + " |"
    rule = "|---|" + "---:|" * len(RUNS)
    rows = [head, rule]
    for label, keys in METRIC_ROWS:
        cells = []
        for run, _ in RUNS:
            obj = metrics.get(run) or {}
            if run == "teacher" and keys[0] in ("mean_deviation", "max_deviation"):
                cells.append("ref.")
            elif all(obj.get(k) is None for k in keys):
                cells.append("—")
            else:
                cells.append(" / ".join(_cell(obj.get(k)) for k in keys))
        if any(c not in ("—", "ref.") for c in cells):
            rows.append(f"| {label} | " + " | ".join(cells) + " |")
    out = "\n".join(rows)
    return f"{out}\n\n{note}" if note else out


def config_note(config: Any, metrics: dict) -> str:
    """One line naming the learner settings of a result (empty when there is no config)."""
    if config is None:
        return ""
    t = metrics.get("teacher") or {}
    split = (f" ({t['train_starts']} training / {t['test_starts']} held-out)"
             if "train_starts" in t and "test_starts" in t else "")
    return (f"Teacher *{config.teacher}*, {config.starts} start poses{split}, Z = {config.Z}, J = {config.J}, "
            f"R_max = {config.r_max:g} m, tracking noise {config.noise:g} m, ridge λ = {config.ridge:g}.")
