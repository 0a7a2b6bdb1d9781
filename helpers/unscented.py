"""Chapter 10.3: the four ways to push a Gaussian through a nonlinearity, and the UKF.

1. **Transforms** of ``X ~ N(mu, P)`` through ``y = f(x)``, each returning a
   :class:`Moments` (mean, covariance, number of evaluations of ``f``):
   :func:`linearized_transform` (10.34), :func:`monte_carlo_transform`,
   :func:`gauss_hermite_transform` (10.35)-(10.40) with the nodes and weights of
   :func:`gauss_hermite` (roots of ``H_N`` and the seed's weight formula), and
   :func:`unscented_transform` with :func:`sigma_points` (10.43) and :func:`ut_weights`
   (10.44)-(10.46); the scalar three-point weights of (10.41)/(10.42) are
   :func:`scalar_ut_weights`.
2. **Filters**: :func:`ukf_step` -- the augmented UKF of (10.47)-(10.58) with the
   summation bounds and the propagated sigma points corrected (ERRATA 10-8, 10-9) -- and
   :func:`ukf_step_additive`, the additive-noise UKF (the form of filterpy's
   ``UnscentedKalmanFilter``); :func:`unscented_kalman_filter` runs either.
3. **Widget**: :func:`ut_figure` -> :func:`ut_view` -> :func:`ut_widget`: alpha, beta
   and kappa for the polar-to-Cartesian map.

Conventions
-----------
Sigma points are the **columns** of an ``L x (2L+1)`` matrix, as in (10.49); column 0
is the mean, columns ``1..L`` are ``mu + delta_i`` and ``L+1..2L`` are ``mu - delta_i``
with ``delta_i`` the ``i``-th column of the lower Cholesky factor of ``(L + lambda) P``.
(filterpy stores points as rows and offsets by the rows of the *upper* factor
``U = L^T``: the same vectors.)  Functions ``f`` passed to the transforms and filters
are **vectorized**: they take an ``(L, N)`` array of column points and return an
``(m, N)`` array; :func:`columnwise` wraps a one-point function.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg
from scipy.linalg import lapack as _lapack

from . import numdiff
from .validation import check_callable
from .validation import (as_array, as_matrix, as_vector, check_covariance, check_definite, check_int, check_scalar,
                         cholesky, first_indefinite)

UT_HINT = ('pass a valid covariance, or for a singular one add a small jitter (e.g. 1e-12 * I), '
           'and keep L + lambda > 0')

# ----------------------------------------------------------------------------------------
# Checks
# ----------------------------------------------------------------------------------------


def check_mean_covariance(mu, P, names=("mu", "P")):
    """A mean vector and a matching PSD covariance, validated (names for the messages)."""
    mu = as_vector(names[0], mu)
    P = as_matrix(names[1], P, square=True)
    if P.shape[0] != mu.size:
        raise ValueError(f"{names[1]}: must have shape ({mu.size}, {mu.size}) to match {names[0]}, "
                         f"got {P.shape}")
    return mu, check_definite(names[1], P, strict=False)


def _chol(name, M):
    """Lower Cholesky factor with a message naming the matrix (:func:`helpers.validation.cholesky`)."""
    return cholesky(name, M, hint=UT_HINT)


def _cov_fast(name, value, *, strict):
    """:func:`helpers.validation.check_covariance` on its fast (Cholesky-first) path."""
    return check_covariance(name, value, strict=strict, fast=True)


# The additive UKF's hot path (one call per filter step, tens of microseconds): the same checks
# as everywhere, made cheaper.  numpy.linalg.cholesky/solve spend most of their time on a small
# 3 x 3 matrix in Python wrappers (error-state context, type dispatch); LAPACK's potrf/posv
# through scipy.linalg.lapack do the same factorization without that.  Every fast test below is
# a *sufficient* condition: when one fails, the full check of the slow path runs and raises its
# usual message (or, for a borderline matrix it accepts, the step continues on the slow path).

#: Contents of Q and R that passed their check, keyed by (name, strict, shape, bytes).
_CHECKED_COV: dict = {}
#: Matrices up to this many entries are remembered (larger ones are checked at every call).
_CHECKED_MAX_SIZE, _CHECKED_MAX_ENTRIES = 4096, 64


def _cov_constant(name, value, *, strict):
    """:func:`_cov_fast`, run once per distinct content of the matrix.

    A filter passes the same ``Q`` and ``R`` at every step; their check (finite, symmetric,
    positive (semi)definite) depends on nothing but their entries, so the result is looked up
    by the complete content: dtype float64, shape and every byte.  A matrix with any entry
    changed is a new key and is checked in full.
    """
    arr = np.asarray(value, dtype=float)
    if arr.size > _CHECKED_MAX_SIZE:
        return _cov_fast(name, arr, strict=strict)
    key = (name, strict, arr.shape, arr.tobytes())
    if key not in _CHECKED_COV:
        arr = _cov_fast(name, arr, strict=strict)
        if len(_CHECKED_COV) >= _CHECKED_MAX_ENTRIES:
            _CHECKED_COV.clear()
        _CHECKED_COV[key] = True
    return arr


def _potrf(M):
    """Lower Cholesky factor of ``M`` by LAPACK ``dpotrf``, or ``None`` if it fails or is not finite."""
    c, info = _lapack.dpotrf(M, lower=1)
    return c if info == 0 and np.isfinite(c).all() else None


def _chol_hot(name, M):
    """:func:`_chol` through :func:`_potrf`; a failure raises :func:`_chol`'s message."""
    c = _potrf(M)
    return _chol(name, M) if c is None else c


