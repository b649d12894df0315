"""The live sandbox's GUI folders, in order: Scene, Simulation, Status, Field, Obstacles,
Robot & controller, View, Plots — one module per folder, each generated from the parameter
tables of :mod:`ispace_viz.app.panels.params`.

Every control maps a GUI event onto one call of the :class:`~ispace_viz.app.panels.contract.SandboxControls`
it was given (the live sandbox provides them); values are written back from the scene
(:meth:`Panels.sync_from_scene`, :meth:`Panels.sync_values`) with the callbacks muted in that
thread. Every value from the browser passes one gate (:attr:`Panels.gate`), whose notes go to
the Scene folder's message.
"""

from __future__ import annotations

import viser

from ispace_viz.app.panels import params as P
from ispace_viz.app.panels.contract import SandboxControls
from ispace_viz.app.panels.field_folder import FieldFolder
from ispace_viz.app.panels.obstacles_folder import ObstaclesFolder
from ispace_viz.app.panels.plots import Plots
from ispace_viz.app.panels.robot_folder import RobotFolder
from ispace_viz.app.panels.scene_folder import SceneFolder
from ispace_viz.app.panels.simulation_folder import SimulationFolder
from ispace_viz.app.panels.view_folder import ViewFolder
from ispace_viz.app.panels.widgets import write_values
from ispace_viz.app.support.gate import GuiGate
from ispace_viz.app.support.muting import Mute
from ispace_viz.core.world import Scene
from ispace_viz.scene import LoadedScene

#: The scene's own parameters (the sliders the scene writes back).
SCENE_PARAMS = (*P.FIELD_PARAMS, *P.ROBOT_PARAMS, *P.SIM_PARAMS)


class Panels:
    """All GUI folders of one sandbox.

    Args:
        app: the sandbox controls the GUI events call.
        layer_visible: initial visibility of the field layers ("arrows", "streamlines",
            "equidistant", "saddles").

    Attributes:
        sliders: key → slider of every scene parameter (Simulation, Field, Obstacles, Robot).
        show: layer key → its checkbox (Field, Robot & controller, View).
        gate: every value from the browser passes it (range, type, finiteness) first.
    """

    def __init__(self, app: SandboxControls, layer_visible: dict[str, bool]) -> None:
        self.app = app
        self.mute = Mute()
        self.gate = GuiGate(self.mute, lambda line: self.set_scene_message(line))
        gui = app.target.gui
        args = (gui, app, self.gate, self.mute)
        self.scene_file = SceneFolder(*args)
        self.simulation = SimulationFolder(*args)
        with gui.add_folder("Status"):
            self.status = gui.add_markdown("")
        self.field = FieldFolder(*args, layer_visible)
        self.obstacles = ObstaclesFolder(*args)
        self.robot = RobotFolder(*args)
        self.view = ViewFolder(*args)
        with gui.add_folder("Plots", expand_by_default=False):
            self.plots = Plots(gui)
        self.sliders: dict[str, viser.GuiSliderHandle] = {**self.simulation.sliders, **self.field.sliders,
                                                          **self.obstacles.sliders, **self.robot.sliders}
        self.show: dict[str, viser.GuiCheckboxHandle] = {**self.field.show, **self.robot.show, **self.view.show}
        self.gate.remember(self.field.density, self.field.color_mode, self.view.show_gizmos, self.simulation.loop,
                           *self.show.values())

    # ---- scene → GUI ---------------------------------------------------------------------------
    def sync_values(self, scene: Scene) -> None:
        """Write slider values that differ from the scene (after a drag turned a zone or the start)."""
        with self.mute():
            write_values(self.sliders, SCENE_PARAMS, scene, changed_only=True)
            self.obstacles.sync_values(scene)

    def sync_from_scene(self, scene: Scene) -> None:
        """Write every control's value from a (newly loaded) scene."""
        with self.mute():
            write_values(self.sliders, SCENE_PARAMS, scene)
            self.field.sync(scene)
            self.robot.sync(scene)
            self.scene_file.sync(scene)
        self.obstacles.sync_zone_list(scene)

    # ---- what the live sandbox shows -----------------------------------------------------------
    def set_status(self, markdown: str) -> None:
        self.status.content = markdown

    def set_scene_message(self, markdown: str) -> None:
        self.scene_file.set_message(markdown)

    def show_scene_message(self, loaded: LoadedScene, verb: str) -> None:
        self.scene_file.show_loaded(loaded, verb)

    def show_field_info(self, q: tuple[float, ...], auto: bool, delta_used: float, clamped: bool) -> None:
        self.field.show_info(q, auto, delta_used, clamped)

    def show_playing(self, playing: bool) -> None:
        self.simulation.show_playing(playing)

    def gizmos_wanted(self) -> bool:
        return self.view.gizmos_wanted()
