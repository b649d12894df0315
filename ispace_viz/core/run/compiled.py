"""The compiled rollout: many robots stepped by the scalar twins' step, compiled (one nogil kernel).

"One transition, transformed": the step of :mod:`ispace_viz.core.scalar.step` (the field at the
robot, the sliding-mode law and its guards, the exact arc, the run rules) is a set of pure functions
over floats and the field's tables. The live robot runs them in Python on tuples; here numba
compiles the same functions (:mod:`ispace_viz.core.run._numba_rollout`) into one kernel that loops
robots × steps × integration steps with the GIL released, on every core (robots interleaved over
the threads of :mod:`ispace_viz.core.backend.parallel`; each robot is independent, so no result
depends on the number of threads). The numpy engine (:class:`~ispace_viz.core.run.steppers.VectorStepper`)
stays the reference it is tested against (tests/core/test_compiled.py) and the fallback: without
numba, with ``ISPACE_VIZ_KERNELS=numpy`` or inside ``kernels.numpy_only()``, for small work (a few
robots for a short time: :func:`~ispace_viz.core.backend.kernels.use_for`) and for controllers
without a compiled twin (walkers, learned guides, the teachers' styles).

numba compiles the kernel once per machine and caches it on disk (``cache=True``). Its cache is
keyed to the kernel's own file only (numba issue 1833), so :func:`_module` drops the cached kernel
when any source of the step (:data:`STEP_SOURCES`) changed.
"""

from __future__ import annotations

import threading
from pathlib import Path
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np

from ispace_viz.core.backend import kernels, parallel
from ispace_viz.core.field.navigation import FieldSample
from ispace_viz.core.rules import RUNNING, EpisodeRules
from ispace_viz.core.run.controls import Controls
from ispace_viz.core.run.record import Trajectory, final_row
from ispace_viz.core.scalar.field import ScalarField
from ispace_viz.core.scalar.step import ScalarController

Array = np.ndarray

#: The episode that owns a stepper (:class:`ispace_viz.core.run.engine.Episode`; not imported: it imports
#: this module).
Episode = Any

#: The records this stepper keeps (every one of the engine's).
RECORDS = ("trajectory", "paths", "outcome")

#: Robots below this run on one thread (a thread hand-off costs more than their steps).
SPLIT_ROBOTS = 16

_CORE = Path(__file__).resolve().parents[1]
#: Every file whose code or constants the compiled step contains (the cache check of :func:`_module`).
STEP_SOURCES = tuple(_CORE / p for p in (
    "run/_numba_rollout.py", "scalar/elements.py", "scalar/field.py", "scalar/guard.py", "scalar/robot.py",
    "scalar/step.py", "backend/_numba_elements.py", "backend/_numba_field.py", "rules.py", "control/robot.py"))

def _import_rollout() -> ModuleType:
    from ispace_viz.core.run import _numba_rollout

    return _numba_rollout


def _module() -> ModuleType:
    """The numba module (imported, and its cache checked against :data:`STEP_SOURCES`, on first use)."""
    return kernels.compiled_module(_import_rollout, STEP_SOURCES)


#: The kernel's record arguments when it records no paths or no rows (it writes neither then).
_NO_PATHS = np.empty((1, 1, 3))
_NO_ROWS = np.empty((1, 1, 14))

#: Set once this process has called the rollout kernel (:func:`preload`, or a batch): from then on
#: the one-robot stepper runs on it too (:func:`warm`), never waiting for numba's load or compile.
_WARM = threading.Event()


def warm() -> ModuleType | None:
    """The compiled rollout module if it has run in this process and the kernels are on, else None."""
    if _WARM.is_set() and kernels.use_for(1):
        return _module()
    return None


def preload() -> bool:
    """Load (or on a fresh install compile, ~10 s of CPU) the compiled rollout now, e.g. on a background
    thread at start-up, so that the first sweep or Map does not wait for it. False without numba."""
    if not kernels.enabled():
        return False
    e, z = np.empty(0), np.empty(0, complex)
    tables = StepTables(0j, 0.0, e, z, e, e, np.zeros(14))
    n = np.empty(0)
    _module().rollout_kernel(0, 1, 0, 0.0, 0, 0, 0.01, 1, np.zeros(6), *tables.field_args(), tables.saddles, tables.ctl,
                             n, n, n, n, np.empty(0, np.int8), np.empty(0, np.int64), n, n, n, _NO_PATHS,
                             False, _NO_ROWS, False)
    clearance(tables, n, n)
    _WARM.set()
    return True


