"""Compiled twins of the hottest array kernels (numba), for large arrays on both cores.

The numpy functions stay the reference (tests/core/test_kernels.py): :func:`two_closest` here is
bit-identical to :func:`ispace_viz.core.geometry.eberly.two_closest` (the same Eberly iteration, element
by element, the same pruning bound and tie rule); :func:`zone_derivatives` follows Python's
complex arithmetic and equals the scalar fast path bit for bit and numpy's complex arithmetic
to ~1e-15 relative. The blends of :mod:`ispace_viz.core.field.junction` (:func:`merge_walls`,
:func:`third_ellipse`, :func:`junction_weights` bit-identical; :func:`pair_blend`,
:func:`junction_field` in Python's complex arithmetic, tests/core/test_junction.py) likewise.
Each point is independent, so no result depends on how the points are split into chunks or
threads: a call on at least :data:`SPLIT_POINTS` points runs in one piece per core.

numba is optional and imported only on the first call with at least :data:`MIN_POINTS` points
(so ``ispace-viz`` starts without it, and neither the live robot nor the sandbox's 50×50 arrows
wait for it); once imported, the kernels serve every size;
compiled code is cached on disk (numba ``cache=True``). Set ``ISPACE_VIZ_KERNELS=numpy`` to use
the numpy path everywhere.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import os
import threading
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from types import ModuleType

import numpy as np

from ispace_viz.core.backend import parallel

Array = np.ndarray

#: Work on fewer points does not import numba. The kernels win from a few hundred points (their
#: call overhead is a few µs), but importing numba costs ~0.5 s and ~100 MB: the limit keeps the
#: sandbox's interactive work (50×50 arrows, the 121×121 equidistant-line grid, streamlines, the
#: one robot) on numpy. Large work (a 200×200 grid, a batch, a sweep, learning) loads it.
MIN_POINTS = 32_768

#: A kernel call on at least this many points is split over the cores (:func:`_launch`).
SPLIT_POINTS = 2048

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
        from ispace_viz.core.backend import _numba_junction, _numba_kernels
    except ImportError:  # numba not installed: numpy everywhere
        return False
    _state["mod"] = _numba_kernels
    _state["blend"] = _numba_junction
    return True


def drop_stale_cache(module: Path, sources: Iterable[Path]) -> None:
    """Delete numba's cached code of ``module`` if any of ``sources`` changed since it was cached.

    numba keys a kernel's cache to the kernel's own file only (numba issue 1833), but a kernel
    contains the code and constants of every function it calls: the digest of those files is kept
    beside the cache (``<stem>.sources``) and a mismatch drops the cache before the module is imported.
    """
    digest = hashlib.sha256()
    for path in sources:
        digest.update(Path(path).read_bytes())
    cache = module.parent / "__pycache__"
    stamp = cache / f"{module.stem}.sources"
    want = digest.hexdigest()
    try:
        if stamp.exists() and stamp.read_text() == want:
            return
        for old in cache.glob(f"{module.stem}.*.nb[ic]"):
            old.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(want)
    except OSError:  # a read-only install: numba then compiles in memory (its own cache check)
        pass


_loaded: dict[Callable[[], ModuleType | None], ModuleType | None] = {}
_load_lock = threading.Lock()


def compiled_module(load: Callable[[], ModuleType | None], sources: tuple[Path, ...]) -> ModuleType | None:
    """The numba module that ``load`` imports (its file ``sources[0]``), imported once per process,
    its cache first checked against every file of ``sources`` (:func:`drop_stale_cache`); ``load``'s
    None (a module that cannot be imported) is kept too."""
    if load not in _loaded:
        with _load_lock:
            if load not in _loaded:
                drop_stale_cache(sources[0], sources)
                _loaded[load] = load()
    return _loaded[load]


_SCALAR = Path(__file__).resolve().parents[1] / "scalar"
#: The files whose code the compiled field sample contains (:func:`field_samples`' cache check).
FIELD_SOURCES = (Path(__file__).with_name("_numba_field.py"), Path(__file__).with_name("_numba_elements.py"),
                 _SCALAR / "field.py", _SCALAR / "elements.py")


def _import_field() -> ModuleType:
    from ispace_viz.core.backend import _numba_field

    return _numba_field


def field_samples(tables: tuple, p: Array, out: tuple) -> None:
    """The compiled field sample (:func:`ispace_viz.core.scalar.field.field_sample`) at (N, 2) points,
    into ``out`` = the arrays of a FieldSample (ρ, J, d₁, d₂, k₁, k₂, λ, inside, n₁, n₂), split over
    the cores like every kernel here. ``tables``: (goal, δ, zones, fields, walls) as
    ``ScalarField.arrays()`` gives them."""
    if not enabled():
        raise RuntimeError("compiled kernels are not available (numba missing or ISPACE_VIZ_KERNELS=numpy)")
    mod = compiled_module(_import_field, FIELD_SOURCES)
    p = np.ascontiguousarray(p, dtype=float)
    px, py = p[:, 0].copy(), p[:, 1].copy()
    _launch(p.shape[0], lambda s: mod.sample_kernel(s.start, s.stop, px, py, *tables, *out))


def use_for(points: int) -> bool:
    """Whether work over this many points goes to the compiled kernels.

    Large work does (importing numba on first use); once numba is loaded, everything does, so
    within a process the choice never depends on how work was split into arrays.
    """
    if _state.get("ok") and "mod" in _state:
        return points > 0
    return points >= MIN_POINTS and enabled()


def _launch(n: int, call: Callable[[slice], object]) -> None:
    """Run ``call(rows)`` over [0, n): in one piece, or in one piece per thread on the pool of
    :mod:`ispace_viz.core.backend.parallel` for large n (the kernels are ``nogil`` and compute every point
    on its own, so the split changes no result; inside a pool thread it runs serially)."""
    w = parallel.workers()
    if n < SPLIT_POINTS or w <= 1:
        call(slice(0, n))
        return
    parallel.map_chunks(lambda i, j: call(slice(i, j)), parallel.chunk_bounds(n, math.ceil(n / w)))


def two_closest(p: Array, cx: Array, cy: Array, a: Array, b: Array, cos: Array, sin: Array, newton_stop: float
                ) -> tuple[Array, Array, Array, Array, Array, Array]:
    """The compiled :func:`ispace_viz.core.geometry.eberly.two_closest` (newton_stop: ``eberly.NEWTON_STOP``)."""
    if not enabled():
        raise RuntimeError("compiled kernels are not available (numba missing or ISPACE_VIZ_KERNELS=numpy)")
    mod = _state["mod"]
    n = p.shape[0]
    d1, d2 = np.empty(n), np.empty(n)
    k1, k2 = np.empty(n, np.intp), np.empty(n, np.intp)
    n1, n2 = np.empty((n, 2)), np.empty((n, 2))
    p = np.ascontiguousarray(p, dtype=float)
    _launch(n, lambda s: mod.two_closest_kernel(p[s], cx, cy, a, b, cos, sin, float(newton_stop),
                                                d1[s], d2[s], k1[s], k2[s], n1[s], n2[s]))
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
    mod = _state["mod"]
    _launch(flat[0].size, lambda s: mod.signed_distance_kernel(*(v[s] for v in flat), float(newton_stop),
                                                               *(o[s] for o in out)))
    return tuple(o.reshape(shape) for o in out)


def zone_derivatives(z: Array, center: Array, rot: Array, c: Array, zeta_goal: Array, q: Array
                     ) -> tuple[Array, Array, Array, Array]:
    """The compiled :func:`ispace_viz.core.field.navigation._zone_derivatives` (arguments broadcast together)."""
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
    _launch(n, lambda s: mod.zone_derivatives_kernel(*(v[s] for v in flat), *(o[s] for o in out)))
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


def junction_weights(D: Array, NX: Array, NY: Array, delta: float, k2: Array
                     ) -> tuple[Array, Array, Array, Array, Array]:
    """The compiled ``junction._junction_weights_numpy``: (on, wt, gwt_x, gwt_y, λ) of (m, nb) boundaries."""
    if not enabled():
        raise RuntimeError("compiled kernels are not available (numba missing or ISPACE_VIZ_KERNELS=numpy)")
    m, nb = D.shape
    on = np.empty((m, nb), bool)
    WT, GX, GY = np.empty((m, nb)), np.empty((m, nb)), np.empty((m, nb))
    lam = np.empty(m)
    _state["blend"].junction_weights_kernel(np.ascontiguousarray(D, dtype=float), np.ascontiguousarray(NX, dtype=float),
                                          np.ascontiguousarray(NY, dtype=float), float(delta),
                                          np.ascontiguousarray(k2, dtype=np.intp), on, WT, GX, GY, lam)
    return on, WT, GX, GY, lam


def _boundary_args(zones, goal: complex) -> tuple:
    """The boundary constants the blend kernels read: the zones' (K,) arrays and the goal (a wall's field
    is the goal's sink)."""
    return (np.asarray(zones.center, complex), np.asarray(zones.rot, complex), np.asarray(zones.c, float),
            np.asarray(zones.zeta_goal, complex), np.asarray(zones.q, float), complex(goal))


