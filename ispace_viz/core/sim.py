"""The sliding-mode run loop, its per-step record and its metrics.

:class:`Simulation` is the one mutable object: it owns the scene, the field built from it and
the robot state, and advances by fixed steps of dt. The same vectorized step serves one robot
(the live sandbox, ``ispace-viz run``) and many (batch rollouts): state arrays have one entry
per robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ispace_viz.core.control import (
    reaching_time_bound,
    sliding_mode_law,
    speed_profile,
    switching_term,
)
from ispace_viz.core.fast import FastPathUnavailable, ScalarController, ScalarField, ScalarSample, ScalarStep
from ispace_viz.core.field import FieldSample, NavigationField
from ispace_viz.core.robot import wrap
from ispace_viz.core.world import Scene

Array = np.ndarray

#: |σ| below which the sliding surface counts as reached (for reaching_time), rad (1°).
REACHED_SIGMA = np.deg2rad(1.0)
#: |σ| below this counts as zero in switch_count, rad.
SIGMA_ROUNDOFF = 1e-9


@dataclass
class StepResult:
    """Controls and field data of one step for N robots (all arrays of shape (N,))."""

    theta: Array
    v: Array
    sigma: Array
    beta: Array
    phi_rho: Array
    S: Array
    sample: FieldSample


def control_step(scene: Scene, field: NavigationField, x: Array, y: Array, phi: Array, beta: Array) -> StepResult:
    """Field, sliding surface and steering for N robots at their current poses."""
    points = np.stack([x, y], -1)
    sample = field.evaluate(points)
    r = scene.robot
    vmag = speed_profile(scene.goal_distance(x, y), r.speed, r.slowdown_radius, r.min_speed)
    law = sliding_mode_law(field, sample, points, phi, beta, r.wheelbase, vmag, scene.controller)
    return StepResult(law.theta, law.v, law.sigma, law.beta, law.phi_rho, law.S, sample)


@dataclass
class Trajectory:
    """Per-step record of a run. Row k is the state at t[k] and the controls applied from it.

    The last row is the final state (its controls are what the law would apply there).
    """

    t: Array
    x: Array
    y: Array
    phi: Array
    theta: Array
    v: Array
    sigma: Array
    beta: Array
    phi_rho: Array
    S: Array
    clearance: Array
    zone1: Array
    zone2: Array
    lam: Array
    end_reason: str = "running"

    ARRAYS = ("t", "x", "y", "phi", "theta", "v", "sigma", "beta", "phi_rho", "S", "clearance", "zone1", "zone2", "lam")

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def as_dict(self) -> dict[str, Array]:
        return {k: getattr(self, k) for k in self.ARRAYS}

    @staticmethod
    def from_dict(d: dict[str, Array], end_reason: str) -> Trajectory:
        return Trajectory(**{k: np.asarray(d[k]) for k in Trajectory.ARRAYS}, end_reason=end_reason)

    def save(self, path: str) -> None:
        """Write ``.npz`` (arrays + end_reason) or ``.csv`` (one row per step, header line)."""
        cols = self.as_dict()
        if str(path).endswith(".csv"):
            data = np.stack([cols[k].astype(float) for k in self.ARRAYS], -1)
            np.savetxt(path, data, delimiter=",", header=",".join(self.ARRAYS), comments="", fmt="%.10g")
        else:
            np.savez(path, end_reason=np.array(self.end_reason), **cols)

    @staticmethod
    def load(path: str) -> Trajectory:
        with np.load(path, allow_pickle=False) as z:
            return Trajectory.from_dict({k: z[k] for k in Trajectory.ARRAYS}, str(z["end_reason"]))


class _Recorder:
    """Growable column store (amortised O(1) appends, no per-step list of dicts)."""

    def __init__(self, capacity: int = 1024) -> None:
        self.n = 0
        self.cols = {k: np.zeros(capacity, dtype=int if k.startswith("zone") else float) for k in Trajectory.ARRAYS}
        self._order = [self.cols[k] for k in Trajectory.ARRAYS]
        self._t = self.cols["t"]

    def append(self, **vals: float) -> None:
        if self.n == len(self.cols["t"]):
            for k, arr in self.cols.items():
                self.cols[k] = np.concatenate([arr, np.zeros_like(arr)])
            self._order = [self.cols[k] for k in Trajectory.ARRAYS]
            self._t = self.cols["t"]
        for k, v in vals.items():
            self.cols[k][self.n] = v
        self.n += 1

    def append_row(self, row: tuple) -> None:
        """Append one value per column, in the order of ``Trajectory.ARRAYS``."""
        n = self.n
        if n == len(self._t):
            for k, arr in self.cols.items():
                self.cols[k] = np.concatenate([arr, np.zeros_like(arr)])
            self._order = [self.cols[k] for k in Trajectory.ARRAYS]
            self._t = self.cols["t"]
        for arr, v in zip(self._order, row, strict=True):
            arr[n] = v
        self.n = n + 1

    def view(self) -> dict[str, Array]:
        return {k: a[: self.n] for k, a in self.cols.items()}


def _step_result(st: ScalarStep) -> StepResult:
    """One-robot StepResult (arrays of shape (1,)) from the scalar fast path's result."""
    s = st.sample
    sample = FieldSample(
        rho=np.array([[s.rho_x, s.rho_y]]), jac=np.array([[[s.j00, s.j01], [s.j10, s.j11]]]),
        d1=np.array([s.d1]), d2=np.array([s.d2]), k1=np.array([s.k1]), k2=np.array([s.k2]),
        lam=np.array([s.lam]), inside=np.array([s.inside]), normal1=np.array([[s.n1x, s.n1y]]),
    )
    return StepResult(np.array([st.theta]), np.array([st.v]), np.array([st.sigma]), np.array([st.beta]),
                      np.array([st.phi_rho]), np.array([st.S]), sample)


