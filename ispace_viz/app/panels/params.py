"""The sandbox's tunable parameters, declared once (name, range, unit, default from the scene).

The GUI folders are generated from these tables (see :mod:`ispace_viz.app.panels`): each
:class:`~ispace_viz.app.support.controls.Control` knows how to read its value from a
:class:`~ispace_viz.core.world.Scene` and how to write it back with :func:`dataclasses.replace`,
so a slider never touches the simulation directly.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ispace_viz.app.support.controls import Control
from ispace_viz.core.geometry.ellipse import SecurityEllipse
from ispace_viz.core.world import Scene


def with_field_config(sc: Scene, **kw) -> Scene:
    return replace(sc, field=replace(sc.field, **kw))


def with_robot(sc: Scene, **kw) -> Scene:
    return replace(sc, robot=replace(sc.robot, **kw))


def with_controller(sc: Scene, **kw) -> Scene:
    return replace(sc, controller=replace(sc.controller, **kw))


def with_sim(sc: Scene, **kw) -> Scene:
    return replace(sc, sim=replace(sc.sim, **kw))


FIELD_PARAMS: tuple[Control, ...] = (
    Control("q", "q (manual)", 0.01, 0.99, 0.01,
            get=lambda s: s.field.q if s.field.q is not None else 0.5,
            put=lambda s, v: with_field_config(s, q=float(v)),
            hint="source strength q of every zone when q mode is manual (equivalent point placement when auto)"),
    Control("boundary_layer", "δ boundary layer (m)", 0.0, 1.5, 0.01,
            get=lambda s: s.field.boundary_layer,
            put=lambda s, v: with_field_config(s, boundary_layer=float(v)),
            hint="width of the blend around the equidistant line σ_eq = 0, m (clamped to 95% of the smallest gap)"),
)

ROBOT_PARAMS: tuple[Control, ...] = (
    Control("speed", "|v| speed (m/s)", 0.05, 2.0, 0.05,
            get=lambda s: s.robot.speed, put=lambda s, v: with_robot(s, speed=float(v)),
            hint="front-wheel speed far from the goal, m/s"),
    Control("start_heading_deg", "start heading (deg)", -180.0, 180.0, 1.0,
            get=lambda s: math.degrees(s.robot.heading),
            put=lambda s, v: s.with_start(*s.robot.start, math.radians(float(v))),
            hint="heading of the start pose, degrees from +x (used at Reset; moves the robot while t = 0)"),
    Control("wheelbase", "L wheelbase (m)", 0.1, 1.5, 0.05,
            get=lambda s: s.robot.wheelbase, put=lambda s, v: with_robot(s, wheelbase=float(v)),
            hint="distance rear axle → steered front wheel, m"),
    Control("amplitude_deg", "θ₀ amplitude (deg)", 5.0, 90.0, 1.0,
            get=lambda s: math.degrees(s.controller.amplitude),
            put=lambda s, v: with_controller(s, amplitude=math.radians(float(v))),
            hint="switching amplitude θ₀ of the steering law θ = φ̃ + θ₀ sat(σ/ε), degrees"),
    Control("epsilon", "ε sat. layer (rad)", 0.005, 0.5, 0.005,
            get=lambda s: s.controller.epsilon, put=lambda s, v: with_controller(s, epsilon=float(v)),
            hint="width of the saturation layer on σ (saturated law), rad"),
)

SIM_PARAMS: tuple[Control, ...] = (
    Control("dt", "dt step (s)", 0.001, 0.05, 0.001,
            get=lambda s: s.sim.dt, put=lambda s, v: with_sim(s, dt=float(v)),
            hint="fixed integration step of the loop, s"),
)


def replace_zone(sc: Scene, k: int, zone: SecurityEllipse) -> Scene:
    obs = list(sc.obstacles)
    obs[k] = zone
    return replace(sc, obstacles=tuple(obs))


def resize_zone(z: SecurityEllipse, a: float, b: float, angle: float) -> SecurityEllipse:
    """New axes/angle; the physical obstacle keeps its size relative to the zone."""
    ra, rb = z.body_a / z.a, z.body_b / z.b
    return SecurityEllipse.make(z.center, (a, b), angle, (a * ra, b * rb))


def _zone_axes(sc: Scene, k: int, a: float | None = None, b: float | None = None,
               angle: float | None = None) -> Scene:
    z = sc.obstacles[k]
    return replace_zone(sc, k, resize_zone(z, z.a if a is None else float(a), z.b if b is None else float(b),
                                           z.angle if angle is None else float(angle)))


#: The selected zone's sliders: ``get(zone)``; ``put(scene, k, value)`` a new scene.
ZONE_PARAMS: tuple[Control, ...] = (
    Control("a", "a semi-axis (m)", 0.1, 8.0, 0.05, get=lambda z: z.a,
            put=lambda s, k, v: _zone_axes(s, k, a=v),
            hint="semi-axis of the security ellipse along its angle, m"),
    Control("b", "b semi-axis (m)", 0.1, 8.0, 0.05, get=lambda z: z.b,
            put=lambda s, k, v: _zone_axes(s, k, b=v),
            hint="the other semi-axis, m (if b > a the zone turns by 90° so that a ≥ b)"),
    Control("angle_deg", "γ angle (deg)", -90.0, 90.0, 0.5,
            get=lambda z: math.degrees(math.atan2(math.sin(2 * z.angle), math.cos(2 * z.angle)) / 2),
            put=lambda s, k, v: _zone_axes(s, k, angle=math.radians(v)),
            hint="rotation of the major axis from +x, degrees (an ellipse repeats every 180°)"),
)

#: Time scale of the real-time loop (not part of the scene): sim seconds per wall second.
TIME_SCALE = Control("time_scale", "Time scale (×)", 0.1, 10.0, 0.1, default=1.0,
                     hint="simulated seconds per wall-clock second")
#: Arrow grid density: arrows per side.
ARROW_DENSITY = Control("arrow_density", "Arrow density (per side)", 10, 80, 5, default=30, integer=True)
