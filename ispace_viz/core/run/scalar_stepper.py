"""One robot on its controller's scalar twin: Python floats, or the twin's compiled step once the
compiled rollout has run in the process (:class:`ScalarStepper`; the steppers' interface and the
vectorized reference are in :mod:`ispace_viz.core.run.steppers`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ispace_viz.core.rules import NO_ZONE_CLEARANCE, RUNNING
from ispace_viz.core.run import compiled
from ispace_viz.core.run.controls import Controls, controls_of
from ispace_viz.core.run.record import LiveRecord, RowRecorder, Trajectory
from ispace_viz.core.scalar.robot import chord_length
from ispace_viz.core.scalar.step import ScalarStep, end_code_scalar, tricycle_step_scalar

#: The episode that owns a stepper (:class:`ispace_viz.core.run.engine.Episode`; not imported: it imports
#: this module).
Episode = Any

Array = np.ndarray

#: Steps of one compiled call of a one-robot episode at most (its rows buffer: 4096 × 14 floats).
COMPILED_BLOCK = 4096


class _Deferred:
    """The controls of a step taken compiled, computed when asked: its controller's twin at the state
    the step started from (the same function and inputs as the Python step: the same values)."""

    __slots__ = ("controller", "state")

    def __init__(self, controller: Any, t: float, x: float, y: float, phi: float, beta: float) -> None:
        self.controller = controller
        self.state = (t, x, y, phi, beta)

    def controls(self) -> ScalarStep:
        return self.controller.scalar(*self.state)


class ScalarStepper:
    """One robot on its controller's scalar twin (``controller.scalar``): rows on Python floats, or
    (:meth:`_advance_compiled`) the same rows from the twin's compiled step."""

    def __init__(self, ep: Episode) -> None:
        self.ep = ep
        self._rec = RowRecorder()
        self._last: ScalarStep | Controls | None = None
        self._inner_min = math.inf  # smallest d₁ at the integration steps between recorded rows

    def running_ids(self) -> Array:
        return np.flatnonzero(self.ep.end_code == RUNNING)

    def pose(self) -> Array:
        return self.ep.final.copy()

    def betas(self) -> Array:
        return self.ep.final_beta.copy()

    def last(self) -> Controls | None:
        if self._last is None:
            return None
        if isinstance(self._last, _Deferred):
            self._last = self._last.controls()
        if not isinstance(self._last, Controls):
            self._last = controls_of(self._last)
        return self._last

    def last_steering(self) -> tuple[float, float] | None:
        """(θ, d₁) of the last step: a compiled step's from its recorded row (its θ and clearance
        columns hold the same values; d₁ beyond every zone is recorded as NO_ZONE_CLEARANCE, also
        ≥ 0), without computing its controls (the pose push reads this 30 times a second)."""
        last = self._last
        if last is None:
            return None
        if isinstance(last, _Deferred):
            row = self._rec.last_row()
            return float(row[4]), float(row[10])
        if isinstance(last, Controls):
            return last.steering()
        return float(last.theta), float(last.sample.d1)

    def advance(self, n_steps: int) -> int:
        ep = self.ep
        if ep.end_code.item() != RUNNING:
            return 0
        on = self._compiled_on()
        if on is None:
            return self._advance_python(n_steps)
        return self._advance_compiled(*on, n_steps)

    def _compiled_on(self) -> tuple | None:
        """(module, tables) when this episode steps on the compiled rollout: the process has it loaded
        (:func:`~ispace_viz.core.run.compiled.warm`; never waiting for numba), the controller has its
        tables and no cancel or progress is asked for; else None (the Python twin steps it)."""
        ep = self.ep
        if ep.cancel is not None or ep.progress is not None:
            return None
        mod = compiled.warm()
        tables = getattr(ep.controller, "compiled", None) if mod is not None else None
        return None if tables is None else (mod, tables)

    def _advance_compiled(self, mod, tables, n_steps: int) -> int:
        """``n_steps`` steps on the compiled rollout: the Python twin's rows, path length, clearance
        and end bit for bit, ~1 µs a step and a few µs a call instead of ~30 µs a step.

        All but the last step run in blocks of at most COMPILED_BLOCK steps, never past the run's
        last step (a ``step(10**9)`` asks for "to the end"; a block in which the run ends is run
        again to the step before its end, once a run); the last step is a call of its own, so its
        starting state is known and :meth:`last` computes its controls (with the twin, the same
        values) only when asked. Past the run's step limit without an end, Python goes on.
        """
        ep = self.ep
        left = min(n_steps - 1, max(ep.rules.max_steps - ep.steps_taken - 1, 0))
        total = 0
        while left > 0:
            m = min(left, COMPILED_BLOCK)
            taken = self._compiled_block(mod, tables, m, may_end=False)
            total += taken
            if taken < m:  # the run ends at its next step: the last call takes it
                break
            left -= m
        t = ep.t  # the state the last step starts from: its controls, computed when asked
        x, y, phi = ep.final[0].tolist()
        beta = ep.final_beta.item()
        if self._compiled_block(mod, tables, 1, may_end=True):
            total += 1
            self._last = _Deferred(ep.controller, t, x, y, phi, beta)
        if total < n_steps and ep.end_code.item() == RUNNING:  # past the step limit, not ended: Python goes on
            total += self._advance_python(n_steps - total)
        return total

    def _compiled_block(self, mod, tables, n_steps: int, may_end: bool) -> int:
        """One call of the compiled rollout for up to ``n_steps`` steps (see :meth:`_advance_compiled`);
        unless ``may_end``, a run that ends in it is taken back to the step before its end."""
        ep = self.ep
        if not may_end:
            before = (ep.steps.item(), ep.end_time.item(), ep.path_length.item(), *ep.final[0].tolist())
        beta0 = ep.final_beta.item()
        minc = np.array([math.inf])
        taken, rows, beta = compiled.advance_one(mod, ep, tables, n_steps, beta0, minc)
        if not may_end and ep.end_code.item() != RUNNING:
            ep.end_code[0] = RUNNING
            ep.steps[0], ep.end_time[0], ep.path_length[0], ep.final[0, 0], ep.final[0, 1], ep.final[0, 2] = before
            if taken <= 1:
                return 0
            minc[0] = math.inf
            taken, rows, beta = compiled.advance_one(mod, ep, tables, taken - 1, beta0, minc)
        if not taken:
            return 0
        self._rec.append_block(rows)
        ep.final_beta[0] = beta
        ep._k += taken
        ep.steps_taken += taken
        ep.robot_steps += taken
        if minc[0] < self._inner_min:
            self._inner_min = float(minc[0])
        return taken

    def _advance_python(self, n_steps: int) -> int:
        ep = self.ep
        rules = ep.rules
        dt, L = rules.dt, ep.scene.robot.wheelbase
        control, append = ep.controller.scalar, self._rec.append_row
        x, y, phi = ep.final.ravel().tolist()
        beta = ep.final_beta.item()
        t0, k = ep._t0, ep._k
        t = t0 + k * dt
        code = RUNNING
        taken = 0
        st = None
        check = ep.cancel is not None or ep.progress is not None
        isfinite = math.isfinite
        base = ep.steps_taken
        nsub = ep.substeps
        h = dt / nsub
        plen = ep.path_length.item()
        inner_min = math.inf  # smallest d₁ at the integration steps between recorded rows
        try:
            while taken < n_steps and code == RUNNING:
                if check:
                    ep.steps_taken = base + taken
                    ep._tick()
                st = control(t, x, y, phi, beta)
                s = st.sample
                append((t, x, y, phi, st.theta, st.v, st.sigma, st.beta, st.phi_rho, st.S,
                        s.d1 if isfinite(s.d1) else NO_ZONE_CLEARANCE, s.k1, s.k2, s.lam))
                beta = st.beta
                x1, y1, phi = tricycle_step_scalar(x, y, phi, st.v, st.theta, L, h)
                plen += chord_length(x1 - x, y1 - y)
                x, y = x1, y1
                for j in range(1, nsub):
                    sj = control(t + j * h, x, y, phi, beta)
                    if sj.sample.d1 < inner_min:
                        inner_min = sj.sample.d1
                    beta = sj.beta
                    x1, y1, phi = tricycle_step_scalar(x, y, phi, sj.v, sj.theta, L, h)
                    plen += chord_length(x1 - x, y1 - y)
                    x, y = x1, y1
                k += 1
                t = t0 + k * dt
                taken += 1
                code = end_code_scalar(rules, x, y, t)
        finally:
            ep.steps_taken = base + taken
            ep.path_length[0] = plen
            if inner_min < self._inner_min:
                self._inner_min = inner_min
            if taken:
                ep._k = k
                final = ep.final
                final[0, 0], final[0, 1], final[0, 2] = x, y, phi
                ep.final_beta[0] = beta
                ep.steps[0] += taken
                ep.robot_steps += taken
                ep.end_time[0] = t
                ep.end_code[0] = code
                self._last = st
        return taken

    def final_controls(self) -> Controls:
        ep = self.ep
        pose, beta = self.pose(), self.betas()
        return controls_of(ep.controller.scalar(ep.t, *map(float, pose[0]), float(beta[0])))

    def live_record(self) -> LiveRecord:
        ep = self.ep
        ctl = ep.controller
        pose, beta = tuple(map(float, self.pose()[0])), float(self.betas()[0])
        return LiveRecord(self._rec.view(), ep.t, pose, beta,
                          lambda t, x, y, phi, b: controls_of(ctl.scalar(t, x, y, phi, b)), ep.end_reason(0))

    def trajectories(self) -> list[Trajectory]:
        return [self.live_record().trajectory()]

    def paths(self) -> Array | None:
        ep = self.ep
        if ep.record != "paths":
            return None
        v = self._rec.view()
        return np.concatenate([np.stack([v["x"], v["y"], v["phi"]], -1), ep.final[:1]])[:, None, :]

    def min_clearance(self) -> Array:
        fin = self.final_controls()
        c = np.append(self._rec.view()["clearance"], fin.sample.d1)
        c = np.where(c >= NO_ZONE_CLEARANCE, np.inf, c)
        return np.array([min(c.min(), self._inner_min)])
