"""The sliding-mode law as a controller, the live single-robot run and the headless run.

:func:`control_step` is the vectorized law (the source of truth); :class:`SlidingController` is it
as an engine controller, with the scalar twin of :mod:`ispace_viz.core.scalar.step` for one robot.
:class:`Simulation` is the one mutable object of a live run: the scene, the field built from it
and an :class:`~ispace_viz.core.run.engine.Episode` of one robot, advanced by fixed steps of dt; the
run rules, time grid and record are the engine's.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cached_property

import numpy as np

from ispace_viz.core.control.law import integration_substeps, sliding_mode_law, speed_profile
from ispace_viz.core.field.navigation import NavigationField
from ispace_viz.core.rules import max_steps_of
from ispace_viz.core.run.compiled import StepTables
from ispace_viz.core.run.engine import Controller, Controls, Episode
from ispace_viz.core.run.metrics import heading_total_variation, reaching, run_metrics, summarize, switch_count
from ispace_viz.core.run.record import LiveRecord, Trajectory
from ispace_viz.core.scalar.step import FastPathUnavailable, ScalarController, ScalarField, ScalarSample, ScalarStep
from ispace_viz.core.world import Scene

Array = np.ndarray

#: How a live run gets its controller: (scene, static field, the controller it continues from or
#: None at a reset) -> controller. The default is the sliding-mode law on the scene's field; a
#: scene with walkers gets one that moves them (``learn.space``), continuing their state mid-run.
ControllerMaker = Callable[[Scene, NavigationField, "Controller | None"], Controller]


def sliding_maker(scene: Scene, field: NavigationField, previous: Controller | None) -> Controller:
    """The default :data:`ControllerMaker`: :class:`SlidingController` (it has no state to continue)."""
    return SlidingController(scene, field)


def substeps_of(scene: Scene) -> int:
    """Integration steps per step of dt for the scene's law and robot (``control.integration_substeps``)."""
    r = scene.robot
    return integration_substeps(scene.controller, r.speed, r.wheelbase, scene.sim.dt)


def control_step(scene: Scene, field: NavigationField, x: Array, y: Array, phi: Array, beta: Array,
                 h: float | None = None) -> Controls:
    """Field, sliding surface (eq 12–13), S (eq 15) and steering (eq 16–17) for N robots at their poses,
    for one integration step h (default dt / :func:`substeps_of`; the guard checks that step exactly).

    Scalar twin: :meth:`ispace_viz.core.scalar.step.ScalarController.control_step`.
    """
    points = np.stack([x, y], -1)
    sample = field.evaluate(points)
    r = scene.robot
    vmag = speed_profile(scene.goal_distance(x, y), r.speed, r.slowdown_radius, r.min_speed)
    if h is None:
        h = scene.sim.dt / substeps_of(scene)
    law = sliding_mode_law(field, sample, points, phi, beta, r.wheelbase, vmag, scene.controller, h)
    return Controls(law.theta, law.v, law.sigma, law.beta, law.phi_rho, law.S, sample.lam, sample)


def _scalar_step(res: Controls) -> ScalarStep:
    """One robot's ScalarStep from a vectorized result (a step the scalar twin could not take)."""
    s = res.sample
    j = s.jac[0]
    sample = (float(s.rho[0, 0]), float(s.rho[0, 1]), float(j[0, 0]), float(j[0, 1]), float(j[1, 0]), float(j[1, 1]),
              float(s.d1[0]), float(s.d2[0]), int(s.k1[0]), int(s.k2[0]), float(s.lam[0]), bool(s.inside[0]),
              float(s.normal1[0, 0]), float(s.normal1[0, 1]))
    return ScalarStep(float(res.theta[0]), float(res.v[0]), float(res.sigma[0]), float(res.beta[0]),
                      float(res.phi_rho[0]), float(res.S[0]), ScalarSample(*sample))


