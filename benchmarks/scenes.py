"""Scenes the benchmark rows share (built in code so a peer can be given the same world)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from ispace_viz.core.control.law import ControllerParams
from ispace_viz.core.geometry.ellipse import SecurityEllipse
from ispace_viz.core.world import FieldConfig, RobotConfig, Scene, SimConfig
from ispace_viz.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]

#: Three circular zones off the start–goal diagonal of a 10 m × 10 m room (radius 0.6 m), the
#: same world for our step and IR-SIM's.
THREE_ZONES = ((3.0, 6.0), (6.0, 2.5), (5.5, 8.0))
ZONE_RADIUS_M = 0.6

#: Five obstacles around the scan pose, all within the 3 m scan range; the room walls are 5 m
#: away, out of range (IR-SIM's world has no walls).
SCAN_POSE = (5.0, 5.0, 0.3)
FIVE_OBSTACLES = ((6.5, 5.0), (5.0, 6.7), (3.5, 3.7), (6.3, 3.3), (3.5, 6.3))


def shipped(name: str) -> Scene:
    return load_scene(ROOT / "scenes" / f"{name}.toml").scene


def three_zone_scene() -> Scene:
    """The 3-zone world of the single-step row."""
    return Scene(
        name="bench_three_zones", room=(10.0, 10.0),
        robot=RobotConfig(start=(1.0, 1.0), heading=np.pi / 4, wheelbase=0.5, speed=0.5),
        goal=(9.0, 9.0), goal_tolerance=0.15,
        obstacles=tuple(SecurityEllipse.make(c, (ZONE_RADIUS_M, ZONE_RADIUS_M)) for c in THREE_ZONES),
        field=FieldConfig(None, 0.3), controller=ControllerParams(), sim=SimConfig(0.01, 60.0),
    )


def five_obstacle_scene() -> Scene:
    """The 5-obstacle world of the range-scan row (zones 1/0.7 of the physical radius 0.4 m)."""
    base = three_zone_scene()
    obstacles = tuple(SecurityEllipse.make(c, (0.4 / 0.7, 0.4 / 0.7)) for c in FIVE_OBSTACLES)
    return replace(base, name="bench_five_obstacles", obstacles=obstacles, goal=(9.0, 9.0))
