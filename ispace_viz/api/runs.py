"""One headless run for the Python API — the code path of ``ispace-viz run``.

:func:`run` is what the ``run`` command calls: the same field, the same engine (the robot among its
walkers on a walker scene), the same summary; its :attr:`RunResult.summary` *is* ``run --json``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from ispace_viz.api.scenes import SceneFile, SceneLike, as_scene_file
from ispace_viz.core.field.navigation import NavigationField
from ispace_viz.core.run.record import Trajectory
from ispace_viz.core.run.sim import run as run_scene
from ispace_viz.core.run.sim import summarize
from ispace_viz.jsonout import dumps


@dataclass(frozen=True)
class RunResult:
    """What one run produced.

    Attributes:
        scene: the scene that ran.
        field: its navigation field (q per zone, δ after clamping).
        trajectory: the per-step record (``t, x, y, phi, theta, v, sigma, …``; ``run --out``).
        summary: the ``ispace-viz run --json`` object: ``reached_goal``, ``time_to_goal`` (s or
            None), ``min_clearance`` (m), ``switch_count``, ``reaching_time`` and its bound (s), …,
            ``wall_seconds`` and ``steps_per_second`` (wall clock of this run).
    """

    scene: SceneFile
    field: NavigationField
    trajectory: Trajectory
    summary: dict[str, Any]

    def __getitem__(self, key: str) -> Any:
        """A summary value: ``result["time_to_goal"]``."""
        return self.summary[key]

    def to_json(self) -> str:
        """The summary as strict JSON (what ``run --json`` prints)."""
        return dumps(self.summary)

    def save(self, path: str) -> None:
        """Write the per-step record as ``.npz`` or ``.csv`` (``run --out``)."""
        self.trajectory.save(path)

    def plot(self, ax: Any = None, field_lines: bool = True) -> Any:
        """Draw the room, the zones, the goal and the robot's path on a matplotlib Axes.

        Args:
            ax: an Axes to draw on; None makes a new figure (pyplot's if pyplot is already imported,
                as in a notebook, else a plain Agg figure that needs no display).
            field_lines: also draw gradient lines of the field (grey), Fig 8 style.

        Returns:
            The Axes (its figure: ``ax.figure``, e.g. ``ax.figure.savefig("run.png")``).
        """
        from ispace_viz.api.plots import plot_run

        return plot_run(self, ax, field_lines)

    def __repr__(self) -> str:
        s = self.summary
        end = (f"reached the goal at {s['time_to_goal']:.2f} s" if s["reached_goal"]
               else f"{s['end_reason']} at {s['duration']:.2f} s")
        return (f"RunResult({s['scene']}: {end}, {s['switch_count']} switches, "
                f"min clearance {s['min_clearance']:.3f} m)")


def run(scene: SceneLike) -> RunResult:
    """Run a scene headless until its goal, its duration or the robot leaves the room.

    Args:
        scene: a scene (:func:`ispace_viz.load_scene`, changed with ``.with_``) or a file path.

    Returns:
        A :class:`RunResult`; ``result.summary`` holds the same numbers as
        ``ispace-viz run SCENE --json`` (the wall-clock keys aside).
    """
    sf = as_scene_file(scene)
    s = sf.scene
    field = s.build_field()
    t0 = time.perf_counter()
    extra: dict[str, Any] = {}
    if s.walkers:  # the robot among walkers: the field is rebuilt from their zones every step
        from ispace_viz.learn.crowd_nav import walker_controller_for
        from ispace_viz.learn.space import run_scene_walkers

        traj, extra = run_scene_walkers(s, make=walker_controller_for(s))
    else:
        traj = run_scene(s, field)
    wall = time.perf_counter() - t0
    summary = summarize(traj, s, field)
    summary.update(extra)
    summary["wall_seconds"] = wall
    summary["steps_per_second"] = summary["steps"] / wall if wall > 0 else None
    return RunResult(sf, field, traj, summary)
