"""Appendix A, *Matrix Algebra*: every statement of A.1-A.4 as a numerically checked identity.

Two layers (the figures and the widget are in :mod:`helpers.chapters.chA_matrix_algebra`):

1. **Operators** (pure functions): the stacking operator :func:`vec` (the seed's s(.)),
   :func:`kron` in both conventions the seed mentions, the symmetric/antisymmetric split
   (A.2), the quadratic form (A.1), :func:`definiteness`, the matrix inversion lemma,
   block-diagonal determinant and inverse.
2. **Identities**: :data:`IDENTITIES` lists each statement of the appendix with a
   function that evaluates both sides on seeded random matrices; :func:`identity_table`
   returns the relative residual of every identity.  Derivative identities of A.4 are
   checked against central finite differences (:mod:`helpers.numdiff`).

Conditions that the seed leaves out (square factors for ``|A kron B|``, all pairs
``lambda_i mu_j`` for the Kronecker eigenvalues, symmetry for "definite iff eigenvalues
positive", ...) are stated in the docstrings and in ``ERRATA.md``.
"""

from __future__ import annotations

import contextvars
from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg

from . import numdiff
from .validation import (as_matrix, as_vector, check_int, check_nonsingular, check_scalar,
                         check_symmetric)

# ----------------------------------------------------------------------------------------
# 1. Operators
# ----------------------------------------------------------------------------------------


def vec(A) -> np.ndarray:
    """Stacking operator s(A) of A.1: the columns of ``A`` stacked into one vector.

    ``s(A) = [a_11 ... a_m1 ... a_1n ... a_mn]^T``, i.e. column-major (Fortran) order.
    NumPy's default ``A.ravel()`` is row-major and stacks the *rows*; it equals
    ``vec(A.T)``.
    """
    A = as_matrix("A", A)
    return A.reshape(-1, order="F").copy()


def unvec(v, shape) -> np.ndarray:
    """Inverse of :func:`vec`: rebuild an ``(m, n)`` matrix from its stacked columns."""
    v = as_vector("v", v)
    if len(shape) != 2:
        raise ValueError(f"shape: must be (m, n), got {shape!r}")
    m = check_int("shape[0]", shape[0], low=1)
    n = check_int("shape[1]", shape[1], low=1)
    if v.size != m * n:
        raise ValueError(f"v: has {v.size} entries, shape {shape} needs {m * n}")
    return v.reshape((m, n), order="F").copy()


def kron(A, B, *, convention: str = "seed") -> np.ndarray:
    """Kronecker product in either convention of A.1.

    Parameters
    ----------
    A : array_like, shape (m, n)
    B : array_like, shape (p, q)
    convention : {"seed", "alt"}
        ``"seed"``: ``A kron B = [a_ij B]`` (block (i, j) is ``a_ij B``), the seed's
        definition and ``numpy.kron(A, B)``.  ``"alt"``: ``[A b_ij]`` (block (i, j) is
        ``A b_ij``), the "some literature" definition, which equals ``numpy.kron(B, A)``.

    Returns
    -------
    ndarray, shape (m p, n q)
    """
    A = as_matrix("A", A)
    B = as_matrix("B", B)
    if convention == "seed":
        return np.kron(A, B)
    if convention == "alt":
        return np.kron(B, A)
    raise ValueError(f"convention: must be 'seed' or 'alt', got {convention!r}")


def kron_blocks(A, B, *, convention: str = "seed") -> np.ndarray:
    """The Kronecker product assembled literally from its definition, block by block.

    Slow on purpose: it is the independent construction that :func:`kron` is checked
    against (``[a_ij B]`` for ``"seed"``, ``[A b_ij]`` for ``"alt"``).
    """
    A = as_matrix("A", A)
    B = as_matrix("B", B)
    if convention == "alt":
        # [A b_ij]: block (i, j) of size (m, n), for i < p and j < q.
        outer, inner = B, A
        block = lambda i, j: A * B[i, j]  # noqa: E731
    elif convention == "seed":
        outer, inner = A, B
        block = lambda i, j: A[i, j] * B  # noqa: E731
    else:
        raise ValueError(f"convention: must be 'seed' or 'alt', got {convention!r}")
    rows, cols = outer.shape
    return np.block([[block(i, j) for j in range(cols)] for i in range(rows)])


def sym_antisym(Q) -> tuple[np.ndarray, np.ndarray]:
    """Split ``Q`` into symmetric and antisymmetric parts, eq. (A.2).

    ``Q_s = (Q + Q^T)/2`` and ``Q_a = (Q - Q^T)/2``, so ``Q = Q_s + Q_a``,
    ``Q_s^T = Q_s`` and ``Q_a^T = -Q_a``.  (The seed calls ``Q_a`` "asymmetric"; the
    standard term is antisymmetric or skew-symmetric.)
    """
    Q = as_matrix("Q", Q, square=True)
    return (Q + Q.T) / 2, (Q - Q.T) / 2


