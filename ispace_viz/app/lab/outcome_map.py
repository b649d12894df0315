"""The outcome map of a scene (pure numpy): one batch rollout from a grid of starts, cell by cell.

:func:`map_outcomes` runs :func:`ispace_viz.core.run.batch.rollout` from every start of
:func:`ispace_viz.core.run.batch.start_grid` (free cell centres × K headings) and folds the K
headings of each cell into one cell outcome, the worst of them, in this order:
touched a walker > left the room > entered a security zone > timeout > reached the goal. On a scene
with walkers every start has its own walkers run (:func:`ispace_viz.learn.walker_batch.walker_rollout`:
they start with the robot, under the scene's ``[space]`` navigation). A cell whose starts all
reached the goal is coloured by its mean time to goal (:data:`TIME_STOPS`, short = yellow,
long = dark blue); the other outcomes have their own colours (:data:`OUTCOME_COLORS`).
:meth:`OutcomeMap.save_npz` writes the arrays behind the picture.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ispace_viz.core.rules import END_REASONS, GOAL, LEFT_ROOM, TIMEOUT
from ispace_viz.core.run.batch import BatchResult, rollout, start_grid
from ispace_viz.core.world import Scene
from ispace_viz.learn.walker_batch import WalkerBatch, walker_rollout

Array = np.ndarray

#: Cell outcomes (index = cell code); "none" = no start in the cell (inside a zone or at the goal).
CELL_OUTCOMES = ("none", "reached", "timeout", "entered", "left_room", "collided")
NONE, REACHED, TIMED_OUT, ENTERED, LEFT, COLLIDED = range(6)
#: Colours (RGB) of the outcomes that are not a time to goal.
OUTCOME_COLORS: dict[str, tuple[int, int, int]] = {
    "timeout": (150, 150, 150),    # grey: still driving when the duration ran out
    "entered": (220, 30, 30),      # red: a start whose run crossed into a security zone
    "left_room": (200, 40, 200),   # magenta: drove out through a wall
    "collided": (255, 140, 0),     # orange: among walkers, the robot's body touched a walker's
}
#: Time-to-goal colour scale (viridis stops, reversed: short = yellow, long = dark blue).
TIME_STOPS = np.array([(253, 231, 37), (94, 201, 98), (33, 145, 140), (59, 82, 139), (68, 1, 84)], float)


class MapCancelled(Exception):
    """Raised out of the rollout's progress callback when the user pressed Cancel."""


@dataclass(frozen=True)
class OutcomeMap:
    """One sweep of a scene, per start and folded per cell.

    Attributes:
        scene: the scene that was mapped.
        xs, ys: (n,) cell-centre coordinates, m.
        headings: (K,) start headings, rad.
        free: (n, n) bool, [i, j] = cell (xs[i], ys[j]) has starts.
        index: (M, 3) int (i, j, k) of each start.
        result: the batch rollout of the M starts.
        cell: (n, n) int cell outcome (index into :data:`CELL_OUTCOMES`).
        cell_time: (n, n) mean time to goal of a cell whose starts all reached it, s (NaN otherwise).
    """

    scene: Scene
    xs: Array
    ys: Array
    headings: Array
    free: Array
    index: Array
    result: BatchResult
    cell: Array
    cell_time: Array

    @property
    def n(self) -> int:
        return int(self.xs.size)

    @property
    def cell_size(self) -> tuple[float, float]:
        W, D = self.scene.room
        return W / self.n, D / self.n

    def shares(self) -> dict[str, float]:
        """Fractions of the starts that reached the goal, entered a zone, left the room, timed out."""
        r = self.result
        m = max(len(r), 1)
        out = {"reached": float(np.count_nonzero(r.reached)) / m,
                "entered": float(np.count_nonzero(r.entered_zone)) / m,
                "left_room": float(np.count_nonzero(r.end_code == LEFT_ROOM)) / m,
                "timeout": float(np.count_nonzero(r.end_code == TIMEOUT)) / m}
        if isinstance(r, WalkerBatch):
            out["collided"] = float(np.count_nonzero(r.collided)) / m
        return out

    def status_line(self) -> str:
        """"N starts: X% reached, Y% entered, Z% left the room" (and the timeouts, if any), then the detour
        (path length / straight line) of the starts that reached the goal: median and worst."""
        s = self.shares()
        line = (f"{len(self.result)} starts: {100 * s['reached']:.0f}% reached, {100 * s['entered']:.0f}% entered, "
                f"{100 * s['left_room']:.0f}% left the room")
        if s["timeout"] > 0:
            line += f", {100 * s['timeout']:.0f}% timed out"
        if "collided" in s:
            line += f", {100 * s['collided']:.0f}% touched a walker"
        det = self.result.detour(self.scene)[self.result.reached]
        det = det[np.isfinite(det)]
        if det.size:
            line += f"; detour median {np.median(det):.2f}, worst {det.max():.2f}"
        return line

    def time_range(self) -> tuple[float, float] | None:
        """(shortest, longest) mean time to goal over the reached cells, s (None if none)."""
        t = self.cell_time[np.isfinite(self.cell_time)]
        return (float(t.min()), float(t.max())) if t.size else None

    def colors(self) -> Array:
        """(n, n, 3) uint8 colour of each cell (cells without starts: 0)."""
        out = np.zeros((self.n, self.n, 3), np.uint8)
        rng = self.time_range()
        if rng is not None:
            lo, hi = rng
            reached = self.cell == REACHED
            out[reached] = time_colors(self.cell_time[reached], lo, hi)
        for code, name in ((TIMED_OUT, "timeout"), (ENTERED, "entered"), (LEFT, "left_room"), (COLLIDED, "collided")):
            out[self.cell == code] = OUTCOME_COLORS[name]
        return out

    def cell_at(self, x: float, y: float) -> tuple[int, int] | None:
        """(i, j) of the cell containing floor point (x, y), None outside the room."""
        W, D = self.scene.room
        if not (0.0 <= x <= W and 0.0 <= y <= D):
            return None
        n = self.n
        return min(int(x / W * n), n - 1), min(int(y / D * n), n - 1)

    def save_npz(self) -> bytes:
        """The map as ``.npz`` bytes: grid, per-start outcomes (the sweep's columns), per-cell codes."""
        r = self.result
        buf = io.BytesIO()
        np.savez(buf, scene=np.array(self.scene.name), xs=self.xs, ys=self.ys, headings=self.headings,
                 free=self.free, index=self.index, starts=r.starts, reached=r.reached, end_code=r.end_code,
                 end_reasons=np.array(END_REASONS), time=r.time, steps=r.steps,
                 min_clearance=r.min_clearance, entered_zone=r.entered_zone, final=r.final, cell=self.cell,
                 cell_outcomes=np.array(CELL_OUTCOMES), cell_time=self.cell_time,
                 **({"collided": r.collided, "min_walker_distance": r.min_walker_distance}
                    if isinstance(r, WalkerBatch) else {}))
        return buf.getvalue()


