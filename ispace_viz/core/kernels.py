"""Compiled twins of the hottest array kernels (numba), for large arrays on both cores.

The numpy functions stay the reference (tests/core/test_kernels.py): :func:`two_closest` here is
bit-identical to :func:`ispace_viz.core.eberly.two_closest` (the same Eberly iteration, element
by element, the same pruning bound and tie rule); :func:`zone_derivatives` follows Python's
complex arithmetic and equals the scalar fast path bit for bit and numpy's complex arithmetic
to ~1e-15 relative. Each point is independent, so no result depends on how the points are split
into chunks or threads.

numba is optional and imported only on the first call with at least :data:`MIN_POINTS` points
(so ``ispace-viz`` starts without it, and neither the live robot nor the sandbox's 50×50 arrows
wait for it); once imported, the kernels serve every size;
compiled code is cached on disk (numba ``cache=True``). Set ``ISPACE_VIZ_KERNELS=numpy`` to use
the numpy path everywhere.
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Iterator

import numpy as np

Array = np.ndarray

#: Work on fewer points does not import numba. The kernels win from a few hundred points (their
#: call overhead is a few µs), but importing numba costs ~0.5 s and ~100 MB: the limit keeps the
#: sandbox's interactive work (50×50 arrows, the 121×121 equidistant-line grid, streamlines, the
#: one robot) on numpy. Large work (a 200×200 grid, a batch, a sweep, learning) loads it.
MIN_POINTS = 32_768

_lock = threading.Lock()
_state: dict[str, object] = {}


def enabled() -> bool:
    """True if the compiled kernels can be used (numba importable, not disabled by the env)."""
    if "ok" not in _state:
        with _lock:
            if "ok" not in _state:
                _state["ok"] = _load()
    return bool(_state["ok"])


def _load() -> bool:
    if os.environ.get("ISPACE_VIZ_KERNELS", "").lower() == "numpy":
        return False
    try:
        from ispace_viz.core import _numba_kernels
    except ImportError:  # numba not installed: numpy everywhere
        return False
    _state["mod"] = _numba_kernels
    return True


def use_for(points: int) -> bool:
    """Whether work over this many points goes to the compiled kernels.

    Large work does (importing numba on first use); once numba is loaded, everything does, so
    within a process the choice never depends on how work was split into arrays.
    """
    if _state.get("ok") and "mod" in _state:
        return points > 0
    return points >= MIN_POINTS and enabled()


def two_closest(p: Array, cx: Array, cy: Array, a: Array, b: Array, cos: Array, sin: Array, newton_stop: float
                ) -> tuple[Array, Array, Array, Array, Array, Array]:
    """The compiled :func:`ispace_viz.core.eberly.two_closest` (newton_stop: ``eberly.NEWTON_STOP``)."""
    if not enabled():
        raise RuntimeError("compiled kernels are not available (numba missing or ISPACE_VIZ_KERNELS=numpy)")
    mod = _state["mod"]
    n = p.shape[0]
    d1, d2 = np.empty(n), np.empty(n)
    k1, k2 = np.empty(n, np.intp), np.empty(n, np.intp)
    n1, n2 = np.empty((n, 2)), np.empty((n, 2))
    mod.two_closest_kernel(np.ascontiguousarray(p, dtype=float), cx, cy, a, b, cos, sin, float(newton_stop),
                           d1, d2, k1, k2, n1, n2)
    return d1, d2, k1, k2, n1, n2


def signed_distance_parts(lx: Array, ly: Array, a: Array, b: Array, newton_stop: float
                          ) -> tuple[Array, Array, Array]:
    """The compiled ``eberly._signed_distance_parts`` (arguments broadcast together): d, n_x, n_y."""
    if not enabled():
        raise RuntimeError("compiled kernels are not available (numba missing or ISPACE_VIZ_KERNELS=numpy)")
    args = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (lx, ly, a, b)))
    shape = args[0].shape
    flat = [np.ascontiguousarray(v).ravel() for v in args]
    out = [np.empty(flat[0].size) for _ in range(3)]
    _state["mod"].signed_distance_kernel(*flat, float(newton_stop), *out)
    return tuple(o.reshape(shape) for o in out)


def zone_derivatives(z: Array, center: Array, rot: Array, c: Array, zeta_goal: Array, q: Array
                     ) -> tuple[Array, Array, Array, Array]:
    """The compiled :func:`ispace_viz.core.field._zone_derivatives` (arguments broadcast together)."""
    if not enabled():
        raise RuntimeError("compiled kernels are not available (numba missing or ISPACE_VIZ_KERNELS=numpy)")
    mod = _state["mod"]
    args = [np.asarray(z, complex), np.asarray(center, complex), np.asarray(rot, complex), np.asarray(c, float),
            np.asarray(zeta_goal, complex), np.asarray(q, float)]
    shape = args[0].shape
    if any(v.shape != shape for v in args):  # e.g. (N, 1) points against (K,) zones
        args = np.broadcast_arrays(*args)
        shape = args[0].shape
    flat = [np.ascontiguousarray(v).reshape(-1) for v in args]
    n = flat[0].size
    out = [np.empty(n, complex) for _ in range(4)]
    mod.zone_derivatives_kernel(*flat, *out)
    return tuple(o.reshape(shape) for o in out)


@contextlib.contextmanager
def numpy_only() -> Iterator[None]:
    """Run the numpy reference everywhere inside the block (benchmarks and tests; not thread-safe)."""
    enabled()
    before = _state["ok"]
    _state["ok"] = False
    try:
        yield
    finally:
        _state["ok"] = before
