"""PBG (paper eq 1–2), in two forms, and VFB (eq 3–6) neuro-fuzzy guiding models (docs/learn.md, step 4).

All work in the **goal-aligned frame**: the scan lines are taken at angles ψ_z from the goal
direction, so e_g = (1, 0) and e_z = (cos ψ_z, sin ψ_z). With μ_j the Ruspini memberships of the
scan distance x_z:

    PBG-shared (``pbg-shared``, the paper's PBG):
          y = b_g e_g + Σ_z w(x_z) (−e_z),  w(x) = Σ_j μ_j(x) b_j   one potential for every line (J + 1)
    PBG (``pbg``, per-line weights):
          y = b_g e_g + Σ_z Σ_j μ_j(x_z) b_{z,j} (−e_z)            each line its own weights (1 + Z·J)
    VFB:  y = b_g e_g + Σ_z Σ_j μ_j(x_z) B_{z,j}                   B_{z,j} a free 2-vector (1 + 2·Z·J)

The difference between the two PBGs, plainly: in ``pbg-shared`` every scan line is repelled by the
*same* potential function of its distance, as in the paper ("the same formula is used to compute
all the repulsive forces"), so the obstacle term is a symmetric sum of −e_z vectors; ``pbg`` lets
each line have its own signed weights, and with that freedom it can add −e_z vectors up to a
wall-parallel one (our correction, docs/learn.md step 4) — it is freer than the paper's PBG. (VFB's
weights depend on x_z, the distance of their own line; the printed x_i of eq 3 would collapse VFB
into PBG.) All are linear in their parameters, y = Φ(x) b, so :meth:`GuidingModel.fit` is ridge
least squares against unit target directions. The forms nest: PBG-shared is PBG with b_{z,j} = b_j
(:meth:`PBG.shared_form_basis`), PBG is VFB with B_{z,j} = −b_{z,j} e_z
(:meth:`VFB.pbg_form_basis`); fitting the wider model through the constraint reproduces the
narrower one exactly.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from ispace_viz.core.world import Scene
from ispace_viz.learn.fuzzy import fuzzy_cores, memberships
from ispace_viz.learn.scan import FULL_CIRCLE, range_scan, scan_angles

Array = np.ndarray

#: Every model kind, in the order tables and figures list them.
KINDS = ("pbg", "pbg-shared", "vfb")
#: What ``ispace-viz learn`` fits unless ``--models`` says otherwise.
DEFAULT_MODELS = ("pbg", "vfb")
#: Display names.
LABELS = {"pbg": "PBG", "pbg-shared": "PBG-shared", "vfb": "VFB"}


def goal_bearing(points: Array, goal: tuple[float, float]) -> Array:
    """Direction (rad, world frame) from each point (N, 2) to the goal: the frame's +x axis."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    return np.arctan2(goal[1] - p[:, 1], goal[0] - p[:, 0])


def rotate(vectors: Array, angle: Array) -> Array:
    """Rotate 2-vectors (N, 2) by angles (N,) (rad)."""
    c, s = np.cos(angle), np.sin(angle)
    v = np.asarray(vectors, dtype=float)
    return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]], axis=-1)


def ridge_solve(phi: Array, targets: Array, ridge: float, weights: Array | None = None) -> Array:
    """b = (ΦᵀWΦ/N + λI)⁻¹ ΦᵀW d/N for Φ (N, 2, P) and d (N, 2).

    The normal matrix is divided by the sample count N, so λ means the same for any data size.
    """
    n, _, p = phi.shape
    A = phi.reshape(2 * n, p)
    d = np.asarray(targets, dtype=float).reshape(2 * n)
    if weights is not None:
        w = np.repeat(np.asarray(weights, dtype=float), 2)
        Aw = A * w[:, None]
    else:
        Aw = A
    normal = Aw.T @ A / n + ridge * np.eye(p)
    return np.linalg.solve(normal, Aw.T @ d / n)