@functools.lru_cache(maxsize=64)
def _weights_cached(L, alpha, beta, kappa):
    Wm, Wc = ut_weights(L, alpha, beta, kappa)
    Wm.setflags(write=False)
    Wc.setflags(write=False)
    return Wm, Wc, ut_lambda(L, alpha, kappa)


def _points(x, D):
    """Columns ``[x, x + D, x - D]`` of (10.43)."""
    n, L = D.shape
    X = np.empty((n, 2 * L + 1))
    X[:, 0] = x
    X[:, 1:L + 1] = x[:, None] + D
    X[:, L + 1:] = x[:, None] - D
    return X


def columnwise(f: Callable) -> Callable:
    """Turn ``f(x) -> y`` on one point into the vectorized ``F(X) -> Y`` on column points."""
    check_callable("f", f)

    def F(*arrays):
        cols = [np.atleast_1d(np.asarray(f(*(a[:, i] for a in arrays)), dtype=float))
                for i in range(arrays[0].shape[1])]
        return np.column_stack(cols)

    return F


def _apply(f, X, name="f"):
    Y = np.asarray(f(X), dtype=float)
    if Y.ndim == 1:
        Y = Y[None, :] if Y.size == X.shape[1] else Y[:, None]
    if Y.ndim != 2 or Y.shape[1] != X.shape[1]:
        raise ValueError(f"{name}: must map an (L, N) array of column points to (m, N), "
                         f"got {Y.shape} for N = {X.shape[1]}")
    if not np.all(np.isfinite(Y)):
        raise ValueError(f"{name}: returned NaN or inf")
    return Y


@dataclass
class Moments:
    """Mean and covariance of ``y = f(X)`` from one method, and its cost."""

    method: str
    mean: np.ndarray
    cov: np.ndarray
    n_evals: int


# ----------------------------------------------------------------------------------------
# Linearization (10.34) and Monte Carlo
# ----------------------------------------------------------------------------------------


def linearized_transform(f, mu, P, jacobian=None) -> Moments:
    """First-order Taylor expansion (10.34): ``E[y] = f(mu)``, ``Cov[y] = J P J^T``.

    ``jacobian(mu)`` is used when given (1 evaluation of ``f``); otherwise central
    finite differences (:func:`helpers.numdiff.jacobian`, ``2L`` more evaluations).
    """
    mu, P = check_mean_covariance(mu, P)
    y0 = _apply(f, mu[:, None])[:, 0]
    if jacobian is None:
        J = numdiff.jacobian(lambda x: _apply(f, np.asarray(x, dtype=float)[:, None])[:, 0], mu)
        n_evals = 1 + 2 * mu.size
    else:
        J = as_matrix("jacobian", jacobian(mu), shape=(y0.size, mu.size))
        n_evals = 1
    J = np.atleast_2d(J)
    return Moments("linearization", y0, J @ P @ J.T, n_evals)


def monte_carlo_transform(f, mu, P, n_samples: int, rng) -> Moments:
    """Sample mean and covariance (``ddof=1``) of ``f`` at ``n_samples`` draws of ``N(mu, P)``.

    Each entry of the mean has standard error ``sqrt(Var y_i / n_samples)``.
    """
    mu, P = check_mean_covariance(mu, P)
    n_samples = check_int("n_samples", n_samples, low=2)
    eig, V = np.linalg.eigh(P)
    S = V * np.sqrt(np.maximum(eig, 0.0))
    X = mu[:, None] + S @ rng.standard_normal((mu.size, n_samples))
    Y = _apply(f, X)
    return Moments("Monte Carlo", Y.mean(axis=1), np.atleast_2d(np.cov(Y)), n_samples)


# ----------------------------------------------------------------------------------------
# Gauss-Hermite quadrature (10.35)-(10.40)
# ----------------------------------------------------------------------------------------

