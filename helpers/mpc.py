"""Chapter 6.1.1, *Model and Constraint*: the linear constraint forms of MPC, eqs. (6.1)-(6.3).

Only the constraint bookkeeping of chapter 6 lives here; the finite-horizon LQR of 6.1.3
((6.4)-(6.7)) is in :mod:`helpers.lqr`. Every constraint is written as ``G z <= h``; a point
satisfies it when every row does (:func:`satisfies`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .validation import check_instance
from .validation import as_array, as_matrix, as_vector, check_definite, check_int, check_scalar, warn_if_indefinite


def input_bounds(u_min, u_max) -> tuple[np.ndarray, np.ndarray]:
    """Input limits ``u_min <= u(k) <= u_max`` as ``[-I; I] u(k) <= [-u_min; u_max]``, eq. (6.1).

    Returns
    -------
    G : ndarray, shape (2m, m)
    h : ndarray, shape (2m,)
    """
    u_min = as_vector("u_min", u_min)
    u_max = as_vector("u_max", u_max, size=u_min.size)
    if np.any(u_min > u_max):
        raise ValueError("u_max: must be >= u_min in every entry")
    eye = np.eye(u_min.size)
    return np.vstack([-eye, eye]), np.concatenate([-u_min, u_max])


def augmented_constraints(F, f, u_min, u_max, du_min=None, du_max=None):
    """All constraints of 6.1.1 in the form (6.3), ``F~ x~(k) + E u(k) <= e``, ``x~ = [x(k); u(k-1)]``.

    Stacks, in this order: the input limits (6.1), the state constraints ``F x(k) <= f`` (6.2)
    and, when given, the rate limits ``du_min <= u(k) - u(k-1) <= du_max`` written as the
    seed does, ``[0 -I; 0 I] x~ + [I; -I] u <= [du_max; -du_min]``.

    Parameters
    ----------
    F : array_like, shape (r, n)
    f : array_like, shape (r,)
    u_min, u_max : array_like, shape (m,)
    du_min, du_max : array_like, shape (m,), optional
        Both or neither.

    Returns
    -------
    Ft : ndarray, shape (q, n + m)
    E : ndarray, shape (q, m)
    e : ndarray, shape (q,)
    """
    F = as_matrix("F", F)
    f = as_vector("f", f, size=F.shape[0])
    G_u, h_u = input_bounds(u_min, u_max)
    n, m = F.shape[1], G_u.shape[1]
    blocks_x = [np.zeros((2 * m, n + m)), np.hstack([F, np.zeros((F.shape[0], m))])]
    blocks_u = [G_u, np.zeros((F.shape[0], m))]
    rhs = [h_u, f]
    if (du_min is None) != (du_max is None):
        raise ValueError("du_min, du_max: give both rate limits or neither")
    if du_min is not None:
        du_min = as_vector("du_min", du_min, size=m)
        du_max = as_vector("du_max", du_max, size=m)
        if np.any(du_min > du_max):
            raise ValueError("du_max: must be >= du_min in every entry")
        eye = np.eye(m)
        blocks_x.append(np.block([[np.zeros((m, n)), -eye], [np.zeros((m, n)), eye]]))
        blocks_u.append(np.vstack([eye, -eye]))
        rhs.append(np.concatenate([du_max, -du_min]))
    return np.vstack(blocks_x), np.vstack(blocks_u), np.concatenate(rhs)


def satisfies(G, z, h, *, atol: float = 0.0) -> bool:
    """True when ``G z <= h + atol`` holds in every row."""
    G = as_matrix("G", G)
    z = as_vector("z", z, size=G.shape[1])
    h = as_vector("h", h, size=G.shape[0])
    return bool(np.all(G @ z <= h + atol))


def state_bounds(x_min=None, x_max=None, *, n: int | None = None):
    """Box ``x_min <= x <= x_max`` as ``F x <= f`` (6.2); infinite entries give no row.

    Returns ``F`` (r, n) and ``f`` (r,), upper rows first; ``r = 0`` gives ``F`` of shape ``(0, n)``.
    """
    if x_min is None and x_max is None:
        if n is None:
            raise ValueError("x_min, x_max: give at least one bound, or n for no bound")
        return np.zeros((0, n)), np.zeros(0)
    ref = x_max if x_max is not None else x_min
    size = np.asarray(ref, dtype=float).size
    hi = np.full(size, np.inf) if x_max is None else _vector_allow_inf("x_max", x_max, size)
    lo = np.full(size, -np.inf) if x_min is None else _vector_allow_inf("x_min", x_min, size)
    if np.any(lo > hi):
        i = int(np.flatnonzero(lo > hi)[0])
        raise ValueError(f"x_max: must be >= x_min in every entry, entry {i} has {hi[i]:g} < {lo[i]:g}")
    eye = np.eye(size)
    up, dn = np.isfinite(hi), np.isfinite(lo)
    return np.vstack([eye[up], -eye[dn]]), np.concatenate([hi[up], -lo[dn]])


def _vector_allow_inf(name, value, size):
    """A float vector of ``size`` entries; +-inf allowed (no bound), NaN refused."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(size, float(arr))
    arr = arr.reshape(-1)
    if arr.size != size:
        raise ValueError(f"{name}: must have {size} entries, got {arr.size}")
    if np.any(np.isnan(arr)):
        raise ValueError(f"{name}: must not contain NaN")
    return arr


# ========================================================================================
# 6.1.3: the finite LQR by dynamic programming, and the batch (condensed) form
# ========================================================================================


def dp_finite_lqr(A, B, Q, R, P_f, N: int):
    """The seed's dynamic programming for the finite LQR (6.4)-(6.6), with erratum 6-1 applied.

    Stage ``k`` minimises, over ``u(k)`` for a fixed ``x(k)``, the stage cost plus the cost
    to go (the two-stage minimisation (6.7) applied backwards)::

        1/2 [x; u]^T W_k [x; u],   W_k = [[Q + A^T Pi A,  A^T Pi B],
                                          [B^T Pi A,      R + B^T Pi B]],   Pi = Pi_{k+1}

    whose minimiser is ``u*(k) = K_k x(k)`` with ``K_k = -W_uu^{-1} W_ux`` and whose value is
    ``1/2 x^T Pi_k x`` with ``Pi_k = W_xx - W_xu W_uu^{-1} W_ux`` (the Schur complement),
    starting from ``Pi_N = P_f``.  Sign convention of chapter 6: ``u = K x`` (chapter 5 and
    :func:`helpers.lqr.dlqr_finite` write ``u = -K x``).

    Returns
    -------
    K : ndarray (N, m, n), ``K[k] = K_k``
    Pi : ndarray (N+1, n, n), ``V*(x(k)) = 1/2 x(k)^T Pi[k] x(k)``
    """
    from .lqr import check_system, check_weights

    A, B = check_system(A, B)
    n, m = B.shape
    Q, R, P_f = check_weights(Q, R, n, m, P_f, S_name="P_f")
    N = check_int("N", N, low=1)
    AB = np.hstack([A, B])
    stage = np.zeros((n + m, n + m))
    stage[:n, :n], stage[n:, n:] = Q, R
    K = np.empty((N, m, n))
    Pi = np.empty((N + 1, n, n))
    Pi[N] = P_f
    for k in range(N - 1, -1, -1):
        W = stage + AB.T @ Pi[k + 1] @ AB
        K[k] = -np.linalg.solve(W[n:, n:], W[n:, :n])
        P = W[:n, :n] + W[:n, n:] @ K[k]
        Pi[k] = 0.5 * (P + P.T)
    from .lqr import RICCATI_REMEDY
    warn_if_indefinite("Pi", Pi[N - 1::-1], what="the dynamic-programming recursion (6.6)",
                       remedy=RICCATI_REMEDY.replace("S_N", "P_f"), step=lambda i: N - 1 - i)
    return K, Pi


