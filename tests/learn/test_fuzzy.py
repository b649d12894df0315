"""The triangular fuzzy sets form a Ruspini partition with cores R_max (j/(J−1))^1.5."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.learn.fuzzy import fuzzy_cores, memberships


@pytest.mark.parametrize("J", [2, 3, 5, 8])
def test_ruspini_partition(J):
    r_max = 3.0
    c = fuzzy_cores(J, r_max)
    assert np.allclose(c, r_max * (np.arange(J) / (J - 1)) ** 1.5)
    x = np.concatenate([np.random.default_rng(J).uniform(-1.0, 4.0, 5000), c])
    mu = memberships(x, c)
    assert mu.shape == (x.size, J)
    assert np.allclose(mu.sum(axis=-1), 1.0, atol=1e-12)
    assert np.all(mu >= 0) and np.all(mu <= 1)
    # Each μ_j is 1 at its own core, 0 at the others, and at most two sets are active at once.
    assert np.allclose(memberships(c, c), np.eye(J))
    assert np.all(np.count_nonzero(mu > 1e-12, axis=-1) <= 2)
    # Triangular: linear between neighbouring cores.
    for j in range(J - 1):
        mid = 0.5 * (c[j] + c[j + 1])
        assert memberships(np.array([mid]), c)[0, j] == pytest.approx(0.5)


def test_cores_denser_near_robot():
    c = fuzzy_cores(5, 3.0)
    assert np.all(np.diff(np.diff(c)) > 0)
    with pytest.raises(ValueError):
        fuzzy_cores(1, 3.0)