def time_colors(t: Array, lo: float, hi: float) -> Array:
    """(N, 3) uint8 colours of times t on the time-to-goal scale from lo (yellow) to hi (dark blue)."""
    u = np.zeros_like(t, dtype=float) if hi <= lo else np.clip((np.asarray(t, float) - lo) / (hi - lo), 0.0, 1.0)
    pos = u * (len(TIME_STOPS) - 1)
    k = np.minimum(pos.astype(int), len(TIME_STOPS) - 2)
    f = (pos - k)[:, None]
    return np.round(TIME_STOPS[k] * (1 - f) + TIME_STOPS[k + 1] * f).astype(np.uint8)


def fold_cells(n: int, index: Array, result: BatchResult) -> tuple[Array, Array]:
    """(cell outcome (n, n), mean time to goal (n, n)) from per-start outcomes (worst heading wins)."""
    per_start = np.where(result.end_code == LEFT_ROOM, LEFT,
                         np.where(result.entered_zone, ENTERED,
                                  np.where(result.end_code == GOAL, REACHED, TIMED_OUT)))
    if isinstance(result, WalkerBatch):
        per_start = np.where(result.collided, COLLIDED, per_start)
    cell = np.zeros((n, n), np.int64)
    np.maximum.at(cell, (index[:, 0], index[:, 1]), per_start)
    tsum = np.zeros((n, n))
    cnt = np.zeros((n, n))
    np.add.at(tsum, (index[:, 0], index[:, 1]), result.time)
    np.add.at(cnt, (index[:, 0], index[:, 1]), 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_t = np.where(cell == REACHED, tsum / cnt, np.nan)
    return cell, mean_t


def map_outcomes(scene: Scene, n: int, k: int,
                 progress: Callable[[float, int], None] | None = None, models: list | None = None) -> OutcomeMap:
    """Sweep the scene from an n×n grid × k headings (raises :class:`MapCancelled` from ``progress``);
    among walkers each start with its own walkers (``models``: their learned habits, for ``predict =
    "habit"``; observed first if None)."""
    field = scene.build_field()
    grid = start_grid(scene, n, k, field)
    if scene.walkers:
        result: BatchResult = walker_rollout(scene, grid.starts, models, progress=progress)
    else:
        result = rollout(scene, grid.starts, field=field, progress=progress)
    cell, cell_time = fold_cells(n, grid.index, result)
    return OutcomeMap(scene, grid.xs, grid.ys, grid.headings, grid.free, grid.index, result, cell, cell_time)


def same_map_scene(a: Scene, b: Scene) -> bool:
    """True if a map of ``a`` is still a map of ``b`` (the start pose plays no part in it)."""
    return replace(a, robot=replace(a.robot, start=b.robot.start, heading=b.robot.heading)) == b