@dataclass(frozen=True)
class Prediction:
    """Condensed prediction ``X = Phi x(0) + Gamma U + Gamma_d d`` over ``x(1..N)``.

    ``X = [x(1); ...; x(N)]`` (N n), ``U = [u(0); ...; u(N-1)]`` (N m); ``Gamma`` is block
    lower triangular with blocks ``A^(k-1-j) B``; ``Gamma_d`` (N n, n_d) stacks
    ``sum_{j<k} A^j B_d`` for a disturbance ``d`` constant over the horizon (``None`` without ``B_d``).
    """

    Phi: np.ndarray
    Gamma: np.ndarray
    Gamma_d: np.ndarray | None


def prediction_matrices(A, B, N: int, Bd=None) -> Prediction:
    """:class:`Prediction` for ``x(k+1) = A x(k) + B u(k) + B_d d`` (vectorised over the diagonals)."""
    A = as_matrix("A", A, square=True)
    n = A.shape[0]
    B = as_matrix("B", B, shape=(n, None))
    m = B.shape[1]
    N = check_int("N", N, low=1)
    powers = np.empty((N + 1, n, n))
    powers[0] = np.eye(n)
    for k in range(1, N + 1):
        powers[k] = A @ powers[k - 1]
    AkB = powers[:N] @ B                                    # A^i B, i = 0..N-1
    G4 = np.zeros((N, n, N, m))
    for i in range(N):                                      # diagonal i: block (j + i, j) = A^i B
        j = np.arange(N - i)
        G4[j + i, :, j, :] = AkB[i]
    Gd = None
    if Bd is not None:
        Bd = as_matrix("Bd", Bd, shape=(n, None))
        Gd = np.cumsum(powers[:N] @ Bd, axis=0).reshape(N * n, Bd.shape[1])
    return Prediction(powers[1:].reshape(N * n, n), G4.reshape(N * n, N * m), Gd)


# ========================================================================================
# Constrained linear MPC: condensed (or sparse) QP, soft constraints, diagnosis
# ========================================================================================

#: Kinds of constraint rows, in the order of :attr:`MPCSolution.active_counts`.
KINDS = ("input", "rate", "state", "slack")
_INPUT, _RATE, _STATE, _SLACK = range(4)


class InfeasibleError(ValueError):
    """The hard MPC problem has no solution from this state; the message names the constraint.

    ``diagnosis`` is a list of ``(name, largest_violation, steps)``: the hard state
    constraints that must be violated (by at least that much, at those prediction steps)
    whatever the inputs, found by the least-violation problem of :meth:`LinearMPC.diagnose`.
    """

    def __init__(self, message, diagnosis):
        super().__init__(message)
        self.diagnosis = diagnosis


class SolverError(RuntimeError):
    """The QP solver stopped without a solution for a reason other than infeasibility."""


def _row_name(F_row, bound, state_names):
    """``x_2 <= 1`` for a row ``+-e_j``, else ``F[i] x <= f_i`` spelled out."""
    nz = np.flatnonzero(F_row)
    if nz.size == 1 and abs(abs(F_row[nz[0]]) - 1.0) < 1e-12:
        j = int(nz[0])
        name = state_names[j] if state_names is not None else f"x_{j + 1}"
        return f"{name} <= {bound:g}" if F_row[j] > 0 else f"{name} >= {-bound:g}"
    terms = " + ".join(f"{F_row[j]:g} x_{j + 1}" for j in nz)
    return f"{terms} <= {bound:g}"


@dataclass(frozen=True)
class MPCSolution:
    """One solved MPC problem.  Cheap fields are set by :meth:`LinearMPC.solve`; the
    predicted trajectory, cost and the descriptions are computed on first access.

    Attributes
    ----------
    u0 : ndarray (m,), the move to apply, ``u(0)``
    U : ndarray (N, m), the optimal input sequence
    qp : :class:`helpers.qp.QPResult` (status, multipliers, active rows, iterations, solve time)
    """

    u0: np.ndarray
    U: np.ndarray
    qp: object
    mpc: "LinearMPC"
    x0: np.ndarray
    d: np.ndarray | None
    x_ref: np.ndarray | None
    u_ref: np.ndarray | None

    @property
    def solve_time(self) -> float:
        return self.qp.solve_time

    @cached_property
    def X(self) -> np.ndarray:
        """Predicted states ``x(0..N)``, shape (N+1, n)."""
        return self.mpc.predict(self.x0, self.U, self.d)

    @cached_property
    def cost(self) -> float:
        """The MPC cost (6.6) of the prediction (with references), without the slack penalty."""
        mpc = self.mpc
        ex = self.X if self.x_ref is None else self.X - self.x_ref
        eu = self.U if self.u_ref is None else self.U - self.u_ref
        return float(0.5 * (np.einsum("ki,ij,kj->", ex[:-1], mpc.Q, ex[:-1]) + ex[-1] @ mpc.P_f @ ex[-1]
                            + np.einsum("ki,ij,kj->", eu, mpc.R, eu)))

    @cached_property
    def slack(self) -> np.ndarray:
        """Slack of each softened row of ``F`` (zeros when nothing is soft)."""
        mpc = self.mpc
        return np.maximum(self.qp.z[mpc._eps], 0.0)

    @cached_property
    def softened(self) -> list:
        """``[(name, slack, steps)]``: soft rows relaxed by more than ``1e-7``, with the
        prediction steps ``k`` where the predicted state violates the original bound."""
        mpc = self.mpc
        out = []
        for s, i in enumerate(mpc._soft_rows):
            if self.slack[s] > 1e-7:
                viol = self.X[1:] @ mpc.F[i] - mpc.f[i]
                steps = tuple(int(k) + 1 for k in np.flatnonzero(viol > 1e-7))
                out.append((mpc.row_names[i], float(self.slack[s]), steps))
        return out

    @cached_property
    def needed_rho(self) -> float:
        """``max_i sum_k lambda_{i,k}`` over the soft rows: the exact-penalty weight this
        state needs (``rho`` must exceed it for the soft problem to equal the hard one)."""
        mpc = self.mpc
        if not mpc._soft_rows.size:
            return 0.0
        lam = self.qp.lam[mpc._eps_rows]                  # lower bound eps >= 0: lam = -mu
        return float(np.max(mpc.rho + mpc.sigma * self.slack + lam))

    @cached_property
    def active_counts(self) -> np.ndarray:
        """Per kind of :data:`KINDS`: active input, rate and state rows over the horizon, and
        the number of softened rows (slack > 1e-7; an inactive slack bound)."""
        kinds = self.mpc._row_kind[self.qp.active]
        counts = np.bincount(kinds, minlength=len(KINDS) + 1)[:len(KINDS)]
        counts[_SLACK] = int(np.count_nonzero(self.slack > 1e-7))
        return counts

    @cached_property
    def first_active(self) -> np.ndarray:
        """Per kind: does it bind the first move (an input or rate row at k = 0, a state row
        at k = 1, a softened row)?"""
        mpc = self.mpc
        act = self.qp.active
        kinds, steps = mpc._row_kind[act], mpc._row_step[act]
        first = kinds[steps == np.where(kinds == _STATE, 1, 0)]
        out = np.bincount(first, minlength=len(KINDS) + 1)[:len(KINDS)] > 0
        out[_SLACK] = bool(np.any(self.slack > 1e-7))
        return out

    @cached_property
    def active(self) -> list:
        """Names of the active rows, e.g. ``"u_1 <= 1 at k=0"``, ``"x_2 <= 1 at k=3"``."""
        mpc = self.mpc
        return [mpc.describe_row(int(i), float(self.qp.lam[i])) for i in self.qp.active
                if mpc._row_kind[i] in (_INPUT, _RATE, _STATE)]


