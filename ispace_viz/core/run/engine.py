"""The episode engine: the one loop that runs every robot (live, headless, sweeps, teachers, replays).

An :class:`Episode` is N robots started at the same time from their start poses, driven by one
*controller*, advanced by fixed steps of dt and ended by the run rules of
:mod:`ispace_viz.core.rules` (goal → left room → timeout; t = t₀ + k·dt; the step budget). It
owns the recording (a :class:`~ispace_viz.core.run.record.Trajectory` per robot, or only the poses,
or only the outcome), the cancel event and the progress calls. Its users are thin:
:class:`ispace_viz.core.run.sim.Simulation` (N = 1, stepped incrementally, scene changes mid-run),
:func:`ispace_viz.core.run.sim.run`, :func:`ispace_viz.core.run.batch.rollout` (the sweep) and
:func:`run_episodes` (the learner's teachers and replays).

A controller maps time t and the state arrays (x, y, φ, β) of N robots to their :class:`Controls`
(the sliding-mode law, :class:`ispace_viz.core.run.sim.SlidingController`; any direction field through
:func:`ispace_viz.learn.rollout.steer_to`). Moving zones (walkers) belong in a controller: it is
given t every step and reports the field sample (hence the clearance) it steered by. A controller
may carry a scalar twin, ``controller.scalar(t, x, y, phi, beta) -> ScalarStep`` (:mod:`.fast`):
a one-robot episode then runs on Python floats (~15× numpy's speed at N = 1), same rules; and a
compiled twin, ``controller.compiled`` (:class:`~ispace_viz.core.run.compiled.StepTables`): a
many-robot episode that keeps outcomes or paths then runs that same step compiled
(:mod:`ispace_viz.core.run.compiled`), same rules, and so does a one-robot episode once the compiled
rollout has run in the process (the same rows, and last controls, bit for bit).
"""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np

from ispace_viz.core.field.walls import room_walls
from ispace_viz.core.geometry.ellipse import EllipseArrays
from ispace_viz.core.rules import END_REASONS, RUNNING, EpisodeRules
from ispace_viz.core.run import compiled
from ispace_viz.core.run.controls import Controller, Controls, controls_of, zone_data  # noqa: F401 (re-exported)
from ispace_viz.core.run.record import LiveRecord, Trajectory
from ispace_viz.core.run.scalar_stepper import ScalarStepper
from ispace_viz.core.run.steppers import VectorStepper
from ispace_viz.core.world import Scene

Array = np.ndarray

#: Steps between progress calls and checks of the cancel event.
PROGRESS_EVERY = 50

#: What an episode keeps: every column of every robot, only the poses, or only the outcome.
RECORDS = ("trajectory", "paths", "outcome")


class Cancelled(Exception):
    """The cancel event of a run was set (raised by the engine and by the learner between phases)."""