class StepTables(NamedTuple):
    """The step's constants as the compiled kernel reads them: the field's tables as arrays
    (:meth:`ScalarField.arrays`) and the controller's as a float array (:attr:`ScalarController.table`)."""

    goal: complex
    delta: float
    zones: Array  # (6K,)
    fields: Array  # (5K,) complex
    walls: Array  # (3·nw,)
    saddles: Array  # (2K,)
    ctl: Array  # (14,)

    @staticmethod
    def of(sf: ScalarField, ctl: ScalarController) -> StepTables:
        return StepTables(*sf.arrays(), np.array(ctl.table, dtype=float))

    def field_args(self) -> tuple:
        return self.goal, self.delta, self.zones, self.fields, self.walls


def usable(controller: object, record: str, work: int) -> bool:
    """Whether an episode steps on the compiled kernel: a controller with a compiled twin
    (``controller.compiled``), any record, and work the compiled kernels take
    (:func:`ispace_viz.core.backend.kernels.use_for`: numba importable and not switched off)."""
    return record in RECORDS and hasattr(controller, "compiled") and kernels.use_for(work)


def controls(tables: StepTables, x: Array, y: Array, phi: Array, beta: Array) -> Array:
    """(N, 23) the compiled step's controls at N states: θ, v, σ, β, φ_ρ, S, then the field sample
    (ρ, J, d₁, d₂, k₁, k₂, λ, inside, n₁, n₂) as in ``_numba_rollout.controls_kernel``."""
    out = np.empty((len(x), 23))
    f = np.ascontiguousarray
    _module().controls_kernel(f(x, float), f(y, float), f(phi, float), f(beta, float), *tables.field_args(),
                              tables.saddles, tables.ctl, out)
    return out


def controls_of_table(out: Array) -> Controls:
    """The engine's :class:`Controls` (with the field sample) of :func:`controls`'s rows."""
    k1, k2 = out[:, 14].astype(np.intp), out[:, 15].astype(np.intp)
    sample = FieldSample(out[:, 6:8].copy(), out[:, 8:12].reshape(-1, 2, 2).copy(), out[:, 12].copy(),
                         out[:, 13].copy(), k1, k2, out[:, 16].copy(), out[:, 17] != 0, out[:, 18:20].copy(),
                         out[:, 20:22].copy())
    return Controls(*(out[:, j].copy() for j in range(6)), out[:, 16].copy(), sample)


def clearance(tables: StepTables, x: Array, y: Array) -> Array:
    """(N,) d₁ of the compiled field at N points."""
    out = np.empty(len(x))
    _module().clearance_kernel(np.ascontiguousarray(x, float), np.ascontiguousarray(y, float), *tables.field_args(),
                               out)
    return out


def rule_args(rules: EpisodeRules) -> Array:
    """The run rules as the kernel reads them: (goal x, goal y, tolerance, W, D, t_end)."""
    return np.array([rules.goal_x, rules.goal_y, rules.tolerance, rules.width, rules.depth, rules.t_end])


def kernel_args(ep: Episode, tables: StepTables, n_steps: int, x: Array, y: Array, phi: Array, beta: Array,
                minc: Array, paths: Array, record_paths: bool, rows: Array, record_rows: bool) -> tuple:
    """``rollout_kernel``'s arguments after (first, stride), in its order: the episode's time grid,
    rules, end state and the step's tables around the state arrays given (the one place they are
    written: the many-robot stepper and the one-robot call both pass this)."""
    rules: EpisodeRules = ep.rules
    return (int(n_steps), float(ep._t0), int(ep._k), int(ep.steps_taken), float(rules.dt), int(ep.substeps),
            rule_args(rules), *tables.field_args(), tables.saddles, tables.ctl, x, y, phi, beta, ep.end_code,
            ep.steps, ep.end_time, ep.path_length, minc, paths, record_paths, rows, record_rows)


def advance_one(mod: ModuleType, ep: Episode, tables: StepTables, n_steps: int, beta: float,
                minc: Array) -> tuple[int, Array, float]:
    """Up to ``n_steps`` steps of a one-robot episode on the compiled rollout (in this thread, the GIL
    released): the episode's end code, steps, end time and path length are updated in place, its
    pose and β are returned with the rows. Returns (steps taken, rows (taken, 14), β after).

    The rows are the scalar twin's (:class:`~ispace_viz.core.run.scalar_stepper.ScalarStepper`), bit for bit
    (tests/core/test_compiled.py); ``minc`` (1,) takes the smallest d₁ of every state controlled.
    """
    x, y, phi = (np.array([float(v)]) for v in ep.final[0])
    b = np.array([float(beta)])
    rows = np.empty((n_steps, 1, 14))
    args = kernel_args(ep, tables, n_steps, x, y, phi, b, minc, _NO_PATHS, False, rows, True)
    taken = mod.rollout_kernel(0, 1, *args)
    ep.final[0, 0], ep.final[0, 1], ep.final[0, 2] = x[0], y[0], phi[0]
    return int(taken), rows[:taken, 0], float(b[0])