class SlidingController:
    """The sliding-mode law (eq 11–19) on a scene's harmonic field, as an engine controller.

    Calling it is :func:`control_step`; :meth:`scalar` is its one-robot twin on Python floats
    (a non-generic pose falls back to :func:`control_step` for that step), and :attr:`compiled`
    the twin's constants for the compiled rollout of many robots (:mod:`ispace_viz.core.run.compiled`).
    """

    def __init__(self, scene: Scene, field: NavigationField | None = None) -> None:
        self.scene = scene
        self.field = field if field is not None else scene.build_field()
        #: integration steps per step of dt (the engine takes them; the record keeps the first)
        self.substeps = substeps_of(scene)

    def __call__(self, t: float | Array, x: Array, y: Array, phi: Array, beta: Array) -> Controls:
        return control_step(self.scene, self.field, x, y, phi, beta)

    @cached_property
    def _twins(self) -> tuple[ScalarField, ScalarController]:
        return ScalarField.of(self.field), ScalarController.of(self.scene)

    @cached_property
    def compiled(self) -> StepTables:
        """The scalar twin's constants as the compiled rollout reads them (:mod:`ispace_viz.core.run.compiled`)."""
        return StepTables.of(*self._twins)

    def scalar(self, t: float, x: float, y: float, phi: float, beta: float) -> ScalarStep:
        sf, ctl = self._twins
        try:
            return ctl.control_step(sf, x, y, phi, beta)
        except FastPathUnavailable:
            return _scalar_step(control_step(self.scene, self.field, np.array([x]), np.array([y]), np.array([phi]),
                                             np.array([beta])))


class Simulation:
    """A live single-robot run: owns scene, field and state, steps at fixed dt.

    A parameter change calls :meth:`set_scene`; the robot continues from where it is unless
    ``restart`` is set. Steps run on the engine's scalar path (the sliding law's scalar twin, on
    its compiled form once that is loaded), or on its vector path for a controller without one
    (walkers: ``controllers`` gives it).
    """

    def __init__(self, scene: Scene, field: NavigationField | None = None,
                 controllers: ControllerMaker = sliding_maker) -> None:
        self._scene = scene
        self._field = field if field is not None else scene.build_field()
        self.controllers = controllers
        self.reset()

    def reset(self) -> None:
        r = self._scene.robot
        self.episode = Episode(self._scene, self.controllers(self._scene, self._field, None),
                               np.array([[r.start[0], r.start[1], r.heading]]))

    @property
    def controller(self) -> Controller:
        return self.episode.controller

    @property
    def live_field(self) -> NavigationField:
        """The field the robot steers by now: the controller's (rebuilt from moving zones among
        walkers), else the scene's."""
        return getattr(self.episode.controller, "field", self._field)

    @property
    def scene(self) -> Scene:
        return self._scene

    @scene.setter
    def scene(self, scene: Scene) -> None:
        self.set_scene(scene, self._field)

    @property
    def field(self) -> NavigationField:
        return self._field

    @field.setter
    def field(self, field: NavigationField) -> None:
        self.set_scene(self._scene, field)

    def set_scene(self, scene: Scene, field: NavigationField | None = None, restart: bool = False) -> None:
        self._scene = scene
        self._field = field if field is not None else scene.build_field()
        if restart:
            self.reset()
        else:
            self.episode.set_scene(scene, self.controllers(scene, self._field, self.episode.controller))

    @property
    def t(self) -> float:
        return self.episode.t

    # the current pose on either path of the episode (scalar: kept in ``final``; vector, e.g. the
    # walker controller: the running robots' own arrays; ``final`` holds only ended robots there)
    @property
    def x(self) -> Array:
        return self.episode.pose()[:, 0]

    @property
    def y(self) -> Array:
        return self.episode.pose()[:, 1]

    @property
    def phi(self) -> Array:
        return self.episode.pose()[:, 2]

    @property
    def beta(self) -> Array:
        return self.episode.betas()

    @property
    def last(self) -> Controls | None:
        """Controls and field sample of the latest step (None before the first)."""
        return self.episode.last

    @property
    def last_steering(self) -> tuple[float, float] | None:
        """(θ, d₁) of the latest step (None before the first): ``last``'s θ and d₁, cheaper."""
        return self.episode.last_steering

    @property
    def end_reason(self) -> str:
        return self.episode.end_reason(0)

    @property
    def done(self) -> bool:
        return self.end_reason != "running"

    def step(self, n: int = 1) -> int:
        """Advance up to n steps; returns how many were taken (fewer when the run ends)."""
        return self.episode.advance(n)

    def trajectory(self) -> Trajectory:
        """The record so far, with the current state as its last row."""
        return self.episode.trajectories()[0]

    def live_record(self) -> LiveRecord:
        """The record as an O(1) snapshot (take it under the caller's lock, ``.trajectory()`` after)."""
        return self.episode.live_record()


def run(scene: Scene, field: NavigationField | None = None) -> Trajectory:
    """A whole headless run: until the goal, the duration, or leaving the room."""
    sim = Simulation(scene, field)
    sim.step(max_steps_of(scene))
    return sim.trajectory()


__all__ = [
    "ControllerMaker", "Simulation", "sliding_maker",
    "SlidingController", "Trajectory", "Controls", "control_step", "run", "summarize", "run_metrics",
    "switch_count", "heading_total_variation", "reaching",
]
