"""Central finite differences, the independent check of every derivative formula.

Used to verify the matrix-calculus identities of Appendix A.4 (gradient form (A.3),
Jacobian, Hessian, d(A^-1)/dt) and, in later chapters, the stationarity conditions of
the optimal-control derivations.  All functions use second-order central differences,
whose truncation error is O(h^2) and whose rounding error is O(eps/h) (O(eps/h^2) for
the Hessian); the default steps balance the two for functions with O(1) derivatives.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .validation import check_callable
from .validation import as_array, as_vector, check_scalar

#: Default step for first derivatives: eps**(1/3) is the optimum for central differences.
H_FIRST = float(np.finfo(float).eps ** (1 / 3))
#: Default step for second derivatives: eps**(1/4).
H_SECOND = float(np.finfo(float).eps ** (1 / 4))


def gradient(f: Callable[[np.ndarray], float], x, *, h: float = H_FIRST) -> np.ndarray:
    """Gradient of a scalar function in the seed's *gradient form*, eq. (A.3).

    Parameters
    ----------
    f : callable
        ``f(x) -> float`` for ``x`` of shape ``(n,)``.
    x : array_like, shape (n,)
        Point of evaluation.
    h : float
        Step, ``> 0``.

    Returns
    -------
    ndarray, shape (n,)
        ``[df/dx_1, ..., df/dx_n]`` -- a column vector; the Jacobian form ``J(s)`` of
        the seed is its transpose.
    """
    x = as_vector("x", x)
    h = check_scalar("h", h, low=0.0, low_open=True)
    g = np.empty_like(x)
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h
        g[i] = (float(f(x + e)) - float(f(x - e))) / (2 * h)
    return g


def jacobian(f: Callable[[np.ndarray], np.ndarray], x, *, h: float = H_FIRST) -> np.ndarray:
    """Jacobian ``[df_i/dx_j]`` of a vector function, shape ``(m, n)`` (seed, A.4)."""
    x = as_vector("x", x)
    h = check_scalar("h", h, low=0.0, low_open=True)
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h
        cols.append((np.atleast_1d(f(x + e)) - np.atleast_1d(f(x - e))) / (2 * h))
    return np.column_stack(cols)


def hessian(f: Callable[[np.ndarray], float], x, *, h: float = H_SECOND) -> np.ndarray:
    """Hessian ``[d^2 f / dx_i dx_j]`` of a scalar function by second central differences.

    The four-point formula is used off the diagonal and the three-point one on it; the
    result is symmetric by construction.
    """
    x = as_vector("x", x)
    h = check_scalar("h", h, low=0.0, low_open=True)
    n = x.size
    H = np.empty((n, n))
    f0 = float(f(x))
    eye = np.eye(n) * h
    for i in range(n):
        H[i, i] = (float(f(x + eye[i])) - 2 * f0 + float(f(x - eye[i]))) / h**2
        for j in range(i):
            d = (float(f(x + eye[i] + eye[j])) - float(f(x + eye[i] - eye[j]))
                 - float(f(x - eye[i] + eye[j])) + float(f(x - eye[i] - eye[j]))) / (4 * h**2)
            H[i, j] = H[j, i] = d
    return H


def time_derivative(F: Callable[[float], np.ndarray], t: float, *, h: float = H_FIRST) -> np.ndarray:
    """Derivative ``dF/dt`` of a scalar-, vector- or matrix-valued function of time."""
    t = check_scalar("t", t)
    h = check_scalar("h", h, low=0.0, low_open=True)
    return (np.asarray(F(t + h), dtype=float) - np.asarray(F(t - h), dtype=float)) / (2 * h)


def step_study(estimate: Callable[[float], np.ndarray], exact, steps) -> np.ndarray:
    """Error of a finite-difference estimate as a function of the step.

    Parameters
    ----------
    estimate : callable
        ``estimate(h)`` -> the finite-difference result for step ``h``.
    exact : array_like
        The exact value.
    steps : array_like
        Positive steps.

    Returns
    -------
    ndarray
        ``||estimate(h) - exact|| / max(||exact||, 1)`` for each step.  On a log-log plot
        the curve is V-shaped: truncation error ``~h^2`` on the right, rounding error
        ``~eps/h`` on the left, minimum near :data:`H_FIRST`.
    """
    check_callable("estimate", estimate, " as estimate(h)")
    exact = as_array("exact", exact)
    steps = as_vector("steps", steps)
    if np.any(steps <= 0):
        raise ValueError("steps: must all be > 0")
    scale = max(float(np.linalg.norm(exact)), 1.0)
    return np.array([np.linalg.norm(np.asarray(estimate(h)) - exact) / scale for h in steps])
