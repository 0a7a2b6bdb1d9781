"""Chapter 5.2-5.8: discrete and continuous LQR, its properties, tracking, LQG, H2 and H-infinity.

Layers:

1. **Checks**: :func:`check_system`, :func:`check_weights`, :func:`is_stabilizable`,
   :func:`is_detectable` (the PBH tests of :mod:`helpers.state_space`, imported),
   :func:`unobservable_boundary_modes`.  The infinite-horizon solvers (:func:`dare`, :func:`dlqr`,
   :func:`care`, :func:`lqr`) solve the *stabilizing* LQR -- minimise
   ``J = 1/2 sum (x^T Q x + u^T R u)`` (or the integral) over the inputs that drive ``x`` to 0 --
   and refuse, with a ``ValueError`` naming the cause, exactly the cases where that problem has no
   solution: a non-square ``A``, a ``B`` of the wrong height, a non-symmetric or indefinite
   ``Q``/``S``, an ``R`` that is not positive definite, a non-stabilizable ``(A, B)`` (no input
   drives ``x`` to 0) and a mode of ``A`` *on* the unit circle (imaginary axis) that ``Q`` does not
   see (then the infimum over stabilizing inputs is not attained and the Riccati equation has no
   stabilizing solution; python-control returns ``K = 0`` for ``Q = 0`` on a double integrator).
   A non-detectable ``(A, Q^{1/2})`` with its unseen modes off the circle is *not* refused: the
   stabilizing solution exists (``x+ = 2x + u``, ``Q = 0``: ``S = 3``, ``K = 1.5``); detectability
   is what makes it also the unconstrained optimum, the unique PSD solution and the limit of the
   recursion (5.25) from ``S_N = 0``.
2. **Discrete LQR** (5.2): the Riccati recursion (5.25)/(5.26) (:func:`dlqr_finite`), the
   Hamiltonian/costate two-point boundary-value problem of 5.2.2 (:func:`costate_solution`),
   simulation and cost (:func:`simulate`, :func:`lqr_cost`), the DARE by the structured
   doubling algorithm (:func:`dare`, the *correct* form of (5.27), which lacks ``+ Q``),
   the static gain (5.28) (:func:`dlqr`).
3. **Continuous LQR** (5.3): the Riccati ODE (5.30) integrated backward with ``solve_ivp``
   (:func:`riccati_ode`), the gain (5.31), the CARE (5.32) by the ordered Schur form of the
   Hamiltonian (:func:`care`, :func:`lqr`), zero-order-hold sampling (:func:`c2d`).
4. **Properties, tracking, LQG, H2/H-infinity** (the seed's empty 5.4-5.8):
   :func:`loop_frequency_response`, :func:`gain_interval`, :func:`phase_margin`;
   :func:`feedforward_gain`, :func:`integral_lqr`, :func:`tracking_finite`;
   :func:`kalman_predictor`, :func:`lqg_closed_loop`, :func:`lqg_input_loop`; :func:`h2_norm`,
   :func:`hinf_norm_sweep`, :func:`hinf_state_feedback`, :func:`hinf_gamma_bisection`.
5. **Figures and widgets**: :func:`gains_figure`, :func:`dlqr_view`/:func:`dlqr_widget`,
   :func:`clqr_view`/:func:`clqr_widget` (log sliders for diagonal Q and R).

Conventions: ``u = -K x`` everywhere (the seed's sign; chapter 6 writes ``u = K x``), cost
with the seed's factor 1/2, ``S`` is the Riccati matrix (python-control calls it ``S`` in
``lqr`` and ``X`` in ``care``/``dare``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.integrate
import scipy.linalg

# Zero-order-hold sampling ``A_d = e^{A h}``, ``B_d = int_0^h e^{A s} ds B``: the project's one
# implementation lives with the rest of sampling (chapter 4).
from .sampled_data import zoh as c2d
# the PBH tests live in the chapter-2 module; re-exported here for the LQR checks (one copy)
from .state_space import is_detectable, is_stabilizable, pbh
from .kalman import steady_state
from .validation import as_array, as_matrix, as_vector, check_definite, check_int, check_scalar, warn_if_indefinite

#: The remedy a :class:`helpers.validation.DefinitenessWarning` of a Riccati recursion gives.
RICCATI_REMEDY = ("rounding in the subtraction of the recursion (badly scaled states or weights); rescale the "
                  "states so that Q, R and S_N have comparable entries, or use the symmetric form "
                  "S_k = (A - B K)^T S_{k+1} (A - B K) + K^T R K + Q, a sum of semidefinite terms")

# ----------------------------------------------------------------------------------------
# 1. Checks
# ----------------------------------------------------------------------------------------


def check_system(A, B):
    """Return ``(A, B)`` as arrays after checking ``A`` is ``n x n`` and ``B`` is ``n x m``."""
    A = as_matrix("A", A, square=True)
    B = as_matrix("B", B)
    if B.shape[0] != A.shape[0]:
        raise ValueError(f"B: must have {A.shape[0]} rows to match A {A.shape}, got shape {B.shape}")
    return A, B


def check_weights(Q, R, n: int, m: int, S=None, *, S_name: str = "S"):
    """Check ``Q`` (n x n, symmetric PSD), ``R`` (m x m, symmetric PD) and optionally ``S`` (n x n, PSD)."""
    Q = as_matrix("Q", Q, shape=(n, n))
    Q = check_definite("Q", Q, strict=False)
    R = as_matrix("R", R, shape=(m, m))
    R = check_definite("R", R, strict=True)
    if S is None:
        return Q, R
    S = as_matrix(S_name, S, shape=(n, n))
    S = check_definite(S_name, S, strict=False)
    return Q, R, S


def sqrt_psd(Q) -> np.ndarray:
    """A factor ``C`` with ``C^T C = Q`` for symmetric PSD ``Q`` (rows of zero eigenvalues dropped)."""
    Q = check_definite("Q", Q, strict=False)
    w, V = np.linalg.eigh(Q)
    keep = w > 1e-12 * max(1.0, float(np.max(np.abs(w))))
    if not np.any(keep):
        return np.zeros((1, Q.shape[0]))
    return (V[:, keep] * np.sqrt(w[keep])).T


def unobservable_boundary_modes(A, C, *, discrete: bool, margin: float = 1e-7) -> np.ndarray:
    """Eigenvalues of ``A`` on the stability boundary that ``(A, C)`` does not observe (PBH test).

    The boundary is ``||lambda| - 1| <= margin`` (discrete) or ``|Re lambda| <= margin``
    (continuous); the margin covers the rounding of defective eigenvalues (a Jordan block of size
    two splits by about ``sqrt(eps)``).  With ``C = Q^{1/2}`` and ``(A, B)`` stabilizable, the
    Riccati equation has a stabilizing solution iff this set is empty.
    """
    A = as_matrix("A", A, square=True)
    C = as_matrix("C", C, shape=(None, A.shape[0]))
    lam = np.linalg.eigvals(A)
    on = np.abs(np.abs(lam) - 1.0) <= margin if discrete else np.abs(lam.real) <= margin
    if not np.any(on):
        return np.zeros(0, complex)
    return pbh(A.T, C.T, eigenvalues=lam[on]).uncontrollable


def _check_lqr(A, B, Q, R, discrete: bool):
    """Refuse what makes the stabilizing infinite-horizon LQR undefined (see the module docstring)."""
    A, B = check_system(A, B)
    n, m = B.shape
    Q, R = check_weights(Q, R, n, m)
    kind = "|lambda| >= 1" if discrete else "Re(lambda) >= 0"
    if not is_stabilizable(A, B, discrete=discrete):
        raise ValueError(f"A, B: (A, B) is not stabilizable: an eigenvalue of A with {kind} is not "
                         "reachable from B, so no input drives x to 0 and the infinite-horizon LQR "
                         "(minimise J over stabilizing inputs) has no admissible input")
    bad = unobservable_boundary_modes(A, sqrt_psd(Q), discrete=discrete)
    if bad.size:
        where = "on the unit circle" if discrete else "on the imaginary axis"
        modes = ", ".join(f"{complex(l):.3g}" for l in bad)
        raise ValueError(f"Q: (A, Q^1/2) has an unobservable mode {where} (eigenvalues {modes}): Q does not "
                         "penalise it, so slower and slower stabilizing gains cost less and less and no "
                         "stabilizing input is optimal -- the Riccati equation has no stabilizing solution "
                         "(python-control returns a gain that leaves the mode on the boundary, e.g. K = 0 "
                         "for Q = 0)")
    return A, B, Q, R


# ----------------------------------------------------------------------------------------
# 2. Discrete LQR
# ----------------------------------------------------------------------------------------


@dataclass
class FiniteHorizon:
    """Result of :func:`dlqr_finite`: ``S[k]`` for ``k = 0..N`` and ``K[k]`` for ``k = 0..N-1``."""

    S: np.ndarray
    K: np.ndarray


def _stack(name, M, N, shape):
    M = np.asarray(M, dtype=float)
    if M.ndim == 2:
        M = as_matrix(name, M, shape=shape)
        return np.broadcast_to(M, (N,) + M.shape)
    if M.ndim != 3 or M.shape[0] != N:
        raise ValueError(f"{name}: must be a matrix or a stack of N = {N} matrices, got shape {M.shape}")
    for k in range(N):
        as_matrix(f"{name}[{k}]", M[k], shape=shape)
    return M


def dlqr_finite(A, B, Q, R, S_N, N: int) -> FiniteHorizon:
    """Finite-horizon discrete LQR: the backward Riccati recursion (5.25) and gains (5.26).

    ``S_N`` given; for ``k = N-1, ..., 0``::

        K(k) = (B^T S_{k+1} B + R)^{-1} B^T S_{k+1} A                   (5.26)
        S_k  = A^T (S_{k+1} - S_{k+1} B (B^T S_{k+1} B + R)^{-1} B^T S_{k+1}) A + Q   (5.25)
             = A^T S_{k+1} (A - B K(k)) + Q

    and the optimal cost from ``x(0)`` is ``1/2 x(0)^T S_0 x(0)``.  Each step is a few
    BLAS-3 products and one Cholesky solve; the only Python loop is over ``k``.
    ``A``, ``B``, ``Q``, ``R`` may be single matrices or stacks of ``N`` (time-varying).
    No stabilizability check is made: a finite horizon is well defined for any ``(A, B)``.

    Warns
    -----
    helpers.validation.DefinitenessWarning
        ``"S: the backward Riccati recursion (5.25) lost positive semidefiniteness at step k ..."``
        at the first (largest) ``k`` whose ``S_k`` is indefinite -- the step the recursion reached
        first -- with the remedy (one batched check after the loop).
    """
    N = check_int("N", N, low=1)
    A0 = np.asarray(A, dtype=float)
    B0 = np.asarray(B, dtype=float)
    A2 = A0 if A0.ndim == 2 else A0[0]
    B2 = B0 if B0.ndim == 2 else B0[0]
    A2, B2 = check_system(A2, B2)
    n, m = B2.shape
    As = _stack("A", A0, N, (n, n))
    Bs = _stack("B", B0, N, (n, m))
    Qs = _stack("Q", Q, N, (n, n))
    Rs = _stack("R", R, N, (m, m))
    check_weights(Qs[0], Rs[0], n, m)
    if np.asarray(Q).ndim == 3 or np.asarray(R).ndim == 3:
        for k in range(N):
            check_weights(Qs[k], Rs[k], n, m)
    S_N = check_definite("S_N", as_matrix("S_N", S_N, shape=(n, n)), strict=False)
    S = np.empty((N + 1, n, n))
    K = np.empty((N, m, n))
    S[N] = S_N
    for k in range(N - 1, -1, -1):
        Ak, Bk, Sk1 = As[k], Bs[k], S[k + 1]
        SB = Sk1 @ Bk
        M = Bk.T @ SB + Rs[k]
        # numpy's solve, not scipy's: numpy and scipy each bundle an OpenBLAS with its own thread
        # pool, and alternating between them in this loop made n = 160 20x slower on 2 cores
        # (tests/benchmarks/RESULTS.md, scaling in n)
        K[k] = np.linalg.solve(M, SB.T @ Ak)
        Sk = Ak.T @ (Sk1 @ Ak - SB @ K[k]) + Qs[k]
        S[k] = 0.5 * (Sk + Sk.T)
    # the recursion runs k = N-1 .. 0: look in that order, so the step named is the first one reached
    warn_if_indefinite("S", S[N - 1::-1], what="the backward Riccati recursion (5.25)", remedy=RICCATI_REMEDY,
                       step=lambda i: N - 1 - i)
    return FiniteHorizon(S, K)


def simulate_feedback(A, B, K, x0, n_steps: int | None = None):
    """Closed loop ``x(k+1) = A x(k) + B u(k)``, ``u(k) = -K(k) x(k)``.

    ``K`` is one gain (then ``n_steps`` is required) or a stack of ``n_steps`` gains.

    Returns
    -------
    x : ndarray, shape (n_steps+1, n)
    u : ndarray, shape (n_steps, m)
    """
    A, B = check_system(A, B)
    n, m = B.shape
    K = np.asarray(K, dtype=float)
    if K.ndim == 2:
        n_steps = check_int("n_steps", n_steps, low=1)
        K = np.broadcast_to(as_matrix("K", K, shape=(m, n)), (n_steps, m, n))
    elif K.ndim != 3 or K.shape[1:] != (m, n):
        raise ValueError(f"K: must be ({m}, {n}) or a stack (n_steps, {m}, {n}), got shape {K.shape}")
    n_steps = K.shape[0]
    x0 = as_vector("x0", x0, size=n)
    x = np.empty((n_steps + 1, n))
    u = np.empty((n_steps, m))
    x[0] = x0
    for k in range(n_steps):
        u[k] = -K[k] @ x[k]
        x[k + 1] = A @ x[k] + B @ u[k]
    return x, u


def lqr_cost(x, u, Q, R, S_N=None) -> float:
    """``J = 1/2 x(N)^T S_N x(N) + 1/2 sum_k (x^T Q x + u^T R u)`` (5.24 with the LQR terms)."""
    x, u = as_array("x", x), as_array("u", u)
    Q, R = as_array("Q", Q), as_array("R", R)
    S_N = None if S_N is None else as_array("S_N", S_N)
    N = u.shape[0]
    J = 0.5 * np.einsum("ki,ij,kj->", x[:N], Q, x[:N]) + 0.5 * np.einsum("ki,ij,kj->", u, R, u)
    if S_N is not None:
        J += 0.5 * float(x[N] @ S_N @ x[N])
    return float(J)


def costate_solution(A, B, Q, R, S_N, N: int, x0):
    """Solve the Hamiltonian conditions of 5.2.2 for the LQR as one linear system.

    With ``H^k = 1/2 (x^T Q x + u^T R u) + lambda_{k+1}^T (A x + B u)`` the conditions are::

        x(k+1)  = A x(k) + B u(k)                k = 0..N-1   (state, (5.23))
        lambda_k = A^T lambda_{k+1} + Q x(k)      k = 1..N-1   (costate)
        0        = B^T lambda_{k+1} + R u(k)      k = 0..N-1   (stationarity)
        lambda_N = S_N x(N)                                    (boundary, phi = 1/2 x^T S_N x)

    The unknowns ``x(1..N)``, ``u(0..N-1)``, ``lambda(1..N)`` are solved together (no
    Riccati equation is used), which is the independent check of (5.25)/(5.26).

    Returns
    -------
    x : (N+1, n), u : (N, m), lam : (N+1, n) with ``lam[0]`` from the costate equation at k = 0.
    """
    A, B = check_system(A, B)
    n, m = B.shape
    Q, R, S_N = check_weights(Q, R, n, m, S_N, S_name="S_N")
    N = check_int("N", N, low=1)
    x0 = as_vector("x0", x0, size=n)
    nx, nu = N * n, N * m
    size = 2 * nx + nu
    ix = lambda k: slice((k - 1) * n, k * n)  # noqa: E731  x(k), k = 1..N
    iu = lambda k: slice(nx + k * m, nx + (k + 1) * m)  # noqa: E731  u(k), k = 0..N-1
    il = lambda k: slice(nx + nu + (k - 1) * n, nx + nu + k * n)  # noqa: E731  lambda_k, k = 1..N
    M = np.zeros((size, size))
    rhs = np.zeros(size)
    row = 0
    for k in range(N):  # state
        r = slice(row, row + n)
        M[r, ix(k + 1)] = np.eye(n)
        M[r, iu(k)] = -B
        if k == 0:
            rhs[r] = A @ x0
        else:
            M[r, ix(k)] = -A
        row += n
    for k in range(1, N):  # costate
        r = slice(row, row + n)
        M[r, il(k)] = np.eye(n)
        M[r, il(k + 1)] = -A.T
        M[r, ix(k)] = -Q
        row += n
    for k in range(N):  # stationarity
        r = slice(row, row + m)
        M[r, il(k + 1)] = B.T
        M[r, iu(k)] = R
        row += m
    r = slice(row, row + n)  # boundary
    M[r, il(N)] = np.eye(n)
    M[r, ix(N)] = -S_N
    z = np.linalg.solve(M, rhs)
    x = np.vstack([x0, z[:nx].reshape(N, n)])
    u = z[nx:nx + nu].reshape(N, m)
    lam = np.vstack([np.zeros(n), z[nx + nu:].reshape(N, n)])
    lam[0] = A.T @ lam[1] + Q @ x0
    return x, u, lam


def dare_residual(S, A, B, Q, R, *, form: str = "correct") -> float:
    """Relative residual of the DARE at ``S``.

    ``form="correct"``: ``S = A^T (S - S B (B^T S B + R)^{-1} B^T S) A + Q`` (the fixed
    point of (5.25)).  ``form="seed"``: the seed's (5.27), the same without ``+ Q``.
    """
    S = as_matrix("S", S, square=True)
    A, B = check_system(A, B)
    SB = S @ B
    rhs = A.T @ (S - SB @ np.linalg.solve(B.T @ SB + R, SB.T)) @ A
    if form == "correct":
        rhs = rhs + Q
    elif form != "seed":
        raise ValueError(f"form: must be 'correct' or 'seed', got {form!r}")
    return float(np.linalg.norm(S - rhs) / max(1.0, np.linalg.norm(S)))


def dare(A, B, Q, R, *, tol: float = 1e-13, max_iter: int = 200) -> np.ndarray:
    """Stabilizing solution of the discrete algebraic Riccati equation (the correct (5.27)).

    ``S = A^T (S - S B (B^T S B + R)^{-1} B^T S) A + Q`` -- the seed's (5.27) omits ``+ Q``
    (then ``S = 0`` always solves it).  *Stabilizing* means ``A - B K`` with the gain (5.28) has
    its eigenvalues inside the unit circle; such an ``S`` exists, is unique and is ``>= 0`` iff
    ``(A, B)`` is stabilizable and ``(A, Q^{1/2})`` has no unobservable mode on the unit circle
    (``R > 0``); those are the only refusals besides bad shapes and weights.

    When ``(A, Q^{1/2})`` is detectable, ``S`` is found by the structured doubling algorithm
    (Chu, Fan & Lin 2005)::

        A_{k+1} = A_k (I + G_k H_k)^{-1} A_k
        G_{k+1} = G_k + A_k (I + G_k H_k)^{-1} G_k A_k^T
        H_{k+1} = H_k + A_k^T H_k (I + G_k H_k)^{-1} A_k,

    ``A_0 = A``, ``G_0 = B R^{-1} B^T``, ``H_0 = Q``; ``H_k -> S`` quadratically.  It
    doubles the horizon of the recursion (5.25) at every step (``H_k`` is ``S_0`` of a
    horizon ``2^k`` with ``S_N = 0``), needs no inverse of ``A`` and is independent of the
    QZ method inside ``scipy.linalg.solve_discrete_are``.

    Without detectability the recursion from ``S_N = 0`` may converge to another, non-stabilizing
    solution (``x+ = 2x + u``, ``Q = 0``: it stays at ``S = 0``, while the stabilizing solution is
    ``S = 3``).  Then the doubling algorithm only supplies a stabilizing starting gain (from
    ``Q + I``), and Newton's method (Hewer 1971) -- a Lyapunov equation
    ``S_i = (A - B K_i)^T S_i (A - B K_i) + Q + K_i^T R K_i`` per step and ``K_{i+1}`` from (5.28)
    -- converges from it to the stabilizing (the maximal) solution (Guo 1998).

    Raises
    ------
    ValueError
        For bad shapes/weights, non-stabilizable ``(A, B)``, an unobservable mode of
        ``(A, Q^{1/2})`` on the unit circle, or no convergence.
    """
    A, B, Q, R = _check_lqr(A, B, Q, R, discrete=True)
    if is_detectable(A, sqrt_psd(Q), discrete=True):
        return _doubling(A, B, Q, R, tol, max_iter)
    S_start = _doubling(A, B, Q + max(1.0, float(np.abs(Q).max())) * np.eye(A.shape[0]), R, tol, max_iter)
    return _newton_dare(A, B, Q, R, dlqr_gain(A, B, R, S_start), tol, max_iter)


def _doubling(A, B, Q, R, tol, max_iter):
    n = A.shape[0]
    Ak, Gk, Hk = A.copy(), B @ np.linalg.solve(R, B.T), Q.copy()
    I = np.eye(n)
    for _ in range(max_iter):
        W = I + Gk @ Hk
        V1 = np.linalg.solve(W, Ak)
        V2 = np.linalg.solve(W, Gk)
        H_new = Hk + Ak.T @ Hk @ V1
        G_new = Gk + Ak @ V2 @ Ak.T
        Ak = Ak @ V1
        H_new, Gk = 0.5 * (H_new + H_new.T), 0.5 * (G_new + G_new.T)
        done = np.linalg.norm(H_new - Hk) <= tol * max(1.0, np.linalg.norm(H_new))
        Hk = H_new
        if done:
            return Hk
    raise ValueError(f"max_iter: the doubling iteration did not converge in {max_iter} steps")


def _newton_dare(A, B, Q, R, K, tol, max_iter):
    """Newton-Hewer iteration for the DARE from a stabilizing gain ``K``."""
    S = None
    for _ in range(max_iter):
        Acl = A - B @ K
        S_new = scipy.linalg.solve_discrete_lyapunov(Acl.T, Q + K.T @ R @ K)
        S_new = 0.5 * (S_new + S_new.T)
        K = dlqr_gain(A, B, R, S_new)
        done = S is not None and np.linalg.norm(S_new - S) <= 1e3 * tol * max(1.0, np.linalg.norm(S_new))
        S = S_new
        if done:
            return S
    raise ValueError(f"max_iter: Newton's iteration for the DARE did not converge in {max_iter} steps")


def dlqr_gain(A, B, R, S) -> np.ndarray:
    """Static gain (5.28): ``K_inf = (B^T S B + R)^{-1} B^T S A``."""
    A, B, R, S = as_array("A", A), as_array("B", B), as_array("R", R), as_array("S", S)
    SB = S @ B
    return scipy.linalg.solve(B.T @ SB + R, SB.T @ A, assume_a="pos")


def dlqr(A, B, Q, R):
    """Infinite-horizon discrete LQR: ``(K, S, eigenvalues of A - B K)``, python-control's order.

    The problem solved: minimise ``J = 1/2 sum_{k>=0} (x^T Q x + u^T R u)`` over the input
    sequences that drive ``x(k)`` to 0, for every ``x(0)``.  Its solution is ``u = -K x`` with ``S``
    the stabilizing solution of the DARE (:func:`dare`) and ``J* = 1/2 x(0)^T S x(0)``; it exists
    iff ``(A, B)`` is stabilizable and ``(A, Q^{1/2})`` has no unobservable mode on the unit circle,
    and only those failures are refused.  If ``(A, Q^{1/2})`` is detectable, every input of finite
    cost drives ``x`` to 0, so ``K`` minimises ``J`` over *all* inputs as well; without
    detectability the unconstrained minimum can be lower and unstable (``x+ = 2x + u``, ``Q = 0``:
    ``u = 0`` costs 0 while ``x`` diverges; this function returns ``K = 1.5``, the cheapest
    stabilizing law, ``S = 3``).
    """
    S = dare(A, B, Q, R)
    A, B = check_system(A, B)
    K = dlqr_gain(A, B, np.asarray(R, float), S)
    return K, S, np.linalg.eigvals(A - B @ K)


def feedback_cost(A, B, K, Q, R, x0, *, discrete: bool = True) -> float:
    """Infinite-horizon cost ``1/2 x0^T P x0`` of the fixed law ``u = -K x`` (any stabilizing ``K``).

    ``P`` solves the Lyapunov equation ``P = A_cl^T P A_cl + Q + K^T R K`` (discrete) or
    ``A_cl^T P + P A_cl + Q + K^T R K = 0`` (continuous), ``A_cl = A - B K``; for the LQR gain it is
    the Riccati solution ``S``.  Refused when ``A - B K`` is not stable (the cost is infinite).
    """
    A, B = check_system(A, B)
    n, m = B.shape
    K = as_matrix("K", K, shape=(m, n))
    Q, R = check_weights(Q, R, n, m)
    x0 = as_vector("x0", x0, size=n)
    Acl = A - B @ K
    lam = np.linalg.eigvals(Acl)
    if (np.max(np.abs(lam)) >= 1) if discrete else (np.max(lam.real) >= 0):
        raise ValueError("K: A - B K is not stable, so the cost of u = -K x is infinite")
    W = Q + K.T @ R @ K
    P = (scipy.linalg.solve_discrete_lyapunov(Acl.T, W) if discrete
         else scipy.linalg.solve_continuous_lyapunov(Acl.T, -W))
    return float(0.5 * x0 @ P @ x0)


def spectral_radius(M) -> float:
    """``max |lambda_i(M)|``; a discrete closed loop is asymptotically stable iff it is < 1."""
    return float(np.max(np.abs(np.linalg.eigvals(as_matrix("M", M, square=True)))))


# ----------------------------------------------------------------------------------------
# 3. Continuous LQR
# ----------------------------------------------------------------------------------------


def riccati_rhs(S, A, B, Q, R) -> np.ndarray:
    """``dS/dt`` from (5.30): ``-(A^T S + S A - S B R^{-1} B^T S + Q)``."""
    S, A, B, Q, R = (as_array(name, v) for name, v in zip("SABQR", (S, A, B, Q, R)))
    return _riccati_rhs(S, A, B, Q, R)


def _riccati_rhs(S, A, B, Q, R) -> np.ndarray:
    """:func:`riccati_rhs` without the argument checks (the ODE right-hand side of :func:`riccati_finite`)."""
    SB = S @ B
    return -(A.T @ S + S @ A - SB @ np.linalg.solve(R, SB.T) + Q)


def riccati_ode(A, B, Q, R, S_T, T: float, num: int = 201, *, rtol: float = 1e-10, atol: float = 1e-12):
    """Integrate the Riccati differential equation (5.30) backward from ``S(T) = S_T`` to ``t = 0``.

    Uses ``scipy.integrate.solve_ivp`` (DOP853) in reversed time.

    Returns
    -------
    t : ndarray, shape (num,)
        Increasing times in ``[0, T]``.
    S : ndarray, shape (num, n, n)
        ``S(t)``.  ``K(t) = R^{-1} B^T S(t)`` is (5.31), see :func:`clqr_gain`.
    """
    A, B = check_system(A, B)
    n, m = B.shape
    Q, R, S_T = check_weights(Q, R, n, m, S_T, S_name="S_T")
    T = check_scalar("T", T, low=0.0, low_open=True)
    num = check_int("num", num, low=2)
    t = np.linspace(0.0, T, num)

    def f(_t, s):
        S = s.reshape(n, n)
        return _riccati_rhs(0.5 * (S + S.T), A, B, Q, R).ravel()

    sol = scipy.integrate.solve_ivp(f, (T, 0.0), S_T.ravel(), method="DOP853", t_eval=t[::-1],
                                    rtol=rtol, atol=atol)
    if not sol.success:
        raise ValueError(f"T: the backward integration of (5.30) failed: {sol.message}")
    S = sol.y.T[::-1].reshape(num, n, n)
    S = 0.5 * (S + np.transpose(S, (0, 2, 1)))
    # the integration runs backward from t = T: the first bad time is the last index that is bad
    warn_if_indefinite("S", S[::-1], what="the backward integration of the Riccati ODE (5.30)",
                       remedy=RICCATI_REMEDY.replace("rounding in the subtraction of the recursion",
                                                     "integration error") + ", or tighten rtol and atol",
                       step=lambda i: f"t = {t[num - 1 - i]:.6g}")
    return t, S


def clqr_gain(B, R, S) -> np.ndarray:
    """(5.31): ``K = R^{-1} B^T S`` for one ``S`` or a stack of them (then returns a stack)."""
    B, R, S = as_array("B", B), as_array("R", R), as_array("S", S)
    if S.ndim == 2:
        return np.linalg.solve(R, B.T @ S)
    return np.linalg.solve(R, np.einsum("ji,kjl->kil", B, S))


def care_residual(S, A, B, Q, R) -> float:
    """Relative residual of (5.32): ``||A^T S + S A - S B R^{-1} B^T S + Q|| / max(1, ||S||)``."""
    S = as_array("S", S)
    return float(np.linalg.norm(-riccati_rhs(S, A, B, Q, R)) / max(1.0, np.linalg.norm(S)))


def care(A, B, Q, R) -> np.ndarray:
    """Stabilizing solution of the CARE (5.32) by the ordered Schur form of the Hamiltonian.

    ``H = [[A, -B R^{-1} B^T], [-Q, -A^T]]`` has no eigenvalue on the imaginary axis, hence ``n``
    in the open left half-plane, when ``(A, B)`` is stabilizable and ``(A, Q^{1/2})`` has no
    unobservable mode on the imaginary axis -- the conditions for a stabilizing solution, and the
    only ones refused; with the Schur vectors ``[U11; U21]`` of that invariant subspace,
    ``S = U21 U11^{-1}`` (Laub 1979).  When ``(A, Q^{1/2})`` is detectable this is also the limit
    ``S(-inf)`` of (5.30) from ``S_T = 0``, the solution the seed picks among the many solutions of
    (5.32), and the only one ``>= 0``; without detectability (``x' = x + u``, ``Q = 0``) the limit
    from ``S_T = 0`` is the non-stabilizing ``S = 0`` and this function returns ``S = 2``, ``K = 2``.
    """
    A, B, Q, R = _check_lqr(A, B, Q, R, discrete=False)
    n = A.shape[0]
    G = B @ np.linalg.solve(R, B.T)
    H = np.block([[A, -G], [-Q, -A.T]])
    T, U, sdim = scipy.linalg.schur(H, sort="lhp")
    if sdim != n:
        raise ValueError(f"A: the Hamiltonian has {sdim} stable eigenvalues instead of {n}")
    U11, U21 = U[:n, :n], U[n:, :n]
    S = np.linalg.solve(U11.T, U21.T).T
    return 0.5 * (S + S.T)


def lqr(A, B, Q, R):
    """Infinite-horizon continuous LQR: ``(K, S, eigenvalues of A - B K)``, python-control's order.

    The problem solved: minimise ``J = 1/2 int_0^inf (x^T Q x + u^T R u) dt`` over the inputs that
    drive ``x(t)`` to 0; defined iff ``(A, B)`` is stabilizable and ``(A, Q^{1/2})`` has no
    unobservable mode on the imaginary axis (see :func:`dlqr` for the role of detectability).
    """
    S = care(A, B, Q, R)
    A, B = check_system(A, B)
    K = clqr_gain(B, np.asarray(R, float), S)
    return K, S, np.linalg.eigvals(A - B @ K)


def sampled_lqr(A, B, Q, R, h: float):
    """Discrete LQR of the ZOH-sampled plant with weights ``Q h`` and ``R h``.

    The sum ``sum_k (x^T Q x + u^T R u) h`` is a Riemann sum of the continuous cost, so
    ``K_d -> K`` and ``S_d -> S`` as ``h -> 0`` (the weights already carry the ``h``),
    with an ``O(h)`` error.

    Returns ``(K_d, S_d)``.
    """
    Ad, Bd = c2d(A, B, h)
    S = dare(Ad, Bd, np.asarray(Q, float) * h, np.asarray(R, float) * h)
    K = dlqr_gain(Ad, Bd, np.asarray(R, float) * h, S)
    return K, S


# ----------------------------------------------------------------------------------------
# 4a. LQR properties (5.4): return difference, gain and phase margins
# ----------------------------------------------------------------------------------------


def loop_frequency_response(A, B, K, omega, *, discrete: bool = False, h: float = 1.0):
    """Loop transfer ``L = K (sI - A)^{-1} B`` at ``s = j omega`` (or ``z = e^{j omega h}``), SISO.

    Returns a complex array of shape ``omega.shape``.
    """
    A, B = check_system(A, B)
    n, m = B.shape
    K = as_matrix("K", K, shape=(m, n))
    if m != 1:
        raise ValueError(f"B: the margin functions are for single-input loops, got m = {m}")
    omega = np.atleast_1d(np.asarray(omega, float))
    s = np.exp(1j * omega * h) if discrete else 1j * omega
    w, V = np.linalg.eig(A)
    if np.linalg.cond(V) < 1e8:  # diagonalisable: O(n) per frequency
        kv = (K @ V).ravel()
        vb = np.linalg.solve(V, B).ravel()
        return (kv * vb / (s[:, None] - w[None, :])).sum(axis=1)
    # defective A (e.g. a Jordan block): one batched solve of (s I - A) X = B over all frequencies
    X = np.linalg.solve(s[:, None, None] * np.eye(n) - A, np.broadcast_to(B, (s.size, n, 1)))
    return (K @ X)[:, 0, 0]


def gain_interval(A, B, K, *, discrete: bool, g_max: float = 1e4, tol: float = 1e-6):
    """Interval ``(g_low, g_high)`` of loop gains ``g`` with ``A - g B K`` stable, around ``g = 1``.

    Found by bisection on each side of ``g = 1`` (which must be stabilizing); ``g_high``
    is reported as ``inf`` when ``A - g B K`` is still stable at ``g_max``.  LQR on a
    continuous SISO plant guarantees ``g_low <= 1/2`` and ``g_high = inf``.
    """
    A, B = check_system(A, B)
    K = as_matrix("K", K, shape=(B.shape[1], A.shape[0]))

    def stable(g):
        lam = np.linalg.eigvals(A - g * B @ K)
        return bool(np.all(np.abs(lam) < 1)) if discrete else bool(np.all(lam.real < 0))

    if not stable(1.0):
        raise ValueError("K: A - B K is not stable, so there is no stability interval around g = 1")

    def edge(lo, hi):  # stable(lo) != stable(hi); geometric bisection
        s_lo = stable(lo)
        while hi / lo > 1 + tol:
            mid = np.sqrt(lo * hi)
            if stable(mid) == s_lo:
                lo = mid
            else:
                hi = mid
        return np.sqrt(lo * hi)

    g_low = 0.0 if stable(1e-9) else edge(1e-9, 1.0)
    g_high = np.inf if stable(g_max) else edge(1.0, g_max)
    return float(g_low), float(g_high)


def phase_margin(A, B, K, *, discrete: bool = False, h: float = 1.0, num: int = 20001) -> float:
    """Phase margin in degrees of the loop ``K (sI - A)^{-1} B``: ``min (180 + angle L)`` over the
    gain-crossover frequencies ``|L| = 1`` (``inf`` if ``|L|`` never crosses 1).

    The crossover is bracketed on a log grid (continuous) / linear grid up to Nyquist
    (discrete) and refined by ``brentq``.
    """
    import scipy.optimize

    omega = np.logspace(-4, 4, num) if not discrete else np.linspace(1e-6, np.pi / h, num)
    L = loop_frequency_response(A, B, K, omega, discrete=discrete, h=h)
    mag = np.abs(L) - 1.0
    idx = np.nonzero(np.sign(mag[:-1]) != np.sign(mag[1:]))[0]
    if idx.size == 0:
        return float("inf")
    pms = []
    for i in idx:
        f = lambda w: abs(loop_frequency_response(A, B, K, [w], discrete=discrete, h=h)[0]) - 1.0  # noqa: E731
        wc = scipy.optimize.brentq(f, omega[i], omega[i + 1], xtol=1e-12)
        Lc = loop_frequency_response(A, B, K, [wc], discrete=discrete, h=h)[0]
        pm = 180.0 + np.degrees(np.angle(Lc))
        pms.append(pm if pm <= 180 else pm - 360)
    return float(np.min(np.abs(pms)))


# ----------------------------------------------------------------------------------------
# 4b. Tracking (5.5)
# ----------------------------------------------------------------------------------------


def feedforward_gain(A, B, C, K, *, discrete: bool) -> np.ndarray:
    """``N_bar`` with ``u = -K x + N_bar r`` giving ``y = C x -> r`` for constant ``r``.

    Continuous: ``N_bar = -(C (A - B K)^{-1} B)^{-1}``; discrete:
    ``N_bar = (C (I - A + B K)^{-1} B)^{-1}`` (the DC gain of the closed loop, inverted).
    """
    A, B = check_system(A, B)
    C = as_matrix("C", C, shape=(None, A.shape[0]))
    Acl = A - B @ as_matrix("K", K, shape=(B.shape[1], A.shape[0]))
    dc = C @ np.linalg.solve(np.eye(A.shape[0]) - Acl, B) if discrete else -C @ np.linalg.solve(Acl, B)
    if dc.shape[0] != dc.shape[1]:
        raise ValueError(f"C: needs as many outputs as inputs ({B.shape[1]}), got {C.shape[0]}")
    return np.linalg.inv(_check_dc_gain(dc))


def _check_dc_gain(dc):
    if np.linalg.cond(dc) > 1e12:
        raise ValueError("C: the closed-loop DC gain C (I - A + B K)^{-1} B is singular "
                         "(the plant has a zero at s = 0 / z = 1), so no feedforward gain exists")
    return dc


def integral_lqr(A, B, C, Q, R, q_int):
    """Discrete LQR with integral action: augment ``q(k+1) = q(k) + r - C x(k)``.

    Augmented plant ``[x; q]``: ``[[A, 0], [-C, I]]``, ``[B; 0]``; weights
    ``blkdiag(Q, q_int I)`` and ``R``.

    Returns
    -------
    K_x, K_q : the gains with ``u = -K_x x - K_q q``.
    """
    A, B = check_system(A, B)
    n, m = B.shape
    C = as_matrix("C", C, shape=(None, n))
    p = C.shape[0]
    q_int = check_scalar("q_int", q_int, low=0.0, low_open=True)
    Aa = np.block([[A, np.zeros((n, p))], [-C, np.eye(p)]])
    Ba = np.vstack([B, np.zeros((p, m))])
    Qa = scipy.linalg.block_diag(np.asarray(Q, float), q_int * np.eye(p))
    K, _, _ = dlqr(Aa, Ba, Qa, R)
    return K[:, :n], K[:, n:]


def simulate_integral(A, B, C, K_x, K_q, r, d, x0, n_steps: int):
    """Simulate the integral-action loop with input disturbance ``d``: ``x+ = A x + B (u + d)``.

    ``r`` and ``d`` are constant vectors. Returns ``x (n_steps+1, n)``, ``u (n_steps, m)``, ``y (n_steps+1, p)``.
    """
    A, B = check_system(A, B)
    n, m = B.shape
    C = as_matrix("C", C, shape=(None, n))
    r = as_vector("r", r, size=C.shape[0])
    d = as_vector("d", d, size=m)
    n_steps = check_int("n_steps", n_steps, low=1)
    x = np.empty((n_steps + 1, n))
    u = np.empty((n_steps, m))
    x[0] = as_vector("x0", x0, size=n)
    q = np.zeros(C.shape[0])
    for k in range(n_steps):
        u[k] = -K_x @ x[k] - K_q @ q
        q = q + r - C @ x[k]
        x[k + 1] = A @ x[k] + B @ (u[k] + d)
    return x, u, x @ C.T


def tracking_finite(A, B, C, Qy, R, P, r):
    """Finite-horizon tracking of ``r(0..N)`` by backward recursion (Lewis, *Optimal Control*, 4.4).

    Cost ``1/2 (C x(N) - r(N))^T P (C x(N) - r(N)) + 1/2 sum_{k<N} ((C x - r)^T Qy (C x - r) + u^T R u)``.
    Backward from ``S_N = C^T P C``, ``v_N = C^T P r(N)``::

        K(k)   = (B^T S_{k+1} B + R)^{-1} B^T S_{k+1} A
        K_v(k) = (B^T S_{k+1} B + R)^{-1} B^T
        S_k    = A^T S_{k+1} (A - B K(k)) + C^T Qy C
        v_k    = (A - B K(k))^T v_{k+1} + C^T Qy r(k)

    and ``u(k) = -K(k) x(k) + K_v(k) v_{k+1}`` (feedback plus a feedforward that
    previews the reference).

    Returns
    -------
    K (N, m, n), K_v (N, m, n), v (N+1, n)
    """
    A, B = check_system(A, B)
    n, m = B.shape
    C = as_matrix("C", C, shape=(None, n))
    p = C.shape[0]
    Qy = check_definite("Qy", as_matrix("Qy", Qy, shape=(p, p)), strict=False)
    R = check_definite("R", as_matrix("R", R, shape=(m, m)))
    P = check_definite("P", as_matrix("P", P, shape=(p, p)), strict=False)
    r = np.asarray(r, float)
    if r.ndim == 1:
        r = r[:, None]
    if r.ndim != 2 or r.shape[1] != p or r.shape[0] < 2:
        raise ValueError(f"r: must have shape (N+1, {p}) with N >= 1, got {np.shape(r)}")
    N = r.shape[0] - 1
    S = C.T @ P @ C
    v = np.empty((N + 1, n))
    v[N] = C.T @ P @ r[N]
    K = np.empty((N, m, n))
    Kv = np.empty((N, m, n))
    CQC = C.T @ Qy @ C
    Ss = np.empty((N, n, n))
    for k in range(N - 1, -1, -1):
        M = B.T @ S @ B + R
        K[k] = np.linalg.solve(M, B.T @ S @ A)
        Kv[k] = np.linalg.solve(M, B.T)
        Acl = A - B @ K[k]
        S = A.T @ S @ Acl + CQC
        S = 0.5 * (S + S.T)
        Ss[k] = S
        v[k] = Acl.T @ v[k + 1] + C.T @ Qy @ r[k]
    warn_if_indefinite("S", Ss[::-1], what="the backward Riccati recursion of tracking_finite", remedy=RICCATI_REMEDY,
                       step=lambda i: N - 1 - i)
    return K, Kv, v


def simulate_tracking(A, B, K, Kv, v, x0):
    """Apply ``u(k) = -K(k) x(k) + K_v(k) v_{k+1}``. Returns ``x (N+1, n)``, ``u (N, m)``."""
    A, B = check_system(A, B)
    N = K.shape[0]
    x = np.empty((N + 1, A.shape[0]))
    u = np.empty((N, B.shape[1]))
    x[0] = as_vector("x0", x0, size=A.shape[0])
    for k in range(N):
        u[k] = -K[k] @ x[k] + Kv[k] @ v[k + 1]
        x[k + 1] = A @ x[k] + B @ u[k]
    return x, u


def tracking_cost(x, u, C, Qy, R, P, r) -> float:
    """The cost minimised by :func:`tracking_finite`."""
    x, u, C, Qy, R, P = (as_array(name, v) for name, v in
                         (("x", x), ("u", u), ("C", C), ("Qy", Qy), ("R", R), ("P", P)))
    r = as_array("r", r).reshape(len(x), -1)
    e = x @ C.T - r
    N = len(u)
    return float(0.5 * np.einsum("ki,ij,kj->", e[:N], Qy, e[:N]) + 0.5 * np.einsum("ki,ij,kj->", u, R, u)
                 + 0.5 * e[N] @ P @ e[N])


# ----------------------------------------------------------------------------------------
# 4c. LQG (5.6/5.7)
# ----------------------------------------------------------------------------------------


def kalman_predictor(A, C, W, V):
    """Steady-state Kalman predictor gain ``L`` for ``x(k+1) = A x + w``, ``y = C x + v``.

    ``P`` is the DARE of the dual pair ``(A^T, C^T)`` with weights ``W`` (process
    covariance) and ``V`` (measurement covariance), solved by :func:`helpers.kalman.steady_state`;
    ``L = A P C^T (C P C^T + V)^{-1} = A K_f`` with the filter gain ``K_f``, and the predictor is ``xhat(k+1) = A xhat + B u + L (y - C xhat)``.

    Returns ``(L, P)``.
    """
    A = as_matrix("A", A, square=True)
    C = as_matrix("C", C, shape=(None, A.shape[0]))
    W = check_definite("W", as_matrix("W", W, shape=A.shape), strict=False)
    V = check_definite("V", as_matrix("V", V, shape=(C.shape[0], C.shape[0])))
    P, _, K_f = steady_state(A, C, W, V)          # the filter's DARE (chapter 10): one Kalman gain in the project
    return A @ K_f, P


def lqg_closed_loop(A, B, C, K, L) -> np.ndarray:
    """Closed loop of plant and predictor-based LQG in the coordinates ``[x; xhat]``::

        x(k+1)    = A x - B K xhat
        xhat(k+1) = L C x + (A - B K - L C) xhat
    """
    A, B = check_system(A, B)
    return np.block([[A, -B @ K], [L @ C, A - B @ K - L @ C]])


def lqg_input_loop(A, B, C, K, L):
    """The LQG loop broken at the plant input, as a state-space triple ``(A_L, B_L, C_L)``.

    Plant ``x+ = A x + B u`` (or ``x' = ...``), ``y = C x``; controller: the estimator
    ``xhat+ = (A - B K - L C) xhat + L y`` driven by its own command ``u_c = -K xhat``.  The loop
    transfer from the plant input back to ``-u_c`` is ``C_L (zI - A_L)^{-1} B_L`` with::

        A_L = [[A, 0], [L C, A - B K - L C]],  B_L = [B; 0],  C_L = [0, K],

    the same form as ``K (zI - A)^{-1} B`` of the state-feedback loop, so
    :func:`loop_frequency_response`, :func:`gain_interval` and :func:`phase_margin` apply to it as
    they are (with ``A_L, B_L, C_L`` in place of ``A, B, K``); ``A_L - B_L C_L`` is
    :func:`lqg_closed_loop`.  Valid for the discrete predictor and for the continuous Kalman-Bucy
    estimator alike.
    """
    A, B = check_system(A, B)
    n, m = B.shape
    C = as_matrix("C", C, shape=(None, n))
    K = as_matrix("K", K, shape=(m, n))
    L = as_matrix("L", L, shape=(n, C.shape[0]))
    A_L = np.block([[A, np.zeros((n, n))], [L @ C, A - B @ K - L @ C]])
    return A_L, np.vstack([B, np.zeros((n, m))]), np.hstack([np.zeros((m, n)), K])


def lqg_continuous(A, B, C, Q, R, W, V):
    """Continuous LQG: LQR gain ``K`` (CARE (5.32)) and Kalman-Bucy gain ``L = P C^T V^{-1}``.

    ``P`` is the filter CARE ``A P + P A^T - P C^T V^{-1} C P + W = 0``, i.e. :func:`care` on the dual
    ``(A^T, C^T, W, V)``.  The closed loop in ``[x; xhat]`` driven by ``[w; v]`` (covariances ``W``, ``V``)
    and observed through ``z = [Q^{1/2} x; R^{1/2} u]`` is returned as ``(A_cl, B_cl, C_cl)``, so that
    ``h2_norm(A_cl, B_cl, C_cl)**2`` is the LQG cost ``lim E[x^T Q x + u^T R u]``, which equals
    ``trace(S W) + trace(P K^T R K) = trace(Q P) + trace(S L V L^T)``.

    Returns
    -------
    dict with ``K, L, S, P, A_cl, B_cl, C_cl``
    """
    A, B = check_system(A, B)
    n, m = B.shape
    C = as_matrix("C", C, shape=(None, n))
    p = C.shape[0]
    W = check_definite("W", as_matrix("W", W, shape=(n, n)), strict=False)
    V = check_definite("V", as_matrix("V", V, shape=(p, p)))
    K, S, _ = lqr(A, B, Q, R)
    P = care(A.T, C.T, W, V)
    L = P @ C.T @ np.linalg.inv(V)
    Wh, Vh = sqrt_psd(W), np.linalg.cholesky(V)
    Qh, Rh = sqrt_psd(Q), np.linalg.cholesky(np.asarray(R, float)).T
    A_cl = np.block([[A, -B @ K], [L @ C, A - B @ K - L @ C]])
    B_cl = np.block([[Wh.T, np.zeros((n, p))], [np.zeros((n, Wh.shape[0])), L @ Vh]])
    C_cl = np.block([[Qh, np.zeros((Qh.shape[0], n))], [np.zeros((m, n)), -Rh @ K]])
    return {"K": K, "L": L, "S": S, "P": P, "A_cl": A_cl, "B_cl": B_cl, "C_cl": C_cl}


# ----------------------------------------------------------------------------------------
# 4d. H2 and H-infinity (5.8), continuous time
# ----------------------------------------------------------------------------------------


def h2_norm(A, B, C) -> float:
    """``||C (sI - A)^{-1} B||_2 = sqrt(trace(C W_c C^T))`` with ``A W_c + W_c A^T + B B^T = 0``."""
    A, B = check_system(A, B)
    if np.max(np.linalg.eigvals(A).real) >= 0:
        raise ValueError("A: must be Hurwitz for a finite H2 norm")
    Wc = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
    return float(np.sqrt(np.trace(C @ Wc @ C.T)))


def sigma_max_response(A, B, C, D=None, omega=None) -> tuple[np.ndarray, np.ndarray]:
    """The largest singular value of ``C (j omega I - A)^{-1} B + D`` on a frequency grid.

    Returns ``(omega, sigma)``; the default grid is 0 and 3000 points from 1e-3 to 1e3 rad/s.
    """
    A, B = check_system(A, B)
    C = as_matrix("C", C, shape=(None, A.shape[0]))
    D = np.zeros((C.shape[0], B.shape[1])) if D is None else as_matrix("D", D, shape=(C.shape[0], B.shape[1]))
    omega = np.concatenate([[0.0], np.logspace(-3, 3, 3000)]) if omega is None else np.asarray(omega, float)
    w, V = np.linalg.eig(A)
    CV, VB = C @ V, np.linalg.solve(V, B)
    sigma = np.array([np.linalg.svd((CV / (1j * om - w)) @ VB + D, compute_uv=False)[0] for om in omega])
    return omega, sigma


def hinf_norm_sweep(A, B, C, D=None, omega=None) -> tuple[float, float]:
    """``max_omega sigma_max(C (j omega I - A)^{-1} B + D)`` on a frequency grid (a lower bound
    of the H-infinity norm that is tight on a fine grid), and the maximising frequency."""
    omega, sigma = sigma_max_response(A, B, C, D, omega)
    k = int(np.argmax(sigma))
    return float(sigma[k]), float(omega[k])


def hinf_state_feedback(A, B1, B2, C1, R, gamma: float):
    """H-infinity state feedback for ``x' = A x + B1 w + B2 u``, ``z = [C1 x; R^{1/2} u]``.

    Solves ``A^T X + X A + X (gamma^-2 B1 B1^T - B2 R^{-1} B2^T) X + C1^T C1 = 0`` by the
    stable invariant subspace of its Hamiltonian; ``u = -R^{-1} B2^T X x`` gives a closed
    loop with ``||T_zw||_inf < gamma``.  As ``gamma -> inf`` this is the CARE (5.32).

    Returns ``(K, X)``, or ``None`` when ``gamma`` is not achievable (eigenvalues on the
    imaginary axis, singular ``U11``, or ``X`` not positive semidefinite).
    """
    A, B1 = check_system(A, B1)
    _, B2 = check_system(A, B2)
    n = A.shape[0]
    C1 = as_matrix("C1", C1, shape=(None, n))
    R = check_definite("R", as_matrix("R", R, shape=(B2.shape[1], B2.shape[1])))
    gamma = check_scalar("gamma", gamma, low=0.0, low_open=True)
    G = B2 @ np.linalg.solve(R, B2.T) - B1 @ B1.T / gamma**2
    H = np.block([[A, -G], [-C1.T @ C1, -A.T]])
    ev = np.linalg.eigvals(H)
    if np.min(np.abs(ev.real)) < 1e-8 * max(1.0, np.max(np.abs(ev))):
        return None
    _, U, sdim = scipy.linalg.schur(H, sort="lhp")
    if sdim != n:
        return None
    U11, U21 = U[:n, :n], U[n:, :n]
    if np.linalg.cond(U11) > 1e10:
        return None
    X = np.linalg.solve(U11.T, U21.T).T
    X = 0.5 * (X + X.T)
    if np.min(np.linalg.eigvalsh(X)) < -1e-9 * max(1.0, np.max(np.abs(X))):
        return None
    K = np.linalg.solve(R, B2.T @ X)
    if np.max(np.linalg.eigvals(A - B2 @ K).real) >= 0:
        return None
    return K, X


def hinf_gamma_bisection(A, B1, B2, C1, R, *, gamma_hi: float | None = None, rtol: float = 1e-4):
    """Bisection for the smallest achievable ``gamma`` of :func:`hinf_state_feedback`.

    ``gamma_hi`` defaults to twice the closed-loop norm of the LQR design (always
    achievable).  Returns ``(gamma_opt, K, X, n_iter)``, with ``K`` the controller at the
    returned (achievable) ``gamma_opt``.
    """
    A, B1 = check_system(A, B1)
    C1 = as_matrix("C1", C1, shape=(None, A.shape[0]))
    R = np.asarray(R, float)
    if gamma_hi is None:
        K, _, _ = lqr(A, B2, C1.T @ C1, R)
        Acl = A - B2 @ K
        Cz = np.vstack([C1, scipy.linalg.sqrtm(R).real @ K])
        gamma_hi = 2.0 * hinf_norm_sweep(Acl, B1, Cz)[0]
    hi = check_scalar("gamma_hi", gamma_hi, low=0.0, low_open=True)
    best = hinf_state_feedback(A, B1, B2, C1, R, hi)
    if best is None:
        raise ValueError(f"gamma_hi: gamma = {hi:.4g} is not achievable; give a larger gamma_hi")
    lo, it = 0.0, 0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        sol = hinf_state_feedback(A, B1, B2, C1, R, mid)
        if sol is None:
            lo = mid
        else:
            hi, best = mid, sol
        it += 1
    return hi, best[0], best[1], it