GH_MAX = 100


def hermite(n: int, x) -> np.ndarray:
    """Physicists' Hermite polynomial ``H_n(x)``: ``H_0 = 1``, ``H_1 = 2x``,
    ``H_{k+1} = 2x H_k - 2k H_{k-1}``."""
    n = check_int("n", n, low=0)
    x = np.asarray(x, dtype=float)
    h0, h1 = np.ones_like(x), 2 * x
    if n == 0:
        return h0
    for k in range(1, n):
        h0, h1 = h1, 2 * x * h1 - 2 * k * h0
    return h1


def gauss_hermite(N: int):
    """Nodes and weights of ``int f(x) e^{-x^2} dx ~ sum_i w_i f(x_i)`` (10.40).

    The nodes are the roots of ``H_N``, found as the eigenvalues of the symmetric
    tridiagonal Jacobi matrix of the Hermite recurrence (off-diagonal ``sqrt(k/2)``), then
    polished by Newton steps on ``H_N``; the weights use the seed's formula
    ``w_i = 2^(N-1) N! sqrt(pi) / (N^2 H_{N-1}(x_i)^2)``, evaluated in logarithms.
    Exact for polynomials of degree ``<= 2N - 1``.

    Parameters
    ----------
    N : int, 1 <= N <= 100
    """
    N = check_int("N", N, low=1, high=GH_MAX)
    off = np.sqrt(np.arange(1, N) / 2.0)
    x = scipy.linalg.eigh_tridiagonal(np.zeros(N), off, eigvals_only=True)
    for _ in range(2):                       # Newton on H_N, H_N' = 2N H_{N-1}
        hN, hN1 = hermite(N, x), hermite(N - 1, x)
        x = x - hN / (2 * N * hN1)
    x = np.sort(x)
    logw = ((N - 1) * math.log(2.0) + math.lgamma(N + 1) + 0.5 * math.log(math.pi)
            - 2 * math.log(N) - 2 * np.log(np.abs(hermite(N - 1, x))))
    return x, np.exp(logw)


def gauss_hermite_transform(f, mu, P, N: int = 5) -> Moments:
    """Mean and covariance of ``f(X)``, ``X ~ N(mu, P)``, by the tensor Gauss-Hermite rule.

    With the change of variable (10.36) ``x = mu + sqrt(2) S z`` (``S S^T = P``) the mean
    (10.35) becomes (10.37) ``E[y] = pi^{-L/2} int f(mu + sqrt 2 S z) e^{-|z|^2} dz``,
    evaluated on the ``N^L`` grid of the 1-D rule (10.40); the covariance likewise.
    """
    mu, P = check_mean_covariance(mu, P)
    N = check_int("N", N, low=1, high=GH_MAX)
    L = mu.size
    if N**L > 10**6:
        raise ValueError(f"N: N^L = {N}^{L} grid points is too many (limit 1e6)")
    z, w = gauss_hermite(N)
    grids = np.meshgrid(*([z] * L), indexing="ij")
    Z = np.vstack([g.ravel() for g in grids])
    W = np.prod(np.meshgrid(*([w] * L), indexing="ij"), axis=0).ravel() / math.pi ** (L / 2)
    eig, V = np.linalg.eigh(P)
    S = V * np.sqrt(np.maximum(eig, 0.0))
    Y = _apply(f, mu[:, None] + math.sqrt(2.0) * S @ Z)
    mean = Y @ W
    D = Y - mean[:, None]
    return Moments(f"Gauss-Hermite N={N}", mean, (D * W) @ D.T, Z.shape[1])


# ----------------------------------------------------------------------------------------
# Unscented transform (10.41)-(10.46)
# ----------------------------------------------------------------------------------------


def scalar_ut_weights(sigma2, delta):
    """Three-point weights of (10.41)/(10.42) for points ``mu, mu +- delta``.

    ``w_0 = 1 - sigma^2 / delta^2`` and ``w_1 = w_2 = sigma^2 / (2 delta^2)``, the unique
    solution of ``sum w_i = 1``, ``w_1 = w_2`` and ``sum w_i (x_i - mu)^2 = sigma^2``.
    """
    sigma2 = check_scalar("sigma2", sigma2, low=0.0, low_open=True)
    delta = check_scalar("delta", delta)
    if delta == 0:
        raise ValueError("delta: must be nonzero (the points mu +- delta must differ from mu)")
    w1 = sigma2 / (2 * delta**2)
    return np.array([1 - 2 * w1, w1, w1])


