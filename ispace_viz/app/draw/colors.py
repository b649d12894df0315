"""Colours (RGB, 0–255) of what the sandbox draws, shared by the live view and the rooms side by side.

The replay's lane colours live with the replay view (:mod:`ispace_viz.app.replay.view`) and the
field's zone palette and colour map with the layers (:mod:`ispace_viz.app.draw.layers`).
"""

from __future__ import annotations

# ---- the live room ---------------------------------------------------------------------------
ROBOT_COLOR = (70, 90, 120)
ROBOT_ALARM_COLOR = (220, 40, 40)
OBSTACLE_COLOR = (120, 110, 100)
EQ_LINE_COLOR = (215, 30, 40)
BAND_COLOR = (240, 150, 150)
STREAM_COLOR = (90, 90, 100)
TRAIL_COLOR = (30, 110, 230)
WALL_MARGIN_COLOR = (200, 90, 60)
GOAL_COLOR = (40, 180, 70)
SADDLE_COLOR = (200, 40, 200)
SCAN_COLOR = (250, 170, 40)
START_COLOR = (120, 120, 120)

#: Colour of each walker habit (body, ellipse, predicted zone; the legend's swatches).
HABIT_COLORS: dict[str, tuple[int, int, int]] = {
    "keep-left": (220, 90, 40),
    "keep-right": (40, 120, 220),
    "far": (150, 70, 190),
    "close": (30, 160, 110),
}

# ---- a room side by side (replay lanes, compare rooms) ----------------------------------------
ROOM_ZONE = (220, 60, 60)
ROOM_BODY = (120, 110, 105)
#: Gold, not the live sandbox's green: green is the VFB run's colour in the replay.
ROOM_GOAL = (250, 204, 21)