@dataclass
class GuidingModel(ABC):
    """A learned guiding model (base of :class:`PBG` and :class:`VFB`).

    Attributes:
        Z: number of scanned lines.
        J: number of fuzzy sets per line.
        r_max: R_max, m (scan clip and the fuzzy partition's range).
        fov_rad: scanned sector around the goal direction (2π: full circle).
        params: fitted parameters b (None before :meth:`fit`).
        fit_seconds: wall time of the last fit.
    """

    Z: int = 16
    J: int = 5
    r_max: float = 3.0
    fov_rad: float = FULL_CIRCLE
    params: Array | None = None
    fit_seconds: float = 0.0
    kind: str = field(default="", init=False)

    @property
    def angles(self) -> Array:
        """ψ_z of the scanned lines in the goal-aligned frame, rad."""
        return scan_angles(self.Z, self.fov_rad)

    @property
    def cores(self) -> Array:
        return fuzzy_cores(self.J, self.r_max)

    @property
    def line_vectors(self) -> Array:
        """e_z (Z, 2) in the goal-aligned frame."""
        a = self.angles
        return np.stack([np.cos(a), np.sin(a)], axis=-1)

    @property
    @abstractmethod
    def n_params(self) -> int:
        ...

    @abstractmethod
    def features(self, scans: Array) -> Array:
        """Φ (N, 2, P) with y = Φ b, from goal-frame scans (N, Z)."""
        ...

    def fit(self, samples, ridge: float = 1e-3, basis: Array | None = None, weights: Array | None = None):
        """Ridge least squares of y = Φ b against the samples' unit target directions.

        Args:
            samples: anything with ``scans`` (N, Z) and ``targets`` (N, 2), goal-frame.
            ridge: λ (per-sample normal matrix, see :func:`ridge_solve`).
            basis: optional (P, R) matrix T constraining b = T c (fit c, store T c).
            weights: optional per-sample weights (N,).

        Returns:
            self, with ``params`` and ``fit_seconds`` set.
        """
        t0 = time.perf_counter()
        phi = self.features(samples.scans)
        if basis is not None:
            phi = phi @ basis
        b = ridge_solve(phi, samples.targets, ridge, weights)
        self.params = basis @ b if basis is not None else b
        self.fit_seconds = time.perf_counter() - t0
        return self

    @abstractmethod
    def line_vectors_of_sets(self) -> Array:
        """(Z·J, 2): the vector each fuzzy set of each line contributes at full membership."""
        ...

    def output(self, scans: Array) -> Array:
        """y (N, 2) in the goal-aligned frame for goal-frame scans (N, Z).

        Equal to Φ(x) b, computed as b_g e_g + μ(x) M with M = :meth:`line_vectors_of_sets`
        (no (N, 2, P) feature tensor on the replay's per-step path).
        """
        if self.params is None:
            raise RuntimeError(f"{self.kind} model is not fitted")
        mu = memberships(scans, self.cores).reshape(-1, self.Z * self.J)
        y = mu @ self.line_vectors_of_sets()
        y[:, 0] += self.params[0]
        return y

    def scan(self, points: Array, scene: Scene) -> tuple[Array, Array]:
        """Goal-frame scans (N, Z) at points (N, 2) and the frame angles (goal bearings) (N,)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        frame = goal_bearing(p, scene.goal)
        scans = range_scan(np.column_stack([p, frame]), scene, self.Z, self.r_max, self.fov_rad)
        return scans, frame

    def vectors(self, points: Array, scene: Scene) -> Array:
        """The model's output y (N, 2) rotated back into the world frame."""
        scans, frame = self.scan(points, scene)
        return rotate(self.output(scans), frame)

    def direction(self, pose: Array, scene: Scene) -> Array:
        """Desired heading atan2(y) in the world frame (rad, (N,)) at poses (N, 2|3).

        The model depends on the position only (its frame is the goal's), so a heading column is
        accepted and ignored.
        """
        p = np.asarray(pose, dtype=float)
        p = p.reshape(-1, p.shape[-1])[:, :2]
        y = self.vectors(p, scene)
        return np.arctan2(y[:, 1], y[:, 0])

    def to_arrays(self, prefix: str) -> dict[str, Array]:
        return {f"{prefix}_params": np.asarray(self.params), f"{prefix}_Z": np.array(self.Z),
                f"{prefix}_J": np.array(self.J), f"{prefix}_r_max": np.array(self.r_max),
                f"{prefix}_fov_rad": np.array(self.fov_rad), f"{prefix}_fit_seconds": np.array(self.fit_seconds)}

    @classmethod
    def from_arrays(cls, arrays: dict[str, Array], prefix: str) -> GuidingModel:
        """Inverse of :meth:`to_arrays`; raises ValueError on a missing or inconsistent entry."""
        try:
            m = cls(Z=int(arrays[f"{prefix}_Z"]), J=int(arrays[f"{prefix}_J"]),
                    r_max=float(arrays[f"{prefix}_r_max"]), fov_rad=float(arrays[f"{prefix}_fov_rad"]),
                    fit_seconds=float(arrays[f"{prefix}_fit_seconds"]))
            params = np.asarray(arrays[f"{prefix}_params"], dtype=float)
        except KeyError as e:
            raise ValueError(f"missing array {e.args[0]!r}") from None
        except (TypeError, ValueError) as e:
            raise ValueError(f"bad {prefix} model entry ({e})") from None
        if m.Z < 1 or m.J < 2 or not (m.r_max > 0):
            raise ValueError(f"{prefix}: invalid sizes Z={m.Z}, J={m.J}, r_max={m.r_max}")
        if params.shape != (m.n_params,):
            raise ValueError(f"{prefix}_params has shape {params.shape}, expected ({m.n_params},) for Z={m.Z}, J={m.J}")
        if not np.all(np.isfinite(params)):
            raise ValueError(f"{prefix}_params is not finite")
        m.params = params
        return m


