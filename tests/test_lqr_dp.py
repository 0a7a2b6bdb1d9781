"""Chapter 6.1.3 (the seed's finite LQR by dynamic programming), a short extension of 5.2:
the Bellman recursion for Pi_k is the Riccati recursion (5.25) with the sign convention u = K x.

(6.5) y = x only says the state is measured; it is used (not separately tested) by feeding x to the gain.
"""

import numpy as np
import pytest
import scipy.optimize

from helpers import lqr


def _batch_V(A, B, Q, R, P_f, N, x0):
    """Minimise (6.6) over the stacked u by one linear solve: x = Phi x0 + Gamma u."""
    n, m = B.shape
    Phi = np.vstack([np.linalg.matrix_power(A, k) for k in range(N + 1)])
    Gam = np.zeros(((N + 1) * n, N * m))
    for k in range(1, N + 1):
        for j in range(k):
            Gam[k * n:(k + 1) * n, j * m:(j + 1) * m] = np.linalg.matrix_power(A, k - 1 - j) @ B
    Qbar = np.kron(np.eye(N + 1), Q)
    Qbar[N * n:, N * n:] = P_f
    H = Gam.T @ Qbar @ Gam + np.kron(np.eye(N), R)
    g = Gam.T @ Qbar @ Phi @ x0
    u = -np.linalg.solve(H, g)
    x = (Phi @ x0 + Gam @ u).reshape(N + 1, n)
    V = 0.5 * (np.einsum("ki,ij,kj->", x[:N], Q, x[:N]) + np.einsum("ki,ij,kj->", u.reshape(N, m), R, u.reshape(N, m))
               + x[N] @ P_f @ x[N])
    return u.reshape(N, m), V


def _seed_dp(A, B, Q, R, P_f, N):
    """The seed's stage recursion: K_k = -(B^T Pi B + R)^-1 B^T Pi A,
    Pi_k = Q + A^T Pi A - A^T Pi B (B^T Pi B + R)^-1 B^T Pi A, from Pi = P_f."""
    Pi = P_f
    Ks, Pis = [], [P_f]
    for _ in range(N):
        M = B.T @ Pi @ B + R
        Ks.append(-np.linalg.solve(M, B.T @ Pi @ A))
        Pi = Q + A.T @ Pi @ A - A.T @ Pi @ B @ np.linalg.solve(M, B.T @ Pi @ A)
        Pis.append(Pi)
    return Ks[::-1], Pis[::-1]


@pytest.mark.seed_eq("6.4", "6.5", "6.6")
@pytest.mark.parametrize("seed", range(4))
def test_dynamic_programming_equals_batch_and_riccati(seed):
    rng = np.random.default_rng(seed)
    n, m, N = 3, 2, 7
    A, B = rng.standard_normal((n, n)), rng.standard_normal((n, m))
    Q, R, P_f = np.eye(n), np.diag([0.5, 2.0]), 3 * np.eye(n)
    x0 = rng.standard_normal(n)
    Ks, Pis = _seed_dp(A, B, Q, R, P_f, N)
    u_batch, V = _batch_V(A, B, Q, R, P_f, N, x0)
    assert np.isclose(0.5 * x0 @ Pis[0] @ x0, V, rtol=1e-10)
    # closed loop u*(k) = K_k x(k) with y(k) = x(k) (6.5) reproduces the batch optimum
    x, us = x0, []
    for k in range(N):
        us.append(Ks[k] @ x)
        x = A @ x + B @ us[-1]
    np.testing.assert_allclose(np.array(us), u_batch, atol=1e-9 * max(1.0, np.abs(u_batch).max()))
    # same as chapter 5's Riccati recursion, with the opposite sign of K (u = -K x there)
    fh = lqr.dlqr_finite(A, B, Q, R, P_f, N)
    np.testing.assert_allclose(np.array(Ks), -fh.K, atol=1e-9 * np.abs(fh.K).max())
    np.testing.assert_allclose(np.array(Pis), fh.S, atol=1e-9 * np.abs(fh.S).max())


@pytest.mark.seed_eq("6.7")
@pytest.mark.parametrize("seed", range(4))
def test_two_stage_minimisation_equals_joint(seed):
    """(6.7): argmin over (x, y) equals y* = argmin_y min_x f(x, y), x* = argmin_x f(x, y*)."""
    rng = np.random.default_rng(seed)
    G = rng.standard_normal((4, 4))
    H = G @ G.T + 0.5 * np.eye(4)
    c = rng.standard_normal(4)
    f = lambda x, y: 0.5 * np.concatenate([x, y]) @ H @ np.concatenate([x, y]) + c @ np.concatenate([x, y])  # noqa: E731
    joint = -np.linalg.solve(H, c)
    inner = lambda y: scipy.optimize.minimize(lambda x: f(x, y), np.zeros(2), method="BFGS",  # noqa: E731
                                              options={"gtol": 1e-11}).x
    y_star = scipy.optimize.minimize(lambda y: f(inner(y), y), np.zeros(2), method="Nelder-Mead",
                                     options={"xatol": 1e-10, "fatol": 1e-14, "maxiter": 4000}).x
    x_star = inner(y_star)
    np.testing.assert_allclose(np.concatenate([x_star, y_star]), joint, atol=1e-5)


def test_stage_cost_without_cost_to_go_is_wrong():
    """ERRATA 6-1: the seed's stage problem V^sub(N-2) omits 1/2 x(N-1)^T Pi_{N-1} x(N-1); without it
    the stage optimum is u(N-2) = 0, not K_{N-2} x(N-2)."""
    rng = np.random.default_rng(3)
    A, B = rng.standard_normal((2, 2)), rng.standard_normal((2, 1))
    Q, R, P_f = np.eye(2), np.eye(1), np.eye(2)
    Ks, _ = _seed_dp(A, B, Q, R, P_f, 2)
    x = rng.standard_normal(2)
    as_written = scipy.optimize.minimize(lambda u: 0.5 * (x @ Q @ x + u @ R @ u), np.ones(1)).x
    assert np.allclose(as_written, 0, atol=1e-6)
    assert np.linalg.norm(Ks[0] @ x) > 1e-2