def _scalar_step(res: StepResult) -> ScalarStep:
    """The inverse of :func:`_step_result` (used when a step fell back to the vectorized kernel)."""
    s = res.sample
    j = s.jac[0]
    sample = (float(s.rho[0, 0]), float(s.rho[0, 1]), float(j[0, 0]), float(j[0, 1]), float(j[1, 0]), float(j[1, 1]),
              float(s.d1[0]), float(s.d2[0]), int(s.k1[0]), int(s.k2[0]), float(s.lam[0]), bool(s.inside[0]),
              float(s.normal1[0, 0]), float(s.normal1[0, 1]))
    return ScalarStep(float(res.theta[0]), float(res.v[0]), float(res.sigma[0]), float(res.beta[0]),
                      float(res.phi_rho[0]), float(res.S[0]), ScalarSample(*sample))


class Simulation:
    """A live single-robot run: owns scene, field and state, steps at fixed dt.

    A parameter change calls :meth:`set_scene`; the robot continues from where it is unless
    ``restart`` is set. Steps use the scalar fast path (:mod:`ispace_viz.core.fast`), which
    computes the same maths as :func:`control_step` without numpy's per-call overhead; a
    non-generic pose falls back to :func:`control_step` for that step.
    """

    def __init__(self, scene: Scene, field: NavigationField | None = None) -> None:
        self.scene = scene
        self.field = field if field is not None else scene.build_field()
        self._fast_key: tuple[object, object] | None = None
        self.reset()

    def reset(self) -> None:
        r = self.scene.robot
        self.t = 0.0
        # t = t0 + k·dt within a stretch of constant dt (no accumulated round-off in t)
        self._seg_t0, self._seg_k, self._seg_dt = 0.0, 0, self.scene.sim.dt
        self.x = np.array([r.start[0]], dtype=float)
        self.y = np.array([r.start[1]], dtype=float)
        self.phi = np.array([r.heading], dtype=float)
        self.beta = np.zeros(1)
        self.end_reason = "running"
        self._rec = _Recorder()
        self.last = None

    @property
    def last(self) -> StepResult | None:
        """Controls and field sample of the latest step (None before the first)."""
        if self._last is None and self._last_fast is not None:
            self._last = _step_result(self._last_fast)
        return self._last

    @last.setter
    def last(self, value: StepResult | None) -> None:
        self._last = value
        self._last_fast = None

    def set_scene(self, scene: Scene, field: NavigationField | None = None, restart: bool = False) -> None:
        self.scene = scene
        self.field = field if field is not None else scene.build_field()
        if restart:
            self.reset()

    @property
    def done(self) -> bool:
        return self.end_reason != "running"

    def _fast(self) -> tuple[ScalarField, ScalarController]:
        # Rebuilt whenever the scene or field object changes (set_scene or direct assignment).
        key = (self.scene, self.field)
        if self._fast_key is None or self._fast_key[0] is not key[0] or self._fast_key[1] is not key[1]:
            self._fast_pair = (ScalarField.of(self.field), ScalarController.of(self.scene))
            self._fast_key = key
        return self._fast_pair

    def _control(self, x: float, y: float, phi: float, beta: float) -> ScalarStep:
        sf, ctl = self._fast()
        try:
            return ctl.step(sf, x, y, phi, beta)
        except FastPathUnavailable:
            res = control_step(self.scene, self.field, np.array([x]), np.array([y]), np.array([phi]),
                               np.array([beta]))
            return _scalar_step(res)

    def _row(self, x: float, y: float, phi: float, st: ScalarStep) -> tuple:
        s = st.sample
        return (self.t, x, y, phi, st.theta, st.v, st.sigma, st.beta, st.phi_rho, st.S,
                s.d1 if math.isfinite(s.d1) else 1e9, s.k1, s.k2, s.lam)

    def step(self, n: int = 1) -> int:
        """Advance up to n steps; returns how many were taken (fewer when the run ends)."""
        sc = self.scene
        dt = sc.sim.dt
        gx, gy = float(sc.goal[0]), float(sc.goal[1])
        tol = float(sc.goal_tolerance)
        W, D = float(sc.room[0]), float(sc.room[1])
        t_end = sc.sim.duration - 1e-9
        x, y, phi, beta = float(self.x[0]), float(self.y[0]), float(self.phi[0]), float(self.beta[0])
        if dt != self._seg_dt:
            self._seg_t0, self._seg_k, self._seg_dt = self.t, 0, dt
        taken = 0
        st = None
        try:
            for _ in range(n):
                if self.end_reason != "running":
                    break
                st = self._control(x, y, phi, beta)
                self._rec.append_row(self._row(x, y, phi, st))
                beta = st.beta
                x, y, phi = self._fast()[1].move(x, y, phi, st.v, st.theta, dt)
                self._seg_k += 1
                self.t = self._seg_t0 + self._seg_k * dt
                taken += 1
                if math.hypot(x - gx, y - gy) <= tol:
                    self.end_reason = "goal"
                elif not (0.0 <= x <= W and 0.0 <= y <= D):
                    self.end_reason = "left_room"
                elif self.t >= t_end:
                    self.end_reason = "timeout"
        finally:
            if taken:
                self.x, self.y, self.phi = np.array([x]), np.array([y]), np.array([phi])
                self.beta = np.array([beta])
                self._last, self._last_fast = None, st
        return taken

    def trajectory(self) -> Trajectory:
        """The record so far, with the current state as its last row."""
        x, y, phi = float(self.x[0]), float(self.y[0]), float(self.phi[0])
        st = self._control(x, y, phi, float(self.beta[0]))
        cols = {k: v.copy() for k, v in self._rec.view().items()}
        for k, v in zip(Trajectory.ARRAYS, self._row(x, y, phi, st), strict=True):
            cols[k] = np.append(cols[k], v)
        return Trajectory.from_dict(cols, self.end_reason)


