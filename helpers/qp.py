"""The QP solver of chapter 6, behind one small interface so that it can be exchanged.

Every model predictive controller of :mod:`helpers.mpc` solves, at each step, the convex
quadratic program::

    minimise    1/2 z^T H z + f^T z
    subject to  lb <= z[:n_simple] <= ub          (simple bounds, e.g. input limits (6.1))
                bl <= A z <= bu                    (general rows, e.g. (6.2) and rate limits)
                A_eq z = b_eq                      (rows flagged ``equality``, sparse form only)

with ``H`` positive definite.  :func:`make_solver` returns a :class:`QPSolver` for fixed
``H`` and ``A``; its :meth:`QPSolver.solve` takes the data that change from one MPC step
to the next (``f`` and the bounds) and returns a :class:`QPResult`.  :func:`solve_qp`
is the one-shot form.  Only this module imports a solver.

Backends
--------
``"daqp"`` (default, the runtime dependency pinned in ``environment.txt``): DAQP, a dual
active-set solver for dense QPs (Arnström, Bemporad & Axehill, "A dual active-set solver
for embedded quadratic programming using recursive LDL^T updates", IEEE TAC 67(8), 2022;
MIT licence, no dependencies).  Its workspace keeps the factorisation of ``H`` and the
last active set, so a closed-loop step is warm-started.  It returns the exact active set
and multipliers, which :func:`kkt_report` checks against the KKT conditions (5.18)-(5.22).

``"osqp"`` (optional; not a runtime dependency, used by the benchmark for the solver
comparison): OSQP, a sparse ADMM solver (Stellato et al., "OSQP: an operator splitting
solver for quadratic programs", Math. Prog. Comp. 12, 2020).  It returns approximate
multipliers; its active set is read off them with a tolerance.

Multiplier convention (both backends): one ``lam[i]`` per constraint row (simple bounds
first, then the rows of ``A``); ``lam[i] > 0`` when the upper bound of row ``i`` is active,
``< 0`` when the lower one is, 0 when neither, so that ``H z + f + [I; A]^T lam = 0``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .validation import as_array, as_matrix, as_vector, check_definite, check_int

#: DAQP's exit flags (``include/constants.h`` of DAQP) and our status strings.
DAQP_STATUS = {1: "optimal", 2: "optimal", -1: "infeasible", -2: "cycling", -3: "unbounded",
               -4: "iteration limit", -5: "nonconvex", -6: "overdetermined initial active set"}

BACKENDS = ("daqp", "osqp")

#: Primal feasibility tolerance passed to the solver (DAQP's default is 1e-6).
PRIMAL_TOL = 1e-9


@dataclass(frozen=True)
class QPResult:
    """Solution of one QP.

    Attributes
    ----------
    z : ndarray or None
        The minimiser (``None`` unless ``status == "optimal"``).
    objective : float
        ``1/2 z^T H z + f^T z`` at ``z`` (``nan`` when there is no solution).
    status : str
        ``"optimal"``, ``"infeasible"``, ``"unbounded"``, ``"iteration limit"``, ...
    lam : ndarray or None
        Multipliers, one per row (simple bounds first), sign convention of the module.
    active : ndarray of int (property)
        Indices of the active rows (``lam != 0`` for DAQP; ``|lam| > 1e-7`` for OSQP).
    iterations : int
    solve_time : float
        Wall-clock seconds of the solver call alone (``time.perf_counter``).
    """

    z: np.ndarray | None
    objective: float
    status: str
    lam: np.ndarray | None
    iterations: int
    solve_time: float
    active_tol: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status == "optimal"

    @cached_property
    def active(self) -> np.ndarray:
        if self.lam is None:
            return np.zeros(0, dtype=int)
        return np.flatnonzero(np.abs(self.lam) > self.active_tol)


def _bounds(name, value, size, default):
    if value is None:
        return np.full(size, default)
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size != size:
        raise ValueError(f"{name}: must have {size} entries, got {arr.size}")
    if np.any(np.isnan(arr)):
        raise ValueError(f"{name}: must not contain NaN")
    return arr


class QPSolver:
    """A QP with fixed ``H`` and ``A``; :meth:`solve` takes ``f`` and the bounds.

    Made by :func:`make_solver`, which validates ``H`` and ``A`` once.  :meth:`solve` only
    checks sizes (it runs at every MPC step): pass finite ``f`` and bounds with
    ``lower <= upper`` (``+-inf`` means no bound).
    """

    def __init__(self, H, A, n_simple, equality, backend, primal_tol):
        self.H, self.A, self.n_simple = H, A, n_simple
        self.n = H.shape[0]
        self.m = n_simple + A.shape[0]
        self.equality = equality
        self.backend = backend
        self.primal_tol = primal_tol
        self._model = None
        self._set_up = False

    # -- backends -------------------------------------------------------------------------
    def _solve_daqp(self, f, upper, lower):
        if self._model is None:
            import daqp

            self._model = daqp.Model()
            self._sense = np.zeros(self.m, dtype=np.int32)
            self._sense[self.n_simple:][self.equality] = 5
        t0 = time.perf_counter()
        if not self._set_up:
            flag, _ = self._model.setup(self.H, f, self.A, upper, lower, self._sense)
            self._model.settings = {"primal_tol": self.primal_tol}
            self._set_up = flag >= 0
            if not self._set_up:
                return None, np.nan, DAQP_STATUS.get(flag, f"error {flag}"), None, 0, time.perf_counter() - t0
        else:
            self._model.update(f=f, bupper=upper, blower=lower)
        z, fval, flag, info = self._model.solve()
        elapsed = time.perf_counter() - t0
        status = DAQP_STATUS.get(flag, f"error {flag}")
        if status != "optimal":
            # the working set of a failed solve is meaningless: start the next solve afresh
            self._set_up = False
            return None, np.nan, status, None, int(info["iterations"]), elapsed
        return np.asarray(z), float(fval), status, np.asarray(info["lam"]), int(info["iterations"]), elapsed

    def _solve_osqp(self, f, upper, lower):
        import osqp
        import scipy.sparse as sp

        if self._model is None:
            P = sp.triu(sp.csc_matrix(self.H), format="csc")
            Afull = sp.vstack([sp.eye(self.n_simple, self.n, format="csc"), sp.csc_matrix(self.A)], format="csc")
            self._model = osqp.OSQP()
            self._model.setup(P, f, Afull, lower, upper, verbose=False, eps_abs=1e-3, eps_rel=1e-3,
                              polishing=False)
        else:
            self._model.update(q=f, l=lower, u=upper)
        t0 = time.perf_counter()
        res = self._model.solve(raise_error=False)
        elapsed = time.perf_counter() - t0
        status = str(res.info.status)
        if status not in ("solved", "solved inaccurate"):
            status = "infeasible" if "infeasible" in status else status
            return None, np.nan, status, None, int(res.info.iter), elapsed
        z = np.asarray(res.x)
        return z, float(0.5 * z @ self.H @ z + f @ z), "optimal", np.asarray(res.y), int(res.info.iter), elapsed

    # -- public ---------------------------------------------------------------------------
    def solve(self, f, upper, lower) -> QPResult:
        """Solve with linear term ``f`` (size n) and bounds ``lower <= [z[:n_simple]; A z] <= upper``
        (size ``n_simple + rows of A``), all float ndarrays."""
        f, upper, lower = (np.asarray(v, dtype=float) for v in (f, upper, lower))
        if f.shape != (self.n,) or upper.shape != (self.m,) or lower.shape != (self.m,):
            raise ValueError(f"f, upper, lower: must have sizes {self.n}, {self.m}, {self.m}, got "
                             f"{np.shape(f)}, {np.shape(upper)}, {np.shape(lower)}")
        return self._solve(f, upper, lower)

    def _solve(self, f, upper, lower) -> QPResult:
        """:meth:`solve` without the size checks (the inner loop of :class:`helpers.mpc.LinearMPC`)."""
        if self.backend == "daqp":
            return QPResult(*self._solve_daqp(f, upper, lower))
        return QPResult(*self._solve_osqp(f, upper, lower), active_tol=1e-7)


def make_solver(H, A=None, *, n_simple: int | None = None, equality=None, backend: str = "daqp",
                primal_tol: float = PRIMAL_TOL) -> QPSolver:
    """A :class:`QPSolver` for ``min 1/2 z^T H z + f^T z`` with rows ``[z[:n_simple]; A z]``.

    Parameters
    ----------
    H : array_like, (n, n)
        Symmetric positive definite Hessian.
    A : array_like, (r, n), optional
        General constraint rows (none if omitted).
    n_simple : int, optional
        Number of leading variables with simple bounds (default: all ``n``).
    equality : array_like of bool, (r,), optional
        Rows of ``A`` that are equalities (then give ``lower == upper`` for them).
    backend : {"daqp", "osqp"}
    primal_tol : float
        Primal feasibility tolerance of the solver.
    """
    H = check_definite("H", as_matrix("H", H, square=True))
    n = H.shape[0]
    A = np.zeros((0, n)) if A is None else np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[1] != n:
        raise ValueError(f"A: must have {n} columns (one per variable), got shape {A.shape}")
    if A.size and not np.all(np.isfinite(A)):
        raise ValueError("A: must be finite (contains NaN or inf)")
    n_simple = n if n_simple is None else check_int("n_simple", n_simple, low=0, high=n)
    equality = np.zeros(A.shape[0], bool) if equality is None else np.asarray(equality, bool).reshape(-1)
    if equality.size != A.shape[0]:
        raise ValueError(f"equality: must have one entry per row of A ({A.shape[0]}), got {equality.size}")
    if backend not in BACKENDS:
        raise ValueError(f"backend: must be one of {BACKENDS}, got {backend!r}")
    return QPSolver(np.ascontiguousarray(H), np.ascontiguousarray(A), n_simple, equality, backend, primal_tol)


def solve_qp(H, f, A=None, upper=None, lower=None, *, n_simple: int | None = None, equality=None,
             backend: str = "daqp", primal_tol: float = PRIMAL_TOL) -> QPResult:
    """One-shot :func:`make_solver` + :meth:`QPSolver.solve`; missing bounds are ``+-inf``.

    ``upper``/``lower`` have one entry per row: ``n_simple`` simple bounds, then one per row of ``A``.
    """
    solver = make_solver(H, A, n_simple=n_simple, equality=equality, backend=backend, primal_tol=primal_tol)
    f = as_vector("f", f, size=solver.n)
    upper = _bounds("upper", upper, solver.m, np.inf)
    lower = _bounds("lower", lower, solver.m, -np.inf)
    bad = np.flatnonzero(lower > upper)
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"lower: must be <= upper in every row, row {i} has {lower[i]:g} > {upper[i]:g}")
    return solver.solve(f, upper, lower)


def kkt_report(H, f, A, upper, lower, z, lam, *, n_simple: int | None = None) -> dict:
    """The KKT conditions (5.18)-(5.22) of 5.1.3 at a solver's ``(z, lam)``.

    The two-sided rows ``lower <= G z <= upper`` (``G = [I_simple; A]``) are written as the
    one-sided ``g(z) = G_fin z - g_fin <= 0`` of (5.17) -- the finite upper bounds, then the
    finite lower bounds with the sign flipped -- with multipliers
    ``beta = [max(lam, 0); max(-lam, 0)]`` on those rows, and checked by
    :func:`helpers.optimization.kkt_residuals` (stationarity, complementarity, primal and
    dual feasibility; the last also fails when a multiplier sits on a missing bound).
    Returns its dict plus ``n_active``.
    """
    from .optimization import QP, kkt_residuals

    H = as_matrix("H", H, square=True)
    n = H.shape[0]
    n_simple = n if n_simple is None else n_simple
    A = np.zeros((0, n)) if A is None else as_array("A", A)
    G = np.vstack([np.eye(n)[:n_simple], A])
    upper, lower, lam = (as_array(name, v) for name, v in (("upper", upper), ("lower", lower), ("lam", lam)))
    f, z = as_array("f", f), as_array("z", z)
    fin_u, fin_l = np.isfinite(upper), np.isfinite(lower)
    Gi = np.vstack([G[fin_u], -G[fin_l]])
    gi = np.concatenate([upper[fin_u], -lower[fin_l]])
    beta = np.concatenate([np.maximum(lam, 0.0)[fin_u], np.maximum(-lam, 0.0)[fin_l]])
    stray = np.concatenate([np.maximum(lam, 0.0)[~fin_u], np.maximum(-lam, 0.0)[~fin_l]])
    qp = QP(H, f, np.zeros((0, n)), np.zeros(0), Gi, gi)
    out = kkt_residuals(qp, z, np.zeros(0), beta)
    out["dual"] = max(out["dual"], float(np.max(stray, initial=0.0)))
    out["n_active"] = int(np.count_nonzero(lam))
    return out
