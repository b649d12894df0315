"""Replay folders and the metrics table (no viser here).

A replay folder is the ``LearnResult.save`` format of the learner (``scene.toml``,
``teacher.npz``, ``pbg.npz``, ``vfb.npz``, ``models.npz``, ``summary.json``). :func:`load_replay`
reads it with ``LearnResult.load`` and adds the checks the replay view relies on: every run is
finite, its times increase, and it starts at the scene's start pose (the three runs are compared
from the same start). Every problem is one :class:`ReplayLoadError` line naming the folder and
the file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ispace_viz.app.replay_data import RUNS
from ispace_viz.learn.pipeline import LearnResult, ReplayLoadError

#: Start-pose agreement required between a run's first row and the scene's start (m, rad).
START_TOL = 1e-6

def load_replay(directory: str | Path) -> LearnResult:
    """Load a replay folder; raises :class:`ReplayLoadError` (one line) on any problem."""
    d = Path(str(directory).strip()).expanduser()
    if not str(directory).strip():
        raise ReplayLoadError("replay folder: no folder given")
    if not d.is_dir():
        raise ReplayLoadError(f"{d}: not a folder")
    result = LearnResult.load(d)
    check_runs(result, d)
    return result


def check_runs(result: Any, where: Path | str) -> None:
    """The view's own consistency checks on a loaded result (see the module docstring)."""
    sc = result.scene
    start = np.array([sc.robot.start[0], sc.robot.start[1]])
    for key, _ in RUNS:
        traj = getattr(result, key)
        name = f"{where}/{key}.npz"
        cols = np.stack([traj.t, traj.x, traj.y, traj.phi])
        if len(traj) < 1 or not np.all(np.isfinite(cols)):
            raise ReplayLoadError(f"{name}: empty run or non-finite values")
        if len(traj) > 1 and not np.all(np.diff(traj.t) > 0):
            raise ReplayLoadError(f"{name}: times do not increase")
        gap = float(np.hypot(*(np.array([traj.x[0], traj.y[0]]) - start)))
        if gap > START_TOL:
            raise ReplayLoadError(
                f"{name}: starts at ({traj.x[0]:.3f}, {traj.y[0]:.3f}), not at scene.toml's start "
                f"({start[0]:.3f}, {start[1]:.3f}) — the runs do not belong to this scene")
