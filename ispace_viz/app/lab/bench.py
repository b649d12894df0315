"""The lab bench of a session: the Map, Compare and Export folders (after the live sandbox's own).

:class:`Lab` builds the three and owns them; :meth:`Lab.stop` ends their threads.
"""

from __future__ import annotations

from collections.abc import Callable

from ispace_viz.app.lab.compare_panel import ComparePanel
from ispace_viz.app.lab.export_panel import ExportPanel
from ispace_viz.app.lab.map_panel import MapPanel
from ispace_viz.app.stage import LiveRoom, Stage
from ispace_viz.app.support.gate import GuiGate
from ispace_viz.core.run.record import Trajectory
from ispace_viz.core.run.sim import ControllerMaker, sliding_maker


class Lab:
    """The three lab folders of one session.

    Args:
        live: the live sandbox.
        stage: the room the compare shows in.
        gate: the live panels' input gate (the map's and the compare's values pass it).
        live_run: (scene name, the live run since the last reset) — Export's Download run.
        controllers: how the compare's rooms get their controllers (the live sandbox's: among walkers
            each room runs its own walkers).
    """

    def __init__(self, live: LiveRoom, stage: Stage, gate: GuiGate,
                 live_run: Callable[[], tuple[str, Trajectory]], controllers: ControllerMaker = sliding_maker) -> None:
        self.map = MapPanel(live, gate)
        self.compare = ComparePanel(live, stage, gate, controllers)
        self.export = ExportPanel(live.target, live_run, lambda: self.map.map)

    def stop(self) -> None:
        self.compare.stop()
        self.map.stop()