def pair_blend(z: Array, d1: Array, d2: Array, k1: Array, k2: Array, n1: Array, n2: Array, delta: float,
               blend: bool, zones, goal: complex) -> tuple[Array, Array, Array, Array]:
    """The compiled ``junction._blend_closest_numpy`` before its junction points: (ρ, J, λ, band)."""
    if not enabled():
        raise RuntimeError("compiled kernels are not available (numba missing or ISPACE_VIZ_KERNELS=numpy)")
    n = z.shape[0]
    rho, jac, lam, band = np.empty((n, 2)), np.empty((n, 2, 2)), np.empty(n), np.empty(n, bool)
    c = np.ascontiguousarray
    mod = _state["blend"]
    pts = (c(z, complex), c(d1, float), c(d2, float), c(k1, np.intp), c(k2, np.intp), c(n1, float), c(n2, float))
    consts = _boundary_args(zones, goal)
    _launch(n, lambda s: mod.pair_blend_kernel(*(v[s] for v in pts), float(delta), bool(blend), *consts,
                                               rho[s], jac[s], lam[s], band[s]))
    return rho, jac, lam, band


def junction_field(z: Array, on: Array, wt: Array, gx: Array, gy: Array, zones, goal: complex) -> tuple[Array, Array]:
    """The compiled sum of ``junction.junction_blend`` over the boundaries with w_k > 0: (ρ, J)."""
    if not enabled():
        raise RuntimeError("compiled kernels are not available (numba missing or ISPACE_VIZ_KERNELS=numpy)")
    m = z.shape[0]
    rho, jac = np.empty((m, 2)), np.empty((m, 2, 2))
    c = np.ascontiguousarray
    _state["blend"].junction_field_kernel(c(z, complex), c(on, bool), c(wt, float), c(gx, float), c(gy, float),
                                        *_boundary_args(zones, goal), rho, jac)
    return rho, jac