@dataclass
class PBG(GuidingModel):
    """Potential based guiding (eq 1–2) with per-line weights: line z pushes along −e_z by
    Σ_j μ_j(x_z) b_{z,j}, each line with its own signed weights — freer than the paper's PBG
    (:class:`PBGShared`), enough to output wall-parallel vectors along a wall.

    Parameters b = [b_g, b_{0,0}, …, b_{Z−1,J−1}] (1 + Z·J).
    """

    def __post_init__(self) -> None:
        self.kind = "pbg"

    @property
    def n_params(self) -> int:
        return 1 + self.Z * self.J

    def features(self, scans: Array) -> Array:
        mu = memberships(scans, self.cores)  # (N, Z, J)
        n = mu.shape[0]
        ez = self.line_vectors
        obs = -mu[:, :, :, None] * ez[None, :, None, :]  # (N, Z, J, 2)
        phi = np.empty((n, 2, self.n_params))
        phi[:, 0, 0], phi[:, 1, 0] = 1.0, 0.0
        phi[:, :, 1:] = obs.reshape(n, self.Z * self.J, 2).transpose(0, 2, 1)
        return phi

    def line_vectors_of_sets(self) -> Array:
        return -self.params[1:, None] * np.repeat(self.line_vectors, self.J, axis=0)

    def obstacle_term(self, scans: Array) -> Array:
        """The plain sum of eq 2, Σ_z Σ_j μ_j(x_z) b_{z,j}(−e_z), (N, 2) (goal frame, no b_g)."""
        return self.features(scans)[:, :, 1:] @ self.params[1:]

    def shared_form_basis(self) -> Array:
        """T (P_pbg, P_shared) with b_pbg = T b_shared: b_{z,j} = b_j for every line z (PBG-shared)."""
        T = np.zeros((self.n_params, 1 + self.J))
        T[0, 0] = 1.0
        T[1:, 1:] = np.tile(np.eye(self.J), (self.Z, 1))
        return T


@dataclass
class PBGShared(GuidingModel):
    """The paper's potential based guiding (eq 1–2): one potential w(x) = Σ_j μ_j(x) b_j for every
    scan line, y = b_g e_g + Σ_z w(x_z)(−e_z) (our correction, docs/learn.md step 4).

    Parameters b = [b_g, b_0, …, b_{J−1}] (J + 1). Along a wall the lines that see it change
    membership one after another and their −e_z sum turns with them: the direction fluctuates
    (paper Fig 6), which per-line weights (:class:`PBG`) can fit away.
    """

    def __post_init__(self) -> None:
        self.kind = "pbg-shared"

    @property
    def n_params(self) -> int:
        return 1 + self.J

    def features(self, scans: Array) -> Array:
        mu = memberships(scans, self.cores)  # (N, Z, J)
        n = mu.shape[0]
        phi = np.empty((n, 2, self.n_params))
        phi[:, 0, 0], phi[:, 1, 0] = 1.0, 0.0
        phi[:, :, 1:] = -np.einsum("nzj,zc->ncj", mu, self.line_vectors)
        return phi

    def line_vectors_of_sets(self) -> Array:
        return -np.tile(self.params[1:], self.Z)[:, None] * np.repeat(self.line_vectors, self.J, axis=0)

    def potential(self, x: Array) -> Array:
        """w(x) = Σ_j μ_j(x) b_j, the repulsion of a line that sees an obstacle at distance x (m)."""
        if self.params is None:
            raise RuntimeError("pbg-shared model is not fitted")
        return memberships(np.asarray(x, dtype=float), self.cores) @ self.params[1:]