class LinearMPC:
    """Constrained linear MPC of 6.1: minimise (6.6) subject to (6.1)-(6.3) over ``N`` steps.

    Cost (with references ``x_ref``, ``u_ref`` that default to 0)::

        V = 1/2 sum_{k=0}^{N-1} (|x(k) - x_ref(k)|_Q^2 + |u(k) - u_ref(k)|_R^2) + 1/2 |x(N) - x_ref(N)|_{P_f}^2

    subject to ``x(k+1) = A x(k) + B u(k) + B_d d`` (``d`` constant over the horizon),
    ``u_min <= u(k) <= u_max`` (6.1), ``du_min <= u(k) - u(k-1) <= du_max`` (the rate
    form of (6.3), with ``u(-1) = u_prev``) for ``k = 0..N-1``, and ``F x(k) <= f`` (6.2) for
    ``k = 1..N`` (``x(0)`` is measured, not decided).

    Soft constraints: the rows of ``F`` flagged by ``soft`` get one slack each,
    ``F_i x(k) <= f_i + eps_i`` for every ``k``, ``eps_i >= 0``, penalised by
    ``rho eps_i + sigma/2 eps_i^2``.  The L1 term makes the penalty *exact*: when the hard
    problem is feasible and ``rho > sum_k lambda_{i,k}`` (its multipliers), the soft
    problem has the same solution with ``eps = 0`` (Kerrigan & Maciejowski, "Soft
    constraints and exact penalty functions in model predictive control", UKACC 2000).

    Parameters
    ----------
    A, B : (n, n), (n, m) model
    Q, R : state weight (symmetric PSD), input weight (symmetric PD)
    N : int >= 1, horizon
    P_f : "dare" (default) or (n, n) PSD matrix
        Terminal weight; ``"dare"`` is the stabilising DARE solution (:func:`helpers.lqr.dare`),
        with which the unconstrained MPC equals the infinite-horizon LQR for every ``N``.
    u_min, u_max : (m,) or scalar, +-inf allowed
    du_min, du_max : (m,) or scalar, optional, both or neither; ``du_min <= 0 <= du_max``
    F, f : (r, n), (r,), optional, state constraints ``F x <= f`` (:func:`state_bounds` for a box)
    soft : bool or (r,) bool, which rows of ``F`` are soft
    rho, sigma : float, exact-penalty weight (default 1e4) and quadratic slack weight (default 1)
    Bd : (n, n_d), optional, disturbance input of the model
    formulation : "condensed" (default: inputs only, dense Hessian) or "sparse" (inputs and
        states, the model as equality constraints)
    backend : QP backend of :mod:`helpers.qp`
    state_names : list of str, optional, used in the names of the state constraints
    """

    def __init__(self, A, B, Q, R, N, *, P_f="dare", u_min=None, u_max=None, du_min=None, du_max=None,
                 F=None, f=None, soft=False, rho: float = 1e4, sigma: float = 1.0, Bd=None,
                 formulation: str = "condensed", backend: str = "daqp", state_names=None):
        from . import qp as qp_mod
        from .lqr import check_system, check_weights, dare

        A, B = check_system(A, B)
        n, m = B.shape
        Q, R = check_weights(Q, R, n, m)
        N = check_int("N", N, low=1)
        if isinstance(P_f, str):
            if P_f != "dare":
                raise ValueError(f"P_f: must be 'dare' or an (n, n) matrix, got {P_f!r}")
            P_f = dare(A, B, Q, R)
        else:
            P_f = check_definite("P_f", as_matrix("P_f", P_f, shape=(n, n)), strict=False)
        u_min = np.full(m, -np.inf) if u_min is None else _vector_allow_inf("u_min", u_min, m)
        u_max = np.full(m, np.inf) if u_max is None else _vector_allow_inf("u_max", u_max, m)
        if np.any(u_min > u_max):
            i = int(np.flatnonzero(u_min > u_max)[0])
            raise ValueError(f"u_max: must be >= u_min in every entry, entry {i} has {u_max[i]:g} < {u_min[i]:g}")
        if (du_min is None) != (du_max is None):
            raise ValueError("du_min, du_max: give both rate limits or neither")
        has_rate = du_min is not None
        if has_rate:
            du_min = _vector_allow_inf("du_min", du_min, m)
            du_max = _vector_allow_inf("du_max", du_max, m)
            if np.any(du_min > du_max):
                i = int(np.flatnonzero(du_min > du_max)[0])
                raise ValueError(f"du_max: must be >= du_min in every entry, entry {i} has {du_max[i]:g} < {du_min[i]:g}")
            if np.any(du_min > 0) or np.any(du_max < 0):
                raise ValueError("du_min: must be <= 0 <= du_max in every entry (holding u(k) = u(k-1) must be allowed)")
        if (F is None) != (f is None):
            raise ValueError("F, f: give both or neither")
        if F is None:
            F, f = np.zeros((0, n)), np.zeros(0)
        else:
            F = np.asarray(F, dtype=float)
            if F.ndim != 2 or F.shape[1] != n:
                raise ValueError(f"F: must have shape (r, {n}) (one column per state), got {F.shape}")
            F = as_matrix("F", F) if F.size else F
            f = as_vector("f", f, size=F.shape[0]) if F.shape[0] else np.zeros(0)
        r = F.shape[0]
        soft = np.broadcast_to(np.asarray(soft, dtype=bool), (r,)) if np.ndim(soft) == 0 else np.asarray(soft, bool)
        if soft.shape != (r,):
            raise ValueError(f"soft: must be a bool or one bool per row of F ({r}), got shape {soft.shape}")
        self.rho = check_scalar("rho", rho, low=0.0, low_open=True)
        self.sigma = check_scalar("sigma", sigma, low=0.0, low_open=True)
        nd = 0
        if Bd is not None:
            Bd = as_matrix("Bd", Bd, shape=(n, None))
            nd = Bd.shape[1]
        if formulation not in ("condensed", "sparse"):
            raise ValueError(f"formulation: must be 'condensed' or 'sparse', got {formulation!r}")
        if state_names is not None and len(state_names) != n:
            raise ValueError(f"state_names: must have {n} names, got {len(state_names)}")

        self.A, self.B, self.Q, self.R, self.N, self.P_f = A, B, Q, R, N, P_f
        self.n, self.m, self.nd, self.r = n, m, nd, r
        self.u_min, self.u_max, self.du_min, self.du_max = u_min, u_max, du_min, du_max
        self.has_rate = has_rate
        self.F, self.f, self.soft, self.Bd = F, f, soft, Bd
        self.formulation, self.backend = formulation, backend
        self.row_names = [_row_name(F[i], f[i], state_names) for i in range(r)]
        self._soft_rows = np.flatnonzero(soft)
        self._hard_rows = np.flatnonzero(~soft)
        self._F_hard, self._f_hard = F[self._hard_rows], f[self._hard_rows]
        self._zeros_m = np.zeros(m)
        self.pred = prediction_matrices(A, B, N, Bd)
        self._build(qp_mod)

    # ------------------------------------------------------------------------------------
    def _build(self, qp_mod):
        n, m, N, r = self.n, self.m, self.N, self.r
        s = self._soft_rows.size
        Nm, Nn = N * m, N * n
        Rbar = np.kron(np.eye(N), self.R)
        Qbar = np.kron(np.eye(N), self.Q)
        Qbar[-n:, -n:] = self.P_f
        self._Rbar, self._Qbar = Rbar, Qbar
        Phi, Gam = self.pred.Phi, self.pred.Gamma
        # rate rows D U: u(k) - u(k-1); u(-1) = u_prev enters the bounds of row block 0
        D = np.eye(Nm) - np.eye(Nm, k=-m) if self.has_rate else np.zeros((0, Nm))
        Fbar = np.kron(np.eye(N), self.F)                   # rows (k = 1..N, i)
        E = np.zeros((N * r, s))                            # slack columns: -1 on the soft rows
        for c, i in enumerate(self._soft_rows):
            E[i::r, c] = -1.0
        n_rate, n_state = D.shape[0], Fbar.shape[0]
        if self.formulation == "condensed":
            nz = Nm + s
            GtQ = Gam.T @ Qbar
            H = np.zeros((nz, nz))
            H[:Nm, :Nm] = GtQ @ Gam + Rbar
            H[Nm:, Nm:] = self.sigma * np.eye(s)
            FG = Fbar @ Gam
            Arows = np.zeros((n_rate + n_state, nz))
            Arows[:n_rate, :Nm] = D
            Arows[n_rate:, :Nm] = FG
            Arows[n_rate:, Nm:] = E
            self._GtQ, self._Fx = GtQ, GtQ @ Phi
            self._Fd = GtQ @ self.pred.Gamma_d if self.nd else None
            self._FPhi = Fbar @ Phi
            self._FGd = Fbar @ self.pred.Gamma_d if self.nd else None
            equality = np.zeros(Arows.shape[0], bool)
            self._eps = slice(Nm, Nm + s)
            n_simple = nz
            n_eq = 0
        else:
            nz = Nm + s + Nn                               # z = [U; eps; X]
            H = np.zeros((nz, nz))
            H[:Nm, :Nm] = Rbar
            H[Nm:Nm + s, Nm:Nm + s] = self.sigma * np.eye(s)
            H[Nm + s:, Nm + s:] = Qbar
            n_eq = Nn                                       # x(k+1) - A x(k) - B u(k) = B_d d
            Aeq = np.zeros((Nn, nz))
            Aeq[:, Nm + s:] = np.eye(Nn) - np.kron(np.eye(N, k=-1), self.A)
            Aeq[:, :Nm] = -np.kron(np.eye(N), self.B)
            Arows = np.zeros((n_eq + n_rate + n_state, nz))
            Arows[:n_eq] = Aeq
            Arows[n_eq:n_eq + n_rate, :Nm] = D
            Arows[n_eq + n_rate:, Nm:Nm + s] = E
            Arows[n_eq + n_rate:, Nm + s:] = Fbar
            equality = np.zeros(Arows.shape[0], bool)
            equality[:n_eq] = True
            self._eps = slice(Nm, Nm + s)
            n_simple = Nm + s
        self._H, self._A_rows, self._n_simple, self._n_eq = H, Arows, n_simple, n_eq
        # static parts of the bounds, and the row bookkeeping (kind, prediction step, index)
        upper = np.concatenate([np.tile(self.u_max, N), np.full(s, np.inf), np.zeros(n_eq),
                                np.tile(self.du_max, N) if self.has_rate else np.zeros(0), np.tile(self.f, N)])
        lower = np.concatenate([np.tile(self.u_min, N), np.zeros(s), np.zeros(n_eq),
                                np.tile(self.du_min, N) if self.has_rate else np.zeros(0), np.full(N * r, -np.inf)])
        self._upper0, self._lower0 = upper, lower
        kind = np.concatenate([np.full(Nm, _INPUT), np.full(s, _SLACK), np.full(n_eq, -1),
                               np.full(n_rate, _RATE), np.full(n_state, _STATE)])
        step = np.concatenate([np.repeat(np.arange(N), m), np.zeros(s, int), np.zeros(n_eq, int),
                               np.repeat(np.arange(N), m)[:n_rate], np.repeat(np.arange(1, N + 1), r)])
        index = np.concatenate([np.tile(np.arange(m), N), self._soft_rows, np.zeros(n_eq, int),
                                np.tile(np.arange(m), N)[:n_rate], np.tile(np.arange(r), N)])
        self._row_kind_all = kind
        # equality rows (sparse form) are always active: count them as kind len(KINDS), dropped below
        self._row_kind = np.where(kind < 0, len(KINDS), kind)
        self._row_step, self._row_index = step, index
        self._eps_rows = np.arange(Nm, Nm + s)
        self._rho_s = np.full(s, self.rho)
        self._rate0 = n_simple + n_eq                       # first rate row (bounds shift by u_prev)
        self._state0 = n_simple + n_eq + n_rate
        self._solver = qp_mod.make_solver(H, Arows, n_simple=n_simple, equality=equality, backend=self.backend)
        # every map of x0 one step needs, in one matrix: [linear term (condensed) or A (sparse);
        # F Phi (state-row shifts, condensed); F_hard (x0 inside the hard set); 1^T (finiteness)]
        blocks = [self._Fx, self._FPhi] if self.formulation == "condensed" else [self.A]
        start = sum(b.shape[0] for b in blocks)
        blocks += [self._F_hard, np.ones((1, n))]
        self._M = np.ascontiguousarray(np.vstack(blocks))
        self._viol = slice(start, start + self._F_hard.shape[0])
        self._Nm = Nm
        self._u_lo_tol = (self.u_min - 1e-7).tolist()
        self._u_hi_tol = (self.u_max + 1e-7).tolist()

    # ------------------------------------------------------------------------------------
    def predict(self, x0, U, d=None) -> np.ndarray:
        """States ``x(0..N)`` for inputs ``U`` (N, m) from ``x0`` (and disturbance ``d``)."""
        X = self.pred.Phi @ x0 + self.pred.Gamma @ np.asarray(U, float).reshape(-1)
        if d is not None and self.nd:
            X = X + self.pred.Gamma_d @ d
        return np.vstack([x0, X.reshape(self.N, self.n)])

    def describe_row(self, i: int, lam: float = 1.0) -> str:
        """Human-readable name of QP row ``i`` (``lam`` picks the side of a two-sided row)."""
        kind, k, j = self._row_kind_all[i], int(self._row_step[i]), int(self._row_index[i])
        if kind == _INPUT:
            return (f"u_{j + 1} <= {self.u_max[j]:g}" if lam > 0 else f"u_{j + 1} >= {self.u_min[j]:g}") + f" at k={k}"
        if kind == _RATE:
            return (f"u_{j + 1}(k) - u_{j + 1}(k-1) <= {self.du_max[j]:g}" if lam > 0
                    else f"u_{j + 1}(k) - u_{j + 1}(k-1) >= {self.du_min[j]:g}") + f" at k={k}"
        if kind == _STATE:
            return f"{self.row_names[j]} at k={k}"
        if kind == _SLACK:
            return f"slack of {self.row_names[j]} >= 0"
        return f"model equation at k={k}"

    def _data(self, y, u_prev, x_ref, u_ref, d):
        """Linear term and bounds of the QP for this step (the only per-step work).

        ``y = self._M @ x0`` stacks every map of ``x0`` the QP needs (see :meth:`_build`).
        """
        N, n, m = self.N, self.n, self.m
        upper, lower = self._upper0.copy(), self._lower0.copy()
        if self.has_rate:
            upper[self._rate0:self._rate0 + m] += u_prev
            lower[self._rate0:self._rate0 + m] += u_prev
        Nm = N * m
        if self.formulation == "condensed":
            fU = y[:Nm]
            if self.r:
                upper[self._state0:] -= y[Nm:Nm + N * self.r]
                if d is not None:
                    upper[self._state0:] -= self._FGd @ d
            if d is not None:
                fU = fU + self._Fd @ d
            if x_ref is not None:
                fU = fU - self._GtQ @ x_ref[1:].reshape(-1)
            if u_ref is not None:
                fU = fU - self._Rbar @ u_ref.reshape(-1)
            fz = np.concatenate([fU, self._rho_s]) if self._rho_s.size else fU
        else:
            fX = np.zeros(N * n) if x_ref is None else -self._Qbar @ x_ref[1:].reshape(-1)
            fU = np.zeros(Nm) if u_ref is None else -self._Rbar @ u_ref.reshape(-1)
            fz = np.concatenate([fU, self._rho_s, fX])
            e0 = self._n_simple
            upper[e0:e0 + n] += y[:n]                       # A x0 in the first model equation
            if d is not None:
                upper[e0:e0 + N * n] += np.tile(self.Bd @ d, N)
            lower[e0:e0 + N * n] = upper[e0:e0 + N * n]
        return fz, upper, lower

    def _check(self, x0, u_prev, x_ref, u_ref, d):
        """Validated arguments and ``y = M x0`` (one product gives every ``x0`` term).

        Written for speed (it runs at every closed-loop step): the finiteness of ``x0`` is
        read off the last entry of ``y`` (the sum of ``x0``), scalar checks are Python.
        """
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (self.n,):
            x0 = as_vector("x0", x0, size=self.n)
        y = self._M.dot(x0)                                # (ndarray.dot: 1.7 us against 4.5 us for x0 @ M^T, numpy 2.4)
        if not math.isfinite(y[-1]):
            as_vector("x0", x0)                             # raises with the standard message
        if u_prev is None:
            u_prev = self._zeros_m
        else:
            u_prev = np.asarray(u_prev, dtype=float)
            if u_prev.shape != (self.m,):
                u_prev = as_vector("u_prev", u_prev, size=self.m)
            for v, lo, hi in zip(u_prev.tolist(), self._u_lo_tol, self._u_hi_tol):
                if not math.isfinite(v):
                    as_vector("u_prev", u_prev)
                if self.has_rate and not lo <= v <= hi:
                    raise ValueError(f"u_prev: must satisfy the input bounds (6.1), got {np.round(u_prev, 6).tolist()}")
        if x_ref is not None:
            x_ref = np.asarray(x_ref, dtype=float)
            if x_ref.ndim == 1:
                x_ref = np.broadcast_to(as_vector("x_ref", x_ref, size=self.n), (self.N + 1, self.n))
            x_ref = as_matrix("x_ref", x_ref, shape=(self.N + 1, self.n))
        if u_ref is not None:
            u_ref = np.asarray(u_ref, dtype=float)
            if u_ref.ndim == 1:
                u_ref = np.broadcast_to(as_vector("u_ref", u_ref, size=self.m), (self.N, self.m))
            u_ref = as_matrix("u_ref", u_ref, shape=(self.N, self.m))
        if d is not None:
            if not self.nd:
                raise ValueError("d: the model has no disturbance input (give Bd to LinearMPC)")
            d = as_vector("d", d, size=self.nd)
        if self._hard_rows.size:
            viol = y[self._viol] - self._f_hard
            vmax = max(viol.tolist())                       # (a few rows: the builtin max is 2.5x faster)
            if vmax > 1e-9:
                j = int(self._hard_rows[np.argmax(viol)])
                raise ValueError(f"x0: violates the hard state constraint {self.row_names[j]} "
                                 f"(by {vmax:.4g}); the state is outside the hard constraint set")
        return x0, u_prev, x_ref, u_ref, d, y

    def qp_data(self, x0, u_prev=None, *, x_ref=None, u_ref=None, d=None):
        """The QP of one step from ``x0``: ``(f, upper, lower)`` with the fixed ``H`` and rows.

        What :meth:`solve` hands the solver (linear term and the bounds of the simple and the
        general rows), after the same argument checks; for checking a solution's KKT
        conditions (:func:`helpers.qp.kkt_report`) outside the solver.
        """
        x0, u_prev, x_ref, u_ref, d, y = self._check(x0, u_prev, x_ref, u_ref, d)
        return self._data(y, u_prev, x_ref, u_ref, d)

    def solve(self, x0, u_prev=None, *, x_ref=None, u_ref=None, d=None) -> MPCSolution:
        """Solve the MPC problem from ``x0`` (with ``u(-1) = u_prev`` for the rate limits).

        Raises
        ------
        ValueError
            Bad arguments, or ``x0`` outside the hard state constraints.
        InfeasibleError
            No input sequence meets the hard constraints; the message names the state
            constraint that cannot be met, at which prediction steps, by how much.
        SolverError
            The solver stopped for another reason (iteration limit, cycling).
        """
        x0, u_prev, x_ref, u_ref, d, y = self._check(x0, u_prev, x_ref, u_ref, d)
        fz, upper, lower = self._data(y, u_prev, x_ref, u_ref, d)
        res = self._solver._solve(fz, upper, lower)
        if res.status == "infeasible":
            diag = self.diagnose(x0, u_prev, d=d)
            raise InfeasibleError(self._infeasible_message(diag), diag)
        if not res.ok:
            raise SolverError(f"solver: {self.backend} stopped with status {res.status!r} after {res.iterations} iterations")
        U = res.z[:self._Nm].reshape(self.N, self.m)
        return MPCSolution(U[0], U, res, self, x0, d, x_ref, u_ref)

    # ------------------------------------------------------------------------------------
    def diagnose(self, x0, u_prev=None, *, d=None):
        """Least total violation of the hard state constraints over all admissible inputs.

        Solves ``min sum e + 1e-6/2 |e|^2 + 1e-8/2 |U|^2`` subject to the input and rate
        limits and ``F_i x(k) <= f_i + e_{i,k}``, ``e >= 0``, for the hard rows ``i``.
        Returns ``[(name, largest e_{i,k}, steps k with e_{i,k} > 1e-6)]`` for the rows that
        must be violated; empty when the hard problem is feasible.
        """
        from . import qp as qp_mod

        x0 = as_vector("x0", x0, size=self.n)
        u_prev = np.zeros(self.m) if u_prev is None else as_vector("u_prev", u_prev, size=self.m)
        N, m, n = self.N, self.m, self.n
        hard = self._hard_rows
        h = hard.size
        if h == 0:
            return []
        Nm = N * m
        FG = np.kron(np.eye(N), self.F[hard]) @ self.pred.Gamma
        shift = np.kron(np.eye(N), self.F[hard]) @ (self.pred.Phi @ x0)
        if d is not None and self.nd:
            shift += np.kron(np.eye(N), self.F[hard]) @ (self.pred.Gamma_d @ d)
        H = np.diag(np.concatenate([np.full(Nm, 1e-8), np.full(N * h, 1e-6)]))
        fz = np.concatenate([np.zeros(Nm), np.ones(N * h)])
        rows = [np.hstack([FG, -np.eye(N * h)])]
        up = [np.tile(self.f[hard], N) - shift]
        lo = [np.full(N * h, -np.inf)]
        if self.has_rate:
            D = np.eye(Nm) - np.eye(Nm, k=-m)
            rows.insert(0, np.hstack([D, np.zeros((Nm, N * h))]))
            shift_u = np.zeros(Nm)
            shift_u[:m] = u_prev
            up.insert(0, np.tile(self.du_max, N) + shift_u)
            lo.insert(0, np.tile(self.du_min, N) + shift_u)
        upper = np.concatenate([np.tile(self.u_max, N), np.full(N * h, np.inf)] + up)
        lower = np.concatenate([np.tile(self.u_min, N), np.zeros(N * h)] + lo)
        res = qp_mod.solve_qp(H, fz, np.vstack(rows), upper, lower)
        if not res.ok:
            return [("(diagnosis failed: " + res.status + ")", float("nan"), ())]
        e = res.z[Nm:].reshape(N, h)
        out = []
        for c, i in enumerate(hard):
            steps = np.flatnonzero(e[:, c] > 1e-6)
            if steps.size:
                out.append((self.row_names[i], float(e[:, c].max()), tuple(int(k) + 1 for k in steps)))
        out.sort(key=lambda t: -t[1])
        return out

    @staticmethod
    def _infeasible_message(diag) -> str:
        if not diag:
            return "x0: the hard MPC problem is infeasible, but no single state constraint could be named"
        parts = []
        for name, viol, steps in diag[:3]:
            contiguous = steps[-1] - steps[0] == len(steps) - 1
            where = (f"k={steps[0]}" if len(steps) == 1 else f"k={steps[0]}..{steps[-1]}" if contiguous
                     else "k=" + ",".join(map(str, steps)))
            parts.append(f"'{name}' cannot be met at prediction steps {where} (it must be exceeded by up to {viol:.3g})")
        more = f" and {len(diag) - 3} more" if len(diag) > 3 else ""
        return ("x0: the hard MPC problem is infeasible from this state: " + "; ".join(parts) + more
                + " whatever the inputs within their limits; soften the constraint or relax it")


