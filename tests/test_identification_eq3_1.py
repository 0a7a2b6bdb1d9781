"""Seed eq. (3.1) (chapter 3, digital signals), claimed here because chapter 7 uses it.

The accumulator y(k) = sum_{i <= k-1} x(i) = y(k-1) + x(k-1) is the running sum behind the
stochastic-approximation gain (7.30), sum_{i <= k} phi(i)^T phi(i).
"""

import numpy as np
import pytest
import scipy.signal

from helpers import identification as idf


@pytest.mark.seed_eq("3.1")
def test_accumulator_recursion_equals_the_sum(rng):
    x = rng.standard_normal(200)
    y = np.zeros(201)                       # y(0) = 0: x(i) = 0 for i < 0
    for k in range(1, 201):
        y[k] = y[k - 1] + x[k - 1]          # (3.1), recursive form
    direct = np.array([x[:k].sum() for k in range(201)])   # (3.1), sum form
    np.testing.assert_allclose(y, direct, atol=1e-12)
    # as an LTI filter: Y(z) = z^-1 / (1 - z^-1) X(z); the output at k depends on x(k-1), not x(k)
    np.testing.assert_allclose(y[:200], scipy.signal.lfilter([0.0, 1.0], [1.0, -1.0], x), atol=1e-12)
    assert not np.allclose(y[1:], scipy.signal.lfilter([0.0, 1.0], [1.0, -1.0], x))
    # and it is the denominator of the SA gain (7.30): for n = 1 SA is the batch LS at every k
    Phi = rng.standard_normal((50, 1))
    obs = 2.0 * Phi[:, 0] + 0.1 * rng.standard_normal(50)
    sa = idf.stochastic_approximation(Phi, obs)
    S = np.cumsum(Phi[:, 0] ** 2)
    np.testing.assert_allclose(sa[:, 0], np.cumsum(Phi[:, 0] * obs) / S, rtol=1e-10)
