"""Scalar twins of the one-robot step (Python floats; each mirrors one vectorized function and is
tested one to one against it)."""

from ispace_viz.core.scalar.field import PRUNE_MARGIN_M as PRUNE_MARGIN_M
from ispace_viz.core.scalar.field import FastPathUnavailable as FastPathUnavailable
from ispace_viz.core.scalar.field import ScalarField as ScalarField
from ispace_viz.core.scalar.field import ScalarSample as ScalarSample
from ispace_viz.core.scalar.field import closest_local_scalar as closest_local_scalar
from ispace_viz.core.scalar.guard import barrier_steering_scalar as barrier_steering_scalar
from ispace_viz.core.scalar.guard import saddle_escape_scalar as saddle_escape_scalar
from ispace_viz.core.scalar.guard import verify_step_scalar as verify_step_scalar
from ispace_viz.core.scalar.step import ScalarController as ScalarController
from ispace_viz.core.scalar.step import ScalarStep as ScalarStep
from ispace_viz.core.scalar.step import end_code_scalar as end_code_scalar
from ispace_viz.core.scalar.step import tricycle_step_scalar as tricycle_step_scalar
from ispace_viz.core.scalar.step import wrap_scalar as wrap_scalar
