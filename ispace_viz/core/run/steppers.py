"""How an :class:`~ispace_viz.core.run.engine.Episode` steps its robots: one interface, three steppers.

:class:`~ispace_viz.core.run.scalar_stepper.ScalarStepper` (its own module) runs one robot whose
controller has a scalar twin on Python floats (~15× numpy's speed at N = 1), and once the compiled
rollout has run in the process, on that (the same rows bit for bit; ~1 µs a step and a few µs a
call instead of ~20–30 µs a step);
:class:`VectorStepper` runs any number of robots on arrays, keeping only the running ones (the
reference); :class:`ispace_viz.core.run.compiled.CompiledStepper` runs many robots on the scalar
twin's step compiled. All take ``ep.substeps`` integration steps per step of
dt (docs/maths.md, "Discrete time"), record one row per dt, count every integration step's clearance and path
length, and end robots by the same rules. The episode owns the shared state (end codes, times,
final poses, the time grid); a stepper owns its record and the running state.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ispace_viz.core.control.robot import tricycle_step
from ispace_viz.core.rules import NO_ZONE_CLEARANCE, RUNNING, end_code, recorded_clearance
from ispace_viz.core.run.controls import Controls, zone_data
from ispace_viz.core.run.record import ColumnRecorder, LiveRecord, Trajectory, final_row

#: The episode that owns a stepper (:class:`ispace_viz.core.run.engine.Episode`; not imported: it imports
#: this module).
Episode = Any

Array = np.ndarray

class VectorStepper:
    """N robots on arrays; a robot that ended leaves the arrays (it costs nothing after)."""

    def __init__(self, ep: Episode) -> None:
        self.ep = ep
        n = ep.n
        self._ids = np.arange(n)
        self._x, self._y, self._phi = (ep.starts[:, i].copy() for i in range(3))
        self._beta = np.zeros(n)
        self._mc = np.full(n, np.inf)  # running min of d₁ of the running robots
        self._min_c = np.full(n, np.inf)
        self._cols = ColumnRecorder(n) if ep.record == "trajectory" else None
        self._paths = None
        if ep.record == "paths":
            self._paths = np.empty((ep.rules.max_steps + 1, n, 3))
            self._paths[0] = ep.starts
        self._deferred = False  # clearance left to the end (controller without a field sample)
        self._last_vec: Controls | None = None  # a one-robot vector episode's latest step (live runs)

    def running_ids(self) -> Array:
        return self._ids

    def pose(self) -> Array:
        out = self.ep.final.copy()
        out[self._ids] = np.stack([self._x, self._y, self._phi], -1)
        return out

    def betas(self) -> Array:
        out = self.ep.final_beta.copy()
        out[self._ids] = self._beta
        return out

    def last(self) -> Controls | None:
        return self._last_vec

    def last_steering(self) -> tuple[float, float] | None:
        c = self._last_vec
        return None if c is None else c.steering()

    def advance(self, n_steps: int) -> int:
        ep = self.ep
        rules, dt, L = ep.rules, ep.rules.dt, ep.scene.robot.wheelbase
        taken = 0
        while taken < n_steps and self._ids.size:
            ep._tick()
            ids, x, y, phi = self._ids, self._x, self._y, self._phi
            t = ep.t
            c = ep.controller(t, x, y, phi, self._beta)
            d1 = None
            if c.sample is not None:
                d1 = c.sample.d1
            elif self._cols is None:
                d1 = zone_data(np.stack([x, y], -1), ep._ells, ep._walls)[0]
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
            if ep.n == 1:
                self._last_vec = c
            beta = c.beta
            nsub = ep.substeps
            h = dt / nsub
            x1, y1, phi = tricycle_step(x, y, phi, c.v, c.theta, L, h)
            dx, dy = x1 - x, y1 - y
            plen = np.sqrt(dx * dx + dy * dy)  # scalar.robot.chord_length on arrays
            x, y = x1, y1
            for j in range(1, nsub):
                cj = ep.controller(t + j * h, x, y, phi, beta)
                if cj.sample is not None:
                    np.minimum(self._mc, cj.sample.d1, out=self._mc)
                beta = cj.beta
                x1, y1, phi = tricycle_step(x, y, phi, cj.v, cj.theta, L, h)
                dx, dy = x1 - x, y1 - y
                plen += np.sqrt(dx * dx + dy * dy)
                x, y = x1, y1
            ep.path_length[ids] += plen
            ep._k += 1
            t = ep.t
            taken += 1
            ep.steps_taken += 1
            ep.robot_steps += ids.size
            if self._paths is not None:
                k = ep.steps_taken
                if k >= self._paths.shape[0]:
                    self._paths = np.concatenate([self._paths, np.empty_like(self._paths)])
                self._paths[k] = self._paths[k - 1]
                self._paths[k, ids] = np.stack([x, y, phi], -1)
            code = end_code(rules, x, y, t)
            end = code != RUNNING
            if end.any():
                e = ids[end]
                ep.end_code[e] = code[end]
                ep.end_time[e] = t
                ep.steps[e] = ep.steps_taken
                ep.final[e, 0], ep.final[e, 1], ep.final[e, 2] = x[end], y[end], phi[end]
                ep.final_beta[e] = beta[end]
                self._min_c[e] = self._mc[end]
                keep = ~end
                ids, x, y, phi, beta, self._mc = ids[keep], x[keep], y[keep], phi[keep], beta[keep], self._mc[keep]
            self._ids, self._x, self._y, self._phi, self._beta = ids, x, y, phi, beta
        if self._ids.size:  # the running robots' time and steps so far (their end values once they end)
            ep.end_time[self._ids] = ep.t
            ep.steps[self._ids] = ep.steps_taken
        return taken


    def final_controls(self) -> Controls:
        ep = self.ep
        pose, beta = self.pose(), self.betas()
        return ep.controller(ep.end_time.copy(), pose[:, 0], pose[:, 1], pose[:, 2], beta)

    def live_record(self) -> LiveRecord:
        ep = self.ep
        ctl = ep.controller
        pose, beta = tuple(map(float, self.pose()[0])), float(self.betas()[0])
        if ep.n != 1 or self._cols is None:
            raise ValueError("live_record is a one-robot episode's record (record='trajectory' on the vector path)")
        n = int(self._cols.length[0])
        cols = {k: a[:n, 0] for k, a in self._cols.cols.items()}
        if self._deferred:
            cols["clearance"], cols["zone1"], cols["zone2"] = zone_data(np.column_stack([cols["x"], cols["y"]]),
                                                                      ep._ells, ep._walls)
        return LiveRecord(cols, ep.t, pose, beta,
                          lambda t, x, y, phi, b: ctl(np.array([t]), np.array([x]), np.array([y]), np.array([phi]),
                                                      np.array([b])), ep.end_reason(0))

    def trajectories(self) -> list[Trajectory]:
        ep = self.ep
        pose, fin = self.pose(), self.final_controls()
        if self._cols is None:
            raise ValueError("trajectories need record='trajectory'")
        out = []
        for i in range(ep.n):
            row = final_row(float(ep.end_time[i]), pose[i], fin, i)
            d = {k: np.append(self._cols.column(k, i), row[k]) for k in Trajectory.ARRAYS}
            if self._deferred:
                d["clearance"], d["zone1"], d["zone2"] = zone_data(np.column_stack([d["x"], d["y"]]), ep._ells,
                                                              ep._walls)
            out.append(Trajectory.from_dict(d, ep.end_reason(i)))
        return out

    def paths(self) -> Array | None:
        return None if self._paths is None else self._paths[: self.ep.steps_taken + 1]

    def min_clearance(self) -> Array:
        ep = self.ep
        fin = self.final_controls()
        if self._deferred:
            return np.array([float(np.min(np.where(tr.clearance >= NO_ZONE_CLEARANCE, np.inf, tr.clearance)))
                             for tr in self.trajectories()])
        mc = self._min_c.copy()
        mc[self._ids] = self._mc
        d1 = fin.sample.d1 if fin.sample is not None else zone_data(self.pose()[:, :2], ep._ells, ep._walls)[0]
        return np.minimum(mc, d1)
