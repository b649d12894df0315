"""What is drawn, shared by the live view, the replay and the compare: the session's viser scope
(:class:`Target`), meshes and field layers as plain arrays, rooms side by side, colours, camera
framings and the walkers' nodes.
"""

from ispace_viz.app.draw.camera import fit_cameras as fit_cameras
from ispace_viz.app.draw.camera import frame_camera as frame_camera
from ispace_viz.app.draw.camera import front_view as front_view
from ispace_viz.app.draw.camera import look_from_above as look_from_above
from ispace_viz.app.draw.camera import look_from_front as look_from_front
from ispace_viz.app.draw.camera import top_view as top_view
from ispace_viz.app.draw.layers import COLOR_MODES as COLOR_MODES
from ispace_viz.app.draw.layers import compute_arrow_segments as compute_arrow_segments
from ispace_viz.app.draw.layers import compute_streamline_segments as compute_streamline_segments
from ispace_viz.app.draw.layers import equidistant_line_segments as equidistant_line_segments
from ispace_viz.app.draw.rooms import add_robot as add_robot
from ispace_viz.app.draw.rooms import add_room as add_room
from ispace_viz.app.draw.rooms import polyline_segments as polyline_segments
from ispace_viz.app.draw.rooms import room_gap as room_gap
from ispace_viz.app.draw.target import Target as Target
from ispace_viz.app.draw.walker_nodes import WalkerNodes as WalkerNodes
