"""Running robots: the one episode engine, the live/headless single run, the batch, the record and
the run metrics."""

from ispace_viz.core.run.batch import BatchResult as BatchResult
from ispace_viz.core.run.batch import StartGrid as StartGrid
from ispace_viz.core.run.batch import rollout as rollout
from ispace_viz.core.run.batch import start_grid as start_grid
from ispace_viz.core.run.engine import PROGRESS_EVERY as PROGRESS_EVERY
from ispace_viz.core.run.engine import RECORDS as RECORDS
from ispace_viz.core.run.engine import Cancelled as Cancelled
from ispace_viz.core.run.engine import Controller as Controller
from ispace_viz.core.run.engine import Controls as Controls
from ispace_viz.core.run.engine import Episode as Episode
from ispace_viz.core.run.engine import controls_of as controls_of
from ispace_viz.core.run.engine import run_episodes as run_episodes
from ispace_viz.core.run.engine import zone_data as zone_data
from ispace_viz.core.run.metrics import REACHED_SIGMA as REACHED_SIGMA
from ispace_viz.core.run.metrics import SIGMA_ROUNDOFF as SIGMA_ROUNDOFF
from ispace_viz.core.run.metrics import beta_flips as beta_flips
from ispace_viz.core.run.metrics import detour as detour
from ispace_viz.core.run.metrics import heading_total_variation as heading_total_variation
from ispace_viz.core.run.metrics import path_length as path_length
from ispace_viz.core.run.metrics import reaching as reaching
from ispace_viz.core.run.metrics import run_metrics as run_metrics
from ispace_viz.core.run.metrics import summarize as summarize
from ispace_viz.core.run.metrics import switch_count as switch_count
from ispace_viz.core.run.record import ColumnRecorder as ColumnRecorder
from ispace_viz.core.run.record import LiveRecord as LiveRecord
from ispace_viz.core.run.record import RowRecorder as RowRecorder
from ispace_viz.core.run.record import Trajectory as Trajectory
from ispace_viz.core.run.record import final_row as final_row
from ispace_viz.core.run.sim import ControllerMaker as ControllerMaker
from ispace_viz.core.run.sim import Simulation as Simulation
from ispace_viz.core.run.sim import SlidingController as SlidingController
from ispace_viz.core.run.sim import control_step as control_step
from ispace_viz.core.run.sim import run as run
from ispace_viz.core.run.sim import sliding_maker as sliding_maker