class CompiledStepper:
    """N robots on the compiled step: the engine's rules, record and time grid, in one kernel per stretch
    of steps between progress calls (see the module docstring)."""

    def __init__(self, ep: Episode) -> None:
        self.ep = ep
        n = ep.n
        self._x, self._y, self._phi = (np.ascontiguousarray(ep.starts[:, i]) for i in range(3))
        self._beta = np.zeros(n)
        self._minc = np.full(n, np.inf)  # smallest d₁ of the states controlled so far
        self._paths = None
        self._rows: list[tuple[Array, Array]] = []  # (rows (chunk, N, 14), each robot's steps in it) per stretch
        if ep.record == "paths":
            self._paths = np.empty((ep.rules.max_steps + 1, n, 3))
            self._paths[0] = ep.starts

    def running_ids(self) -> Array:
        return np.flatnonzero(self.ep.end_code == RUNNING)

    def pose(self) -> Array:
        return np.stack([self._x, self._y, self._phi], -1)

    def betas(self) -> Array:
        return self._beta.copy()

    def last_steering(self) -> None:
        return None  # as last(): kept for one-robot episodes

    def last(self) -> None:
        return None  # kept for one-robot episodes, which run on the scalar stepper

    def advance(self, n_steps: int) -> int:
        ep = self.ep
        tables: StepTables = ep.controller.compiled
        mod = _module()
        paths = self._paths if self._paths is not None else _NO_PATHS
        keep_rows = ep.record == "trajectory"
        taken = 0
        while taken < n_steps and np.any(ep.end_code == RUNNING):
            ep._tick()
            chunk = min(n_steps - taken, ep.progress_every - ep.steps_taken % ep.progress_every)
            before = ep.steps.copy()
            n = ep.n
            rows = np.empty((chunk, n, 14)) if keep_rows else _NO_ROWS
            stride = min(parallel.workers(), n) if n >= SPLIT_ROBOTS else 1
            args = kernel_args(ep, tables, chunk, self._x, self._y, self._phi, self._beta, self._minc, paths,
                               self._paths is not None, rows, keep_rows)
            parts = parallel.map_chunks(lambda j, _, stride=stride, args=args: mod.rollout_kernel(j, stride, *args),
                                        [(j, j + 1) for j in range(stride)])
            ran = int(np.max(ep.steps - before))
            if keep_rows:
                self._rows.append((rows, ep.steps - before))
            ep._k += ran
            ep.steps_taken += ran
            ep.robot_steps += int(sum(parts))
            taken += ran
            _WARM.set()
        ep.final[:] = self.pose()
        ep.final_beta[:] = self._beta
        return taken

    def final_controls(self):
        ep = self.ep
        pose = self.pose()
        return ep.controller(ep.end_time.copy(), pose[:, 0], pose[:, 1], pose[:, 2], self.betas())

    def live_record(self):
        raise ValueError("live_record is a one-robot episode's record (it runs on the scalar stepper)")

    def trajectories(self) -> list[Trajectory]:
        ep = self.ep
        if ep.record != "trajectory":
            raise ValueError("trajectories need record='trajectory'")
        pose = self.pose()
        fin = controls_of_table(controls(ep.controller.compiled, self._x, self._y, self._phi, self._beta))
        out = []
        for i in range(ep.n):
            steps = np.concatenate([rows[:m[i], i] for rows, m in self._rows] + [np.zeros((0, 14))])
            row = final_row(float(ep.end_time[i]), pose[i], fin, i)
            d = {k: np.append(steps[:, j], row[k]) for j, k in enumerate(Trajectory.ARRAYS)}
            d["zone1"], d["zone2"] = d["zone1"].astype(int), d["zone2"].astype(int)
            out.append(Trajectory.from_dict(d, ep.end_reason(i)))
        return out

    def paths(self) -> Array | None:
        if self._paths is None:
            return None
        ep = self.ep
        out = self._paths[: ep.steps_taken + 1]
        after = np.arange(out.shape[0])[:, None] > ep.steps[None, :]  # rows after a robot's end: its final pose
        return np.where(after[..., None], self.pose()[None], out)

    def min_clearance(self) -> Array:
        tables: StepTables = self.ep.controller.compiled
        return np.minimum(self._minc, clearance(tables, self._x, self._y))