def quadratic_form(x, Q) -> float:
    """The quadratic form ``x^T Q x`` of eq. (A.1), for any real square ``Q``."""
    Q = as_matrix("Q", Q, square=True)
    x = as_vector("x", x, size=Q.shape[0])
    return float(x @ Q @ x)


def weighted_norm_sq(x, S) -> float:
    """``||x||_P^2 = ||S x||^2 = x^T P x`` with ``P = S^T S`` (A.3).

    ``S`` must be nonsingular; then ``P`` is symmetric positive definite, which is
    what makes ``||.||_P`` a norm (the seed only says "symmetric").
    """
    S = check_nonsingular("S", S)
    x = as_vector("x", x, size=S.shape[1])
    Sx = S @ x
    return float(Sx @ Sx)


DEFINITENESS = ("positive definite", "positive semidefinite", "negative definite",
                "negative semidefinite", "indefinite", "zero")


def definiteness(Q, *, rtol: float = 1e-10) -> str:
    """Classify the quadratic form ``x^T Q x`` (A.3) from eigenvalues.

    For **symmetric** ``Q`` the form is positive definite iff every eigenvalue of ``Q``
    is positive.  For a non-symmetric ``Q`` that equivalence fails (see
    :func:`nonsymmetric_counterexample`); the form only sees ``Q_s`` (A.1)/(A.2), so
    this function classifies ``Q_s``, which is right for every real ``Q``.

    Parameters
    ----------
    Q : array_like, shape (n, n)
    rtol : float
        Eigenvalues with ``|lambda| <= rtol * max|lambda|`` count as zero.

    Returns
    -------
    str
        One of :data:`DEFINITENESS`.
    """
    Q = as_matrix("Q", Q, square=True)
    rtol = check_scalar("rtol", rtol, low=0.0)
    Qs, _ = sym_antisym(Q)
    lam = np.linalg.eigvalsh(Qs)
    scale = float(np.max(np.abs(lam)))
    if scale == 0.0:
        return "zero"
    pos = lam > rtol * scale
    neg = lam < -rtol * scale
    if pos.all():
        return "positive definite"
    if neg.all():
        return "negative definite"
    if not neg.any():
        return "positive semidefinite"
    if not pos.any():
        return "negative semidefinite"
    return "indefinite"


def nonsymmetric_counterexample():
    """A non-symmetric ``Q`` whose eigenvalues are all positive but whose form is not.

    ``Q = [[1, 4], [0, 1]]`` has the double eigenvalue 1, yet ``x = (1, -1)`` gives
    ``x^T Q x = 1 - 4 + 1 = -2``.  This is why A.3's "positive definite iff all
    eigenvalues are positive" needs ``Q`` symmetric (or must be read for ``Q_s``).

    Returns
    -------
    dict
        ``Q``, ``eigenvalues`` of ``Q``, ``x``, ``form`` (``x^T Q x``),
        ``eigenvalues_Qs`` and :func:`definiteness` of ``Q``.
    """
    Q = np.array([[1.0, 4.0], [0.0, 1.0]])
    x = np.array([1.0, -1.0])
    Qs, _ = sym_antisym(Q)
    return {"Q": Q, "eigenvalues": np.linalg.eigvals(Q), "x": x,
            "form": quadratic_form(x, Q), "eigenvalues_Qs": np.linalg.eigvalsh(Qs),
            "class": definiteness(Q)}


def matrix_inversion_lemma(A, U, C, V) -> np.ndarray:
    """``(A + U C V)^-1`` by the matrix inversion lemma (A.1).

    ``(A + UCV)^-1 = A^-1 - A^-1 U (C^-1 + V A^-1 U)^-1 V A^-1``.

    Conditions (left implicit in the seed): ``A`` (n x n) and ``C`` (k x k) nonsingular,
    ``U`` n x k, ``V`` k x n; then ``A + UCV`` is nonsingular iff
    ``C^-1 + V A^-1 U`` is.  Only k x k systems are solved besides ``A``, which is the
    point of the lemma when ``k << n`` (the Kalman gain form of chapter 10 uses it).
    """
    A = check_nonsingular("A", A)
    C = check_nonsingular("C", C)
    n, k = A.shape[0], C.shape[0]
    U = as_matrix("U", U, shape=(n, k))
    V = as_matrix("V", V, shape=(k, n))
    AinvU = np.linalg.solve(A, U)
    VAinv = np.linalg.solve(A.T, V.T).T
    inner = check_nonsingular("C^-1 + V A^-1 U", np.linalg.inv(C) + V @ AinvU)
    return np.linalg.inv(A) - AinvU @ np.linalg.solve(inner, VAinv)


def block_diag_det(blocks) -> float:
    """``|diag(..., A_ii, ...)| = prod_i |A_ii|`` (A.2); every block must be square."""
    blocks = [as_matrix(f"blocks[{i}]", B, square=True) for i, B in enumerate(blocks)]
    if not blocks:
        raise ValueError("blocks: must contain at least one matrix")
    return float(np.prod([np.linalg.det(B) for B in blocks]))


