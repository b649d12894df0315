"""The scene the core computes on: room, robot, goal, security zones and parameters.

Frozen dataclasses; the TOML loader (``ispace_viz.scene``) builds and validates them, and a
parameter change (a slider, a ``--set``) makes a new one with :func:`dataclasses.replace`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from dataclasses import field as dc_field

import numpy as np

from ispace_viz.core.control.law import ControllerParams
from ispace_viz.core.field.navigation import NavigationField, build_field
from ispace_viz.core.geometry.ellipse import SecurityEllipse
from ispace_viz.core.walkers import Track


@dataclass(frozen=True)
class RobotConfig:
    """Tricycle and start pose. Lengths in m, speeds in m/s, heading in rad."""

    start: tuple[float, float] = (1.0, 1.0)
    heading: float = 0.0
    wheelbase: float = 0.5
    speed: float = 0.5
    slowdown_radius: float = 0.5
    min_speed: float = 0.05
    radius: float = 0.3


@dataclass(frozen=True)
class FieldConfig:
    """q = None means equivalent point placement per zone; boundary_layer is δ, m."""

    q: float | None = None
    boundary_layer: float = 0.3


@dataclass(frozen=True)
class WallConfig:
    """The room's walls as security boundaries of the field (docs/maths.md §Walls).

    Attributes:
        enabled: False = the paper's open plane (the field knows no walls).
        margin: m, security distance to the walls: the boundary lines are this far inside.
    """

    enabled: bool = True
    margin: float = 0.25


@dataclass(frozen=True)
class SimConfig:
    dt: float = 0.01
    duration: float = 60.0


#: Walker habits: the paper's basic guiding styles (Fig 3), ``learn.teachers.STYLES``.
HABITS = ("far", "close", "keep-right", "keep-left")
#: How the Intelligent Space presents a walker to the robot's field (README §Walkers with habits).
PREDICT_MODES = ("none", "default", "habit")
#: How the robot navigates among walkers: "field" = the field rebuilt from the walkers' zones every
#: step (paper §2); "crowd" = the static field steered and paced by the predicted paths
#: (``learn.crowd_nav``, docs/maths.md "Crowds").
NAVIGATION_MODES = ("field", "crowd")


@dataclass(frozen=True)
class WalkerConfig:
    """A person walking from start to goal by a habit (paper §2, Fig 3–4).

    Attributes:
        start, goal: (x, y), m.
        speed: walking speed, m/s.
        habit: one of :data:`HABITS`.
        axes: personal-space security ellipse (a along the walking direction, b across), m.
        radius: body disc, m (collisions are body-disc overlaps).
        reactive: False: the walker does not see the robot (it still avoids the other walkers).
        via: waypoints passed in order before ``goal`` (``waypoints = [...]`` in a scene: the last
            one is the goal), m.
        track: a walker from a trajectory (:class:`~ispace_viz.core.walkers.Track`): it follows
            the samples exactly and reacts to no one; ``start`` / ``goal`` are its first / last
            points, ``speed`` its mean speed, ``habit`` unused.
        habit_track: a separate trace of this walker the Intelligent Space learns its habit from
            (None: the first seconds of ``track``, or the observation phase for generated walkers).
    """

    start: tuple[float, float]
    goal: tuple[float, float]
    speed: float = 0.6
    habit: str = "keep-left"
    axes: tuple[float, float] = (0.6, 0.4)
    radius: float = 0.25
    reactive: bool = True
    via: tuple[tuple[float, float], ...] = ()
    track: Track | None = None
    habit_track: Track | None = None

    @property
    def scripted(self) -> bool:
        """True for a walker from a trajectory (it moves by its file, not by a habit)."""
        return self.track is not None

    @property
    def route(self) -> tuple[tuple[float, float], ...]:
        """The points the walker walks to, in order (the waypoints, then the goal)."""
        return (*self.via, self.goal)


@dataclass(frozen=True)
class SpaceConfig:
    """The Intelligent Space's view of the walkers: ``predict`` one of :data:`PREDICT_MODES`,
    ``horizon`` the prediction horizon T, s; ``observe_seconds`` how much of a file walker's
    trajectory (its first seconds) the space traces to learn its habit, s; ``navigation`` one of
    :data:`NAVIGATION_MODES`."""

    predict: str = "none"
    horizon: float = 3.0
    observe_seconds: float = 10.0
    navigation: str = "field"


@dataclass(frozen=True)
class Scene:
    """Everything a run needs. ``room`` is (width, depth) in m: the floor is [0, W] × [0, D]."""

    name: str
    room: tuple[float, float]
    robot: RobotConfig
    goal: tuple[float, float]
    goal_tolerance: float
    obstacles: tuple[SecurityEllipse, ...] = ()
    field: FieldConfig = dc_field(default_factory=FieldConfig)
    controller: ControllerParams = dc_field(default_factory=ControllerParams)
    sim: SimConfig = dc_field(default_factory=SimConfig)
    description: str = ""
    source: str = ""
    walls: WallConfig = dc_field(default_factory=WallConfig)
    walkers: tuple[WalkerConfig, ...] = ()
    space: SpaceConfig = dc_field(default_factory=SpaceConfig)

    def build_field(self, extra_zones: tuple[SecurityEllipse, ...] = ()) -> NavigationField:
        """The scene's field (zones, goal, q, δ, walls); ``extra_zones`` are added after the
        obstacles (the walkers' zones as the Intelligent Space presents them)."""
        w = self.walls
        return build_field(tuple(self.obstacles) + tuple(extra_zones), self.goal, self.field.q,
                           self.field.boundary_layer, room=self.room if w.enabled else None, wall_margin=w.margin)

    def with_start(self, x: float, y: float, heading: float) -> Scene:
        return replace(self, robot=replace(self.robot, start=(float(x), float(y)), heading=float(heading)))

    def goal_distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.hypot(x - self.goal[0], y - self.goal[1])