# ========================================================================================
# Plants of the chapter
# ========================================================================================


def two_mass_plant(h: float = 0.1):
    """Two 1 kg carts on a line, each tied to a wall by a 1 N/m spring and to each other by a
    0.5 N/m spring, dampers 0.1 N s/m, a force on each: state ``(p1, v1, p2, v2)`` in m and
    m/s, inputs ``(F1, F2)`` in N; zero-order hold at ``h`` s.  Returns ``(A, B)``
    (the nx = 4, nu = 2 problem of the benchmark and of the cvxpy cross-check)."""
    from .lqr import c2d

    h = check_scalar("h", h, low=0.0, low_open=True)
    k, kc, c = 1.0, 0.5, 0.1
    Ac = np.array([[0, 1, 0, 0], [-(k + kc), -c, kc, 0], [0, 0, 0, 1], [kc, 0, -(k + kc), -c]], float)
    Bc = np.array([[0, 0], [1, 0], [0, 0], [0, 1]], float)
    return c2d(Ac, Bc, h)


def two_mass_problem(N: int = 20, **kw):
    """The benchmark problem: :func:`two_mass_plant`, ``Q = I``, ``R = 0.1 I``, DARE terminal
    cost, ``|F_i| <= 1 N``, ``|dF_i| <= 0.3 N`` per step, ``|p_i| <= 1.2 m``, ``|v_i| <= 0.8 m/s``,
    from ``x0 = (1, 0, -1, 0)``.  Returns ``(mpc, x0)``; ``kw`` go to :class:`LinearMPC`."""
    A, B = two_mass_plant()
    F, f = state_bounds(-np.array([1.2, 0.8, 1.2, 0.8]), np.array([1.2, 0.8, 1.2, 0.8]))
    opts = dict(u_min=-1.0, u_max=1.0, du_min=-0.3, du_max=0.3, F=F, f=f)
    opts.update(kw)
    return LinearMPC(A, B, np.eye(4), 0.1 * np.eye(2), N, **opts), np.array([1.0, 0.0, -1.0, 0.0])