def block_diag_inv(blocks) -> np.ndarray:
    """``diag(..., A_ii, ...)^-1 = diag(..., A_ii^-1, ...)`` (A.2); blocks square, nonsingular."""
    blocks = [check_nonsingular(f"blocks[{i}]", B) for i, B in enumerate(blocks)]
    if not blocks:
        raise ValueError("blocks: must contain at least one matrix")
    return scipy.linalg.block_diag(*[np.linalg.inv(B) for B in blocks])


# ----------------------------------------------------------------------------------------
# Random test matrices
# ----------------------------------------------------------------------------------------


def _orthogonal(rng: np.random.Generator, n: int) -> np.ndarray:
    Q, R = np.linalg.qr(rng.standard_normal((n, n)))
    return Q * np.sign(np.diag(R))


#: The default condition number of :func:`random_matrix` and :func:`random_spd`; set for
#: the duration of one :func:`check_identity` call by its ``cond`` argument.
_COND = contextvars.ContextVar("matrix_algebra_cond", default=10.0)


def random_matrix(rng: np.random.Generator, m: int, n: int | None = None, *,
                  cond: float | None = None) -> np.ndarray:
    """A random ``m x n`` matrix ``U diag(s) V^T`` with singular values in ``[1, cond]``.

    Bounded conditioning keeps the residuals of the identities at rounding level for
    every seed, and bounds every eigenvalue of a square result: ``1 <= |lambda| <= cond``.
    ``cond=None`` uses the condition number of the running :func:`check_identity` (10
    outside it).  The random draws do not depend on ``cond``.
    """
    cond = _COND.get() if cond is None else cond
    if not isinstance(rng, np.random.Generator):
        raise ValueError("rng: must be a numpy.random.Generator (np.random.default_rng(seed))")
    n = m if n is None else n
    m = check_int("m", m, low=1)
    n = check_int("n", n, low=1)
    cond = check_scalar("cond", cond, low=1.0)
    k = min(m, n)
    s = np.exp(rng.uniform(0.0, np.log(cond), size=k))
    s[0], s[-1] = 1.0, cond  # attain the bounds exactly
    rng.shuffle(s)
    U = _orthogonal(rng, m)[:, :k]
    V = _orthogonal(rng, n)[:, :k]
    return (U * s) @ V.T


def random_spd(rng: np.random.Generator, n: int, *, cond: float | None = None) -> np.ndarray:
    """A random symmetric positive definite matrix with eigenvalues in ``[1, cond]``
    (``cond=None``: as in :func:`random_matrix`)."""
    cond = _COND.get() if cond is None else cond
    n = check_int("n", n, low=1)
    cond = check_scalar("cond", cond, low=1.0)
    Q = _orthogonal(rng, n)
    lam = np.exp(rng.uniform(0.0, np.log(cond), size=n))
    return (Q * lam) @ Q.T


# ----------------------------------------------------------------------------------------
# 2. The identities of A.1-A.4
# ----------------------------------------------------------------------------------------

#: Tolerance on the relative residual of an exact algebraic identity (matrices with
#: condition number <= 10, n <= 8: observed residuals are below 2e-12).
TOL_ALGEBRA = 1e-10
#: Tolerance for first derivatives by central differences (observed < 2e-9).
TOL_FD1 = 1e-7
#: Tolerance for second derivatives by central differences (observed < 3e-7).
TOL_FD2 = 1e-5


@dataclass(frozen=True)
class Identity:
    """One statement of Appendix A, evaluable on random data.

    Attributes
    ----------
    key : str
        Short unique name.
    section : str
        Seed section, ``"A.1"`` ... ``"A.4"``.
    statement : str
        The identity as printed (corrected where the seed is wrong; see ``note``).
    equations : tuple of str
        Seed equation labels it checks (most statements of A are unnumbered).
    tol : float
        Tolerance on the relative residual.
    sides : callable
        ``sides(rng, n) -> (lhs, rhs)``: both sides on random data of size ``n``.
    note : str
        Condition added to, or correction of, the seed's statement ("" if none).
    """

    key: str
    section: str
    statement: str
    equations: tuple[str, ...]
    tol: float
    sides: Callable[[np.random.Generator, int], tuple[np.ndarray, np.ndarray]]
    note: str = ""


@dataclass(frozen=True)
class IdentityResult:
    """Outcome of one identity: relative residual against its tolerance."""

    key: str
    section: str
    statement: str
    equations: tuple[str, ...]
    residual: float
    tol: float
    note: str

    @property
    def ok(self) -> bool:
        return bool(self.residual <= self.tol)


