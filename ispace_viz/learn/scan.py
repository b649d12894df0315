"""Range scan of the Intelligent Space's map (paper Fig 5; docs/learn.md, step 3 'Range scan').

Z scanned lines leave the robot centre at angles ψ_z relative to a reference heading (the robot's
heading, or the goal direction for the learned models' goal-aligned frame). x_z is the distance
along line z to the nearest physical obstacle (the :meth:`SecurityEllipse.body` ellipse, not the
security zone) or room wall, clipped to R_max. Ray–ellipse and ray–segment intersections are
closed-form, vectorized over poses × rays × obstacles.

One pose (the live robot's scan) takes :func:`scan_one`: the same closed forms with each
obstacle's quadratic precomputed as coefficients (:class:`ScanCoefficients`), so that all rays ×
obstacles and the room's walls are one pass of ~25 numpy calls (the batched path makes ~40 calls
whose cost, not the arithmetic, is most of a 200-beam scan's time).

These numpy paths are the reference. Once numba is loaded :func:`range_scan` runs
:func:`range_scan_compiled`: the same closed forms, per ray and body, written once in
:mod:`ispace_viz.learn.scan_elements` and compiled (:mod:`ispace_viz.learn._numba_scan`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from ispace_viz.core.backend import kernels, parallel
from ispace_viz.core.geometry.ellipse import EllipseArrays, ray_ellipse_distance
from ispace_viz.core.world import Scene
from ispace_viz.learn.scan_elements import PARALLEL_EPS, SEGMENT_SLACK

Array = np.ndarray

FULL_CIRCLE = 2 * np.pi

#: Rays per block of :func:`range_scan_batched` (keeps the (rays, obstacles) work arrays in cache).
SCAN_BLOCK_RAYS = 50_000


def scan_angles(Z: int, fov_rad: float = FULL_CIRCLE) -> Array:
    """Angles ψ_z (rad, relative to the reference heading) of the Z scanned lines.

    A full circle gives ψ_z = 2πz/Z (z = 0..Z−1, line 0 straight ahead); a front sector of width
    fov_rad < 2π spreads the lines evenly from −fov/2 to +fov/2 (both ends included).
    """
    return _scan_angles(int(Z), float(fov_rad)).copy()


@functools.lru_cache(maxsize=64)
def _scan_angles(Z: int, fov_rad: float) -> Array:
    """:func:`scan_angles`, memoised read-only (every scan of a session uses the same lines)."""
    psi = _angles(Z, fov_rad)
    psi.setflags(write=False)
    return psi


def _angles(Z: int, fov_rad: float) -> Array:
    if Z < 1:
        raise ValueError(f"Z must be ≥ 1 (got {Z})")
    if fov_rad >= FULL_CIRCLE - 1e-12:
        return 2 * np.pi * np.arange(Z) / Z
    if Z == 1:
        return np.zeros(1)
    return np.linspace(-fov_rad / 2, fov_rad / 2, Z)


def room_walls(room: tuple[float, float]) -> Array:
    """The four walls of the floor [0, W] × [0, D] as segments (4, 2, 2): [[start], [end]]."""
    W, D = float(room[0]), float(room[1])
    corners = np.array([[0.0, 0.0], [W, 0.0], [W, D], [0.0, D]])
    return np.stack([corners, np.roll(corners, -1, axis=0)], axis=1)


def ray_segment_distance(origins: Array, directions: Array, segments: Array) -> Array:
    """Distance along rays to each segment (closed form), +inf where the ray misses.

    Args:
        origins: (..., 2) ray origins.
        directions: (..., 2) unit directions.
        segments: (S, 2, 2) segment end points.

    Returns:
        (..., S) distances t ≥ 0 with origin + t·direction on the segment.
    """
    o = np.asarray(origins, dtype=float)[..., None, :]
    u = np.asarray(directions, dtype=float)[..., None, :]
    a = segments[:, 0, :]
    e = segments[:, 1, :] - a
    # Solve o + t u = a + s e  ⇔  t u − s e = a − o  (Cramer's rule on the 2×2 system).
    den = u[..., 0] * (-e[:, 1]) - u[..., 1] * (-e[:, 0])
    r = a - o
    safe = np.where(np.abs(den) > PARALLEL_EPS, den, 1.0)
    t = (r[..., 0] * (-e[:, 1]) - r[..., 1] * (-e[:, 0])) / safe
    s = (u[..., 0] * r[..., 1] - u[..., 1] * r[..., 0]) / safe
    hit = (np.abs(den) > PARALLEL_EPS) & (t >= 0) & (s >= -SEGMENT_SLACK) & (s <= 1 + SEGMENT_SLACK)
    return np.where(hit, t, np.inf)


def ray_room_distance(origins: Array, directions: Array, room: tuple[float, float]) -> Array:
    """Distance along rays from inside the floor [0, W] × [0, D] to its walls, (...,).

    The closed form of :func:`ray_segment_distance` on :func:`room_walls` for origins inside the
    room (the exit time of an axis-aligned box), a few array operations instead of a 4-segment solve.
    """
    o = np.asarray(origins, dtype=float)
    u = np.asarray(directions, dtype=float)
    t = np.inf
    for axis, hi in ((0, float(room[0])), (1, float(room[1]))):
        oa, ua = o[..., axis], u[..., axis]
        with np.errstate(divide="ignore", invalid="ignore"):
            ta = np.where(ua > 0, hi - oa, -oa) / ua
        t = np.minimum(t, np.where(ua != 0, ta, np.inf))
    return t


def range_scan(poses: Array, scene: Scene, Z: int = 16, r_max: float = 3.0, fov_rad: float = FULL_CIRCLE) -> Array:
    """Distances x_z along Z lines from each pose, clipped to r_max (docs/learn.md, step 3).

    Args:
        poses: (P, 3) rows [x, y, heading]; line z points at heading + ψ_z (:func:`scan_angles`).
        scene: the map: obstacle bodies and the room walls.
        Z: number of scanned lines.
        r_max: R_max, m; distances are clipped to it (nothing seen = r_max).
        fov_rad: full circle (2π) or a front sector.

    Returns:
        (P, Z) distances in [0, r_max], m. A pose inside an obstacle body scans 0 on every line.
        Once numba is loaded (or for work of at least ``kernels.MIN_POINTS`` rays, which loads it)
        every scan is :func:`range_scan_compiled`; without it one pose inside the room goes through
        :func:`scan_one`, many poses through :func:`range_scan_batched` (the three agree to 1e-12 m,
        tests/learn/test_scan.py and test_scan_compiled.py).
    """
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    mod = _compiled(poses.shape[0] * int(Z))
    if mod is not None:
        return _scan_compiled(mod, poses, scene, Z, r_max, fov_rad)
    if poses.shape[0] == 1:
        x, y, h = (float(v) for v in poses[0])
        W, D = scene.room
        if 0.0 <= x <= W and 0.0 <= y <= D:
            return scan_one(x, y, h, scene, Z, r_max, fov_rad)[None, :]
    return range_scan_batched(poses, scene, Z, r_max, fov_rad)


def range_scan_batched(poses: Array, scene: Scene, Z: int = 16, r_max: float = 3.0,
                       fov_rad: float = FULL_CIRCLE) -> Array:
    """:func:`range_scan` vectorized over P poses × Z rays × obstacles (the learner's path).

    Many poses are scanned in blocks of about SCAN_BLOCK_RAYS rays, on both cores
    (:func:`ispace_viz.core.backend.parallel.map_chunks`; measured: blocks alone cut the CPU time of
    4,000 poses × 200 rays by a third, the arrays staying in cache). The blocks depend only on
    P and Z, so the result does not depend on the number of threads.
    """
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    per = max(1, SCAN_BLOCK_RAYS // max(1, int(Z)))
    if poses.shape[0] > per:
        parts = parallel.map_chunks(lambda i, j: _scan_block(poses[i:j], scene, Z, r_max, fov_rad),
                                    parallel.chunk_bounds(poses.shape[0], per))
        return np.concatenate(parts)
    return _scan_block(poses, scene, Z, r_max, fov_rad)


def _scan_block(poses: Array, scene: Scene, Z: int, r_max: float, fov_rad: float) -> Array:
    ang = poses[:, 2:3] + _scan_angles(int(Z), float(fov_rad))[None, :]
    dirs = np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    origins = np.broadcast_to(poses[:, None, :2], dirs.shape)
    W, D = scene.room
    p = poses[:, :2]
    if np.all((p[:, 0] >= 0) & (p[:, 0] <= W) & (p[:, 1] >= 0) & (p[:, 1] <= D)):
        dist = ray_room_distance(origins, dirs, scene.room)
    else:
        dist = ray_segment_distance(origins, dirs, room_walls(scene.room)).min(axis=-1)
    if scene.obstacles:
        bodies = EllipseArrays.of(scene.obstacles, body=True)
        dist = np.minimum(dist, ray_ellipse_distance(origins, dirs, bodies).min(axis=-1))
    return np.minimum(dist, r_max)


@dataclass(frozen=True)
class ScanCoefficients:
    """Each obstacle body's ray quadratic as coefficients, for :func:`scan_one` (K bodies).

    In body k's frame scaled to the unit circle a ray p + t·u is O + t·U with U = M u and
    O = M (p − o), M = diag(1/a, 1/b)·R(−γ); the first hit solves qa t² + 2 qb t + qc = 0 with
    qa = |U|², qb = O·U = uᵀ(MᵀO), qc = |O|² − 1. Stacked over the bodies (rows 2k, 2k+1 are
    body k's), O of all bodies is one product with the block-diagonal M.
    """

    m: Array  # (2K, 2): M of every body, stacked
    block: Array  # (2K, 2K): block-diagonal M
    centers: Array  # (2K,): [o_x, o_y] of every body
    pair_sum: Array  # (K, 2K): sums each body's two rows
    count: int


@functools.lru_cache(maxsize=64)
def scan_coefficients(obstacles: tuple) -> ScanCoefficients:
    """The :class:`ScanCoefficients` of these zones' bodies (memoised: a scene's bodies rarely move)."""
    bodies = EllipseArrays.of(obstacles, body=True)
    K = len(bodies)
    c, s, a, b = bodies.cos, bodies.sin, bodies.a, bodies.b
    M = np.zeros((K, 2, 2))
    M[:, 0, 0], M[:, 0, 1] = c / a, s / a
    M[:, 1, 0], M[:, 1, 1] = -s / b, c / b
    block = np.zeros((2 * K, 2 * K))
    for k in range(K):
        block[2 * k : 2 * k + 2, 2 * k : 2 * k + 2] = M[k]
    centers = np.stack([bodies.cx, bodies.cy], -1).ravel()
    pair_sum = np.repeat(np.eye(K), 2, axis=1)
    arrays = (M.reshape(2 * K, 2), block, centers, pair_sum)
    for v in arrays:
        v.setflags(write=False)
    return ScanCoefficients(*arrays, K)


def scan_one(x: float, y: float, heading: float, scene: Scene, Z: int = 16, r_max: float = 3.0,
             fov_rad: float = FULL_CIRCLE) -> Array:
    """:func:`range_scan` of one pose inside the room, (Z,) distances: one pass over rays × (bodies + walls).

    Every body's first hit is t = −(qb + √(qb² − qa qc))/qa (:class:`ScanCoefficients`), every
    wall axis's (bound − p)/u; invalid roots (a miss, a body or wall behind) become +inf in the
    same pass. The origin must be inside the room [0, W] × [0, D] (:func:`range_scan` checks).
    """
    psi = _scan_angles(int(Z), float(fov_rad))
    ang = heading + psi
    Zn = psi.shape[0]
    u = np.empty((2, Zn))
    np.cos(ang, out=u[0])
    np.sin(ang, out=u[1])
    W, D = scene.room
    obstacles = scene.obstacles
    K = len(obstacles)
    t = np.empty((K + 2, Zn))
    with np.errstate(invalid="ignore", divide="ignore"):
        if K:
            co = scan_coefficients(obstacles)
            O = np.array((x, y) * K)
            O -= co.centers
            O = co.block @ O
            qc = co.pair_sum @ (O * O)
            qc -= 1.0
            if not qc.min() > 0.0:  # inside (or on) a body: every line reads 0
                return np.minimum(np.zeros(Zn), r_max)
            qb = (O @ co.block).reshape(K, 2) @ u
            U = co.m @ u
            U *= U
            qa = co.pair_sum @ U
            disc = qb * qb
            qa_qc = qa * qc[:, None]
            disc -= qa_qc
            np.sqrt(disc, out=disc)  # NaN where the line misses: dropped below
            qb += disc
            np.negative(qb, out=qb)
            np.divide(qb, qa, out=t[:K])
        # Walls: per axis (W − x)/u_x ahead, −x/u_x behind; u = ±0 gives ±inf or NaN, dropped below.
        bound = np.where(u >= 0.0, np.array([[W - x], [D - y]]), np.array([[-x], [-y]]))
        np.divide(bound, u, out=t[K:])
        # The nearest valid root of every line, clipped to r_max (NaN and t < 0 are not valid).
        return t.min(axis=0, where=t >= 0.0, initial=r_max)


#: A compiled scan of at least this many rays is split over the cores, one chunk of poses per thread
#: (~1 ms of work). Measured at load ~1 (scripts/scan_threads.py, wall clock): 2 threads ~1.0× at
#: 8,000–16,000 rays, 1.06–1.47× at 32,000, 1.3–1.7× at 64,000–200,000 (docs/bench.md).
SPLIT_RAYS = 32_768

#: A scan of fewer rays (the live robot's 16 or 200 lines) does not load the compiled kernel: the
#: first call in a process loads it from numba's cache, ~15 ms, or ~1–2 s as the first numba call
#: of all (numba's typing registries), measured here; see :func:`_compiled`.
SMALL_RAYS = 4096

_compiled_state: dict[str, object] = {}


def _compiled(rays: int) -> ModuleType | None:
    """The compiled scanner's module if work of this many rays goes compiled, else None.

    The choice is the compiled kernels' (:func:`ispace_viz.core.backend.kernels.use_for`: large
    work loads numba, and once it is loaded every scan is compiled), with one refinement: a scan
    of fewer than :data:`SMALL_RAYS` rays (the live robot's) never loads the scan kernel itself; it
    stays on numpy until the kernel has run once (the server's warm-up, :func:`warm_compiled`, or a
    learner's scan), so the live loop never waits for numba's cache or compiler lock.
    """
    if not kernels.use_for(rays) or (rays < SMALL_RAYS and "ready" not in _compiled_state):
        return None
    return _module()


def warm_compiled(scene: Scene) -> bool:
    """Load the compiled scan (one 16-line scan of ``scene``); False without numba. From then on
    every :func:`range_scan` in the process is compiled."""
    if _module() is None:
        return False
    W, D = scene.room
    range_scan_compiled(np.array([[W / 2, D / 2, 0.0]]), scene, 16)
    return True


_HERE = Path(__file__).resolve().parent
#: The files whose code the compiled scan contains (numba's own cache check sees only the first).
SCAN_SOURCES = (_HERE / "_numba_scan.py", _HERE / "scan_elements.py")


def _import_scan() -> ModuleType | None:
    try:
        from ispace_viz.learn import _numba_scan
    except ImportError:  # numba importable for the kernels but not here: numpy
        return None
    return _numba_scan


def _module() -> ModuleType | None:
    """:mod:`ispace_viz.learn._numba_scan` (imported on first use), or None without the compiled kernels."""
    if not kernels.enabled():
        return None
    return kernels.compiled_module(_import_scan, SCAN_SOURCES)


@functools.lru_cache(maxsize=64)
def _body_table(obstacles: tuple) -> Array:
    """(K, 6) rows [c_x, c_y, a, b, cos γ, sin γ] of these zones' bodies, for the compiled kernel."""
    e = EllipseArrays.of(obstacles, body=True)
    table = np.ascontiguousarray(np.stack([e.cx, e.cy, e.a, e.b, e.cos, e.sin], -1).reshape(-1, 6))
    table.setflags(write=False)
    return table


@functools.lru_cache(maxsize=64)
def _wall_table(room: tuple[float, float]) -> Array:
    """(4, 4) rows [start_x, start_y, e_x, e_y] of :func:`room_walls` (e = end − start), for the compiled kernel."""
    w = room_walls(room)
    table = np.ascontiguousarray(np.concatenate([w[:, 0, :], w[:, 1, :] - w[:, 0, :]], axis=1))
    table.setflags(write=False)
    return table


def range_scan_compiled(poses: Array, scene: Scene, Z: int = 16, r_max: float = 3.0,
                        fov_rad: float = FULL_CIRCLE) -> Array:
    """:func:`range_scan` by the compiled kernel (:mod:`ispace_viz.learn._numba_scan`), (P, Z) distances, m.

    The element functions of :mod:`ispace_viz.learn.scan_elements` in a loop over poses × rays ×
    (bodies + walls): equal to :func:`range_scan_batched` and :func:`scan_one` to 1e-12 m (a pose
    outside the room meets the four wall segments, one inside the room's box, pose by pose). Work
    of at least :data:`SPLIT_RAYS` rays runs in one chunk of poses per core (``nogil``; every pose
    on its own, so no result depends on the split). Raises RuntimeError without numba.
    """
    mod = _module()
    if mod is None:
        raise RuntimeError("the compiled scan is not available (numba missing or ISPACE_VIZ_KERNELS=numpy)")
    return _scan_compiled(mod, np.asarray(poses, dtype=float).reshape(-1, 3), scene, Z, r_max, fov_rad)


def _scan_compiled(mod: ModuleType, poses: Array, scene: Scene, Z: int, r_max: float, fov_rad: float) -> Array:
    """:func:`range_scan_compiled` on (P, 3) float poses with ``mod`` loaded: (P, Z) distances, m."""
    poses = np.ascontiguousarray(poses)
    psi = _scan_angles(int(Z), float(fov_rad))
    bodies = _bodies_of(scene.obstacles)
    walls = _wall_table(scene.room)
    W, D = float(scene.room[0]), float(scene.room[1])
    r_max = float(r_max)
    P = poses.shape[0]
    out = np.empty((P, psi.shape[0]))
    if P < 2 or P * psi.shape[0] < SPLIT_RAYS or parallel.workers() <= 1:
        mod.scan_kernel(poses, psi, bodies, W, D, walls, r_max, out)
    else:
        parallel.map_chunks(lambda i, j: mod.scan_kernel(poses[i:j], psi, bodies, W, D, walls, r_max, out[i:j]),
                            parallel.chunk_bounds(P, math.ceil(P / parallel.workers())))
    _compiled_state["ready"] = True
    return out


def _bodies_of(obstacles: tuple) -> Array:
    """:func:`_body_table`, with the last scene's obstacles remembered by identity (hashing the tuple
    of zones costs ~1.5 µs, a sixth of a 200-beam scan; the memo holds the tuple, so its id stays its own)."""
    last = _compiled_state.get("bodies")
    if last is not None and last[0] is obstacles:
        return last[1]
    table = _body_table(obstacles)
    _compiled_state["bodies"] = (obstacles, table)
    return table
