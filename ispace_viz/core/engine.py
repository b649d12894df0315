"""The episode engine: the one loop that runs every robot (live, headless, sweeps, teachers, replays).

An :class:`Episode` is N robots started at the same time from their start poses, driven by one
*controller*, advanced by fixed steps of dt and ended by the run rules of
:mod:`ispace_viz.core.rules` (goal → left room → timeout; t = t₀ + k·dt; the step budget). It
owns the recording (a :class:`~ispace_viz.core.record.Trajectory` per robot, or only the poses,
or only the outcome), the cancel event and the progress calls. Its users are thin:
:class:`ispace_viz.core.sim.Simulation` (N = 1, stepped incrementally, scene changes mid-run),
:func:`ispace_viz.core.sim.run`, :func:`ispace_viz.core.batch.rollout` (the sweep) and
:func:`run_episodes` (the learner's teachers and replays).

A controller maps time t and the state arrays (x, y, φ, β) of N robots to their :class:`Controls`
(the sliding-mode law, :class:`ispace_viz.core.sim.SlidingController`; any direction field through
:func:`ispace_viz.learn.rollout.steer_to`). Moving zones (walkers) belong in a controller: it is
given t every step and reports the field sample (hence the clearance) it steered by. A controller
may carry a scalar twin, ``controller.scalar(t, x, y, phi, beta) -> ScalarStep`` (:mod:`.fast`):
a one-robot episode then runs on Python floats (~15× numpy's speed at N = 1), same rules.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ispace_viz.core.fast import ScalarStep, end_code_scalar, tricycle_step_scalar
from ispace_viz.core.field import FieldSample
from ispace_viz.core.geometry import EllipseArrays, signed_distances
from ispace_viz.core.record import ColumnRecorder, LiveRecord, RowRecorder, Trajectory, final_row
from ispace_viz.core.robot import tricycle_step
from ispace_viz.core.rules import END_REASONS, NO_ZONE_CLEARANCE, RUNNING, EpisodeRules, end_code, recorded_clearance
from ispace_viz.core.walls import RoomWalls, room_walls
from ispace_viz.core.world import Scene

Array = np.ndarray

#: Steps between progress calls and checks of the cancel event.
PROGRESS_EVERY = 50

#: What an episode keeps: every column of every robot, only the poses, or only the outcome.
RECORDS = ("trajectory", "paths", "outcome")


class Cancelled(Exception):
    """The cancel event of a run was set (raised by the engine and by the learner between phases)."""


@dataclass
class Controls:
    """Controls of N robots for one step (arrays (N,)) and what the record keeps of them.

    Attributes:
        theta: steering angle, rad.
        v: signed front-wheel speed, m/s.
        sigma: sliding surface σ (eq 13), rad.
        beta: driving direction ±1 (eq 12).
        phi_rho: the direction tracked (φ_ρ of the field, or a guide's φ_d), rad.
        S: rate of that direction along the heading (eq 15), rad/m.
        lam: blend weight of the second zone.
        sample: the field at the robots when the controller evaluated one (the record's clearance
            and zones come from it); None: the engine measures them from the scene's zones.
    """

    theta: Array
    v: Array
    sigma: Array
    beta: Array
    phi_rho: Array
    S: Array
    lam: Array
    sample: FieldSample | None = None


class Controller(Protocol):
    """Controls of N robots at time t (s; a (N,) array for the rows of their final states)."""

    def __call__(self, t: float | Array, x: Array, y: Array, phi: Array, beta: Array) -> Controls: ...


def controls_of(st: ScalarStep) -> Controls:
    """One-robot Controls (arrays of shape (1,)) from a scalar twin's result."""
    s = st.sample
    sample = FieldSample(
        rho=np.array([[s.rho_x, s.rho_y]]), jac=np.array([[[s.j00, s.j01], [s.j10, s.j11]]]),
        d1=np.array([s.d1]), d2=np.array([s.d2]), k1=np.array([s.k1]), k2=np.array([s.k2]),
        lam=np.array([s.lam]), inside=np.array([s.inside]), normal1=np.array([[s.n1x, s.n1y]]),
    )
    return Controls(np.array([st.theta]), np.array([st.v]), np.array([st.sigma]), np.array([st.beta]),
                    np.array([st.phi_rho]), np.array([st.S]), np.array([s.lam]), sample)


def zone_data(points: Array, ells: EllipseArrays | None,
              walls: RoomWalls | None = None) -> tuple[Array, Array, Array]:
    """(clearance, zone1, zone2) of the record at (N, 2) points (sentinel / −1 without zones).

    With walls their margin lines count as boundaries K..K+3, as in the field (SPEC §8).
    """
    n = points.shape[0]
    if ells is None and walls is None:
        return np.full(n, NO_ZONE_CLEARANCE), -np.ones(n, int), -np.ones(n, int)
    parts = [] if ells is None else [signed_distances(points, ells)[0]]
    if walls is not None:
        parts.append(walls.distances(points))
    d = np.concatenate(parts, axis=1)
    order = np.argsort(d, axis=1)
    k1 = order[:, 0]
    k2 = order[:, 1] if d.shape[1] > 1 else -np.ones(n, int)
    return d[np.arange(n), k1], k1, k2


class Episode:
    """N robots under one controller, stepped by the run rules until each ends.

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
        self.set_scene(scene, controller)
        self.scalar = n == 1 and getattr(controller, "scalar", None) is not None
        if self.scalar:
            self._rec = RowRecorder()
            self._last: ScalarStep | None = None
            self._inner_min = math.inf
        else:
            self._ids = np.arange(n)
            self._x, self._y, self._phi = (self.starts[:, i].copy() for i in range(3))
            self._beta = np.zeros(n)
            self._mc = np.full(n, np.inf)  # running min of d₁ of the running robots
            self._min_c = np.full(n, np.inf)
            self._cols = ColumnRecorder(n) if record == "trajectory" else None
            self._paths = None
            if record == "paths":
                self._paths = np.empty((self.rules.max_steps + 1, n, 3))
                self._paths[0] = self.starts
            self._deferred = False  # clearance left to the end (controller without a field sample)
            self._last_vec: Controls | None = None  # a one-robot vector episode's latest step (live runs)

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
        return np.flatnonzero(self.end_code == RUNNING) if self.scalar else self._ids

    def end_reason(self, i: int = 0) -> str:
        return END_REASONS[int(self.end_code[i])]

    def pose(self) -> Array:
        """(N, 3) current poses (the final pose of the robots that ended)."""
        if self.scalar:
            return self.final.copy()
        out = self.final.copy()
        out[self._ids] = np.stack([self._x, self._y, self._phi], -1)
        return out

    def betas(self) -> Array:
        """(N,) current driving directions β."""
        if self.scalar:
            return self.final_beta.copy()
        out = self.final_beta.copy()
        out[self._ids] = self._beta
        return out

    @property
    def last(self) -> Controls | None:
        """Controls of the latest step of a one-robot episode (None before the first)."""
        if self.n != 1:
            raise AttributeError("last is kept for one-robot episodes only")
        if not self.scalar:
            return self._last_vec
        if self._last is None:
            return None
        if not isinstance(self._last, Controls):
            self._last = controls_of(self._last)
        return self._last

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
        if self.scalar:
            return self._advance_scalar(n_steps)
        return self._advance_vector(n_steps)

    def run(self) -> Episode:
        """Advance by the scene's step budget (every robot ends), then a last progress call."""
        self.advance(self.rules.max_steps)
        if self.progress is not None:
            self.progress(1.0, 0)
        return self

    def _advance_scalar(self, n_steps: int) -> int:
        if self.end_code[0] != RUNNING:
            return 0
        rules, dt, L = self.rules, self.rules.dt, self.scene.robot.wheelbase
        control, append = self.controller.scalar, self._rec.append_row
        x, y, phi = self.final[0].tolist()
        beta = float(self.final_beta[0])
        t0, k = self._t0, self._k
        t = t0 + k * dt
        code = RUNNING
        taken = 0
        st = None
        check = self.cancel is not None or self.progress is not None
        isfinite = math.isfinite
        base = self.steps_taken
        nsub = self.substeps
        h = dt / nsub
        hypot = math.hypot
        plen = float(self.path_length[0])
        inner_min = math.inf  # smallest d₁ at the integration steps between recorded rows
        try:
            while taken < n_steps and code == RUNNING:
                if check:
                    self.steps_taken = base + taken
                    self._tick()
                st = control(t, x, y, phi, beta)
                s = st.sample
                append((t, x, y, phi, st.theta, st.v, st.sigma, st.beta, st.phi_rho, st.S,
                        s.d1 if isfinite(s.d1) else NO_ZONE_CLEARANCE, s.k1, s.k2, s.lam))
                beta = st.beta
                x1, y1, phi = tricycle_step_scalar(x, y, phi, st.v, st.theta, L, h)
                plen += hypot(x1 - x, y1 - y)
                x, y = x1, y1
                for j in range(1, nsub):
                    sj = control(t + j * h, x, y, phi, beta)
                    if sj.sample.d1 < inner_min:
                        inner_min = sj.sample.d1
                    beta = sj.beta
                    x1, y1, phi = tricycle_step_scalar(x, y, phi, sj.v, sj.theta, L, h)
                    plen += hypot(x1 - x, y1 - y)
                    x, y = x1, y1
                k += 1
                t = t0 + k * dt
                taken += 1
                code = end_code_scalar(rules, x, y, t)
        finally:
            self.steps_taken = base + taken
            self.path_length[0] = plen
            if inner_min < self._inner_min:
                self._inner_min = inner_min
            if taken:
                self._k = k
                self.final[0] = (x, y, phi)
                self.final_beta[0] = beta
                self.steps[0] += taken
                self.robot_steps += taken
                self.end_time[0] = t
                self.end_code[0] = code
                self._last = st
        return taken

    def _advance_vector(self, n_steps: int) -> int:
        rules, dt, L = self.rules, self.rules.dt, self.scene.robot.wheelbase
        taken = 0
        while taken < n_steps and self._ids.size:
            self._tick()
            ids, x, y, phi = self._ids, self._x, self._y, self._phi
            t = self.t
            c = self.controller(t, x, y, phi, self._beta)
            d1 = None
            if c.sample is not None:
                d1 = c.sample.d1
            elif self._cols is None:
                d1 = zone_data(np.stack([x, y], -1), self._ells, self._walls)[0]
            else:
                self._deferred = True
            if self._cols is not None:
                vals = dict(t=t, x=x, y=y, phi=phi, theta=c.theta, v=c.v, sigma=c.sigma, beta=c.beta,
                            phi_rho=c.phi_rho, S=c.S, lam=c.lam)
                if d1 is not None:
                    vals.update(clearance=recorded_clearance(d1), zone1=c.sample.k1, zone2=c.sample.k2)
                self._cols.put(ids, vals)
            if d1 is not None:
                np.minimum(self._mc, d1, out=self._mc)
            if self.n == 1:
                self._last_vec = c
            beta = c.beta
            nsub = self.substeps
            h = dt / nsub
            x1, y1, phi = tricycle_step(x, y, phi, c.v, c.theta, L, h)
            plen = np.hypot(x1 - x, y1 - y)
            x, y = x1, y1
            for j in range(1, nsub):
                cj = self.controller(t + j * h, x, y, phi, beta)
                if cj.sample is not None:
                    np.minimum(self._mc, cj.sample.d1, out=self._mc)
                beta = cj.beta
                x1, y1, phi = tricycle_step(x, y, phi, cj.v, cj.theta, L, h)
                plen += np.hypot(x1 - x, y1 - y)
                x, y = x1, y1
            self.path_length[ids] += plen
            self._k += 1
            t = self.t
            taken += 1
            self.steps_taken += 1
            self.robot_steps += ids.size
            if self._paths is not None:
                k = self.steps_taken
                if k >= self._paths.shape[0]:
                    self._paths = np.concatenate([self._paths, np.empty_like(self._paths)])
                self._paths[k] = self._paths[k - 1]
                self._paths[k, ids] = np.stack([x, y, phi], -1)
            code = end_code(rules, x, y, t)
            end = code != RUNNING
            if end.any():
                e = ids[end]
                self.end_code[e] = code[end]
                self.end_time[e] = t
                self.steps[e] = self.steps_taken
                self.final[e, 0], self.final[e, 1], self.final[e, 2] = x[end], y[end], phi[end]
                self.final_beta[e] = beta[end]
                self._min_c[e] = self._mc[end]
                keep = ~end
                ids, x, y, phi, beta, self._mc = ids[keep], x[keep], y[keep], phi[keep], beta[keep], self._mc[keep]
            self._ids, self._x, self._y, self._phi, self._beta = ids, x, y, phi, beta
        if self._ids.size:  # the running robots' time and steps so far (their end values once they end)
            self.end_time[self._ids] = self.t
            self.steps[self._ids] = self.steps_taken
        return taken

    # ---- results ----------------------------------------------------------------------------
    def final_controls(self) -> Controls:
        """Controls the law would apply at every robot's current (final) state, at its own time."""
        pose, beta = self.pose(), self.betas()
        if self.scalar:
            return controls_of(self.controller.scalar(self.t, *map(float, pose[0]), float(beta[0])))
        return self.controller(self.end_time.copy(), pose[:, 0], pose[:, 1], pose[:, 2], beta)

    def live_record(self) -> LiveRecord:
        """The one robot's record as an O(1) snapshot: views of the rows written so far, which are
        never written again, and what the final row needs; build it with ``.trajectory()`` after
        letting go of whatever lock guards this episode.

        On the scalar path the final row is the scalar twin's; on the vector path (a one-robot
        episode recording its trajectory, e.g. among walkers) it is the controller called with an
        array of times, as :meth:`final_controls` does (a controller with moving zones does not
        advance them for such a call).
        """
        ctl = self.controller
        pose, beta = tuple(map(float, self.pose()[0])), float(self.betas()[0])
        if self.scalar:
            return LiveRecord(self._rec.view(), self.t, pose, beta,
                              lambda t, x, y, phi, b: controls_of(ctl.scalar(t, x, y, phi, b)), self.end_reason(0))
        if self.n != 1 or self._cols is None:
            raise ValueError("live_record is a one-robot episode's record (record='trajectory' on the vector path)")
        n = int(self._cols.length[0])
        cols = {k: a[:n, 0] for k, a in self._cols.cols.items()}
        if self._deferred:
            cols["clearance"], cols["zone1"], cols["zone2"] = zone_data(np.column_stack([cols["x"], cols["y"]]),
                                                                      self._ells, self._walls)
        return LiveRecord(cols, self.t, pose, beta,
                          lambda t, x, y, phi, b: ctl(np.array([t]), np.array([x]), np.array([y]), np.array([phi]),
                                                      np.array([b])), self.end_reason(0))

    def trajectories(self) -> list[Trajectory]:
        """One Trajectory per robot: its steps plus the final state's row (record="trajectory" or scalar)."""
        pose, fin = self.pose(), self.final_controls()
        if self.scalar:
            return [self.live_record().trajectory()]
        if self._cols is None:
            raise ValueError("trajectories need record='trajectory'")
        out = []
        for i in range(self.n):
            row = final_row(float(self.end_time[i]), pose[i], fin, i)
            d = {k: np.append(self._cols.column(k, i), row[k]) for k in Trajectory.ARRAYS}
            if self._deferred:
                d["clearance"], d["zone1"], d["zone2"] = zone_data(np.column_stack([d["x"], d["y"]]), self._ells,
                                                              self._walls)
            out.append(Trajectory.from_dict(d, self.end_reason(i)))
        return out

    def paths(self) -> Array | None:
        """(T+1, N, 3) poses per step (rows after a robot's end repeat its final pose), if recorded."""
        if self.scalar:
            if self.record != "paths":
                return None
            v = self._rec.view()
            return np.concatenate([np.stack([v["x"], v["y"], v["phi"]], -1), self.final[:1]])[:, None, :]
        return None if self._paths is None else self._paths[: self.steps_taken + 1]

    def min_clearance(self) -> Array:
        """(N,) smallest signed distance to a zone over every recorded state, final one included (+inf: none)."""
        if self.n == 0:
            return np.zeros(0)
        fin = self.final_controls()
        if self.scalar:
            c = np.append(self._rec.view()["clearance"], fin.sample.d1)
            c = np.where(c >= NO_ZONE_CLEARANCE, np.inf, c)
            return np.array([min(c.min(), self._inner_min)])
        if self._deferred:
            return np.array([float(np.min(np.where(tr.clearance >= NO_ZONE_CLEARANCE, np.inf, tr.clearance)))
                             for tr in self.trajectories()])
        mc = self._min_c.copy()
        mc[self._ids] = self._mc
        d1 = fin.sample.d1 if fin.sample is not None else zone_data(self.pose()[:, :2], self._ells, self._walls)[0]
        return np.minimum(mc, d1)


def run_episodes(scene: Scene, controller: Controller, starts: Array, cancel: threading.Event | None = None,
                 progress: Callable[[float], None] | None = None) -> list[Trajectory]:
    """Run N robots from start poses (N, 3) under a controller until each ends; one Trajectory each.

    ``progress(fraction done)`` is called every :data:`PROGRESS_EVERY` steps.

    Raises:
        Cancelled: when ``cancel`` is set (checked every :data:`PROGRESS_EVERY` steps).
    """
    report = None if progress is None else (lambda frac, running: progress(frac))
    return Episode(scene, controller, starts, "trajectory", cancel, report).run().trajectories()