def merge_walls(wall_d: Array, K: int, normal: Array, d1: Array, d2: Array, k1: Array, k2: Array, n1: Array,
                n2: Array) -> tuple[Array, Array, Array]:
    """The compiled ``junction._merge_walls_numpy``: (n, 3) distances, boundaries, (n, 3, 2) normals."""
    if not enabled():
        raise RuntimeError("compiled kernels are not available (numba missing or ISPACE_VIZ_KERNELS=numpy)")
    n = wall_d.shape[0]
    out_d, out_k, out_n = np.empty((n, 3)), np.empty((n, 3), np.intp), np.empty((n, 3, 2))
    c = np.ascontiguousarray
    mod = _state["blend"]
    wd, nrm = c(wall_d, float), c(normal, float)
    pts = (c(d1, float), c(d2, float), c(k1, np.intp), c(k2, np.intp), c(n1, float), c(n2, float))
    _launch(n, lambda s: mod.merge_walls_kernel(wd[s], int(K), nrm, *(v[s] for v in pts),
                                                out_d[s], out_k[s], out_n[s]))
    return out_d, out_k, out_n


def third_ellipse(p: Array, d2: Array, ex1: Array, ex2: Array, delta: float, ells, newton_stop: float,
                  d3: Array, k3: Array, n3: Array) -> None:
    """The compiled ``junction._third_ellipse_numpy`` on its m points (d3, k3, n3 updated in place)."""
    if not enabled():
        raise RuntimeError("compiled kernels are not available (numba missing or ISPACE_VIZ_KERNELS=numpy)")
    c = np.ascontiguousarray
    _state["blend"].third_ellipse_kernel(c(p, float), c(d2, float), c(ex1, np.intp), c(ex2, np.intp), float(delta),
                                       ells.cx, ells.cy, ells.a, ells.b, ells.cos, ells.sin, float(newton_stop),
                                       d3, k3, n3)