# ========================================================================================
# 6.1.4: tracking, regulation and disturbance rejection -- targets and the disturbance model
# ========================================================================================


def _target_system(A, B, C, Bd):
    A = as_matrix("A", A, square=True)
    n = A.shape[0]
    B = as_matrix("B", B, shape=(n, None))
    C = as_matrix("C", C, shape=(None, n))
    Bd = np.zeros((n, 0)) if Bd is None else as_matrix("Bd", Bd, shape=(n, None))
    m, p = B.shape[1], C.shape[0]
    M = np.block([[np.eye(n) - A, -B], [C, np.zeros((p, m))]])
    return M, Bd, n, m, p


def steady_state_target(A, B, C, r, *, Bd=None, d=None):
    """Steady state ``(x_s, u_s)`` with ``C x_s = r`` under a constant disturbance ``d``.

    Solves ``[[I - A, -B], [C, 0]] [x_s; u_s] = [B_d d; r]`` (Muske & Badgwell, "Disturbance
    modeling for offset-free linear model predictive control", J. Process Control 12, 2002).
    Square and nonsingular when the plant has as many inputs as outputs and no transmission
    zero at ``z = 1``; otherwise the least-squares/minimum-norm solution is taken, and a
    reference that no steady state reaches is refused.
    """
    M, Bd, n, m, p = _target_system(A, B, C, Bd)
    r = as_vector("r", r, size=p)
    rhs_x = np.zeros(n)
    if Bd.shape[1]:
        rhs_x = Bd @ as_vector("d", d, size=Bd.shape[1])
    rhs = np.concatenate([rhs_x, r])
    sol, *_ = np.linalg.lstsq(M, rhs, rcond=None)
    res = float(np.max(np.abs(M @ sol - rhs)))
    if res > 1e-8 * max(1.0, float(np.max(np.abs(rhs)))):
        raise ValueError(f"r: no steady state of the model gives C x_s = r (residual {res:.3g}); "
                         "the plant needs at least as many inputs as tracked outputs and no zero at z = 1")
    return sol[:n], sol[n:]


