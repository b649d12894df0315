"""The sliding-mode law (eq 11–19), its guards (clamp, barrier, saddle escape, exact step) and the
tricycle kinematics (eq 7)."""

from ispace_viz.core.control.guard import barrier_steering as barrier_steering
from ispace_viz.core.control.guard import clamp_steering as clamp_steering
from ispace_viz.core.control.guard import escape_frame as escape_frame
from ispace_viz.core.control.guard import saddle_escape as saddle_escape
from ispace_viz.core.control.guard import saddle_escape_at as saddle_escape_at
from ispace_viz.core.control.guard import verify_step as verify_step
from ispace_viz.core.control.law import EPSILON_MARGIN as EPSILON_MARGIN
from ispace_viz.core.control.law import LAWS as LAWS
from ispace_viz.core.control.law import MAX_RATE_STEP as MAX_RATE_STEP
from ispace_viz.core.control.law import MAX_STEP_DISTANCE_M as MAX_STEP_DISTANCE_M
from ispace_viz.core.control.law import ControllerParams as ControllerParams
from ispace_viz.core.control.law import LawOutput as LawOutput
from ispace_viz.core.control.law import barrier_rate_for as barrier_rate_for
from ispace_viz.core.control.law import equivalent_control as equivalent_control
from ispace_viz.core.control.law import fold as fold
from ispace_viz.core.control.law import integration_substeps as integration_substeps
from ispace_viz.core.control.law import overshoot_epsilon as overshoot_epsilon
from ispace_viz.core.control.law import path_curvature_term as path_curvature_term
from ispace_viz.core.control.law import reaching_time_bound as reaching_time_bound
from ispace_viz.core.control.law import sliding_mode_law as sliding_mode_law
from ispace_viz.core.control.law import sliding_surface as sliding_surface
from ispace_viz.core.control.law import speed_profile as speed_profile
from ispace_viz.core.control.law import steering_angle as steering_angle
from ispace_viz.core.control.law import switching_term as switching_term
from ispace_viz.core.control.robot import STRAIGHT_EPS as STRAIGHT_EPS
from ispace_viz.core.control.robot import tricycle_rates as tricycle_rates
from ispace_viz.core.control.robot import tricycle_step as tricycle_step
from ispace_viz.core.control.robot import wrap as wrap