def relative_residual(lhs, rhs) -> float:
    """``||lhs - rhs|| / max(||lhs||, ||rhs||, 1)`` (Frobenius / 2-norm; complex allowed).

    Relative for large quantities, absolute below 1, so that an identity whose right
    side is zero (``x^T Q_a x = 0``) has a meaningful residual.
    """
    lhs = np.asarray(lhs)
    rhs = np.asarray(rhs)
    for name, side in (("lhs", lhs), ("rhs", rhs)):
        if side.dtype.kind not in "biufc":
            raise ValueError(f"{name}: must be numeric (real or complex), got dtype {side.dtype}")
    if lhs.shape != rhs.shape:
        raise ValueError(f"lhs: shape {lhs.shape} differs from rhs shape {rhs.shape}")
    if not (np.all(np.isfinite(lhs)) and np.all(np.isfinite(rhs))):
        raise ValueError("lhs, rhs: must be finite")
    # divide by the largest entry first: the norms of huge (finite) sides must not overflow
    m = max(float(np.max(np.abs(lhs), initial=0.0)), float(np.max(np.abs(rhs), initial=0.0)), 1.0)
    lhs, rhs = lhs / m, rhs / m
    scale = max(np.linalg.norm(lhs), np.linalg.norm(rhs), 1.0 / m)
    return float(np.linalg.norm(lhs - rhs) / scale)


def _det_transpose(rng, n):
    A = random_matrix(rng, n)
    return np.linalg.det(A), np.linalg.det(A.T)


def _det_product(rng, n):
    A, B = random_matrix(rng, n), random_matrix(rng, n)
    return np.linalg.det(A @ B), np.linalg.det(A) * np.linalg.det(B)


def _inverse_product(rng, n):
    A, B = random_matrix(rng, n), random_matrix(rng, n)
    return np.linalg.inv(A @ B), np.linalg.inv(B) @ np.linalg.inv(A)


def _transpose_product(rng, n):
    A, B = random_matrix(rng, n + 1, n), random_matrix(rng, n, n + 2)   # p x n, n x q
    return (A @ B).T, B.T @ A.T


def _trace_swap(rng, n):
    A, B = random_matrix(rng, n + 1, n), random_matrix(rng, n, n + 1)   # p x n, n x p
    return np.trace(A @ B), np.trace(B @ A)


def _trace_cyclic(rng, n):
    A, B, C = random_matrix(rng, n, n + 1), random_matrix(rng, n + 1, n + 2), random_matrix(rng, n + 2, n)
    return (np.array([np.trace(A @ B @ C), np.trace(B @ C @ A)]),
            np.array([np.trace(C @ A @ B), np.trace(C @ A @ B)]))


def _kron_definition(rng, n):
    A, B = random_matrix(rng, n, n + 1), random_matrix(rng, n + 1, n)
    return kron(A, B), kron_blocks(A, B)


def _kron_alt_definition(rng, n):
    A, B = random_matrix(rng, n, n + 1), random_matrix(rng, n + 1, n)
    return kron(A, B, convention="alt"), kron_blocks(A, B, convention="alt")


def _stacking(rng, n):
    A, B, C = random_matrix(rng, n, n + 1), random_matrix(rng, n + 1, n + 2), random_matrix(rng, n + 2, n)
    return vec(A @ B @ C), kron(C.T, A) @ vec(B)


def _stacking_alt(rng, n):
    A, B, C = random_matrix(rng, n, n + 1), random_matrix(rng, n + 1, n + 2), random_matrix(rng, n + 2, n)
    return vec(A @ B @ C), kron(A, C.T, convention="alt") @ vec(B)


def _det_kron(rng, n):
    m, p = n, n + 1           # different sizes, so swapped exponents would fail
    A, B = random_matrix(rng, m), random_matrix(rng, p)
    return np.linalg.det(kron(A, B)), np.linalg.det(A) ** p * np.linalg.det(B) ** m


def _eig_inverse(rng, n):
    A = random_matrix(rng, n)
    lam, V = np.linalg.eig(A)
    return np.linalg.inv(A) @ V, V / lam


def _eig_kron(rng, n):
    A, B = random_matrix(rng, n), random_matrix(rng, n + 1)
    lam, V = np.linalg.eig(A)
    mu, W = np.linalg.eig(B)
    X = np.column_stack([np.kron(V[:, i], W[:, j]) for i in range(n) for j in range(n + 1)])
    lm = np.array([lam[i] * mu[j] for i in range(n) for j in range(n + 1)])
    return kron(A, B) @ X, X * lm