def ut_lambda(L: int, alpha: float, kappa: float) -> float:
    """``lambda = alpha^2 (L + kappa) - L`` after checking ``alpha > 0`` and ``L + lambda > 0``."""
    L = check_int("L", L, low=1)
    alpha = check_scalar("alpha", alpha, low=0.0, low_open=True)
    kappa = check_scalar("kappa", kappa)
    lam = alpha**2 * (L + kappa) - L
    if L + lam <= 0:
        raise ValueError(f"kappa: L + lambda = alpha^2 (L + kappa) = {L + lam:.3g} must be > 0 "
                         f"(L = {L}, kappa = {kappa:g}): the sigma-point spread sqrt(L + lambda) "
                         f"and the weights 1/(2(L + lambda)) are undefined; use kappa > -L")
    return lam


def ut_weights(L: int, alpha: float = 1e-3, beta: float = 2.0, kappa: float = 0.0):
    """Mean and covariance weights (10.44)-(10.46).

    ``w0m = lambda/(L+lambda)``, ``w0c = w0m + (1 - alpha^2 + beta)``,
    ``wim = wic = 1/(2(L+lambda))``, ``i = 1..2L``.

    Returns
    -------
    Wm, Wc : ndarray, shape (2L+1,)
    """
    lam = ut_lambda(L, alpha, kappa)
    beta = check_scalar("beta", beta)
    Wm = np.full(2 * L + 1, 0.5 / (L + lam))
    Wc = Wm.copy()
    Wm[0] = lam / (L + lam)
    Wc[0] = Wm[0] + (1 - alpha**2 + beta)
    return Wm, Wc


def sigma_points(mu, P, alpha: float = 1e-3, kappa: float = 0.0) -> np.ndarray:
    """The ``2L+1`` sigma points (10.43) as the columns of an ``L x (2L+1)`` matrix (10.49).

    ``delta_i`` is the ``i``-th column of the lower Cholesky factor of ``(L + lambda) P``.
    A ``P`` that is not positive definite raises ``ValueError`` naming ``P``.
    """
    mu, P = check_mean_covariance(mu, P)
    L = mu.size
    lam = ut_lambda(L, alpha, kappa)
    D = _chol("P", (L + lam) * P)
    return np.hstack([mu[:, None], mu[:, None] + D, mu[:, None] - D])


def unscented_transform(f, mu, P, alpha: float = 1e-3, beta: float = 2.0, kappa: float = 0.0) -> Moments:
    """UT estimate of the mean and covariance of ``f(X)``, ``X ~ N(mu, P)``.

    ``E[y] ~ sum w_i^m f(x_i)``, ``Cov[y] ~ sum w_i^c (f(x_i) - E[y])(f(x_i) - E[y])^T``
    over ``i = 0..2L``.  Exact for linear ``f`` (any valid alpha, beta, kappa).
    """
    X = sigma_points(mu, P, alpha, kappa)
    Wm, Wc = ut_weights(X.shape[0], alpha, beta, kappa)
    Y = _apply(f, X)
    mean = Y @ Wm
    D = Y - mean[:, None]
    return Moments("unscented", mean, (D * Wc) @ D.T, X.shape[1])


# ----------------------------------------------------------------------------------------
# Example maps
# ----------------------------------------------------------------------------------------


def polar_to_cartesian(X):
    """``[r, theta] -> [r cos theta, r sin theta]`` for column points (r in m, theta in rad)."""
    X = as_array("X", X)
    return np.vstack([X[0] * np.cos(X[1]), X[0] * np.sin(X[1])])


def polar_to_cartesian_jacobian(x):
    """Jacobian of :func:`polar_to_cartesian` at one point."""
    r, th = as_vector("x", x, size=2)
    return np.array([[np.cos(th), -r * np.sin(th)], [np.sin(th), r * np.cos(th)]])


def polar_exact_moments(mu, P):
    """Exact mean and covariance of the polar-to-Cartesian map for a **diagonal** P.

    With independent ``r ~ N(m_r, s_r^2)``, ``theta ~ N(m_t, s_t^2)``:
    ``E[cos theta] = e^{-s_t^2/2} cos m_t``, ``E[cos^2 theta] = (1 + e^{-2 s_t^2} cos 2 m_t)/2``,
    and so on; ``E[r^2] = m_r^2 + s_r^2``.  The high-accuracy reference of the notebook.
    """
    mu, P = check_mean_covariance(mu, P)
    if mu.size != 2 or abs(P[0, 1]) > 0:
        raise ValueError("P: must be a diagonal 2 x 2 covariance of (r, theta)")
    mr, mt = mu
    sr2, st2 = P[0, 0], P[1, 1]
    Er, Er2 = mr, mr**2 + sr2
    e1, e2 = np.exp(-st2 / 2), np.exp(-2 * st2)
    Ec, Es = e1 * np.cos(mt), e1 * np.sin(mt)
    Ecc = (1 + e2 * np.cos(2 * mt)) / 2
    Ess = (1 - e2 * np.cos(2 * mt)) / 2
    Ecs = e2 * np.sin(2 * mt) / 2
    mean = np.array([Er * Ec, Er * Es])
    second = Er2 * np.array([[Ecc, Ecs], [Ecs, Ess]])
    return mean, second - np.outer(mean, mean)


