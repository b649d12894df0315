"""What one push of the live sandbox sends: the robot's pose and the walkers; with ``trail`` also the
trail and the scan lines; with ``full`` also the Status folder, the field info and the plots — in
one batch.

:meth:`Pusher.push` copies under the state's lock only the pose, the last controls and (full) the
record's O(1) snapshot (``Simulation.live_record``); the record's copy, the status text, the scan
and every viser write are made from those outside it.
"""

from __future__ import annotations

import numpy as np

from ispace_viz.app.draw import meshes
from ispace_viz.app.draw.target import Target
from ispace_viz.app.live.state import LiveState
from ispace_viz.app.live.status import LiveCopy, format_status, take_snapshot
from ispace_viz.app.live.view import LiveView
from ispace_viz.app.panels.panels import Panels
from ispace_viz.app.walkers.live import LiveWalkers, status_lines


class Pusher:
    """Sends the live state to the view, the walkers' nodes and the panels (any thread)."""

    def __init__(self, state: LiveState, target: Target, view: LiveView, walkers: LiveWalkers,
                 panels: Panels) -> None:
        self.state = state
        self.target = target
        self.view = view
        self.walkers = walkers
        self.panels = panels

    def push(self, full: bool = False, trail: bool = False) -> None:
        """Send the robot pose and the walkers; with ``trail`` the trail and scan too; with ``full``
        (which implies ``trail``) the status, field info and plots too — in one batch.

        A trail push reads only the record's x, y columns and the pose (``LiveRecord.path``); a full
        push copies the whole record and recomputes the final row's controls (the status and the
        plots show them), ~5× the cost — the live loop sends it half as often (issue 23).
        """
        st = self.state
        trail = trail or full
        with st.lock:
            sim = st.sim
            live = LiveCopy.of(sim)
            steer = sim.last_steering  # (θ, d₁) of the last step
            theta = steer[0] if steer is not None else 0.0
            inside = bool(steer is not None and steer[1] < 0)
            if trail:
                record = sim.live_record()  # O(1): views of the written rows; copied below, outside
            if full:
                playing, error, speed_ratio = st.play.playing, st.play.error, st.clock.speed_ratio
            show_scan = st.show_scan
            walkers = self.walkers.copy(sim)
        x, y, phi, scene = live.x, live.y, live.phi, live.scene
        if full:
            traj = record.trajectory()
            xs, ys = traj.x, traj.y
            snap = take_snapshot(live, traj, playing, error, speed_ratio)
            inside = bool(np.isfinite(snap.clearance) and snap.clearance < 0)
        elif trail:
            xs, ys = record.path()
        scan = meshes.scan_segments(x, y, phi, scene) if trail and show_scan else None
        with self.view.nodes, self.target.atomic():  # nodes first: a scene load may be rebuilding them
            self.view.update_robot(x, y, phi, theta, inside)
            self.walkers.draw(walkers)
            if trail:
                self.view.update_trail(xs, ys)
                self.view.update_scan(scan)
            if full:
                self.panels.set_status("  \n".join([format_status(snap), *status_lines(walkers)]))
                self.panels.show_field_info(snap.q, snap.q_auto, snap.delta_used, snap.clamped)
                self.panels.plots.update(traj, float(np.hypot(*scene.room)))
                self.panels.show_playing(snap.playing)
