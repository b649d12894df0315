"""The live sandbox's GUI folders, one module each (Scene, Simulation, Field, Obstacles,
Robot & controller, View, Plots), generated from the parameter tables of :mod:`.params`; they
call the sandbox only through :class:`SandboxControls`.
"""

from ispace_viz.app.panels.contract import SandboxControls as SandboxControls
from ispace_viz.app.panels.field_folder import FieldFolder as FieldFolder
from ispace_viz.app.panels.obstacles_folder import ObstaclesFolder as ObstaclesFolder
from ispace_viz.app.panels.panels import Panels as Panels
from ispace_viz.app.panels.params import ARROW_DENSITY as ARROW_DENSITY
from ispace_viz.app.panels.params import FIELD_PARAMS as FIELD_PARAMS
from ispace_viz.app.panels.params import ROBOT_PARAMS as ROBOT_PARAMS
from ispace_viz.app.panels.params import SIM_PARAMS as SIM_PARAMS
from ispace_viz.app.panels.params import TIME_SCALE as TIME_SCALE
from ispace_viz.app.panels.params import ZONE_PARAMS as ZONE_PARAMS
from ispace_viz.app.panels.plots import Plots as Plots
from ispace_viz.app.panels.robot_folder import RobotFolder as RobotFolder
from ispace_viz.app.panels.scene_folder import SceneFolder as SceneFolder
from ispace_viz.app.panels.simulation_folder import SimulationFolder as SimulationFolder
from ispace_viz.app.panels.view_folder import ViewFolder as ViewFolder