def compare_methods(f, mu, P, exact_mean, exact_cov, *, rng, n_mc=1000, N_gh=10, jacobian=None,
                    ut_params=((1.0, 2.0, 0.0), (1e-3, 2.0, 0.0))):
    """The four methods on one map against a reference: rows of (method, mean error, cov error, evals).

    Errors are the 2-norm of the mean difference and the relative Frobenius error of the
    covariance.  ``ut_params`` lists (alpha, beta, kappa) settings of the UT.
    """
    check_callable("f", f)
    exact_mean = np.atleast_1d(as_array("exact_mean", exact_mean))
    exact_cov = np.atleast_2d(as_array("exact_cov", exact_cov))
    results = [linearized_transform(f, mu, P, jacobian),
               monte_carlo_transform(f, mu, P, n_mc, rng),
               gauss_hermite_transform(f, mu, P, N_gh)]
    for a, b, k in ut_params:
        m = unscented_transform(f, mu, P, a, b, k)
        m.method = f"UT a={a:g} b={b:g} k={k:g}"
        results.append(m)
    rows = []
    for m in results:
        rows.append((m.method, float(np.linalg.norm(m.mean - exact_mean)),
                     float(np.linalg.norm(m.cov - exact_cov) / np.linalg.norm(exact_cov)), m.n_evals))
    return rows


def format_comparison(rows, *, digits: int = 2) -> str:
    """Plain-text table of :func:`compare_methods` rows (errors with ``digits`` significant digits)."""
    rows = rows if isinstance(rows, (str, bytes)) else list(rows)
    if isinstance(rows, (str, bytes)) or not all(isinstance(r, tuple) and len(r) == 4 and isinstance(r[0], str) for r in rows):
        raise ValueError(f"rows: must be (method, mean error, cov error, evals) tuples from compare_methods, "
                         f"got {rows!r:.60}")
    digits = check_int("digits", digits, low=1)
    lines = [f"{'method':22} {'|mean err|':>10} {'rel cov err':>11} {'f evals':>8}"]
    for name, em, ec, ne in rows:
        lines.append(f"{name:22} {em:10.{digits - 1}e} {ec:11.{digits - 1}e} {ne:8d}")
    return "\n".join(lines)


# ----------------------------------------------------------------------------------------
# The UKF (10.47)-(10.58)
# ----------------------------------------------------------------------------------------


@dataclass
class UKFStep:
    """Result of one UKF step (time update + measurement update)."""

    x: np.ndarray
    P: np.ndarray
    x_prior: np.ndarray
    P_prior: np.ndarray
    y_hat: np.ndarray
    Pyy: np.ndarray
    Pxy: np.ndarray
    K: np.ndarray


def _ukf_args(x, P, y, Q, R, *, m=None):
    x = as_vector("x", x)
    P = np.asarray(P, dtype=float)
    if P.shape != (x.size, x.size):
        raise ValueError(f"P: must have shape ({x.size}, {x.size}), got {P.shape}")
    P = _cov_fast("P", P, strict=False)
    Q = _cov_fast("Q", Q, strict=False)
    R = _cov_fast("R", R, strict=True)
    y = as_vector("y", y, size=m)
    return x, P, y, Q, R


def _additive_args(x, P, y, Q, R):
    """The arguments of :func:`ukf_step_additive`, checked, and the lower Cholesky factor of ``P``.

    The checks of :func:`_ukf_args`: ``x`` a finite vector; ``P`` finite, ``(n, n)``, symmetric,
    positive semidefinite; ``Q`` PSD, ``R`` PD; ``y`` a finite vector of ``R``'s size.  Fast
    path: exact symmetry of ``P`` (what every step returns) and one ``dpotrf`` that is both the
    definiteness check and the factor the sigma points need; ``Q`` and ``R`` through
    :func:`_cov_constant`.  Anything else (a slightly asymmetric, singular or invalid ``P``, a
    ``y`` of another shape) goes through :func:`_ukf_args`; then the factor is ``None``.
    """
    try:
        xa, Pa = np.asarray(x, dtype=float), np.asarray(P, dtype=float)
    except (TypeError, ValueError):        # not numeric: _ukf_args below names the argument
        xa = Pa = None
    n = xa.shape[0] if xa is not None and xa.ndim == 1 else 0
    S = None
    if n and Pa.shape == (n, n) and np.isfinite(xa).all() and (Pa == Pa.T).all():
        S = _potrf(Pa)
    if S is not None:                      # x and P are valid; then Q, R, y in the order of _ukf_args
        Q = _cov_constant("Q", Q, strict=False)
        R = _cov_constant("R", R, strict=True)
        try:
            ya = np.asarray(y, dtype=float)
        except (TypeError, ValueError):
            ya = None
        if ya is not None and ya.shape == (R.shape[0],) and np.isfinite(ya).all():
            return xa, Pa, ya, Q, R, S
    x, P, y, Q, R = _ukf_args(x, P, y, Q, R, m=np.asarray(R).shape[0] if np.ndim(R) == 2 else None)
    return x, P, y, Q, R, None


