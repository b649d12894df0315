"""Live time plots of the run with viser's built-in uPlot: σ(t), steering θ(t), clearance(t)."""

from __future__ import annotations

import numpy as np
import viser

from ispace_viz.app.draw.meshes import strided_rows
from ispace_viz.core.run.sim import Trajectory

#: Points sent per plot at most (the record is down-sampled by a stride).
MAX_POINTS = 600


def _downsample(n: int) -> np.ndarray:
    return strided_rows(0, n, -(-n // MAX_POINTS))


class Plots:
    """Three uPlot charts in the current GUI container; :meth:`update` feeds them a trajectory."""

    SPECS = (
        ("sigma", "σ sliding surface (deg)", "#d62728"),
        ("theta", "θ steering (deg)", "#1f77b4"),
        ("clearance", "clearance d₁ (m)", "#2ca02c"),
    )

    def __init__(self, gui: viser.GuiApi) -> None:
        empty = (np.zeros(2), np.zeros(2))
        self.handles: dict[str, viser.GuiUplotHandle] = {}
        for key, label, color in self.SPECS:
            self.handles[key] = gui.add_uplot(
                empty,
                ({"label": "t (s)"}, {"label": label, "stroke": color, "width": 1.5}),
                scales={"x": {"time": False, "auto": True}},
                legend={"show": True},
                aspect=2.2,
            )

    def series(self, traj: Trajectory, room_diag: float) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """The (t, y) arrays each plot shows: finite values only (clearance capped to the room)."""
        idx = _downsample(len(traj))
        t = traj.t[idx].astype(float)
        out = {
            "sigma": np.degrees(traj.sigma[idx]),
            "theta": np.degrees(traj.theta[idx]),
            "clearance": np.minimum(traj.clearance[idx], room_diag),
        }
        return {k: (t, np.nan_to_num(v, nan=0.0, posinf=room_diag, neginf=-room_diag)) for k, v in out.items()}

    def update(self, traj: Trajectory, room_diag: float) -> None:
        if len(traj) < 2:
            return
        for key, (t, y) in self.series(traj, room_diag).items():
            self.handles[key].data = (t, y)
