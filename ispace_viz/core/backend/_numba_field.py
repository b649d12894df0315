"""The compiled field at many points: :func:`ispace_viz.core.scalar.field.field_sample` in a loop
(imported only when it is used, by :func:`ispace_viz.core.backend.kernels.field_samples`).

The same function is the field of the compiled rollout (:mod:`ispace_viz.core.run._numba_rollout`,
which imports this module for the registrations below): one field, compiled once, for the robots'
steps and for ``NavigationField.evaluate`` on large work. The registrations:

- the field's functions (:data:`ispace_viz.core.scalar.field.STEP_FUNCTIONS`) compiled by numba
  (``register_jitable``, ``error_model="numpy"``, no fastmath) without numba's reference counting
  (``_nrt=False``): every call of a function that takes the field's tables would otherwise
  increment and decrement each array's count, an atomic operation on a cache line the threads share
  (measured: 30% of a one-thread rollout's time). Nothing in them allocates: the junction blend
  reads the distances from the ``near`` table the kernels below make once per call (it had kept
  lists of them, and the runtime their allocation needs cost the whole sample ~10%, junction or not);
- the compiled form of :func:`~ispace_viz.core.scalar.field.boundary_field`: it catches the
  ZeroDivisionError of a focal point, a circle's centre or the goal and gives NaN, where numpy gives
  inf/nan (both replaced by the inside-a-zone and goal rules).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.extending import overload, register_jitable

from ispace_viz.core.backend import _numba_elements  # noqa: F401 - registers the element functions with numba
from ispace_viz.core.scalar import field as _field
from ispace_viz.core.scalar.field import boundary_field_exact, field_sample, scratch_size

for _fn in _field.STEP_FUNCTIONS:
    register_jitable(error_model="numpy", _nrt=False)(_fn)

_NAN_C = complex(math.nan, math.nan)


@overload(_field.boundary_field, jit_options={"error_model": "numpy"})
def _boundary_field_compiled(k, z, goal, fields):
    """The compiled boundary_field: NaN where the field divides by zero (Python raises there)."""

    def impl(k, z, goal, fields):
        try:
            return boundary_field_exact(k, z, goal, fields)
        except Exception:
            return _NAN_C, _NAN_C

    return impl


@numba.njit(cache=True, nogil=True, error_model="numpy")
def sample_kernel(first, last, px, py, goal, delta, zones, fields, walls, rho, jac, d1, d2, k1, k2, lam, inside,
                  n1, n2):
    """Points first … last − 1: the field sample (:func:`field_sample`) into the arrays of a FieldSample
    (in place: ρ (N, 2), J (N, 2, 2), d₁, d₂, k₁, k₂, λ, inside, n₁ (N, 2), n₂ (N, 2))."""
    near = np.empty(scratch_size(zones, walls))
    for i in range(first, last):
        s = field_sample(px[i], py[i], goal, delta, zones, fields, walls, near)
        rho[i, 0], rho[i, 1] = s[0], s[1]
        jac[i, 0, 0], jac[i, 0, 1], jac[i, 1, 0], jac[i, 1, 1] = s[2], s[3], s[4], s[5]
        d1[i], d2[i], k1[i], k2[i], lam[i], inside[i] = s[6], s[7], s[8], s[9], s[10], s[11]
        n1[i, 0], n1[i, 1], n2[i, 0], n2[i, 1] = s[12], s[13], s[14], s[15]