@dataclass(frozen=True)
class TargetMap:
    """The linear map ``(r, d) -> (x_s, u_s)`` of :func:`steady_state_target`, for many ``r`` at once."""

    Tr: np.ndarray      #: (n + m, p)
    Td: np.ndarray      #: (n + m, n_d)
    n: int

    def __call__(self, r, d=None):
        """Targets for ``r`` of shape (p,) or (J, p); returns ``x_s`` (.., n) and ``u_s`` (.., m)."""
        z = np.asarray(r, float) @ self.Tr.T
        if d is not None and self.Td.shape[1]:
            z = z + self.Td @ d
        return z[..., :self.n], z[..., self.n:]


def target_map(A, B, C, Bd=None) -> TargetMap:
    """:class:`TargetMap` of the model; refused unless every reference has a steady state
    (``[[I - A, -B], [C, 0]]`` of full row rank ``n + p``)."""
    M, Bd, n, m, p = _target_system(A, B, C, Bd)
    if np.linalg.matrix_rank(M) < n + p:
        raise ValueError(f"C: [[I - A, -B], [C, 0]] must have full row rank n + p = {n + p} for every reference "
                         "to have a steady state (as many inputs as tracked outputs, no plant zero at z = 1)")
    Mp = np.linalg.pinv(M)
    return TargetMap(Mp[:, n:], Mp[:, :n] @ Bd, n)