def run(scene: Scene, field: NavigationField | None = None) -> Trajectory:
    """A whole headless run: until the goal, the duration, or leaving the room."""
    sim = Simulation(scene, field)
    max_steps = int(np.ceil(scene.sim.duration / scene.sim.dt)) + 1
    sim.step(max_steps)
    return sim.trajectory()


def switch_count(sigma: Array, law_params) -> int:
    """Sign changes of the switching term after σ first reached zero (a crossing or |σ| ≤ 1e-9)."""
    sig = np.asarray(sigma, dtype=float)
    # |σ| below SIGMA_ROUNDOFF is round-off, not a switch (a symmetric run sits at σ ≈ 1e-16)
    sw = np.where(np.abs(sig) > SIGMA_ROUNDOFF, np.sign(switching_term(sig, law_params)), 0.0)
    if sw.size < 2:
        return 0
    first = np.nonzero(sw[1:] * sw[:-1] <= 0)[0]
    if first.size == 0:
        return 0
    nz = sw[first[0] + 1 :]
    nz = nz[nz != 0]
    return int(np.count_nonzero(nz[1:] != nz[:-1]))


def heading_total_variation(phi: Array) -> float:
    """Σ |wrap(φ_{k+1} − φ_k)|, rad."""
    return float(np.sum(np.abs(wrap(np.diff(phi))))) if len(phi) > 1 else 0.0