class Episode:
    """N robots under one controller, stepped by the run rules until each ends.

    The state that belongs to every episode (end codes, times, final poses, the time grid, the
    scene and its rules) lives here; how the robots are stepped and recorded is a *stepper*
    (:mod:`ispace_viz.core.run.steppers`): one robot with a scalar twin runs on Python floats (or its
    compiled twin, the same bits), any other episode on arrays. Both take the same integration
    substeps and apply the same rules.

    Args:
        scene: robot, goal, room and time grid (the scene's own start pose is not used).
        controller: see :class:`Controller`.
        starts: (N, 3) start poses [x m, y m, heading rad].
        record: one of :data:`RECORDS`.
        cancel: when set, :meth:`advance` raises :class:`Cancelled` (checked every
            ``progress_every`` steps, and before the first).
        progress: called every ``progress_every`` steps and at the end of :meth:`run` with
            (fraction done 0..1, robots still running).
    """

    def __init__(self, scene: Scene, controller: Controller, starts: Array, record: str = "trajectory",
                 cancel: threading.Event | None = None, progress: Callable[[float, int], None] | None = None,
                 progress_every: int = PROGRESS_EVERY) -> None:
        if record not in RECORDS:
            raise ValueError(f"record must be one of {RECORDS} (got {record!r})")
        self.starts = np.array(starts, dtype=float).reshape(-1, 3)
        n = self.n = self.starts.shape[0]
        self.record, self.cancel, self.progress, self.progress_every = record, cancel, progress, progress_every
        self.steps_taken = 0
        self.end_code = np.zeros(n, dtype=np.int8)
        self.end_time = np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)
        self.final = self.starts.copy()
        self.final_beta = np.zeros(n)
        self.path_length = np.zeros(n)  # m travelled by each robot (every integration step)
        self.robot_steps = 0
        self._t0, self._k, self._dt = 0.0, 0, scene.sim.dt  # t = t0 + k·dt within a stretch of constant dt
        self._stepper = None
        self.set_scene(scene, controller)
        self.scalar = n == 1 and getattr(controller, "scalar", None) is not None
        if self.scalar:
            self._stepper = ScalarStepper(self)
        elif compiled.usable(controller, record, n * self.rules.max_steps):
            self._stepper = compiled.CompiledStepper(self)
        else:
            self._stepper = VectorStepper(self)

    # ---- state ------------------------------------------------------------------------------
    @property
    def t(self) -> float:
        return self._t0 + self._k * self._dt

    def set_scene(self, scene: Scene, controller: Controller) -> None:
        """Continue from the current state with a new scene and controller (a new dt starts a new stretch)."""
        if getattr(self, "scalar", False) and getattr(controller, "scalar", None) is None:
            raise ValueError("a one-robot scalar episode needs a controller with a scalar twin")
        self.scene, self.controller = scene, controller
        self.rules = EpisodeRules.of(scene)
        #: integration steps per step of dt (a controller that asks for them; docs/maths.md "Discrete time")
        self.substeps = max(1, int(getattr(controller, "substeps", 1)))
        if scene.sim.dt != self._dt:
            self._t0, self._k, self._dt = self.t, 0, scene.sim.dt
        self._ells = EllipseArrays.of(scene.obstacles) if scene.obstacles else None
        self._walls = room_walls(scene.room, scene.walls.margin, scene.goal) if scene.walls.enabled else None

    @property
    def running(self) -> int:
        return int(np.count_nonzero(self.end_code == RUNNING))

    @property
    def running_ids(self) -> Array:
        """Indices of the running robots: the rows a vector controller is called with, in order."""
        return self._stepper.running_ids()

    def end_reason(self, i: int = 0) -> str:
        return END_REASONS[int(self.end_code[i])]

    def pose(self) -> Array:
        """(N, 3) current poses (the final pose of the robots that ended)."""
        return self._stepper.pose()

    def betas(self) -> Array:
        """(N,) current driving directions β."""
        return self._stepper.betas()

    @property
    def last(self) -> Controls | None:
        """Controls of the latest step of a one-robot episode (None before the first)."""
        if self.n != 1:
            raise AttributeError("last is kept for one-robot episodes only")
        return self._stepper.last()

    @property
    def last_steering(self) -> tuple[float, float] | None:
        """(θ, d₁) of the latest step of a one-robot episode (None before the first): what the live
        view draws (the front wheel, the alarm colour), read without building the step's controls."""
        if self.n != 1:
            raise AttributeError("last_steering is kept for one-robot episodes only")
        return self._stepper.last_steering()

    # ---- stepping ---------------------------------------------------------------------------
    def _tick(self) -> None:
        """Cancel check and progress call before a step (every ``progress_every`` steps)."""
        k = self.steps_taken
        if k % self.progress_every:
            return
        if self.cancel is not None and self.cancel.is_set():
            raise Cancelled("cancelled")
        if self.progress is not None and k:
            self.progress(max(k / self.rules.max_steps, 1.0 - self.running / max(self.n, 1)), self.running)

    def advance(self, n_steps: int) -> int:
        """Take up to n_steps steps; returns how many were taken (fewer once every robot ended)."""
        return self._stepper.advance(n_steps)

    def run(self) -> Episode:
        """Advance by the scene's step budget (every robot ends), then a last progress call."""
        self.advance(self.rules.max_steps)
        if self.progress is not None:
            self.progress(1.0, 0)
        return self

    # ---- results ----------------------------------------------------------------------------
    def final_controls(self) -> Controls:
        """Controls the law would apply at every robot's current (final) state, at its own time."""
        return self._stepper.final_controls()

    def live_record(self) -> LiveRecord:
        """The one robot's record as an O(1) snapshot: views of the rows written so far, which are
        never written again, and what the final row needs; build it with ``.trajectory()`` after
        letting go of whatever lock guards this episode.

        On the scalar path the final row is the scalar twin's; on the vector path (a one-robot
        episode recording its trajectory, e.g. among walkers) it is the controller called with an
        array of times, as :meth:`final_controls` does (a controller with moving zones does not
        advance them for such a call).
        """
        return self._stepper.live_record()

    def trajectories(self) -> list[Trajectory]:
        """One Trajectory per robot: its steps plus the final state's row (record="trajectory" or scalar)."""
        return self._stepper.trajectories()

    def paths(self) -> Array | None:
        """(T+1, N, 3) poses per step (rows after a robot's end repeat its final pose), if recorded."""
        return self._stepper.paths()

    def min_clearance(self) -> Array:
        """(N,) smallest signed distance to a zone over every state, integration steps and the final
        state included (+inf: none)."""
        if self.n == 0:
            return np.zeros(0)
        return self._stepper.min_clearance()


def run_episodes(scene: Scene, controller: Controller, starts: Array, cancel: threading.Event | None = None,
                 progress: Callable[[float], None] | None = None) -> list[Trajectory]:
    """Run N robots from start poses (N, 3) under a controller until each ends; one Trajectory each.

    ``progress(fraction done)`` is called every :data:`PROGRESS_EVERY` steps.

    Raises:
        Cancelled: when ``cancel`` is set (checked every :data:`PROGRESS_EVERY` steps).
    """
    report = None if progress is None else (lambda frac, running: progress(frac))
    return Episode(scene, controller, starts, "trajectory", cancel, report).run().trajectories()