def _measurement_update(x_prior, P_prior, y, Xx, Y, Wm, Wc, R_add=None):
    y_hat = Y @ Wm                                               # (10.53)
    Dy = Y - y_hat[:, None]
    Dx = Xx - x_prior[:, None]
    Pyy = (Dy * Wc) @ Dy.T                                       # (10.54)
    if R_add is not None:
        Pyy = Pyy + R_add
    Pxy = (Dx * Wc) @ Dy.T                                       # (10.55)
    # LAPACK dposv: the Cholesky factorization of Pyy (the definiteness check) and the solve
    # K^T = Pyy^-1 Pxy^T with that factor, in one call
    _, Kt, info = _lapack.dposv(Pyy, Pxy.T, lower=1)
    if info != 0 or not np.isfinite(Kt).all():
        raise ValueError("Pyy: the predicted measurement covariance is not positive definite; "
                         "with alpha near 1e-3 and beta = 2 the large weight w0c can make it "
                         "indefinite -- increase alpha or check R")
    K = Kt.T                                                     # (10.56)
    x = x_prior + K @ (y - y_hat)                                # (10.57)
    P = P_prior - K @ Pyy @ K.T                                  # (10.58)
    P = (P + P.T) / 2
    try:                                   # the cheap test; a singular but semidefinite P takes the slow one
        np.linalg.cholesky(P)
    except np.linalg.LinAlgError:
        found = first_indefinite(P)
        if found is not None and found[2] is not None:
            raise ValueError(f"P: the posterior covariance P = P^- - K P_yy K^T (10.58) is not positive "
                             f"semidefinite (smallest eigenvalue {found[3]:.3g}); a negative weight w0c "
                             "(alpha near 1e-3) can make the sigma-point covariances indefinite -- increase "
                             "alpha (alpha = 1 with kappa = 0 makes every weight >= 0)") from None
    return x, P, y_hat, Pyy, Pxy, K


