"""The harmonic navigation field: one zone's conformal field, the walls' (the goal's sink), the
closest-zone switching with its boundary-layer blend and junctions (docs/maths.md)."""

from ispace_viz.core.field.junction import BlendBoundaries as BlendBoundaries
from ispace_viz.core.field.junction import blend_closest as blend_closest
from ispace_viz.core.field.junction import boundary_derivatives as boundary_derivatives
from ispace_viz.core.field.junction import junction_blend as junction_blend
from ispace_viz.core.field.junction import junction_weights as junction_weights
from ispace_viz.core.field.junction import merge_walls as merge_walls
from ispace_viz.core.field.junction import smoothstep as smoothstep
from ispace_viz.core.field.junction import third_ellipse as third_ellipse
from ispace_viz.core.field.junction import third_zone as third_zone
from ispace_viz.core.field.navigation import EVAL_BLOCK as EVAL_BLOCK
from ispace_viz.core.field.navigation import GOAL_GUARD_M as GOAL_GUARD_M
from ispace_viz.core.field.navigation import FieldSample as FieldSample
from ispace_viz.core.field.navigation import NavigationField as NavigationField
from ispace_viz.core.field.navigation import build_field as build_field
from ispace_viz.core.field.navigation import heading_gradient as heading_gradient
from ispace_viz.core.field.navigation import streamlines as streamlines
from ispace_viz.core.field.walls import WALL_NAMES as WALL_NAMES
from ispace_viz.core.field.walls import RoomWalls as RoomWalls
from ispace_viz.core.field.walls import corner_field as corner_field
from ispace_viz.core.field.walls import ellipse_line_gaps as ellipse_line_gaps
from ispace_viz.core.field.walls import goal_image as goal_image
from ispace_viz.core.field.walls import image_wall_field as image_wall_field
from ispace_viz.core.field.walls import room_walls as room_walls
from ispace_viz.core.field.walls import wall_field as wall_field
from ispace_viz.core.field.zones import ZoneParams as ZoneParams
from ispace_viz.core.field.zones import equivalent_point_q as equivalent_point_q
from ispace_viz.core.field.zones import joukowski_zeta as joukowski_zeta
from ispace_viz.core.field.zones import rho_and_jacobian as rho_and_jacobian
from ispace_viz.core.field.zones import zone_field as zone_field
from ispace_viz.core.field.zones import zone_params as zone_params
from ispace_viz.core.field.zones import zone_saddle as zone_saddle