@dataclass(frozen=True)
class DisturbanceModel:
    """Augmented model for offset-free MPC: ``x+ = A x + B u + B_d d``, ``d+ = d``,
    ``y = C x + C_d d`` (Pannocchia & Rawlings, "Disturbance models for offset-free
    model-predictive control", AIChE J. 49(2), 2003)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    Bd: np.ndarray
    Cd: np.ndarray

    @property
    def augmented(self):
        """``(A_aug, B_aug, C_aug)`` of the state ``[x; d]``."""
        n, nd = self.Bd.shape
        Aa = np.block([[self.A, self.Bd], [np.zeros((nd, n)), np.eye(nd)]])
        Ba = np.vstack([self.B, np.zeros((nd, self.B.shape[1]))])
        return Aa, Ba, np.hstack([self.C, self.Cd])


def disturbance_model(A, B, C, Bd, Cd=None) -> DisturbanceModel:
    """A :class:`DisturbanceModel`, refused when the augmented state is not detectable.

    ``[x; d]`` is detectable from ``y`` iff ``(A, C)`` is detectable and
    ``rank [[A - I, B_d], [C, C_d]] = n + n_d`` (Pannocchia & Rawlings 2003, Lemma 1); the
    estimate of ``d`` is then unbiased in steady state, which removes the offset.
    """
    from .lqr import check_system, is_detectable

    A, B = check_system(A, B)
    n = A.shape[0]
    C = as_matrix("C", C, shape=(None, n))
    Bd = as_matrix("Bd", Bd, shape=(n, None))
    nd, p = Bd.shape[1], C.shape[0]
    Cd = np.zeros((p, nd)) if Cd is None else as_matrix("Cd", Cd, shape=(p, nd))
    if nd > p:
        raise ValueError(f"Bd: at most as many disturbances as measured outputs ({p}), got {nd}")
    M = np.block([[A - np.eye(n), Bd], [C, Cd]])
    if np.linalg.matrix_rank(M) < n + nd:
        raise ValueError("Bd: [[A - I, Bd], [C, Cd]] must have full column rank n + n_d, otherwise the "
                         "disturbance cannot be told apart from the state and the augmented model is not detectable")
    if not is_detectable(A, C, discrete=True):
        raise ValueError("C: (A, C) must be detectable for the state estimate to converge")
    return DisturbanceModel(A, B, C, Bd, Cd)


class SteadyStateKF:
    """Steady-state Kalman filter (:func:`helpers.kalman.steady_state`) for ``x+ = A x + B u + w``,
    ``y = C x + v`` (chapter 10), in the predict/correct order of the closed loop:
    :meth:`correct` with ``y(k)``, then :meth:`predict` with the applied ``u(k)``.

    With a :class:`DisturbanceModel` pass its ``augmented`` matrices; the estimate then holds
    ``[x_hat; d_hat]``.
    """

    def __init__(self, A, B, C, W, V, x0_hat=None):
        from . import kalman

        A = as_matrix("A", A, square=True)
        n = A.shape[0]
        B = as_matrix("B", B, shape=(n, None))
        C = as_matrix("C", C, shape=(None, n))
        _, P_post, K = kalman.steady_state(A, C, W, V)
        self.A, self.B, self.C, self.K, self.P = A, B, C, K, P_post
        self.x = np.zeros(n) if x0_hat is None else as_vector("x0_hat", x0_hat, size=n).copy()

    def correct(self, y) -> np.ndarray:
        self.x = self.x + self.K @ (y - self.C @ self.x)
        return self.x

    def predict(self, u) -> None:
        self.x = self.A @ self.x + self.B @ u


# ========================================================================================
# Controllers and the closed-loop simulator
# ========================================================================================


@dataclass(frozen=True)
class Step:
    """What a controller reports for one step."""

    u: np.ndarray
    status: str = "unconstrained"
    solution: MPCSolution | None = None


class LQRController:
    """``u = u_s - K (x - x_s)`` with the static LQR gain (5.28); ``clip=True`` saturates
    ``u`` to ``[u_min, u_max]`` and the move ``u - u(k-1)`` to ``[du_min, du_max]`` (the
    usual "clipped LQR" with actuator limits)."""

    def __init__(self, K, *, clip: bool = False, u_min=None, u_max=None, du_min=None, du_max=None):
        self.K = np.asarray(K, float)
        m = self.K.shape[0]
        self.clip = clip
        self.u_min = np.full(m, -np.inf) if u_min is None else _vector_allow_inf("u_min", u_min, m)
        self.u_max = np.full(m, np.inf) if u_max is None else _vector_allow_inf("u_max", u_max, m)
        self.du_min = None if du_min is None else _vector_allow_inf("du_min", du_min, m)
        self.du_max = None if du_max is None else _vector_allow_inf("du_max", du_max, m)

    def __call__(self, x_hat, u_prev, x_s=None, u_s=None, d_hat=None) -> Step:
        if x_s is not None and np.ndim(x_s) == 2:                 # a previewed target: LQR uses the current one
            x_s, u_s = x_s[0], u_s[0]
        e = x_hat if x_s is None else x_hat - x_s
        u = -self.K @ e if u_s is None else u_s - self.K @ e
        if not self.clip:
            return Step(u, "unconstrained")
        v = np.clip(u, self.u_min, self.u_max)
        if self.du_min is not None:
            v = np.clip(v, u_prev + self.du_min, u_prev + self.du_max)
            v = np.clip(v, self.u_min, self.u_max)
        return Step(v, "clipped" if np.any(np.abs(v - u) > 1e-12) else "unconstrained")


class MPCController:
    """:class:`LinearMPC` as a closed-loop controller; tracks ``(x_s, u_s)`` when given.

    ``on_infeasible``: ``"raise"`` (the simulator stops and reports the constraint), or
    ``"hold"`` (apply ``u(k-1)`` and record the step as infeasible).
    """

    def __init__(self, mpc: LinearMPC, on_infeasible: str = "raise"):
        if on_infeasible not in ("raise", "hold"):
            raise ValueError(f"on_infeasible: must be 'raise' or 'hold', got {on_infeasible!r}")
        self.mpc, self.on_infeasible = mpc, on_infeasible

    def __call__(self, x_hat, u_prev, x_s=None, u_s=None, d_hat=None) -> Step:
        mpc = self.mpc
        try:
            sol = mpc.solve(x_hat, u_prev, x_ref=x_s, u_ref=u_s, d=d_hat if mpc.nd else None)
        except InfeasibleError:
            if self.on_infeasible == "raise":
                raise
            return Step(np.asarray(u_prev, float).copy(), "infeasible")
        return Step(sol.u0, "softened" if sol.active_counts[_SLACK] else "optimal", sol)


@dataclass(frozen=True)
class ClosedLoop:
    """A closed-loop run of :func:`simulate` (``T`` steps done, of ``n_steps`` asked).

    Arrays are indexed by the step ``k = 0..T-1`` (``x`` has ``T + 1`` rows).  The MPC
    fields are empty/NaN for other controllers.
    """

    x: np.ndarray            #: plant states x(0..T), (T+1, n)
    u: np.ndarray            #: applied inputs, (T, m)
    y: np.ndarray            #: measurements, (T, p)
    x_hat: np.ndarray        #: state estimates used by the controller, (T, n)
    d_hat: np.ndarray        #: disturbance estimates (zeros without a disturbance model), (T, n_d)
    r: np.ndarray            #: reference of the tracked outputs, (T, p)
    status: tuple            #: per step: "optimal", "softened", "clipped", "unconstrained", "infeasible"
    active_counts: np.ndarray  #: (T, 4) active rows per kind of :data:`KINDS` over the horizon
    first_active: np.ndarray   #: (T, 4) bool, the kind binds the applied move
    solve_time: np.ndarray     #: QP solve time per step (s), NaN without a QP
    iterations: np.ndarray     #: QP iterations per step
    cost_pred: np.ndarray      #: predicted MPC cost V per step, NaN without MPC
    slack: np.ndarray          #: largest slack per step
    pred_x: np.ndarray | None  #: predicted states per step, (T, N+1, n), MPC only
    pred_u: np.ndarray | None  #: predicted inputs per step, (T, N, m), MPC only
    stopped: str               #: "" when all steps ran, else why the run stopped

    @property
    def steps(self) -> int:
        return self.u.shape[0]


def simulate(controller, A, B, x0, n_steps: int, *, C=None, u_prev=None, reference=None,
             preview: bool = False, Bd_plant=None, disturbance=None, meas_std: float = 0.0, estimator=None,
             model: DisturbanceModel | None = None, rng=None) -> ClosedLoop:
    """Closed loop of the plant ``x(k+1) = A x(k) + B u(k) + B_d,plant d(k)``, ``y = C x + v``.

    Per step ``k``: measure ``y(k)`` (noise ``v ~ N(0, meas_std^2 I)`` from ``rng``); estimate
    (``estimator.correct(y)`` when given, else the exact state, (6.5) ``y = x``); compute the
    steady-state target for the reference ``r(k)`` (:func:`steady_state_target`, with the
    estimated disturbance when ``model`` is given); ask ``controller`` for ``u(k)``; apply it to
    the plant (which may differ from the controller's model); ``estimator.predict(u)``.

    The run stops early, with ``stopped`` saying why, when the MPC is infeasible
    (:class:`InfeasibleError`, naming the constraint) or the state leaves the hard constraint
    set; it never applies a move it did not compute.

    Parameters
    ----------
    controller : :class:`LQRController` or :class:`MPCController`
    A, B : plant (possibly different from the controller's model)
    x0 : initial plant state
    n_steps : int >= 1
    C : (p, n) measured/tracked outputs (default the identity, y = x)
    reference : (n_steps, p) or (p,) reference for ``C x``; ``None`` regulates to the origin
    preview : bool
        An MPC sees the reference over its horizon (targets for ``r(k..k+N)``, the last value
        held beyond the run); otherwise ``r(k)`` is held over the horizon.
    Bd_plant, disturbance : (n, n_d) and (n_steps, n_d) or (n_d,): the true disturbance
    estimator : :class:`SteadyStateKF` on ``x`` or on the augmented ``[x; d]`` of ``model``
    model : :class:`DisturbanceModel` of the estimator (gives ``d_hat`` and the targets)
    rng : numpy Generator, required when ``meas_std > 0``
    """
    from .lqr import check_system

    A, B = check_system(A, B)
    n, m = B.shape
    n_steps = check_int("n_steps", n_steps, low=1)
    x0 = as_vector("x0", x0, size=n)
    C = np.eye(n) if C is None else as_matrix("C", C, shape=(None, n))
    p = C.shape[0]
    u_prev = np.zeros(m) if u_prev is None else as_vector("u_prev", u_prev, size=m)
    meas_std = check_scalar("meas_std", meas_std, low=0.0)
    if meas_std > 0 and rng is None:
        raise ValueError("rng: a numpy Generator is required when meas_std > 0")
    if reference is None:
        ref = None
    else:
        ref = np.asarray(reference, float)
        ref = np.broadcast_to(as_vector("reference", ref, size=p), (n_steps, p)) if ref.ndim == 1 else \
            as_matrix("reference", ref, shape=(n_steps, p))
    if (Bd_plant is None) != (disturbance is None):
        raise ValueError("Bd_plant, disturbance: give both or neither")
    if Bd_plant is not None:
        Bd_plant = as_matrix("Bd_plant", Bd_plant, shape=(n, None))
        dist = np.asarray(disturbance, float)
        dist = np.broadcast_to(as_vector("disturbance", dist, size=Bd_plant.shape[1]), (n_steps, Bd_plant.shape[1])) \
            if dist.ndim == 1 else as_matrix("disturbance", dist, shape=(n_steps, Bd_plant.shape[1]))
    mpc = controller.mpc if isinstance(controller, MPCController) else None
    if mpc is not None:
        hard = mpc._hard_rows
        if hard.size and np.any(mpc.F[hard] @ x0 - mpc.f[hard] > 1e-9):
            j = int(hard[np.argmax(mpc.F[hard] @ x0 - mpc.f[hard])])
            raise ValueError(f"x0: outside the hard state constraint {mpc.row_names[j]}")
    nd = model.Bd.shape[1] if model is not None else 0
    tA, tB = (mpc.A, mpc.B) if mpc is not None else (A, B)      # the controller's model for targets
    targets = None
    if ref is not None or nd:
        targets = target_map(model.A, model.B, model.C, model.Bd) if model is not None else target_map(tA, tB, C)
        padded = None
        if ref is not None and preview and mpc is not None:
            padded = np.vstack([ref, np.repeat(ref[-1:], mpc.N, axis=0)])
    noise = rng.standard_normal((n_steps, p)) * meas_std if meas_std > 0 else np.zeros((n_steps, p))

    xs = np.empty((n_steps + 1, n))
    us = np.empty((n_steps, m))
    ys = np.empty((n_steps, p))
    xh = np.empty((n_steps, n))
    dh = np.zeros((n_steps, max(nd, 1)))
    rs = np.zeros((n_steps, p))
    status = []
    counts = np.zeros((n_steps, len(KINDS)), int)
    first = np.zeros((n_steps, len(KINDS)), bool)
    t_solve = np.full(n_steps, np.nan)
    iters = np.zeros(n_steps, int)
    cost = np.full(n_steps, np.nan)
    slack = np.zeros(n_steps)
    pred_x = np.full((n_steps, mpc.N + 1, n), np.nan) if mpc is not None else None
    pred_u = np.full((n_steps, mpc.N, m), np.nan) if mpc is not None else None
    xs[0] = x = x0
    stopped = ""
    T = n_steps
    for k in range(n_steps):
        y = C @ x + noise[k]
        ys[k] = y
        if estimator is None:
            x_hat, d_hat = x, None
        else:
            z = estimator.correct(y)
            x_hat, d_hat = z[:n], (z[n:] if nd else None)
        xh[k] = x_hat
        if nd:
            dh[k] = d_hat
        x_s = u_s = None
        if targets is not None:
            r_k = ref[k] if ref is not None else np.zeros(p)
            rs[k] = r_k
            if padded is not None:
                x_s, u_s = targets(padded[k:k + mpc.N + 1], d_hat)
                u_s = u_s[:-1]
            else:
                x_s, u_s = targets(r_k, d_hat)
        try:
            step = controller(x_hat, u_prev, x_s, u_s, d_hat)
        except ValueError as exc:                       # InfeasibleError, or the state left the hard set
            stopped = f"step {k}: {exc}"
            T = k
            break
        u = step.u
        us[k] = u
        status.append(step.status)
        sol = step.solution
        if sol is not None:
            counts[k] = sol.active_counts
            first[k] = sol.first_active
            t_solve[k] = sol.solve_time
            iters[k] = sol.qp.iterations
            cost[k] = sol.cost
            slack[k] = float(sol.slack.max(initial=0.0))
            pred_x[k] = sol.X
            pred_u[k] = sol.U
        x = A @ x + B @ u
        if Bd_plant is not None:
            x = x + Bd_plant @ dist[k]
        xs[k + 1] = x
        if estimator is not None:
            estimator.predict(u)
        u_prev = u
    cut = slice(0, T)
    return ClosedLoop(xs[:T + 1], us[cut], ys[cut], xh[cut], dh[cut, :max(nd, 1)] if nd else dh[cut, :0],
                      rs[cut], tuple(status), counts[cut], first[cut], t_solve[cut], iters[cut], cost[cut],
                      slack[cut], None if pred_x is None else pred_x[cut], None if pred_u is None else pred_u[cut],
                      stopped)


def violation(run: ClosedLoop, F=None, f=None, u_min=None, u_max=None, du_min=None, du_max=None) -> dict:
    """Largest violation (>= 0) of each kind of constraint along a closed-loop run."""
    check_instance("run", run, ClosedLoop, "a ClosedLoop (from helpers.mpc.simulate)")
    out = {}
    if F is not None:
        out["state"] = float(max(0.0, np.max(run.x[1:] @ as_array("F", F).T - as_array("f", f))))
    if u_min is not None:
        out["input"] = float(max(0.0, np.max(run.u - u_max), np.max(u_min - run.u)))
    if du_min is not None:
        du = np.diff(np.vstack([np.zeros(run.u.shape[1]), run.u]), axis=0)
        out["rate"] = float(max(0.0, np.max(du - du_max), np.max(du_min - du)))
    return out


def compare_controllers(A, B, Q, R, N, x0, n_steps, *, u_min, u_max, du_min=None, du_max=None,
                        F=None, f=None, soft=False):
    """Unconstrained LQR, clipped LQR and MPC (DARE terminal cost) on the same plant and run.

    Returns ``{name: (ClosedLoop, realised cost, violations)}`` for ``"LQR"``, ``"clipped LQR"``,
    ``"MPC"``; the realised cost is ``1/2 sum_k x^T Q x + u^T R u`` over the run
    (:func:`helpers.lqr.lqr_cost`) and the violations those of :func:`violation`.
    A run that the hard MPC cannot continue ends early (its ``stopped`` says why).
    """
    from .lqr import dlqr, lqr_cost

    K, _, _ = dlqr(A, B, Q, R)
    lims = dict(u_min=u_min, u_max=u_max, du_min=du_min, du_max=du_max)
    ctrl = {"LQR": LQRController(K), "clipped LQR": LQRController(K, clip=True, **lims),
            "MPC": MPCController(LinearMPC(A, B, Q, R, N, F=F, f=f, soft=soft, **lims))}
    out = {}
    for name, c in ctrl.items():
        run = simulate(c, A, B, x0, n_steps)
        out[name] = (run, lqr_cost(run.x, run.u, Q, R), violation(run, F, f, **lims))
    return out
