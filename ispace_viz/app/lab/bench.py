"""The lab bench on a sandbox: the Map, Compare and Export folders (and the early refusal of
oversized uploads), attached with one call.

:func:`attach_lab` adds them to a running :class:`~ispace_viz.app.live.sandbox.SandboxApp` (after its
own folders) and returns the :class:`Lab` that owns them; :meth:`Lab.stop` ends their threads.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ispace_viz.app.lab.compare_panel import ComparePanel
from ispace_viz.app.lab.export_panel import ExportPanel
from ispace_viz.app.lab.map_panel import MapPanel
from ispace_viz.app.support.upload_watch import watch_uploads


@dataclass
class Lab:
    """The three lab folders of one sandbox."""

    map: MapPanel
    compare: ComparePanel
    export: ExportPanel

    def stop(self) -> None:
        self.compare.stop()
        self.map.stop()


def attach_lab(app: Any) -> Lab:
    """Add Map, Compare and Export to a sandbox (``app.panels.gate`` guards their inputs)."""
    gate = app.panels.gate

    def live_run():
        with app.lock:
            return app.sim.scene.name, app.sim.trajectory()

    watch_uploads(app.target, app.panels.upload, app.panels.set_scene_message)
    outcome = MapPanel(app, gate)
    return Lab(outcome, ComparePanel(app, gate), ExportPanel(app.target, live_run, lambda: outcome.map))