def ukf_step(x, P, y, f, g, Q, R, alpha: float = 1e-3, beta: float = 2.0, kappa: float = 0.0, *,
             variant: str = "corrected") -> UKFStep:
    """One step of the augmented UKF, (10.47)-(10.58), corrected.

    ``x(k) = f(x(k-1), w)``, ``y(k) = g(x(k), v)`` with ``w ~ N(0, Q)``, ``v ~ N(0, R)``.
    Augmented mean ``[x; 0_{l_w}; 0_{l_v}]`` (10.47) and covariance ``diag(P, Q, R)`` (10.48);
    ``L = n + l_w + l_v`` and ``2L+1`` sigma points (10.49) split by rows into
    ``X^x, X^w, X^v`` (10.50).  The propagated points ``X^x_i(k) = f(X^x_i, X^w_i)`` give the
    prior (10.51) and its covariance (10.52); ``Y_i = g(X^x_i(k), X^v_i)`` give
    (10.53)-(10.55); then (10.56)-(10.58).  All sums run over ``i = 0..2L`` (the seed
    stops at ``2L-1``), and (10.52)/(10.55) use the **propagated** points ``X^x_i(k)``
    (the seed writes the prior points ``X^x_i``).  See ERRATA 10-8 and 10-9.

    Parameters
    ----------
    f : callable ``f(Xx, Xw) -> (n, N)`` on column points
    g : callable ``g(Xx, Xv) -> (m, N)``
    variant : {"corrected", "seed"}
        ``"seed"`` evaluates (10.51)-(10.55) literally -- sums to ``2L-1`` and the prior
        points ``X^x_i`` in (10.52)/(10.55) -- only to show in tests and the notebook that
        it is wrong (it does not reduce to the Kalman filter on a linear model).
    """
    if variant not in ("corrected", "seed"):
        raise ValueError(f"variant: must be 'corrected' or 'seed', got {variant!r}")
    x, P, y, Q, R = _ukf_args(x, P, y, Q, R)
    n, lw, lv = x.size, Q.shape[0], R.shape[0]
    L = n + lw + lv
    xa = np.concatenate([x, np.zeros(lw), np.zeros(lv)])          # (10.47)
    Pa = scipy.linalg.block_diag(P, Q, R)                        # (10.48)
    Wm, Wc, lam = _weights_cached(L, float(alpha), float(beta), float(kappa))
    X = _points(xa, _chol("P_aug = diag(P, Q, R)", (L + lam) * Pa))   # (10.43), (10.49)
    Xx, Xw, Xv = X[:n], X[n:n + lw], X[n + lw:]                  # (10.50)
    Xf = np.asarray(f(Xx, Xw), dtype=float).reshape(n, -1)       # f_{k-1}(X^x_i, X^w_i)
    Y = np.asarray(g(Xf, Xv), dtype=float).reshape(-1, X.shape[1])
    if Y.shape[0] != y.size:
        raise ValueError(f"y: must have {Y.shape[0]} entries (the output size of g), got {y.size}")
    if not (np.all(np.isfinite(Xf)) and np.all(np.isfinite(Y))):
        raise ValueError("f: the process or measurement model returned NaN or inf")
    if variant == "seed":                                        # literal: i = 0..2L-1, prior points
        Wm, Wc = Wm[:-1], Wc[:-1]
        Xf_used, Xx_cov, Y = Xf[:, :-1], Xx[:, :-1], Y[:, :-1]
        x_prior = Xf_used @ Wm
        Dx = Xx_cov - x_prior[:, None]
        P_prior = (Dx * Wc) @ Dx.T
        xk, Pk, y_hat, Pyy, Pxy, K = _measurement_update(x_prior, P_prior, y, Xx_cov, Y, Wm, Wc)
        return UKFStep(xk, Pk, x_prior, (P_prior + P_prior.T) / 2, y_hat, Pyy, Pxy, K)
    x_prior = Xf @ Wm                                            # (10.51)
    Dx = Xf - x_prior[:, None]
    P_prior = (Dx * Wc) @ Dx.T                                   # (10.52), corrected
    xk, Pk, y_hat, Pyy, Pxy, K = _measurement_update(x_prior, P_prior, y, Xf, Y, Wm, Wc)
    return UKFStep(xk, Pk, x_prior, (P_prior + P_prior.T) / 2, y_hat, Pyy, Pxy, K)


def ukf_step_additive(x, P, y, fx, hx, Q, R, alpha: float = 1e-3, beta: float = 2.0,
                      kappa: float = 0.0) -> UKFStep:
    """One step of the additive-noise UKF: ``x(k) = f(x(k-1)) + w``, ``y(k) = h(x(k)) + v``.

    ``2n+1`` sigma points of ``(x, P)`` are propagated, ``P^- = sum w_i^c ... + Q``; then
    sigma points are **redrawn** from ``(x^-, P^-)`` (so they carry ``Q``), pushed through
    ``h``, and ``P_yy = sum w_i^c ... + R``, ``P_xy`` from the redrawn points.  This is what
    filterpy's ``UnscentedKalmanFilter`` does; without the redraw ``P_yy`` would miss
    ``C Q C^T`` and the filter would not reduce to the KF on a linear model.

    Parameters
    ----------
    fx : callable ``fx(X) -> (n, N)``; hx : callable ``hx(X) -> (m, N)`` on column points
    """
    x, P, y, Q, R, S = _additive_args(x, P, y, Q, R)
    n = x.size
    if Q.shape[0] != n:
        raise ValueError(f"Q: must have shape ({n}, {n}) for additive process noise, got {Q.shape}")
    Wm, Wc, lam = _weights_cached(n, float(alpha), float(beta), float(kappa))
    # chol((n + lam) P) = sqrt(n + lam) chol(P): the factor of the argument check serves the points
    X = _points(x, _chol("P", (n + lam) * P) if S is None else math.sqrt(n + lam) * S)
    Xf = np.asarray(fx(X), dtype=float).reshape(n, -1)
    if not np.isfinite(Xf).all():
        raise ValueError("fx: the process model returned NaN or inf")
    x_prior = Xf @ Wm
    Dx = Xf - x_prior[:, None]
    P_prior = (Dx * Wc) @ Dx.T + Q
    P_prior = (P_prior + P_prior.T) / 2
    Xf = _points(x_prior, _chol_hot("P_prior", (n + lam) * P_prior))   # redraw: the prior includes Q
    Y = np.asarray(hx(Xf), dtype=float).reshape(-1, X.shape[1])
    if Y.shape[0] != R.shape[0]:
        raise ValueError(f"hx: must return {R.shape[0]} rows (size of R), got {Y.shape[0]}")
    if not (np.isfinite(Xf).all() and np.isfinite(Y).all()):
        raise ValueError("fx: the process or measurement model returned NaN or inf")
    xk, Pk, y_hat, Pyy, Pxy, K = _measurement_update(x_prior, P_prior, y, Xf, Y, Wm, Wc, R)
    return UKFStep(xk, Pk, x_prior, P_prior, y_hat, Pyy, Pxy, K)


