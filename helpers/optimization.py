"""Chapter 5.1, *Static Optimization*: quadratic surfaces, Lagrange multipliers and KKT.

Three layers, as in every chapter module:

1. **Algorithms** (pure functions):

   * :func:`quadratic_cost`, :func:`critical_point` -- the quadratic surface
     ``L(u) = 1/2 u^T Q u + S u`` of eqs. (5.3)/(5.4), its gradient ``L_u`` and Hessian
     ``L_uu`` (5.1), the critical point ``L_u = 0`` (5.2) and its classification
     (minimum / maximum / saddle / singular);
   * :func:`lagrange_quadratic` -- the closed form (5.15)/(5.16) of the equality-constrained
     example (5.12), with :func:`lagrange_kkt_system` solving the stationarity
     conditions (5.13)/(5.14) as one linear system, the independent check;
   * :func:`solve_eq_qp` and :func:`kkt_active_set` -- the seed's "trial and error" idea of
     5.1.3 made systematic: enumerate the active sets of the inequality constraints,
     solve each equality-constrained problem by Lagrange multipliers (5.10)/(5.11) and keep
     the candidate that satisfies the KKT conditions (5.18)-(5.22);
     :func:`kkt_residuals` measures each KKT condition separately;
     :func:`trial_and_error` is the seed's literal two-step recipe, which can fail.

2. **Figures**: :func:`surface_figure` (contours + surface of (5.3) with the critical
   point), :func:`lagrange_figure` (Figs. 5.1/5.2: contours, the constraint line and the
   parallel gradients at the optimum).

3. **Widget**: :func:`surface_view` (pure) and :func:`surface_widget` (sliders over the
   entries of Q and S).

Seed statements corrected here (see ``/tmp/errata/ch05.md`` / ``ERRATA.md``): the gradient
of ``S u`` is ``S^T`` (S is a row), the Hessian of (5.3) is the symmetric part of Q, the
sign of ``|L_uu|`` classifies only the 2 x 2 case, and an active constraint's multiplier is
*not* arbitrary: its sign is exactly the test that rejects a wrong active set.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from .validation import check_instance
from .validation import as_array, as_matrix, as_vector, check_definite, check_int, check_scalar

VERDICTS = ("minimum", "maximum", "saddle", "singular")

# ----------------------------------------------------------------------------------------
# 1a. Unconstrained quadratic surface (5.1)-(5.4)
# ----------------------------------------------------------------------------------------


def _quadratic_data(Q, S):
    Q = as_matrix("Q", Q, square=True)
    S = as_vector("S", S, size=Q.shape[0])
    return Q, S


def quadratic_cost(u, Q, S) -> np.ndarray:
    """``L(u) = 1/2 u^T Q u + S u``, eq. (5.3)/(5.4), for one point or a stack of points.

    Parameters
    ----------
    u : array_like, shape (m,) or (..., m)
        Point(s); the last axis is the vector.
    Q : array_like, shape (m, m)
        Weight matrix (any real square matrix; only its symmetric part matters).
    S : array_like, shape (m,)
        The row vector ``S`` of (5.3).

    Returns
    -------
    float or ndarray of shape (...)
    """
    Q, S = _quadratic_data(Q, S)
    u = np.asarray(u, dtype=float)
    if u.shape[-1:] != (Q.shape[0],):
        raise ValueError(f"u: last axis must have {Q.shape[0]} entries, got shape {u.shape}")
    val = 0.5 * np.einsum("...i,ij,...j->...", u, Q, u) + u @ S
    return float(val) if val.ndim == 0 else val


def quadratic_gradient(u, Q, S) -> np.ndarray:
    """``L_u`` of (5.1) for (5.3): ``Q_s u + S^T`` with ``Q_s = (Q + Q^T)/2``.

    The seed writes ``L_u = Q u + S``, which is right for symmetric ``Q`` once the row
    ``S`` is transposed.
    """
    Q, S = _quadratic_data(Q, S)
    u = as_vector("u", u, size=Q.shape[0])
    return 0.5 * (Q + Q.T) @ u + S


@dataclass
class CriticalPoint:
    """Result of :func:`critical_point`.

    Attributes
    ----------
    u_star : ndarray or None
        ``-Q_s^{-1} S^T``; ``None`` when ``Q_s`` is singular (no unique critical point).
    verdict : str
        One of :data:`VERDICTS`.
    L_uu : ndarray
        The Hessian ``Q_s``.
    eigenvalues : ndarray
        Eigenvalues of ``L_uu`` (ascending).
    L_star : float or None
        ``L(u_star)``.
    """

    u_star: np.ndarray | None
    verdict: str
    L_uu: np.ndarray
    eigenvalues: np.ndarray
    L_star: float | None


def classify_hessian(L_uu, *, rtol: float = 1e-9) -> str:
    """Classify a critical point from its symmetric Hessian ``L_uu`` (5.1)/(5.2).

    ``"minimum"`` if ``L_uu > 0``, ``"maximum"`` if ``L_uu < 0``, ``"saddle"`` if it has
    eigenvalues of both signs and none zero, ``"singular"`` if an eigenvalue is zero
    (relative to ``rtol * max|eig|``), where the second-order test says nothing.  For a
    2 x 2 matrix this is the seed's rule: ``|L_uu| < 0`` <=> saddle, ``|L_uu| = 0`` <=>
    singular.  For ``m > 2`` the sign of the determinant alone does not decide (three
    negative eigenvalues also give ``|L_uu| < 0``).
    """
    L_uu = as_matrix("L_uu", L_uu, square=True)
    eig = np.linalg.eigvalsh(0.5 * (L_uu + L_uu.T))
    scale = max(float(np.max(np.abs(eig))), np.finfo(float).tiny)
    tol = rtol * scale
    if np.any(np.abs(eig) <= tol):
        return "singular"
    if eig[0] > 0:
        return "minimum"
    if eig[-1] < 0:
        return "maximum"
    return "saddle"


def critical_point(Q, S, *, rtol: float = 1e-9) -> CriticalPoint:
    """Critical point ``L_u = 0`` of (5.3) and its classification.

    ``u* = -Q_s^{-1} S^T`` where ``Q_s = (Q + Q^T)/2`` is the Hessian ``L_uu``.  The seed's
    ``u* = -Q^{-1} S`` agrees for symmetric ``Q``; for a non-symmetric ``Q`` only ``Q_s``
    enters ``L`` (A.1/A.2), so ``Q^{-1}`` would give a point where ``L_u != 0``.
    """
    Q, S = _quadratic_data(Q, S)
    Qs = 0.5 * (Q + Q.T)
    verdict = classify_hessian(Qs, rtol=rtol)
    eig = np.linalg.eigvalsh(Qs)
    if verdict == "singular":
        return CriticalPoint(None, verdict, Qs, eig, None)
    u_star = -np.linalg.solve(Qs, S)
    return CriticalPoint(u_star, verdict, Qs, eig, quadratic_cost(u_star, Q, S))


# ----------------------------------------------------------------------------------------
# 1b. Equality constraint: the Lagrange example (5.12)-(5.16)
# ----------------------------------------------------------------------------------------


@dataclass
class LagrangeSolution:
    """``x``, ``u``, ``lambda`` and the optimal cost of the example (5.12)."""

    x: np.ndarray
    u: np.ndarray
    lam: np.ndarray
    L_star: float
    L_uu: np.ndarray


def lagrange_data(Q, R, B, c):
    """Validated data of the Lagrange example (5.12): Q (n x n), R (m x m), B (n x m), c (n)."""
    Q = check_definite("Q", Q)
    R = check_definite("R", R)
    n, m = Q.shape[0], R.shape[0]
    B = as_matrix("B", B, shape=(n, m))
    c = as_vector("c", c, size=n)
    return Q, R, B, c


def lagrange_cost(x, u, Q, R) -> float:
    """``L(x, u) = 1/2 x^T Q x + 1/2 u^T R u`` of (5.12)."""
    x, u = as_array("x", x), as_array("u", u)
    Q, R = as_array("Q", Q), as_array("R", R)
    return float(0.5 * x @ Q @ x + 0.5 * u @ R @ u)


def lagrange_quadratic(Q, R, B, c) -> LagrangeSolution:
    """Closed-form solution of (5.12): minimize ``1/2 x^T Q x + 1/2 u^T R u`` s.t. ``x + B u + c = 0``.

    The seed's formulas, each checked in the tests:

    * (5.15) ``u = -(R + B^T Q B)^{-1} B^T Q c``
    * (5.16) ``x = -(I - B (R + B^T Q B)^{-1} B^T Q) c``
    * ``lambda = (Q^{-1} + B R^{-1} B^T)^{-1} c`` (= ``-Q x`` by (5.14); the matrix
      inversion lemma makes the two equal)
    * ``L_uu = R + B^T Q B`` and ``L* = 1/2 c^T lambda``.

    Parameters
    ----------
    Q : (n, n) symmetric positive definite
    R : (m, m) symmetric positive definite
    B : (n, m)
    c : (n,)
    """
    Q, R, B, c = lagrange_data(Q, R, B, c)
    L_uu = R + B.T @ Q @ B
    u = -np.linalg.solve(L_uu, B.T @ Q @ c)
    x = -(c - B @ np.linalg.solve(L_uu, B.T @ Q @ c))
    lam = np.linalg.solve(np.linalg.inv(Q) + B @ np.linalg.solve(R, B.T), c)
    return LagrangeSolution(x, u, lam, 0.5 * float(c @ lam), L_uu)


def lagrange_kkt_system(Q, R, B, c):
    """Solve the necessary conditions (5.13), (5.14) and ``R u + B^T lambda = 0`` as one system.

    Unknowns ``z = [x; u; lambda]``::

        [ Q   0   I  ] [x]     [ 0 ]
        [ 0   R   B^T] [u]  =  [ 0 ]
        [ I   B   0  ] [lam]   [-c ]

    This does not use (5.15)/(5.16); it is the independent check of them.

    Returns
    -------
    x, u, lam : ndarray
    """
    Q, R, B, c = lagrange_data(Q, R, B, c)
    n, m = B.shape
    K = np.block([[Q, np.zeros((n, m)), np.eye(n)],
                  [np.zeros((m, n)), R, B.T],
                  [np.eye(n), B, np.zeros((n, n))]])
    rhs = np.concatenate([np.zeros(n + m), -c])
    z = np.linalg.solve(K, rhs)
    return z[:n], z[n:n + m], z[n + m:]


def _check_qp(qp) -> "QP":
    check_instance("qp", qp, QP, "a QP (helpers.optimization.QP)")
    return qp


def gradients_at(x, u, Q, R, B):
    """Gradient of ``L`` and of each constraint row of ``f = x + B u + c`` w.r.t. ``w = [x; u]``.

    Returns
    -------
    L_w : ndarray, shape (n + m,)
    f_w : ndarray, shape (n, n + m)
        ``[I  B]`` -- the Jacobian of the constraint, rows are the constraint gradients.
    """
    x, u = as_array("x", x), as_array("u", u)
    Q, R, B = as_array("Q", Q), as_array("R", R), as_array("B", B)
    L_w = np.concatenate([Q @ x, R @ u])
    f_w = np.hstack([np.eye(len(x)), B])
    return L_w, f_w


# ----------------------------------------------------------------------------------------
# 1c. Equality and inequality constraints: KKT (5.17)-(5.22)
# ----------------------------------------------------------------------------------------


@dataclass
class QP:
    """``minimize 1/2 u^T H u + h^T u  s.t.  F u = f,  G u <= g`` -- (5.17) with linear f, g.

    The seed's ``f(u) = 0`` is ``F u - f = 0`` and ``g(u) <= 0`` is ``G u - g <= 0``.
    """

    H: np.ndarray
    h: np.ndarray
    F: np.ndarray
    f: np.ndarray
    G: np.ndarray
    g: np.ndarray

    @classmethod
    def make(cls, H, h, F=None, f=None, G=None, g=None) -> "QP":
        """Validate and build a QP; ``H`` must be symmetric positive definite (convex problem)."""
        H = check_definite("H", H)
        m = H.shape[0]
        h = as_vector("h", h, size=m)
        if F is None:
            F, f = np.zeros((0, m)), np.zeros(0)
        else:
            F = as_matrix("F", F, shape=(None, m))
            f = as_vector("f", f, size=F.shape[0])
            if F.shape[0] >= m:
                raise ValueError(f"F: needs fewer rows than unknowns (p < m = {m}), got {F.shape[0]}")
        if G is None:
            G, g = np.zeros((0, m)), np.zeros(0)
        else:
            G = as_matrix("G", G, shape=(None, m))
            g = as_vector("g", g, size=G.shape[0])
        return cls(H, h, F, f, G, g)

    def cost(self, u) -> float:
        u = np.asarray(u, float)
        return float(0.5 * u @ self.H @ u + self.h @ u)


@dataclass
class KKTPoint:
    """A KKT point: ``u``, multipliers ``alpha`` (equalities) and ``beta`` (inequalities)."""

    u: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    active: tuple
    cost: float
    candidates: list = field(default_factory=list)


def solve_eq_qp(qp: QP, active=()):
    """Lagrange solution (5.10)/(5.11) with the equalities and the ``active`` inequalities as equalities.

    Returns
    -------
    u, alpha, beta_active : ndarray, or ``None`` if the constraint rows are linearly dependent.
    """
    _check_qp(qp)
    active = tuple(active)
    A = np.vstack([qp.F, qp.G[list(active)]]) if active else qp.F
    b = np.concatenate([qp.f, qp.g[list(active)]]) if active else qp.f
    m, r = qp.H.shape[0], A.shape[0]
    if r and np.linalg.matrix_rank(A) < r:
        return None
    K = np.block([[qp.H, A.T], [A, np.zeros((r, r))]])
    z = np.linalg.solve(K, np.concatenate([-qp.h, b]))
    p = qp.F.shape[0]
    return z[:m], z[m:m + p], z[m + p:]


def kkt_residuals(qp: QP, u, alpha, beta) -> dict:
    """The KKT conditions (5.18)-(5.22), each as a non-negative violation (0 = satisfied).

    * ``stationarity`` (5.18): ``max|H u + h + F^T alpha + G^T beta|``
    * ``equality`` (5.19): ``max|F u - f|``
    * ``complementarity`` (5.20): ``max|beta_i g_i(u)|``
    * ``primal`` (5.21): ``max(0, max g_i(u))``
    * ``dual`` (5.22): ``max(0, -min beta_i)``
    """
    u = as_vector("u", u, size=_check_qp(qp).H.shape[0])
    alpha = as_array("alpha", alpha).reshape(-1)
    beta = as_array("beta", beta).reshape(-1)
    grad = qp.H @ u + qp.h + qp.F.T @ alpha + qp.G.T @ beta
    gval = qp.G @ u - qp.g
    amax = lambda v: float(np.max(np.abs(v))) if v.size else 0.0  # noqa: E731
    return {
        "stationarity": amax(grad),
        "equality": amax(qp.F @ u - qp.f),
        "complementarity": amax(beta * gval),
        "primal": max(0.0, float(np.max(gval))) if gval.size else 0.0,
        "dual": max(0.0, float(-np.min(beta))) if beta.size else 0.0,
    }


def kkt_active_set(qp: QP, *, tol: float = 1e-9) -> KKTPoint:
    """Solve a convex QP by enumerating active sets -- the seed's "trial and error", done fully.

    For every subset ``W`` of the ``q`` inequality constraints (smallest first) solve the
    equality-constrained problem with ``g_i(u) = 0`` for ``i in W`` by Lagrange
    multipliers, set ``beta_i = 0`` for ``i not in W`` and accept the candidate if it is
    primal feasible (5.21) and dual feasible (5.22); (5.18)-(5.20) hold by construction.
    For ``H > 0`` the KKT point is unique and is the global minimum.  Cost: ``2^q`` small
    linear solves, fine for the handful of constraints of a textbook example.

    Returns
    -------
    KKTPoint
        ``candidates`` lists ``(active set, u, beta, verdict)`` for every subset tried,
        which is what the notebook tabulates.

    Raises
    ------
    ValueError
        If no subset gives a KKT point (the constraints are infeasible).
    """
    q = _check_qp(qp).G.shape[0]
    if q > 12:
        raise ValueError(f"G: active-set enumeration is for small examples (q <= 12), got q = {q}")
    candidates = []
    best = None
    for size in range(q + 1):
        for W in itertools.combinations(range(q), size):
            sol = solve_eq_qp(qp, W)
            if sol is None:
                candidates.append((W, None, None, "dependent constraints"))
                continue
            u, alpha, bW = sol
            beta = np.zeros(q)
            beta[list(W)] = bW
            gval = qp.G @ u - qp.g
            scale = tol * max(1.0, float(np.max(np.abs(qp.g))) if q else 1.0)
            primal = bool(np.all(gval <= scale)) if q else True
            dual = bool(np.all(beta >= -tol * max(1.0, float(np.max(np.abs(beta))) if q else 1.0)))
            verdict = "KKT point" if primal and dual else (
                "violates g(u) <= 0" if not primal else "negative multiplier")
            candidates.append((W, u, beta, verdict))
            if primal and dual and best is None:
                best = KKTPoint(u, alpha, beta, W, qp.cost(u))
    if best is None:
        raise ValueError("G: no active set satisfies the KKT conditions; the constraints are infeasible")
    best.candidates = candidates
    return best


def trial_and_error(qp: QP):
    """The seed's literal recipe of 5.1.3: ignore the inequalities; if the result violates them,
    make *all* inequalities equalities.

    Returns ``(u, which)`` with ``which`` in ``{"unconstrained", "all active"}``, or
    ``(None, "all active: dependent")``.  With more than one inequality this can return a
    point that is feasible but not optimal, or infeasible; :func:`kkt_active_set` is the
    correct generalisation.
    """
    u, _, _ = solve_eq_qp(_check_qp(qp), ())
    if qp.G.shape[0] == 0 or np.all(qp.G @ u - qp.g <= 1e-12):
        return u, "unconstrained"
    sol = solve_eq_qp(qp, tuple(range(qp.G.shape[0])))
    if sol is None:
        return None, "all active: dependent"
    return sol[0], "all active"


def grid_2d(center, half_width: float, num: int):
    """A ``num x num`` meshgrid of the square of half width ``half_width`` around ``center``."""
    center = as_vector("center", center, size=2)
    half_width = check_scalar("half_width", half_width, low=0.0)
    num = check_int("num", num, low=1)
    t1 = np.linspace(center[0] - half_width, center[0] + half_width, num)
    t2 = np.linspace(center[1] - half_width, center[1] + half_width, num)
    U1, U2 = np.meshgrid(t1, t2)
    return U1, U2
