"""Triangular fuzzy sets on the scan distance [0, R_max] (paper §3; docs/learn.md, step 4 'Models').

J memberships μ_j form a Ruspini partition (Σ_j μ_j(x) = 1 for every x): each is a hat on its
core c_j with feet on the neighbouring cores; the first and last are shoulders. The cores
c_j = R_max (j/(J−1))^1.5 are denser near the robot, where the response must be finer.
"""

from __future__ import annotations

import numpy as np

Array = np.ndarray


def fuzzy_cores(J: int, r_max: float) -> Array:
    """Cores c_j = R_max (j/(J−1))^1.5, j = 0..J−1 (m)."""
    if J < 2:
        raise ValueError(f"J must be ≥ 2 (got {J})")
    return r_max * (np.arange(J) / (J - 1)) ** 1.5


def memberships(x: Array, cores: Array) -> Array:
    """μ_j(x) for distances x (...,): returns (..., J), a Ruspini partition.

    x outside [c_0, c_{J−1}] is clipped (a scan never exceeds R_max).
    """
    c = np.asarray(cores, dtype=float)
    J = c.shape[0]
    xc = np.clip(np.asarray(x, dtype=float), c[0], c[-1])
    k = np.clip(np.searchsorted(c, xc, side="right") - 1, 0, J - 2)
    t = (xc - c[k]) / (c[k + 1] - c[k])
    mu = np.zeros(xc.shape + (J,))
    np.put_along_axis(mu, k[..., None], (1.0 - t)[..., None], axis=-1)
    np.put_along_axis(mu, (k + 1)[..., None], t[..., None], axis=-1)
    return mu
