"""What a controller gives the engine for one step (:class:`Controls`), the controller protocol, and
the record's zone columns measured from a scene's boundaries (:func:`zone_data`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ispace_viz.core.field.navigation import FieldSample
from ispace_viz.core.field.walls import RoomWalls
from ispace_viz.core.geometry.ellipse import EllipseArrays, signed_distances
from ispace_viz.core.rules import NO_ZONE_CLEARANCE
from ispace_viz.core.scalar.step import ScalarStep

Array = np.ndarray


@dataclass
class Controls:
    """Controls of N robots for one step (arrays (N,)) and what the record keeps of them.

    Attributes:
        theta: steering angle, rad.
        v: signed front-wheel speed, m/s.
        sigma: sliding surface σ (eq 13), rad.
        beta: driving direction ±1 (eq 12).
        phi_rho: the direction tracked (φ_ρ of the field, or a guide's φ_d), rad.
        S: rate of that direction along the heading (eq 15), rad/m.
        lam: blend weight of the second zone.
        sample: the field at the robots when the controller evaluated one (the record's clearance
            and zones come from it); None: the engine measures them from the scene's zones.
    """

    theta: Array
    v: Array
    sigma: Array
    beta: Array
    phi_rho: Array
    S: Array
    lam: Array
    sample: FieldSample | None = None

    def steering(self, i: int = 0) -> tuple[float, float]:
        """(θ, d₁) of robot i: what the pose push shows of a step (its sample must be set)."""
        return float(self.theta[i]), float(self.sample.d1[i])


class Controller(Protocol):
    """Controls of N robots at time t (s; a (N,) array for the rows of their final states)."""

    def __call__(self, t: float | Array, x: Array, y: Array, phi: Array, beta: Array) -> Controls: ...


def controls_of(st: ScalarStep) -> Controls:
    """One-robot Controls (arrays of shape (1,)) from a scalar twin's result."""
    s = st.sample
    sample = FieldSample(
        rho=np.array([[s.rho_x, s.rho_y]]), jac=np.array([[[s.j00, s.j01], [s.j10, s.j11]]]),
        d1=np.array([s.d1]), d2=np.array([s.d2]), k1=np.array([s.k1]), k2=np.array([s.k2]),
        lam=np.array([s.lam]), inside=np.array([s.inside]), normal1=np.array([[s.n1x, s.n1y]]),
    )
    return Controls(np.array([st.theta]), np.array([st.v]), np.array([st.sigma]), np.array([st.beta]),
                    np.array([st.phi_rho]), np.array([st.S]), np.array([s.lam]), sample)


def zone_data(points: Array, ells: EllipseArrays | None,
              walls: RoomWalls | None = None) -> tuple[Array, Array, Array]:
    """(clearance, zone1, zone2) of the record at (N, 2) points (sentinel / −1 without zones).

    With walls their margin lines count as boundaries K..K+3, as in the field (docs/maths.md §Walls).
    """
    n = points.shape[0]
    if ells is None and walls is None:
        return np.full(n, NO_ZONE_CLEARANCE), -np.ones(n, int), -np.ones(n, int)
    parts = [] if ells is None else [signed_distances(points, ells)[0]]
    if walls is not None:
        parts.append(walls.distances(points))
    d = np.concatenate(parts, axis=1)
    order = np.argsort(d, axis=1)
    k1 = order[:, 0]
    k2 = order[:, 1] if d.shape[1] > 1 else -np.ones(n, int)
    return d[np.arange(n), k1], k1, k2