def _inversion_lemma(rng, n):
    k = max(1, n // 2)
    A, C = random_matrix(rng, n), random_matrix(rng, k)
    U, V = random_matrix(rng, n, k), random_matrix(rng, k, n)
    M = A + U @ C @ V
    # A + UCV is built from well-conditioned factors but can itself be near-singular:
    # shift C until M is comfortably invertible (relative to the requested conditioning).
    limit = 1e5 * _COND.get()
    for _ in range(100):
        if np.linalg.cond(M) <= limit:
            break
        C = C + np.eye(k)  # pragma: no cover - rare
        M = A + U @ C @ V
    return matrix_inversion_lemma(A, U, C, V), np.linalg.inv(M)


def _block_sizes(n):
    sizes, left, s = [], n + 2, 1
    while left > 0:
        sizes.append(min(s, left))
        left -= sizes[-1]
        s += 1
    return sizes


def _block_det(rng, n):
    blocks = [random_matrix(rng, s) for s in _block_sizes(n)]
    return np.linalg.det(scipy.linalg.block_diag(*blocks)), block_diag_det(blocks)


def _block_inv(rng, n):
    blocks = [random_matrix(rng, s) for s in _block_sizes(n)]
    return np.linalg.inv(scipy.linalg.block_diag(*blocks)), block_diag_inv(blocks)


def _weighted_norm(rng, n):
    S, x = random_matrix(rng, n), rng.standard_normal(n)
    P = S.T @ S
    return np.array([weighted_norm_sq(x, S), weighted_norm_sq(x, S)]), np.array([x @ P @ x, x @ P.T @ x])


def _split(rng, n):
    Q = rng.standard_normal((n, n))
    Qs, Qa = sym_antisym(Q)
    return np.concatenate([(Qs + Qa).ravel(), Qs.ravel(), Qa.ravel()]), \
        np.concatenate([Q.ravel(), Qs.T.ravel(), -Qa.T.ravel()])


def _form_symmetric_part(rng, n):
    Q, x = rng.standard_normal((n, n)), rng.standard_normal(n)
    Qs, Qa = sym_antisym(Q)
    return np.array([quadratic_form(x, Q), quadratic_form(x, Qa)]), np.array([quadratic_form(x, Qs), 0.0])


def _definite_eigen(rng, n):
    # Symmetric Q: x^T Q x / x^T x ranges over [lambda_min, lambda_max] and reaches both at
    # eigenvectors, so "Q > 0 iff all lambda_i > 0".  Residual: extremes of the Rayleigh
    # quotient on 2000 random directions and on the eigenvectors versus the eigenvalues.
    lam = np.sort(rng.uniform(-2.0, 2.0, size=n))
    Q0 = _orthogonal(rng, n)
    Q = (Q0 * lam) @ Q0.T
    X = rng.standard_normal((n, 2000))
    rq = np.einsum("ij,ij->j", X, Q @ X) / np.einsum("ij,ij->j", X, X)
    w, E = np.linalg.eigh(Q)
    at_eig = np.einsum("ij,ij->j", E, Q @ E)
    inside = float(np.all((rq >= lam[0] - 1e-12) & (rq <= lam[-1] + 1e-12)))
    return np.array([at_eig[0], at_eig[-1], inside]), np.array([lam[0], lam[-1], 1.0])


def _smooth_scalar(A, y):
    """A smooth non-polynomial test function s(x) = sin(y^T x) + x^T A x / 2 + exp(x_1)/10."""
    return lambda x: np.sin(y @ x) + 0.5 * x @ A @ x + 0.1 * np.exp(x[0])


def _smooth_scalar_grad(A, y):
    return lambda x: np.cos(y @ x) * y + 0.5 * (A + A.T) @ x + 0.1 * np.exp(x[0]) * np.eye(x.size)[0]


def _gradient_form(rng, n):
    A, y, x = rng.standard_normal((n, n)), rng.standard_normal(n), rng.standard_normal(n)
    s, grad = _smooth_scalar(A, y), _smooth_scalar_grad(A, y)
    return numdiff.gradient(s, x), grad(x)


def _differential(rng, n):
    # ds = (grad s)^T dx: the directional derivative along dx equals grad^T dx.
    A, y, x, dx = (rng.standard_normal((n, n)), rng.standard_normal(n),
                   rng.standard_normal(n), rng.standard_normal(n))
    s, grad = _smooth_scalar(A, y), _smooth_scalar_grad(A, y)
    return numdiff.time_derivative(lambda t: s(x + t * dx), 0.0), grad(x) @ dx


def _differential_two(rng, n):
    # s(x, y) = x^T M y + sin(sum x) ; ds = (ds/dx)^T dx + (ds/dy)^T dy.
    M = rng.standard_normal((n, n + 1))
    x, y, dx, dy = (rng.standard_normal(n), rng.standard_normal(n + 1),
                    rng.standard_normal(n), rng.standard_normal(n + 1))
    s = lambda x, y: x @ M @ y + np.sin(np.sum(x))  # noqa: E731
    sx = M @ y + np.cos(np.sum(x))
    sy = M.T @ x
    return numdiff.time_derivative(lambda t: s(x + t * dx, y + t * dy), 0.0), sx @ dx + sy @ dy


def _hessian_definition(rng, n):
    A, y, x = rng.standard_normal((n, n)), rng.standard_normal(n), rng.standard_normal(n)
    s = _smooth_scalar(A, y)
    exact = -np.sin(y @ x) * np.outer(y, y) + 0.5 * (A + A.T)
    exact[0, 0] += 0.1 * np.exp(x[0])
    return numdiff.hessian(s, x), exact


def _nonlinear_f(M):
    return lambda x: np.tanh(M @ x) + x[0] * x[-1]


def _nonlinear_f_jac(M):
    def jac(x):
        J = (1 - np.tanh(M @ x) ** 2)[:, None] * M
        J[:, 0] += x[-1]
        J[:, -1] += x[0]
        return J
    return jac


def _jacobian_definition(rng, n):
    M, x = rng.standard_normal((n + 1, n)), rng.standard_normal(n)   # f: R^n -> R^(n+1)
    return numdiff.jacobian(_nonlinear_f(M), x), _nonlinear_f_jac(M)(x)


def _inverse_derivative(rng, n):
    A0, A1, A2 = random_matrix(rng, n), rng.standard_normal((n, n)) / n, rng.standard_normal((n, n)) / n
    A = lambda t: A0 + t * A1 + t**2 * A2  # noqa: E731
    t = 0.1
    Adot = A1 + 2 * t * A2
    Ainv = np.linalg.inv(A(t))
    return numdiff.time_derivative(lambda s: np.linalg.inv(A(s)), t), -Ainv @ Adot @ Ainv


def _grad_linear(rng, n):
    y, x = rng.standard_normal(n), rng.standard_normal(n)
    return np.concatenate([numdiff.gradient(lambda x: y @ x, x), numdiff.gradient(lambda x: x @ y, x)]), \
        np.concatenate([y, y])


def _jac_linear(rng, n):
    A, x = rng.standard_normal((n + 1, n)), rng.standard_normal(n)
    return numdiff.jacobian(lambda x: A @ x, x), A


def _grad_bilinear(rng, n):
    A, y, x = rng.standard_normal((n + 1, n)), rng.standard_normal(n + 1), rng.standard_normal(n)
    return np.concatenate([numdiff.gradient(lambda x: y @ A @ x, x), numdiff.gradient(lambda x: x @ A.T @ y, x)]), \
        np.concatenate([A.T @ y, A.T @ y])


def _grad_y_f(rng, n):
    M, y, x = rng.standard_normal((n + 1, n)), rng.standard_normal(n + 1), rng.standard_normal(n)
    f, J = _nonlinear_f(M), _nonlinear_f_jac(M)
    return numdiff.gradient(lambda x: y @ f(x), x), J(x).T @ y


def _grad_quadratic(rng, n):
    A, x = rng.standard_normal((n, n)), rng.standard_normal(n)
    return numdiff.gradient(lambda x: x @ A @ x, x), A @ x + A.T @ x


def _hess_quadratic(rng, n):
    A, x = rng.standard_normal((n, n)), rng.standard_normal(n)
    return numdiff.hessian(lambda x: x @ A @ x, x), A + A.T


def _grad_quadratic_sym(rng, n):
    Q, x, y = random_spd(rng, n), rng.standard_normal(n), rng.standard_normal(n)
    return (np.concatenate([numdiff.gradient(lambda x: x @ Q @ x, x),
                            numdiff.gradient(lambda x: (x - y) @ Q @ (x - y), x)]),
            np.concatenate([2 * Q @ x, 2 * Q @ (x - y)]))


def _hess_quadratic_sym(rng, n):
    Q, x, y = random_spd(rng, n), rng.standard_normal(n), rng.standard_normal(n)
    return (np.concatenate([numdiff.hessian(lambda x: x @ Q @ x, x).ravel(),
                            numdiff.hessian(lambda x: (x - y) @ Q @ (x - y), x).ravel()]),
            np.concatenate([2 * Q.ravel(), 2 * Q.ravel()]))


def _grad_inner_product(rng, n):
    M, N, x = rng.standard_normal((n + 1, n)), rng.standard_normal((n + 1, n)), rng.standard_normal(n)
    f, Jf = _nonlinear_f(M), _nonlinear_f_jac(M)
    g, Jg = (lambda x: np.sin(N @ x)), (lambda x: np.cos(N @ x)[:, None] * N)
    return numdiff.gradient(lambda x: f(x) @ g(x), x), Jf(x).T @ g(x) + Jg(x).T @ f(x)


def _I(key, section, statement, tol, sides, equations=(), note=""):
    return Identity(key, section, statement, tuple(equations), tol, sides, note)


#: Every statement of Appendix A, in the seed's order.
IDENTITIES: tuple[Identity, ...] = (
    _I("det_transpose", "A.1", "|A| = |A^T|", TOL_ALGEBRA, _det_transpose),
    _I("det_product", "A.1", "|AB| = |A||B|", TOL_ALGEBRA, _det_product),
    _I("inverse_product", "A.1", "(AB)^-1 = B^-1 A^-1", TOL_ALGEBRA, _inverse_product),
    _I("transpose_product", "A.1", "(AB)^T = B^T A^T  (A: p x n, B: n x q)", TOL_ALGEBRA, _transpose_product),
    _I("trace_swap", "A.1", "tr(AB) = tr(BA)  (A: p x n, B: n x p)", TOL_ALGEBRA, _trace_swap),
    _I("trace_cyclic", "A.1", "tr(ABC) = tr(BCA) = tr(CAB)", TOL_ALGEBRA, _trace_cyclic),
    _I("kron_definition", "A.1", "A (x) B = [a_ij B]  (= numpy.kron(A, B))", TOL_ALGEBRA, _kron_definition),
    _I("kron_alt_definition", "A.1", "alt. convention [A b_ij] = numpy.kron(B, A)", TOL_ALGEBRA,
       _kron_alt_definition),
    _I("stacking", "A.1", "s(ABC) = (C^T (x) A) s(B)", TOL_ALGEBRA, _stacking,
       note="seed prints s(C^T (x) A) s(B): the outer s() is a typo (ERRATA A-1)"),
    _I("stacking_alt", "A.1", "s(ABC) = (A (x)' C^T) s(B) in the alt. convention", TOL_ALGEBRA, _stacking_alt),
    _I("det_kron", "A.1", "|A (x) B| = |A|^p |B|^m  (A: m x m, B: p x p)", TOL_ALGEBRA, _det_kron,
       note="needs square A and B; the seed writes m x n and p x q (ERRATA A-2)"),
    _I("eig_inverse", "A.1", "A v = lambda v  =>  A^-1 v = lambda^-1 v", TOL_ALGEBRA, _eig_inverse),
    _I("eig_kron", "A.1", "(A (x) B)(v_i (x) w_j) = lambda_i mu_j (v_i (x) w_j), all i, j", TOL_ALGEBRA,
       _eig_kron, note="all pairs (i, j), not only i = j as the seed's subscripts suggest (ERRATA A-3)"),
    _I("inversion_lemma", "A.1", "(A + UCV)^-1 = A^-1 - A^-1 U (C^-1 + V A^-1 U)^-1 V A^-1",
       TOL_ALGEBRA, _inversion_lemma, note="needs A, C and C^-1 + V A^-1 U nonsingular (ERRATA A-4)"),
    _I("block_det", "A.2", "|diag(A_ii)| = prod |A_ii|  (square blocks)", TOL_ALGEBRA, _block_det),
    _I("block_inv", "A.2", "diag(A_ii)^-1 = diag(A_ii^-1)", TOL_ALGEBRA, _block_inv),
    _I("weighted_norm", "A.3", "||x||_P^2 = ||Sx||^2 = x^T P x,  P = S^T S", TOL_ALGEBRA, _weighted_norm),
    _I("split", "A.3", "Q = Q_s + Q_a, Q_s^T = Q_s, Q_a^T = -Q_a", TOL_ALGEBRA, _split, equations=("A.2",)),
    _I("form_symmetric_part", "A.3", "x^T Q x = x^T Q_s x and x^T Q_a x = 0", TOL_ALGEBRA,
       _form_symmetric_part, equations=("A.1", "A.2")),
    _I("definite_eigen", "A.3", "Q = Q^T: min/max of x^T Q x / x^T x = lambda_min/max", TOL_ALGEBRA,
       _definite_eigen, note="holds for symmetric Q only (ERRATA A-5)"),
    _I("gradient_form", "A.4", "ds/dx = grad s = [ds/dx_i] (column)", TOL_FD1, _gradient_form, equations=("A.3",)),
    _I("differential", "A.4", "ds = (grad s)^T dx", TOL_FD1, _differential, equations=("A.3",)),
    _I("differential_two", "A.4", "ds = (ds/dx)^T dx + (ds/dy)^T dy", TOL_FD1, _differential_two),
    _I("hessian_definition", "A.4", "d^2 s/dx^2 = [d^2 s / dx_i dx_j]", TOL_FD2, _hessian_definition),
    _I("jacobian_definition", "A.4", "df/dx = [df_i/dx_j]  (m x n)", TOL_FD1, _jacobian_definition),
    _I("inverse_derivative", "A.4", "d(A^-1)/dt = -A^-1 (dA/dt) A^-1", TOL_FD1, _inverse_derivative),
    _I("grad_linear", "A.4", "d(y^T x)/dx = d(x^T y)/dx = y", TOL_FD1, _grad_linear),
    _I("jac_linear", "A.4", "d(Ax)/dx = A  (Jacobian form)", TOL_FD1, _jac_linear),
    _I("grad_bilinear", "A.4", "d(y^T A x)/dx = d(x^T A^T y)/dx = A^T y", TOL_FD1, _grad_bilinear),
    _I("grad_y_f", "A.4", "d(y^T f(x))/dx = (df/dx)^T y", TOL_FD1, _grad_y_f),
    _I("grad_quadratic", "A.4", "d(x^T A x)/dx = Ax + A^T x", TOL_FD1, _grad_quadratic),
    _I("hess_quadratic", "A.4", "d^2(x^T A x)/dx^2 = A + A^T", TOL_FD2, _hess_quadratic),
    _I("grad_quadratic_sym", "A.4", "Q = Q^T: d(x^T Q x)/dx = 2Qx, d((x-y)^T Q (x-y))/dx = 2Q(x-y)",
       TOL_FD1, _grad_quadratic_sym),
    _I("hess_quadratic_sym", "A.4", "Q = Q^T: Hessians of both forms = 2Q", TOL_FD2, _hess_quadratic_sym),
    _I("grad_inner_product", "A.4", "d(f^T g)/dx = (df/dx)^T g + (dg/dx)^T f", TOL_FD1, _grad_inner_product),
)

_BY_KEY = {identity.key: identity for identity in IDENTITIES}
SECTIONS = ("A.1", "A.2", "A.3", "A.4")
N_MAX = 8


def check_identity(key: str, n: int = 4, seed: int = 0, *, cond: float = 10.0) -> IdentityResult:
    """Evaluate one identity of :data:`IDENTITIES` on random data of size ``n``.

    The data come from ``np.random.default_rng([seed, index])`` where ``index`` is the
    identity's position, so each identity's draw does not depend on the others.  The
    random matrices have condition number ``cond`` (>= 1; the tolerances are set for the
    default 10): the rounding error of an identity that inverts or solves grows like
    ``cond * eps``, so a large ``cond`` makes such identities fail their tolerance.
    """
    if key not in _BY_KEY:
        raise ValueError(f"key: unknown identity {key!r}; known: {', '.join(_BY_KEY)}")
    n = check_int("n", n, low=2, high=N_MAX)
    seed = check_int("seed", seed, low=0)
    cond = check_scalar("cond", cond, low=1.0)
    identity = _BY_KEY[key]
    index = IDENTITIES.index(identity)
    token = _COND.set(cond)
    try:
        with np.errstate(over="raise"):
            lhs, rhs = identity.sides(np.random.default_rng([seed, index]), n)
    except (ValueError, FloatingPointError) as err:
        # a factor numerically singular at this cond, or a determinant beyond the double range
        # (det(A kron B) at cond 1e8): the identity cannot be evaluated
        return IdentityResult(identity.key, identity.section, identity.statement, identity.equations,
                              float("inf"), identity.tol, f"not evaluable: {err}")
    finally:
        _COND.reset(token)
    return IdentityResult(identity.key, identity.section, identity.statement, identity.equations,
                          relative_residual(lhs, rhs), identity.tol, identity.note)


def identity_table(n: int = 4, seed: int = 0, *, sections=SECTIONS, cond: float = 10.0) -> list[IdentityResult]:
    """Residuals of every identity of the given sections, on matrices of size ``n``.

    Parameters
    ----------
    n : int
        Matrix size, ``2 <= n <= 8`` (rectangular factors use ``n + 1`` and ``n + 2``).
    seed : int
        Seed of the random data, ``>= 0``.
    sections : iterable of str
        Subset of ``("A.1", "A.2", "A.3", "A.4")``.
    cond : float
        Condition number of the random matrices (see :func:`check_identity`).
    """
    sections = tuple(sections)
    for s in sections:
        if s not in SECTIONS:
            raise ValueError(f"sections: {s!r} is not one of {SECTIONS}")
    return [check_identity(identity.key, n, seed, cond=cond) for identity in IDENTITIES if identity.section in sections]


def format_table(results, *, residuals: bool = True) -> str:
    """Plain-text table of identity results.

    With ``residuals=False`` only the verdict is printed, which is the same on every
    machine; use that form in ``# NBVAL_CHECK_OUTPUT`` cells, since rounding-level
    residuals depend on the BLAS and the processor.
    """
    results = [] if isinstance(results, (str, bytes)) else list(results)
    if not results or not all(isinstance(r, IdentityResult) for r in results):
        raise ValueError(f"results: must be a non-empty list of IdentityResult (from the check functions), "
                         f"got {results!r:.60}")
    lines = []
    width = max(len(r.statement) for r in results)
    head = f"{'sec':4} {'identity':{width}}  {'eq.':11}"
    head += f" {'residual':>9}  {'tol':>7}  ok" if residuals else f" {'tol':>7}  ok"
    lines.append(head)
    for r in results:
        eq = ",".join(f"({e})" for e in r.equations)
        line = f"{r.section:4} {r.statement:{width}}  {eq:11}"
        line += f" {r.residual:9.1e}  {r.tol:7.0e}  " if residuals else f" {r.tol:7.0e}  "
        lines.append(line + ("yes" if r.ok else "NO"))
    return "\n".join(lines)


def form_on_unit_circle(Q, num: int = 361):
    """``x^T Q x`` for ``x = (cos t, sin t)``, ``t`` in ``[0, 2 pi]``, for a 2 x 2 ``Q``.

    On the unit circle the form of a symmetric ``Q`` sweeps exactly the interval
    ``[lambda_min, lambda_max]``; for a non-symmetric one it sweeps the interval of
    ``Q_s``'s eigenvalues, which can contain negative values although ``Q``'s own
    eigenvalues are positive.

    Returns
    -------
    t, values : ndarray
    """
    Q = as_matrix("Q", Q, shape=(2, 2))
    num = check_int("num", num, low=3)
    t = np.linspace(0.0, 2 * np.pi, num)
    X = np.vstack([np.cos(t), np.sin(t)])
    return t, np.einsum("ij,ij->j", X, Q @ X)
