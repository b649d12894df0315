"""Batch rollouts over a grid of start poses for the Python API — the code path of ``ispace-viz sweep``.

:func:`sweep` builds the start grid (every free cell centre × K headings), rolls every start out
at once with the batch engine (:func:`ispace_viz.core.run.batch.rollout`) and summarises;
:func:`summarize_sweep` is the ``sweep --json`` object and :func:`save_map` its ``--out`` file,
so the command and a notebook get the same numbers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ispace_viz.api.scenes import SceneFile, SceneLike, as_scene_file
from ispace_viz.core.run.batch import END_REASONS, BatchResult, StartGrid, rollout, start_grid
from ispace_viz.core.world import Scene
from ispace_viz.jsonout import dumps
from ispace_viz.scene import SceneError, scene_to_toml

#: Allowed grid sizes (cells per side) and headings per cell, inclusive.
GRID_RANGE = (1, 2000)
HEADINGS_RANGE = (1, 360)

#: What :func:`save_map` (``sweep --out``) writes. M = number of starts, N = grid size, K = headings.
MAP_KEYS = {
    "starts": "(M, 3) start poses [x m, y m, heading rad]",
    "index": "(M, 3) int grid index (i, j, k): x = xs[i], y = ys[j], heading = headings[k]",
    "reached": "(M,) bool, goal reached",
    "end_code": "(M,) int8, index into end_reasons",
    "end_reasons": "names of the end codes: running, goal, timeout, left_room",
    "time": "(M,) s, time at the end of the run (time to goal where reached)",
    "steps": "(M,) int, steps taken",
    "min_clearance": "(M,) m, smallest signed distance to a zone (< 0: entered; inf: no zones)",
    "entered_zone": "(M,) bool",
    "final": "(M, 3) final poses",
    "xs": "(N,) m, x of the grid's cell centres",
    "ys": "(N,) m, y of the grid's cell centres",
    "headings": "(K,) rad",
    "free": "(N, N) bool [i, j]: the cell centre is a start (outside every zone, not at the goal)",
    "reached_map": "(N, N) share of the K headings that reach the goal (NaN where not free)",
    "entered_map": "(N, N) share of the K headings that enter a zone (NaN where not free)",
    "room": "(2,) m, room width and depth",
    "goal": "(2,) m",
    "dt": "s, time step",
    "scene_name": "str",
    "scene_toml": "str, the scene as run (ispace_viz.scene.scene_to_toml)",
}


def check_counts(grid: int, headings: int, prefix: str = "") -> None:
    """Refuse a grid size or heading count outside :data:`GRID_RANGE` / :data:`HEADINGS_RANGE`.

    Args:
        prefix: put before the names in the error (``"--"`` for the command's options).

    Raises:
        SceneError: one line, e.g. ``--grid: 0: must be an integer in 1..2000``.
    """
    for name, value, (lo, hi) in (("grid", grid, GRID_RANGE), ("headings", headings, HEADINGS_RANGE)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
            raise SceneError(prefix + name, str(value), f"must be an integer in {lo}..{hi}")


def summarize_sweep(scene: Scene, grid: StartGrid, res: BatchResult) -> dict:
    """The ``sweep --json`` object (strict-JSON-safe values)."""
    m = len(res)
    share = (lambda mask: float(np.count_nonzero(mask)) / m) if m else (lambda mask: None)
    times = res.time[res.reached]
    det = res.detour(scene)[res.reached]
    det = det[np.isfinite(det)]
    finite_c = res.min_clearance[np.isfinite(res.min_clearance)]
    codes = {name: share(res.end_code == i) for i, name in enumerate(END_REASONS) if name != "running"}
    return {
        "scene": scene.name,
        "grid": int(grid.xs.size),
        "headings": int(grid.headings.size),
        "free_cells": int(np.count_nonzero(grid.free)),
        "starts": int(m),
        "reached_share": share(res.reached),
        "entered_share": share(res.entered_zone),
        "end_shares": codes,
        "min_clearance": float(finite_c.min()) if finite_c.size else None,
        "median_min_clearance": float(np.median(finite_c)) if finite_c.size else None,
        "time_to_goal_median": float(np.median(times)) if times.size else None,
        "time_to_goal_max": float(times.max()) if times.size else None,
        # path quality of the starts that reached the goal: path length / straight-line distance
        "detour_median": float(np.median(det)) if det.size else None,
        "detour_max": float(det.max()) if det.size else None,
        "robot_steps": int(res.robot_steps),
        "seconds": float(res.seconds),
        "robot_steps_per_second": res.robot_steps / res.seconds if res.seconds > 0 else None,
    }


def cell_shares(grid: StartGrid, res: BatchResult) -> tuple[np.ndarray, np.ndarray]:
    """Per grid cell, the share of its headings that reach the goal and that enter a zone.

    Returns:
        (reached_map, entered_map), each (N, N) indexed [i, j] for (xs[i], ys[j]); NaN where the
        cell is not free (no start there).
    """
    n = grid.xs.size
    reached_map = np.full((n, n), np.nan)
    entered_map = np.full((n, n), np.nan)
    if len(res):
        i, j = grid.index[:, 0], grid.index[:, 1]
        cnt = np.zeros((n, n))
        np.add.at(cnt, (i, j), 1.0)
        r = np.zeros((n, n))
        e = np.zeros((n, n))
        np.add.at(r, (i, j), res.reached.astype(float))
        np.add.at(e, (i, j), res.entered_zone.astype(float))
        reached_map[grid.free] = (r / np.maximum(cnt, 1))[grid.free]
        entered_map[grid.free] = (e / np.maximum(cnt, 1))[grid.free]
    return reached_map, entered_map


def save_map(path: str, scene: Scene, grid: StartGrid, res: BatchResult) -> None:
    """Write the ``--out`` file (keys documented in :data:`MAP_KEYS`)."""
    reached_map, entered_map = cell_shares(grid, res)
    np.savez_compressed(
        path, starts=res.starts, index=grid.index, reached=res.reached, end_code=res.end_code,
        end_reasons=np.array(END_REASONS), time=res.time, steps=res.steps, min_clearance=res.min_clearance,
        entered_zone=res.entered_zone, final=res.final, xs=grid.xs, ys=grid.ys, headings=grid.headings,
        free=grid.free, reached_map=reached_map, entered_map=entered_map, room=np.array(scene.room, float),
        goal=np.array(scene.goal, float), dt=np.array(scene.sim.dt), scene_name=np.array(scene.name),
        scene_toml=np.array(scene_to_toml(scene)),
    )


@dataclass(frozen=True)
class SweepResult:
    """What one sweep produced.

    Attributes:
        scene: the scene swept (its own start pose is not one of the starts).
        grid: the start grid (cell centres ``xs``, ``ys`` in m, ``headings`` in rad, ``free``, ``starts``).
        batch: per-start outcomes (``reached``, ``time`` s, ``min_clearance`` m, ``end_code``, …).
        summary: the ``ispace-viz sweep --json`` object (``reached_share``, ``entered_share``,
            ``end_shares``, ``time_to_goal_median`` s, ``detour_median``, …, ``seconds`` wall clock).
    """

    scene: SceneFile
    grid: StartGrid
    batch: BatchResult
    summary: dict[str, Any]

    def __getitem__(self, key: str) -> Any:
        """A summary value: ``result["reached_share"]``."""
        return self.summary[key]

    def to_json(self) -> str:
        """The summary as strict JSON (what ``sweep --json`` prints)."""
        return dumps(self.summary)

    def cell_shares(self) -> tuple[np.ndarray, np.ndarray]:
        """(reached_map, entered_map): per cell the share of its headings that reach the goal and
        that enter a zone, (N, N) [i, j], NaN where no start (:func:`cell_shares`)."""
        return cell_shares(self.grid, self.batch)

    def save(self, path: str) -> None:
        """Write the per-start outcomes and grid metadata as ``.npz`` (``sweep --out``; :data:`MAP_KEYS`)."""
        if not str(path).endswith(".npz"):
            raise SceneError("out", str(path), "must end in .npz")
        save_map(path, self.scene.scene, self.grid, self.batch)

    def plot(self, ax: Any = None) -> Any:
        """Draw each grid cell's share of headings that reach the goal, over the room and its zones.

        Cells where a heading entered a zone are outlined in red. ``ax`` as in
        :meth:`ispace_viz.api.runs.RunResult.plot`; returns the Axes.
        """
        from ispace_viz.api.plots import plot_sweep

        return plot_sweep(self, ax)

    def __repr__(self) -> str:
        s = self.summary
        pct = lambda v: "-" if v is None else f"{100 * v:.1f}%"  # noqa: E731
        return (f"SweepResult({s['scene']}: {s['starts']} starts, {pct(s['reached_share'])} reached, "
                f"{pct(s['entered_share'])} entered)")


def sweep(scene: SceneLike, grid: int = 20, headings: int = 8,
          progress: Callable[[float, str], None] | None = None) -> SweepResult:
    """Roll out every free cell centre of a grid × headings at once (``ispace-viz sweep``).

    Args:
        scene: a scene (:func:`ispace_viz.load_scene`) or a file path.
        grid: N, the grid's cells per side (1..2000); the room is cut into N × N cells.
        headings: K start headings per cell, 2πk/K rad (1..360).
        progress: called as the batch runs with (fraction done 0..1, a message "R/M running": R
            robots of M still driving), the form :class:`ispace_viz.commands.progress.ProgressReporter` takes.

    Returns:
        A :class:`SweepResult`; ``result.summary`` holds the numbers of ``sweep --json``.

    Raises:
        SceneError: a grid or heading count out of range (one line).
    """
    check_counts(grid, headings)
    sf = as_scene_file(scene)
    s = sf.scene
    field = s.build_field()
    starts = start_grid(s, int(grid), int(headings), field)
    total = len(starts.starts)
    report = None if progress is None else (lambda frac, running: progress(frac, f"{running}/{total} running"))
    res = rollout(s, starts.starts, field, progress=report)
    return SweepResult(sf, starts, res, summarize_sweep(s, starts, res))