@dataclass
class VFB(GuidingModel):
    """Vector field based guiding (eq 3–6): line z contributes the 2-vector Σ_j μ_j(x_z) B_{z,j}.

    Parameters b = [b_g, B_{0,0,x}, B_{0,0,y}, …] (1 + 2·Z·J).
    """

    def __post_init__(self) -> None:
        self.kind = "vfb"

    @property
    def n_params(self) -> int:
        return 1 + 2 * self.Z * self.J

    def features(self, scans: Array) -> Array:
        mu = memberships(scans, self.cores).reshape(-1, self.Z * self.J)  # (N, ZJ)
        n = mu.shape[0]
        phi = np.zeros((n, 2, self.n_params))
        phi[:, 0, 0] = 1.0
        phi[:, 0, 1::2] = mu
        phi[:, 1, 2::2] = mu
        return phi

    def line_vectors_of_sets(self) -> Array:
        return self.params[1:].reshape(self.Z * self.J, 2)

    def pbg_form_basis(self) -> Array:
        """T (P_vfb, P_pbg) with b_vfb = T b_pbg: B_{z,j} = −b_{z,j} e_z (PBG as a special VFB)."""
        ZJ = self.Z * self.J
        T = np.zeros((self.n_params, 1 + ZJ))
        T[0, 0] = 1.0
        ez = np.repeat(self.line_vectors, self.J, axis=0)  # (ZJ, 2), row z*J + j
        rows = np.arange(ZJ)
        T[1 + 2 * rows, 1 + rows] = -ez[:, 0]
        T[2 + 2 * rows, 1 + rows] = -ez[:, 1]
        return T


MODEL_CLASSES: dict[str, type[GuidingModel]] = {"pbg": PBG, "pbg-shared": PBGShared, "vfb": VFB}


def make_model(kind: str, Z: int, J: int, r_max: float, fov_rad: float = FULL_CIRCLE) -> GuidingModel:
    """A fresh, unfitted model of a kind in :data:`KINDS`."""
    if kind not in MODEL_CLASSES:
        raise ValueError(f"unknown model kind {kind!r} (expected one of {', '.join(KINDS)})")
    return MODEL_CLASSES[kind](Z=Z, J=J, r_max=r_max, fov_rad=fov_rad)


def array_prefix(kind: str) -> str:
    """The key prefix of a kind's arrays in a saved ``models.npz`` ("pbg-shared" → "pbg_shared")."""
    return kind.replace("-", "_")


def parse_models(text: str) -> tuple[str, ...]:
    """"pbg,pbg-shared,vfb" → ("pbg", "pbg-shared", "vfb"); ValueError naming a bad or repeated kind."""
    kinds = tuple(k.strip() for k in str(text).split(",") if k.strip())
    problem = models_problem(kinds)
    if problem:
        raise ValueError(problem)
    return kinds


def models_problem(kinds) -> str | None:
    """Why a selection of model kinds is invalid (None when it is valid)."""
    if isinstance(kinds, str) or not isinstance(kinds, (tuple, list)) or not kinds:
        return f"must be a non-empty list of {', '.join(KINDS)} (got {kinds!r})"
    for k in kinds:
        if k not in MODEL_CLASSES:
            return f"unknown model {k!r} (expected some of {', '.join(KINDS)})"
    if len(set(kinds)) != len(kinds):
        return f"a model is listed twice ({', '.join(kinds)})"
    return None