def unscented_kalman_filter(ys, x0, P0, f, g, Q, R, *, augmented: bool = True, alpha: float = 1e-3,
                            beta: float = 2.0, kappa: float = 0.0):
    """Run the UKF over ``ys`` (shape (N, m)); step ``k`` predicts from ``k-1`` then updates.

    ``x0, P0`` describe ``x(-1)``: the first step predicts to time 0 (as filterpy does).
    ``augmented=True`` uses :func:`ukf_step` with ``f(Xx, Xw)``, ``g(Xx, Xv)``;
    ``augmented=False`` uses :func:`ukf_step_additive` with ``f(X)``, ``g(X)``.

    Returns
    -------
    xs : (N, n) posterior estimates; Ps : (N, n, n)

    Raises
    ------
    ValueError
        ``"Pyy: ..."`` or ``"P: ..."`` ending in ``[at step k = ...]`` at the first step whose
        predicted measurement covariance or posterior covariance is not positive (semi)definite,
        with the remedy; never an indefinite covariance in ``Ps``.
    """
    ys = as_array("ys", ys)
    if ys.ndim == 1:
        ys = ys[:, None]
    ys = as_matrix("ys", ys)
    x = as_vector("x0", x0)
    P = as_matrix("P0", P0, shape=(x.size, x.size))
    step = ukf_step if augmented else ukf_step_additive
    xs, Ps = np.empty((ys.shape[0], x.size)), np.empty((ys.shape[0], x.size, x.size))
    for k in range(ys.shape[0]):
        try:
            r = step(x, P, ys[k], f, g, Q, R, alpha, beta, kappa)
        except ValueError as exc:          # P or P_yy lost definiteness (or bad input): say at which step
            raise ValueError(f"{exc} [at step k = {k}]") from None
        x, P = r.x, r.P
        xs[k], Ps[k] = x, P
    return xs, Ps


# ----------------------------------------------------------------------------------------
# Example: pendulum with noisy angle measurements
# ----------------------------------------------------------------------------------------

PENDULUM_DT = 0.05   # s
PENDULUM_G_OVER_L = 9.81  # 1/s^2 (g / l with l = 1 m)


def pendulum_f(X, W=None, dt=PENDULUM_DT):
    """Pendulum, state ``[angle (rad), rate (rad/s)]`` as columns, semi-implicit Euler step.

    ``omega+ = omega - dt (g/l) sin theta + dt w``, then ``theta+ = theta + dt omega+``
    (``w`` an angular-acceleration noise, rad/s^2).  The semi-implicit (symplectic) step
    keeps the swing bounded; explicit Euler would pump energy in and make the pendulum
    spin over.  ``W`` is ``None`` for the additive-noise form.
    """
    X = as_array("X", X)
    th, om = X[0], X[1]
    om_next = om - dt * PENDULUM_G_OVER_L * np.sin(th)
    if W is not None:
        om_next = om_next + dt * as_array("W", W)[0]
    return np.vstack([th + dt * om_next, om_next])


def pendulum_g(X, V=None):
    """Measured: ``sin`` of the angle (the horizontal bob position for l = 1 m) plus noise."""
    X = as_array("X", X)
    y = np.sin(X[0])[None, :]
    return y if V is None else y + as_array("V", V)[:1]


def simulate_pendulum(x0, n_steps: int, q: float, r: float, rng):
    """True pendulum trajectory (process noise of variance q) and measurements (variance r)."""
    x = as_vector("x0", x0, size=2)
    n_steps = check_int("n_steps", n_steps, low=1)
    q = check_scalar("q", q, low=0.0)
    r = check_scalar("r", r, low=0.0, low_open=True)
    xs, ys = np.empty((n_steps, 2)), np.empty((n_steps, 1))
    for k in range(n_steps):
        x = pendulum_f(x[:, None], np.sqrt(q) * rng.standard_normal((1, 1)))[:, 0]
        xs[k] = x
        ys[k] = np.sin(x[0]) + np.sqrt(r) * rng.standard_normal()
    return xs, ys


# ----------------------------------------------------------------------------------------
# Widget: alpha, beta, kappa on the polar-to-Cartesian map
# ----------------------------------------------------------------------------------------

UT_MU = np.array([1.0, np.pi / 2])            # range 1 m, bearing 90 degrees
UT_P = np.diag([0.02**2, np.radians(15.0)**2])  # 2 cm, 15 degrees