def reaching(traj: Trajectory, scene: Scene) -> tuple[float | None, float]:
    """(measured reaching time or None, its bound) — SPEC §5."""
    s = np.abs(traj.sigma)
    hit = np.nonzero(s <= REACHED_SIGMA)[0]
    t_r = None
    if hit.size:
        k = int(hit[0])
        t_r = float(traj.t[k])
        if k > 0 and s[k - 1] > s[k]:
            # σ is sampled once a step: interpolate the crossing of 1° inside the last step.
            frac = (s[k - 1] - REACHED_SIGMA) / (s[k - 1] - s[k])
            t_r = float(traj.t[k - 1] + frac * (traj.t[k] - traj.t[k - 1]))
    upto = hit[0] + 1 if hit.size else len(s)
    v_min = float(np.min(np.abs(traj.v[:upto]))) if upto else scene.robot.speed
    v_min = max(v_min, 1e-9)
    bound = reaching_time_bound(float(s[0]), scene.robot.wheelbase, v_min, scene.controller, REACHED_SIGMA)
    return t_r, bound


def summarize(traj: Trajectory, scene: Scene, field: NavigationField | None = None) -> dict:
    """The run summary of ``ispace-viz run --json`` (strict-JSON-safe values only)."""
    field = field if field is not None else scene.build_field()
    reached = traj.end_reason == "goal"
    t_r, bound = reaching(traj, scene)
    steps = len(traj) - 1
    path = float(np.sum(np.hypot(np.diff(traj.x), np.diff(traj.y))))
    clearance = traj.clearance
    min_c = float(np.min(clearance)) if len(clearance) else 0.0
    return {
        "scene": scene.name,
        "reached_goal": bool(reached),
        "time_to_goal": float(traj.t[-1]) if reached else None,
        "entered_zone": bool(np.any(clearance < 0)),
        "min_clearance": min_c if min_c < 1e8 else None,
        "left_room": traj.end_reason == "left_room",
        "end_reason": traj.end_reason,
        "steps": int(steps),
        "duration": float(traj.t[-1]),
        "path_length": path,
        "switch_count": switch_count(traj.sigma, scene.controller),
        "heading_tv": heading_total_variation(traj.phi),
        "reaching_time": t_r,
        "reaching_time_bound": float(bound),
        "beta_flips": int(np.count_nonzero(np.diff(traj.beta) != 0)),
        "q": list(field.q),
        "boundary_layer_used": float(field.boundary_layer),
        "final_pose": [float(traj.x[-1]), float(traj.y[-1]), float(traj.phi[-1])],
    }


__all__ = [
    "Simulation", "Trajectory", "StepResult", "control_step", "run", "summarize",
    "switch_count", "heading_total_variation", "reaching",
]
