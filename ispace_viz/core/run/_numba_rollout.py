"""The numba code of the compiled rollout (:mod:`ispace_viz.core.run.compiled`; imported only when it is used).

Nothing here is arithmetic of its own: the step is the scalar twins' pure functions
(:data:`ispace_viz.core.scalar.field.STEP_FUNCTIONS`, ``…guard``, ``…robot``, ``…step``) compiled
by numba (``register_jitable``, ``error_model="numpy"``, no fastmath, as the element functions of
:mod:`ispace_viz.core.backend._numba_elements`); the field's, with the compiled form of
``boundary_field``, are registered by :mod:`ispace_viz.core.backend._numba_field` (the compiled
``NavigationField.evaluate`` of large work runs the same field). The kernels are loops: robots ×
steps × integration steps.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.extending import register_jitable

from ispace_viz.core.backend import _numba_field  # noqa: F401 - registers the field's functions with numba
from ispace_viz.core.rules import NO_ZONE_CLEARANCE, RUNNING
from ispace_viz.core.scalar import guard as _guard
from ispace_viz.core.scalar import robot as _robot
from ispace_viz.core.scalar import step as _step
from ispace_viz.core.scalar.field import field_sample, scratch_size
from ispace_viz.core.scalar.robot import arc_step, chord_length
from ispace_viz.core.scalar.step import C_WHEELBASE, control_at, end_code_at

# The guards, the arc and the step without numba's reference counting, as the field's functions
# (:mod:`ispace_viz.core.backend._numba_field`, which registers those).
for _fn in (*_guard.STEP_FUNCTIONS, *_robot.STEP_FUNCTIONS, *_step.STEP_FUNCTIONS):
    register_jitable(error_model="numpy", _nrt=False)(_fn)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def rollout_kernel(first, stride, n_steps, t0, k0, s0, dt, nsub, rules, goal, delta, zones, fields, walls, saddles,
                   ctl, x, y, phi, beta, code, steps, end_time, plen, minc, paths, record_paths, rows, record_rows):
    """Advance robots first, first + stride, … by up to n_steps steps of dt each (in place).

    Each step is the engine's (steppers.VectorStepper): the controls at the recorded state
    (:func:`control_at`), then ``nsub`` integration steps of h = dt/nsub along the exact arc
    (:func:`arc_step`, the scalar twin's tricycle_step_scalar), each
    after the first with its own controls; the smallest d₁ of every state controlled so far goes
    into ``minc``, the length of every arc into ``plen``; after the step the run rules
    (:func:`end_code_at`) at t = t0 + k·dt. ``rules``: (goal x, goal y, tolerance, W, D, t_end).
    Rows s0 + 1, … of ``paths`` (T+1, N, 3) get the poses when ``record_paths``; rows 0, … of
    ``rows`` (n_steps, N, 14) the record's columns (``Trajectory.ARRAYS``: t, pose, θ, v, σ, β, φ_ρ,
    S, clearance, zone1, zone2, λ of the state the step starts from) when ``record_rows``. Returns
    the robot-steps taken.
    """
    L = ctl[C_WHEELBASE]
    h = dt / nsub
    gx, gy, tol, W, D, t_end = rules[0], rules[1], rules[2], rules[3], rules[4], rules[5]
    near = np.empty(scratch_size(zones, walls))  # the field sample's scratch (scalar.field.scratch)
    total = 0
    for i in range(first, x.shape[0], stride):
        if code[i] != RUNNING:
            continue
        xi, yi, pi, bi = x[i], y[i], phi[i], beta[i]
        mc, pl = minc[i], plen[i]
        ci, si = math.cos(pi), math.sin(pi)  # carried from arc to arc (the same values as recomputed)
        k = k0
        c = RUNNING
        taken = 0
        while taken < n_steps and c == RUNNING:
            st = control_at(xi, yi, pi, ci, si, bi, goal, delta, zones, fields, walls, saddles, ctl, near)
            d1 = st[6][6]
            if d1 < mc:
                mc = d1
            if record_rows:
                row = rows[taken, i]
                row[0], row[1], row[2], row[3] = t0 + k * dt, xi, yi, pi
                row[4], row[5], row[6], row[7], row[8], row[9] = st[0], st[1], st[2], st[3], st[4], st[5]
                row[10] = d1 if math.isfinite(d1) else NO_ZONE_CLEARANCE
                row[11], row[12], row[13] = st[6][8], st[6][9], st[6][10]
            bi = st[3]
            x1, y1, pi, ci, si = arc_step(xi, yi, pi, ci, si, st[1], st[0], L, h)
            pl += chord_length(x1 - xi, y1 - yi)
            xi, yi = x1, y1
            for _ in range(1, nsub):
                sj = control_at(xi, yi, pi, ci, si, bi, goal, delta, zones, fields, walls, saddles, ctl, near)
                d1 = sj[6][6]
                if d1 < mc:
                    mc = d1
                bi = sj[3]
                x1, y1, pi, ci, si = arc_step(xi, yi, pi, ci, si, sj[1], sj[0], L, h)
                pl += chord_length(x1 - xi, y1 - yi)
                xi, yi = x1, y1
            k += 1
            taken += 1
            c = end_code_at(xi, yi, t0 + k * dt, gx, gy, tol, W, D, t_end)
            if record_paths:
                r = s0 + taken
                paths[r, i, 0] = xi
                paths[r, i, 1] = yi
                paths[r, i, 2] = pi
        x[i], y[i], phi[i], beta[i] = xi, yi, pi, bi
        minc[i], plen[i] = mc, pl
        code[i] = c
        steps[i] += taken
        end_time[i] = t0 + k * dt
        total += taken
    return total


@numba.njit(cache=True, nogil=True, error_model="numpy")
def clearance_kernel(x, y, goal, delta, zones, fields, walls, out):
    """d₁ of the field at each point (:func:`field_sample`; in place)."""
    near = np.empty(scratch_size(zones, walls))
    for i in range(x.shape[0]):
        out[i] = field_sample(x[i], y[i], goal, delta, zones, fields, walls, near)[6]


@numba.njit(cache=True, nogil=True, error_model="numpy")
def controls_kernel(x, y, phi, beta, goal, delta, zones, fields, walls, saddles, ctl, out):
    """The step's controls and field sample at N states: out (N, 23) = (θ, v, σ, β, φ_ρ, S, the 16 values
    of the sample, 0) per row (:func:`control_at`; the per-step equivalence tests read it)."""
    near = np.empty(scratch_size(zones, walls))
    for i in range(x.shape[0]):
        st = control_at(x[i], y[i], phi[i], math.cos(phi[i]), math.sin(phi[i]), beta[i], goal, delta, zones, fields,
                        walls, saddles, ctl, near)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4], out[i, 5] = st[0], st[1], st[2], st[3], st[4], st[5]
        s = st[6]
        out[i, 6], out[i, 7], out[i, 8], out[i, 9], out[i, 10], out[i, 11] = s[0], s[1], s[2], s[3], s[4], s[5]
        out[i, 12], out[i, 13], out[i, 14], out[i, 15], out[i, 16] = s[6], s[7], s[8], s[9], s[10]
        out[i, 17] = 1.0 if s[11] else 0.0
        out[i, 18], out[i, 19], out[i, 20], out[i, 21] = s[12], s[13], s[14], s[15]
        out[i, 22] = 0.0
