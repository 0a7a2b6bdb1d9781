"""Chapter 2, *Modern Control System*: state-space models, controllability, observability,
pole placement, observers and Lyapunov stability.

The seed leaves chapter 2 empty; this module is built from the standard references:

* [Ogata] K. Ogata, *Modern Control Engineering*, 5th ed., Prentice Hall, 2010:
  ch. 9 (state-space analysis: canonical forms 9-2, transfer matrix 9-3, solution and
  e^{At} 9-4, controllability 9-6, observability 9-7), ch. 10 (pole placement 10-2,
  Ackermann's formula, observers 10-5, servo systems 10-7), Lyapunov analysis.
* [FPE] G. F. Franklin, J. D. Powell, A. Emami-Naeini, *Feedback Control of Dynamic
  Systems*, 7th ed., Pearson, 2015: ch. 7 (state-space design: canonical forms 7.4,
  control law 7.5, estimator 7.7, compensator and separation 7.8, integral control 7.10).
* [AM] K. J. Astrom, R. M. Murray, *Feedback Systems*, 2nd ed., Princeton, 2021: ch. 6
  (linear systems, the matrix exponential), ch. 7 (reachability, state feedback,
  integral action), ch. 8 (observability, observers, the separation principle).
* [MVL] C. Moler, C. Van Loan, "Nineteen dubious ways to compute the exponential of a
  matrix, twenty-five years later", SIAM Review 45(1), 2003.
* [KNV] J. Kautsky, N. K. Nichols, P. Van Dooren, "Robust pole assignment in linear
  state feedback", Int. J. Control 41(5), 1985 (the method behind
  ``scipy.signal.place_poles``, with Tits & Yang's variant).
* [VL78] C. Van Loan, "Computing integrals involving the matrix exponential", IEEE TAC
  23(3), 1978 (finite-horizon Gramians by one block exponential).

Layers
------
1. **Models**: :class:`StateSpace`, :func:`check_ss`, :func:`check_tf`,
   :func:`similarity`, :func:`modal_form`, :func:`tf2ss` (controllable / observable
   canonical forms), :func:`ss2tf`, :func:`controllable_form_transform`.
2. **Solution**: :func:`expm_taylor` (the naive series), :func:`expm_squaring` (scaling
   and squaring), :func:`expm_eig` (diagonalisation), :func:`state_solution` (``x(t)`` for
   an initial state and a constant input, exact), :func:`propagate`,
   :func:`modal_decomposition`.
3. **Structure**: :func:`ctrb`, :func:`obsv`, :func:`numerical_rank`, :func:`pbh`,
   :func:`uncontrollable_modes`, :func:`unobservable_modes`, :func:`is_controllable`,
   :func:`is_observable`, :func:`unstable_eigenvalues`, :func:`is_stabilizable`,
   :func:`is_detectable` (also used by :mod:`helpers.lqr`),
   :func:`staircase`, :func:`balance`, :func:`minimal_realization`, :func:`tf_minreal`,
   :func:`dual`.
4. **Lyapunov and Gramians**: :func:`lyapunov`, :func:`lyapunov_kron`,
   :func:`lyapunov_stability`, :func:`gramian` (finite and infinite horizon),
   :func:`min_energy_input`.
5. **Design**: :func:`check_poles`, :func:`acker`, :func:`place`, :func:`observer_gain`,
   :func:`eigenvalue_condition`, :func:`perturbed_eigenvalues`,
   :func:`observer_controller`, :func:`integral_action`.

Conventions: ``x' = A x + B u``, ``y = C x + D u``; feedback ``u = -K x`` (the seed's sign,
as in :mod:`helpers.lqr`); observer ``xhat' = A xhat + B u + L (y - C xhat)``; Lyapunov
``A^T P + P A = -Q``; polynomials in descending powers (numpy/scipy).  Reference
tracking by a feedforward gain reuses :func:`helpers.lqr.feedforward_gain`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.signal

from .validation import as_complex, as_matrix, as_vector, check_definite, check_int, check_scalar

#: Relative tolerance of the rank decisions of the PBH test (as in :mod:`helpers.lqr`).
PBH_TOL = 1e-9
#: Pole-placement methods of :func:`place`: scipy's Tits-Yang and KNV method 0, Ackermann.
METHODS = ("YT", "KNV0", "acker")

# ----------------------------------------------------------------------------------------
# 1. Models
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StateSpace:
    """``x' = A x + B u``, ``y = C x + D u`` with ``n`` states, ``m`` inputs, ``p`` outputs."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    @property
    def n(self) -> int:
        return self.A.shape[0]

    @property
    def m(self) -> int:
        return self.B.shape[1]

    @property
    def p(self) -> int:
        return self.C.shape[0]


def check_ss(A, B, C=None, D=None) -> StateSpace:
    """Validated model: ``A`` n x n, ``B`` n x m, ``C`` p x n (default ``I``), ``D`` p x m
    (default 0), all finite; the message names the argument."""
    A = as_matrix("A", A, square=True)
    n = A.shape[0]
    B = as_matrix("B", B)
    if B.shape[0] != n:
        raise ValueError(f"B: must have {n} rows to match A {A.shape}, got shape {B.shape}")
    C = np.eye(n) if C is None else as_matrix("C", C)
    if C.shape[1] != n:
        raise ValueError(f"C: must have {n} columns to match A {A.shape}, got shape {C.shape}")
    p, m = C.shape[0], B.shape[1]
    if D is None:
        D = np.zeros((p, m))
    elif np.ndim(D) == 0:
        D = np.full((p, m), check_scalar("D", D.item() if isinstance(D, np.ndarray) else D))
    else:
        D = as_matrix("D", np.atleast_2d(D), shape=(p, m))
    return StateSpace(A, B, C, D)


def _pair(A, B, name="B"):
    """``A`` square and ``B`` (or ``C^T``) with as many rows; ``name`` for the message."""
    A = as_matrix("A", A, square=True)
    B = as_matrix(name, B)
    if name == "C":
        if B.shape[1] != A.shape[0]:
            raise ValueError(f"C: must have {A.shape[0]} columns to match A {A.shape}, got shape {B.shape}")
    elif B.shape[0] != A.shape[0]:
        raise ValueError(f"{name}: must have {A.shape[0]} rows to match A {A.shape}, got shape {B.shape}")
    return A, B


def check_tf(num, den, *, proper: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Validated SISO transfer function ``num(s)/den(s)`` (descending powers).

    Leading zeros are dropped; the denominator is made monic.  Refused: non-finite
    coefficients, a zero denominator, a constant denominator, and (``proper=True``) an
    improper function (``deg num > deg den``), which has no state-space model
    ``C (sI - A)^{-1} B + D``.
    """
    num = as_vector("num", np.atleast_1d(num))
    den = as_vector("den", np.atleast_1d(den))
    if not np.any(den):
        raise ValueError("den: must not be the zero polynomial (all coefficients are 0)")
    den = np.trim_zeros(den, "f")
    num = np.trim_zeros(num, "f")
    if num.size == 0:
        num = np.zeros(1)
    if den.size < 2:
        raise ValueError(f"den: must have degree >= 1 (a constant denominator is a static gain, "
                         f"with no state), got {den.tolist()}")
    if proper and num.size > den.size:
        raise ValueError(f"num: the transfer function must be proper, deg num = {num.size - 1} > "
                         f"deg den = {den.size - 1} (an improper one has no realisation "
                         "C (sI - A)^-1 B + D)")
    lead = den[0]
    return num / lead, den / lead


def similarity(A, B, C, D, T) -> StateSpace:
    """The model in the coordinates ``z`` with ``x = T z``: ``(T^-1 A T, T^-1 B, C T, D)``.

    Eigenvalues, transfer function and Markov parameters ``C A^k B`` are invariant; the
    controllability matrix becomes ``T^-1 ctrb(A, B)`` ([Ogata] 9-2, [FPE] 7.4).
    """
    sys = check_ss(A, B, C, D)
    T = as_matrix("T", T, shape=(sys.n, sys.n))
    diagonal = not np.any(T - np.diag(np.diag(T)))
    if (diagonal and not np.all(np.diag(T))) or (not diagonal and np.linalg.cond(T) > 1e12):
        # a diagonal T (a change of units) is inverted exactly, whatever its condition number
        raise ValueError(f"T: must be nonsingular (condition number {np.linalg.cond(T):.3g})")
    return StateSpace(np.linalg.solve(T, sys.A @ T), np.linalg.solve(T, sys.B), sys.C @ T, sys.D)


def modal_form(A, B, C, D=None) -> tuple[StateSpace, np.ndarray]:
    """Real modal (block-diagonal) form and its ``T`` (``x = T z``).

    A real eigenvalue gives a 1 x 1 block; a pair ``sigma +- j omega`` with eigenvector
    ``v_r + j v_i`` gives the columns ``[v_r, v_i]`` and the block
    ``[[sigma, omega], [-omega, sigma]]``.  Needs a diagonalisable ``A`` (distinct
    eigenvalues are enough); a defective one is refused.
    """
    sys = check_ss(A, B, C, D)
    lam, V = np.linalg.eig(sys.A)
    if np.linalg.cond(V) > 1e10:
        raise ValueError("A: is (nearly) defective (eigenvector matrix condition number "
                         f"{np.linalg.cond(V):.3g}), it has no modal form; use the Jordan form")
    cols, used = [], np.zeros(lam.size, bool)
    order = np.argsort(-lam.real, kind="stable")
    for i in order:
        if used[i]:
            continue
        used[i] = True
        if abs(lam[i].imag) <= 1e-12 * max(1.0, abs(lam[i])):
            cols.append(V[:, i].real / np.linalg.norm(V[:, i].real))
        else:
            j = next(k for k in order if not used[k] and abs(lam[k] - np.conj(lam[i])) <= 1e-8 * max(1.0, abs(lam[i])))
            used[j] = True
            v = V[:, i] if lam[i].imag > 0 else V[:, j]
            cols += [v.real, v.imag]
    T = np.column_stack(cols)
    return similarity(sys.A, sys.B, sys.C, sys.D, T), T


def tf2ss(num, den, *, form: str = "controllable") -> StateSpace:
    """State-space realisation of ``num/den`` in a canonical form ([Ogata] 9-2, [FPE] 7.4).

    With ``den = s^n + a_1 s^{n-1} + ... + a_n`` and ``num = b_0 s^n + ... + b_n``
    (padded to degree ``n``):

    * ``"controllable"``: ``A`` has ones on the superdiagonal and the last row
      ``[-a_n, ..., -a_1]``, ``B = e_n``, ``C = [b_n - a_n b_0, ..., b_1 - a_1 b_0]``,
      ``D = b_0``; the states are ``x_1 = w, x_2 = w', ...`` with ``den(d/dt) w = u``.
    * ``"observable"``: the dual, ``(A^T, C^T, B^T, D)``.

    ``scipy.signal.tf2ss`` (and python-control without slycot) return the controllable
    form with the states in reverse order (first row ``-a``, ``B = e_1``).
    """
    num, den = check_tf(num, den)
    n = den.size - 1
    b = np.concatenate([np.zeros(n + 1 - num.size), num])
    a = den[1:]
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1, :] = -a[::-1]
    B = np.zeros((n, 1))
    B[-1, 0] = 1.0
    C = (b[1:] - a * b[0])[::-1][None, :]
    D = np.array([[b[0]]])
    if form == "controllable":
        return StateSpace(A, B, C, D)
    if form == "observable":
        return StateSpace(A.T.copy(), C.T.copy(), B.T.copy(), D)
    raise ValueError(f"form: must be 'controllable' or 'observable', got {form!r}")


def ss2tf(A, B, C, D=None, *, input: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Transfer functions from input ``input`` to every output: ``num`` (p, n+1), ``den`` (n+1,).

    ``den = det(sI - A)`` from the eigenvalues; the numerators from the determinant
    identity ``c adj(sI - A) b = det(sI - A + b c) - det(sI - A)``, so
    ``num_i = det(sI - A + b c_i) - den + d_i den`` ([Ogata] 9-3).  The result is not
    reduced: cancel common factors with :func:`tf_minreal`.
    """
    sys = check_ss(A, B, C, D)
    input = check_int("input", input, low=0, high=sys.m - 1)
    den = np.real(np.poly(sys.A))
    b = sys.B[:, input:input + 1]
    num = np.empty((sys.p, sys.n + 1))
    for i in range(sys.p):
        num[i] = np.real(np.poly(sys.A - b @ sys.C[i:i + 1])) - den + sys.D[i, input] * den
    return num, den


def controllable_form_transform(A, B) -> np.ndarray:
    """``T`` with ``T^-1 A T`` in controllable canonical form and ``T^-1 B = e_n`` (single input).

    ``T = ctrb(A, B) W`` with ``W`` the upper-left triangular Hankel matrix of the
    characteristic coefficients ``[[a_{n-1}, ..., a_1, 1], [a_{n-2}, ..., 1, 0], ...,
    [1, 0, ..., 0]]`` ([Ogata] 10-2, method 1 of the pole-placement derivation).
    """
    A, B = _pair(A, B)
    if B.shape[1] != 1:
        raise ValueError(f"B: must have one column (single input), got {B.shape[1]}")
    _refuse_uncontrollable(A, B)
    n = A.shape[0]
    a = np.real(np.poly(A))[1:]
    W = np.zeros((n, n))
    for i in range(n):
        W[i, :n - i] = np.concatenate([a[:n - 1 - i][::-1], [1.0]])
    return ctrb(A, B) @ W


# ----------------------------------------------------------------------------------------
# 2. Solution x(t) and the matrix exponential
# ----------------------------------------------------------------------------------------


def expm_taylor(A, terms: int = 60) -> np.ndarray:
    """The truncated series ``sum_{k < terms} A^k / k!`` with no scaling ([MVL] method 1).

    Only for showing why it is not used: for ``||A||`` of a few tens the terms grow to
    ``||A||^k / k!`` (about 1e20 for ``||A|| = 50``) before they shrink, and the
    cancellation leaves an error of about ``eps`` times the largest term.
    """
    A = as_matrix("A", A, square=True)
    terms = check_int("terms", terms, low=1)
    E = np.eye(A.shape[0])
    term = np.eye(A.shape[0])
    for k in range(1, terms):
        term = term @ A / k
        E = E + term
    return E


def expm_squaring(A, *, degree: int = 18) -> np.ndarray:
    """``e^A`` by scaling and squaring with a Taylor polynomial ([MVL] method 3).

    ``A`` is scaled by ``2^-s`` so that ``||A 2^-s||_1 <= 1``, where the Taylor
    remainder of degree 18 is below ``1/19! ~ 8e-18``; then the result is squared ``s``
    times.  ``scipy.linalg.expm`` (Pade degree 13 with Al-Mohy & Higham's choice of
    ``s``) is the reference it is checked against.
    """
    A = as_matrix("A", A, square=True)
    degree = check_int("degree", degree, low=1)
    norm = np.linalg.norm(A, 1)
    s = max(0, int(np.ceil(np.log2(norm)))) if norm > 1 else 0
    X = A / 2.0**s
    n = A.shape[0]
    E = np.eye(n)
    for k in range(degree, 0, -1):  # Horner: I + X/1 (I + X/2 (I + ...))
        E = np.eye(n) + X @ E / k
    for _ in range(s):
        E = E @ E
    return E


def expm_eig(A) -> np.ndarray:
    """``e^A = V diag(e^lambda) V^-1`` by diagonalisation ([MVL] method 14).

    Exact for diagonalisable ``A`` in exact arithmetic; in floating point the error grows
    with the condition number of ``V`` and the method fails for defective ``A``.
    """
    A = as_matrix("A", A, square=True)
    lam, V = np.linalg.eig(A)
    E = np.linalg.solve(V.T, (V * np.exp(lam)).T).T
    return E.real if np.isrealobj(A) else E


def state_solution(A, B, t, x0, u=None) -> np.ndarray:
    """``x(t) = e^{At} x0 + int_0^t e^{A(t - tau)} B u dtau`` for a constant input ``u``.

    Exact at every ``t`` ([Ogata] 9-4, [AM] 6.2): the augmented state ``z = [x; 1]``
    obeys ``z' = [[A, B u], [0, 0]] z``, so ``x(t)`` is the top of ``e^{M t} [x0; 1]``
    (:func:`propagate`: one exponential and ``log2 N`` products on a uniform grid, no
    time loop).

    Parameters
    ----------
    A, B : (n, n), (n, m)
    t : (N,) times (any order, any spacing)
    x0 : (n,) initial state
    u : (m,) constant input (default 0)

    Returns
    -------
    x : (N, n)
    """
    A, B = _pair(A, B)
    n, m = B.shape
    t = as_vector("t", np.atleast_1d(t))
    x0 = as_vector("x0", x0, size=n)
    u = np.zeros(m) if u is None else as_vector("u", np.atleast_1d(u), size=m)
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = B @ u
    return propagate(M, np.append(x0, 1.0), t)[:, :n]


def propagate(M, z0, t) -> np.ndarray:
    """``z(t) = e^{M t} z0`` at the times ``t`` (N,), returned as (N, len(z0)).

    On a uniform grid ``t_k = t_0 + k h`` one exponential ``Phi = e^{M h}`` is computed and
    the powers ``Phi^k z(t_0)`` are built by doubling (``log2 N`` matrix products over all
    samples at once: the states ``0..2^j - 1`` times ``Phi^{2^j}`` give ``2^j..2^{j+1} - 1``);
    otherwise one batched ``scipy.linalg.expm`` over all times.
    """
    M = as_matrix("M", M, square=True)
    z0 = as_vector("z0", z0, size=M.shape[0])
    t = as_vector("t", np.atleast_1d(t))
    with np.errstate(over="ignore", invalid="ignore"):
        if t.size > 2 and np.allclose(np.diff(t), t[1] - t[0], rtol=1e-12, atol=0.0):
            Z = (z0 if t[0] == 0 else scipy.linalg.expm(M * t[0]) @ z0)[None, :]
            P = scipy.linalg.expm(M * (t[1] - t[0])).T
            while True:
                Z = np.vstack([Z, Z @ P])
                if Z.shape[0] >= t.size:
                    break
                P = P @ P
            Z = Z[:t.size]
        else:
            Z = scipy.linalg.expm(t[:, None, None] * M) @ z0
    if not np.all(np.isfinite(Z)):
        grow = float(np.max(np.linalg.eigvals(M).real))
        raise ValueError(f"t: the solution overflows the float range on these times (growth rate "
                         f"max Re(eig) = {grow:.3g} over |t| up to {np.max(np.abs(t)):.3g}); use shorter times")
    return Z


def modal_decomposition(A, x0, t) -> tuple[np.ndarray, np.ndarray]:
    """The free response as a sum of modes: ``x(t) = sum_i v_i (w_i^T x0) e^{lambda_i t}``.

    ``v_i`` right and ``w_i^T`` left eigenvectors (rows of ``V^-1``).  Returns the
    eigenvalues (n,) and the complex contributions (n, N, n); their sum over the first
    axis is real and equals ``e^{At} x0``.  Needs a diagonalisable ``A``.
    """
    A = as_matrix("A", A, square=True)
    x0 = as_vector("x0", x0, size=A.shape[0])
    t = as_vector("t", np.atleast_1d(t))
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) > 1e10:
        raise ValueError("A: is (nearly) defective; its free response has t^k e^{lambda t} terms, not modes")
    c = np.linalg.solve(V, x0.astype(complex))
    contrib = np.exp(np.outer(lam, t))[:, :, None] * (V * c).T[:, None, :]
    return lam, contrib


# ----------------------------------------------------------------------------------------
# 3. Controllability, observability, their tests and the minimal realisation
# ----------------------------------------------------------------------------------------


def ctrb(A, B) -> np.ndarray:
    """Kalman's controllability matrix ``[B, AB, ..., A^{n-1} B]`` (n, n m) ([Ogata] 9-6)."""
    A, B = _pair(A, B)
    blocks = [B]
    for _ in range(A.shape[0] - 1):
        blocks.append(A @ blocks[-1])
    return np.hstack(blocks)


def obsv(A, C) -> np.ndarray:
    """Observability matrix ``[C; CA; ...; C A^{n-1}]`` (n p, n) = ``ctrb(A^T, C^T)^T``."""
    A, C = _pair(A, C, "C")
    return ctrb(A.T, C.T).T


def dual(A, B, C, D=None) -> StateSpace:
    """The dual system ``(A^T, C^T, B^T, D^T)``: ``(A, B)`` is controllable iff the dual's
    ``(A^T, B^T)`` is observable, and ``obsv(A^T, B^T) = ctrb(A, B)^T`` ([Ogata] 9-8)."""
    sys = check_ss(A, B, C, D)
    return StateSpace(sys.A.T.copy(), sys.C.T.copy(), sys.B.T.copy(), sys.D.T.copy())


@dataclass(frozen=True)
class Rank:
    """Numerical rank: ``rank`` singular values above ``tol``; ``sigma`` all of them."""

    rank: int
    sigma: np.ndarray
    tol: float


def numerical_rank(M, tol: float | None = None) -> Rank:
    """Rank by the SVD; default ``tol = max(shape) eps sigma_max`` (``numpy.linalg.matrix_rank``).

    The decision is relative to the largest singular value, so it depends on the units
    of the states: rescaling one state by 1e-6 rescales a row and can change the
    numerical rank of a controllability matrix without changing the system.
    """
    M = as_matrix("M", M)
    s = np.linalg.svd(M, compute_uv=False)
    if tol is None:
        tol = max(M.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)
    else:
        tol = check_scalar("tol", tol, low=0.0)
    return Rank(int(np.sum(s > tol)), s, float(tol))


@dataclass(frozen=True)
class PBH:
    """PBH test of ``(A, B)``: for each eigenvalue ``lam[i]`` of ``A`` the relative smallest
    singular value ``margin[i] = sigma_min / max(1, sigma_max)`` of ``[A - lam_i I, B]``
    and the rank deficiency ``deficiency[i]``; the mode is uncontrollable when
    ``margin[i] <= tol``."""

    lam: np.ndarray
    margin: np.ndarray
    deficiency: np.ndarray
    tol: float

    @property
    def uncontrollable(self) -> np.ndarray:
        return self.lam[self.deficiency > 0]


def _distinct(lam, rtol=1e-9):
    """One representative per cluster of (numerically) equal eigenvalues."""
    out = []
    for l in lam[np.lexsort((lam.imag, lam.real))]:
        if not any(abs(l - o) <= rtol * max(1.0, abs(l)) for o in out):
            out.append(l)
    return np.array(out, dtype=complex)


def pbh(A, B, *, tol: float = PBH_TOL, eigenvalues=None) -> PBH:
    """Popov-Belevitch-Hautus test ([AM] 7.2, [Ogata] 9-6).

    ``(A, B)`` is controllable iff ``rank [A - lambda I, B] = n`` for every eigenvalue
    ``lambda`` of ``A`` (equivalently: no left eigenvector ``w`` with ``w^T B = 0``).
    Repeated eigenvalues are tested once.  ``eigenvalues`` restricts the test to a subset
    (the unstable ones for stabilizability).  One batched SVD for all eigenvalues.
    """
    A, B = _pair(A, B)
    tol = check_scalar("tol", tol, low=0.0)
    n = A.shape[0]
    lam = np.linalg.eigvals(A) if eigenvalues is None else np.asarray(eigenvalues, complex)
    lam = _distinct(lam)
    if lam.size == 0:
        return PBH(lam, np.zeros(0), np.zeros(0, int), tol)
    M = np.concatenate([A[None] - lam[:, None, None] * np.eye(n)[None],
                        np.broadcast_to(B.astype(complex), (lam.size,) + B.shape)], axis=2)
    s = np.linalg.svd(M, compute_uv=False)
    thresh = tol * np.maximum(1.0, s[:, :1])
    deficiency = n - np.sum(s > thresh, axis=1)
    margin = s[:, n - 1] / np.maximum(1.0, s[:, 0])
    return PBH(lam, margin, deficiency, tol)


def uncontrollable_modes(A, B, *, tol: float = PBH_TOL) -> np.ndarray:
    """Eigenvalues of ``A`` that fail the PBH test (each distinct value once)."""
    return pbh(A, B, tol=tol).uncontrollable


def unobservable_modes(A, C, *, tol: float = PBH_TOL) -> np.ndarray:
    """Eigenvalues of ``A`` with ``rank [A - lambda I; C] < n`` (PBH on the dual)."""
    A, C = _pair(A, C, "C")
    return pbh(A.T, C.T, tol=tol).uncontrollable


def is_controllable(A, B, *, tol: float = PBH_TOL) -> bool:
    """``(A, B)`` controllable, by the PBH test (robust to the size of ``n``; the Kalman
    rank test of :func:`ctrb` is not, see :func:`numerical_rank`)."""
    return uncontrollable_modes(A, B, tol=tol).size == 0


def is_observable(A, C, *, tol: float = PBH_TOL) -> bool:
    """``(A, C)`` observable, by the PBH test on the dual."""
    return unobservable_modes(A, C, tol=tol).size == 0


def unstable_eigenvalues(A, *, discrete: bool, margin: float = 1e-9) -> np.ndarray:
    """Eigenvalues of ``A`` with ``|lambda| >= 1 - margin`` (discrete) or ``Re lambda >= -margin``
    (continuous): the modes stabilizability and detectability are about."""
    A = as_matrix("A", A, square=True)
    lam = np.linalg.eigvals(A)
    return lam[np.abs(lam) >= 1 - margin] if discrete else lam[lam.real >= -margin]


def is_stabilizable(A, B, *, discrete: bool, tol: float = PBH_TOL) -> bool:
    """PBH test restricted to the unstable eigenvalues: ``rank [A - lambda I, B] = n`` for
    every eigenvalue with ``|lambda| >= 1`` (discrete) or ``Re lambda >= 0`` (continuous).

    The condition the LQR of chapter 5 needs of ``(A, B)`` (:mod:`helpers.lqr`).
    """
    A, B = _pair(A, B)
    bad = unstable_eigenvalues(A, discrete=discrete)
    return pbh(A, B, tol=tol, eigenvalues=bad).uncontrollable.size == 0


def is_detectable(A, C, *, discrete: bool, tol: float = PBH_TOL) -> bool:
    """``(A, C)`` is detectable iff ``(A^T, C^T)`` is stabilizable (duality)."""
    A, C = _pair(A, C, "C")
    return is_stabilizable(A.T, C.T, discrete=discrete, tol=tol)


def fmt_complex(lam) -> str:
    """An eigenvalue as short text: ``-1``, ``-2+3j`` (4 significant digits; parts below 1e-12
    in magnitude print as 0, so rounding noise never shows as ``-3e-17``)."""
    if isinstance(lam, (str, bytes)) or np.size(lam) != 1:
        raise ValueError(f"lam: must be one (real or complex) number, got {lam!r:.60}")
    try:
        lam = complex(lam)
    except (TypeError, ValueError):
        raise ValueError(f"lam: must be one (real or complex) number, got {lam!r:.60}") from None
    lam = complex(0.0 if abs(lam.real) < 1e-12 else lam.real, 0.0 if abs(lam.imag) < 1e-12 else lam.imag)
    if abs(lam.imag) <= 1e-12 * max(1.0, abs(lam)):
        return f"{lam.real:.4g}"
    return f"{lam.real:.4g}{lam.imag:+.4g}j"


def _refuse_uncontrollable(A, B, *, what: str = "B", tol: float = PBH_TOL):
    """ValueError naming the uncontrollable (or, for ``what='C'``, unobservable) modes."""
    res = pbh(A, B, tol=tol)
    bad = res.uncontrollable
    if bad.size == 0:
        return
    n = A.shape[0]
    lam = bad[0]
    rank = n - int(res.deficiency[res.deficiency > 0][0])
    names = ", ".join(fmt_complex(l) for l in bad)
    stable = all(l.real < 0 for l in bad)
    if what == "C":
        raise ValueError(
            f"C: (A, C) is not observable: the mode lambda = {names} of A does not appear in "
            f"y (PBH: rank [A - lambda I; C] = {rank} < {n} at lambda = {fmt_complex(lam)}); no observer gain "
            f"L moves it, it stays an eigenvalue of A - L C"
            + ("; it is stable, so (A, C) is detectable" if stable else "; it is not stable, so (A, C) is not even detectable"))
    raise ValueError(
        f"{what}: (A, B) is not controllable: the mode lambda = {names} of A is not reachable "
        f"from the input (PBH: rank [A - lambda I, B] = {rank} < {n} at lambda = {fmt_complex(lam)}); no gain K "
        f"moves it, it stays an eigenvalue of A - B K"
        + ("; it is stable, so (A, B) is stabilizable: place the poles of the controllable part "
           "(minimal_realization) or use LQR (chapter 5)" if stable else
           "; it is not stable, so (A, B) is not even stabilizable"))


@dataclass(frozen=True)
class Staircase:
    """Controllability staircase form ``T^T A T = [[A_c, A_12], [0, A_u]]``,
    ``T^T B = [B_c; 0]`` with orthogonal ``T``; ``nc`` the controllable dimension and
    ``blocks`` the sizes of the staircase steps."""

    T: np.ndarray
    A: np.ndarray
    B: np.ndarray
    nc: int
    blocks: tuple

    @property
    def uncontrollable(self) -> np.ndarray:
        """Eigenvalues of the uncontrollable block ``A_u``."""
        return np.linalg.eigvals(self.A[self.nc:, self.nc:]) if self.nc < self.A.shape[0] else np.zeros(0, complex)


def staircase(A, B, *, rtol: float = 1e-10) -> Staircase:
    """Orthogonal reduction to the controllability staircase form (Rosenbrock; Van Dooren 1981).

    Step ``k`` takes the block ``G`` that the previous step left below the identified
    part (``G = B`` first), finds its rank ``r`` by the SVD (singular values above
    ``rtol max(||A||, ||B||)``) and rotates those rows so that only ``r`` are non-zero;
    it stops when ``r = 0`` (the rest is uncontrollable) or every state is reached.
    Only orthogonal transformations: unlike the Kalman matrix no powers ``A^k`` are
    formed, so the rank decisions do not degrade with ``n``.
    """
    A, B = _pair(A, B)
    rtol = check_scalar("rtol", rtol, low=0.0)
    n = A.shape[0]
    At, Bt, T = A.copy(), B.copy(), np.eye(n)
    tol = rtol * max(np.linalg.norm(A, 2), np.linalg.norm(B, 2), np.finfo(float).tiny)
    nc, blocks = 0, []
    G = Bt
    while nc < n:
        U, s, _ = np.linalg.svd(G, full_matrices=True)
        r = int(np.sum(s > tol))
        if r == 0:
            break
        Tk = np.eye(n)
        Tk[nc:, nc:] = U
        At = Tk.T @ At @ Tk
        Bt = Tk.T @ Bt
        T = T @ Tk
        blocks.append(r)
        G = At[nc + r:, nc:nc + r]
        nc += r
    Bt[nc:] = 0.0  # rounding-level entries of the zero blocks made exact
    At[nc:, :nc] = 0.0
    return Staircase(T, At, Bt, nc, tuple(blocks))


@dataclass(frozen=True)
class Minimal:
    """Result of :func:`minimal_realization`: the minimal model and the removed modes
    (eigenvalues of the uncontrollable and of the unobservable parts)."""

    sys: StateSpace
    uncontrollable: np.ndarray
    unobservable: np.ndarray


def minimal_realization(A, B, C, D=None, *, rtol: float = 1e-10) -> Minimal:
    """Remove the uncontrollable, then the unobservable part (Kalman decomposition).

    Two orthogonal staircase reductions: on ``(A, B)`` (keep the controllable part) and
    on the dual of what is left (keep the observable part).  The transfer matrix is
    unchanged and its McMillan degree is the order of the result ([AM] 8.3, [FPE] 7.4).
    """
    sys = check_ss(A, B, C, D)
    sc = staircase(sys.A, sys.B, rtol=rtol)
    nc = sc.nc
    Ac, Bc, Cc = sc.A[:nc, :nc], sc.B[:nc], (sys.C @ sc.T)[:, :nc]
    if nc == 0:
        raise ValueError("B: no state is reachable (B = 0 or rank decisions all zero); the "
                         "transfer function is the constant D")
    so = staircase(Ac.T, Cc.T, rtol=rtol)
    no = so.nc
    if no == 0:
        raise ValueError("C: no reachable state is observable; the transfer function is the constant D")
    To = so.T
    Am = so.A[:no, :no].T
    Bm = (To.T @ Bc)[:no]
    Cm = so.B[:no].T
    return Minimal(StateSpace(Am, Bm, Cm, sys.D.copy()), sc.uncontrollable, so.uncontrollable)


def tf_minreal(num, den, *, rtol: float = 1e-8) -> tuple[np.ndarray, np.ndarray]:
    """Cancel the common factors of ``num/den``: realise in controllable form (always
    controllable), remove the unobservable part (= the cancelled poles), back to a
    transfer function.  Returns the reduced ``(num, den)`` with monic ``den``."""
    sys = tf2ss(num, den)
    mr = minimal_realization(sys.A, sys.B, sys.C, sys.D, rtol=rtol)
    n, d = ss2tf(mr.sys.A, mr.sys.B, mr.sys.C, mr.sys.D)
    return np.trim_zeros(n[0], "f") if np.any(n[0]) else np.zeros(1), d


def balance(A, B) -> tuple[StateSpace, np.ndarray]:
    """A change of units that equilibrates ``[[A, B], [0, 0]]``: ``x = T z`` with ``T``
    diagonal (powers of 2, so exact), from ``scipy.linalg.matrix_balance`` (LAPACK
    ``gebal``, no permutation).  The system is the same; rank decisions made relative to
    the largest entry (:func:`numerical_rank`, :func:`pbh`, :func:`staircase`) become
    meaningful again after a bad choice of units.  Returns the balanced model (with
    ``C = T^-1``, i.e. the original states as outputs) and ``T``."""
    A, B = _pair(A, B)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    _, (scale, _) = scipy.linalg.matrix_balance(M, permute=False, separate=True)
    T = np.diag(scale[:n] / scale[n:].max())
    return similarity(A, B, np.eye(n), None, T), T


# ----------------------------------------------------------------------------------------
# 4. Lyapunov equation and Gramians
# ----------------------------------------------------------------------------------------


def _check_lyapunov_unique(A):
    lam = np.linalg.eigvals(A)
    sums = np.abs(lam[:, None] + lam[None, :])
    i, j = np.unravel_index(np.argmin(sums), sums.shape)
    if sums[i, j] <= 1e-10 * max(1.0, float(np.max(np.abs(lam)))):
        raise ValueError(f"A: the Lyapunov equation has no unique solution: the eigenvalues "
                         f"{fmt_complex(lam[i])} and {fmt_complex(lam[j])} of A sum to zero (lambda_i + lambda_j = 0)")


def lyapunov(A, Q) -> np.ndarray:
    """Solve ``A^T P + P A = -Q`` ([Ogata] Lyapunov analysis of linear systems, [AM] 5.3).

    Unique iff ``lambda_i + lambda_j != 0`` for all eigenvalues of ``A`` (checked).
    ``scipy.linalg.solve_continuous_lyapunov(a, q)`` solves ``a X + X a^H = q``: it is
    called with ``a = A^T``, ``q = -Q`` (Bartels-Stewart).
    """
    A = as_matrix("A", A, square=True)
    Q = as_matrix("Q", Q, shape=A.shape)
    _check_lyapunov_unique(A)
    P = scipy.linalg.solve_continuous_lyapunov(A.T, -Q)
    return 0.5 * (P + P.T) if np.allclose(Q, Q.T) else P


def lyapunov_kron(A, Q) -> np.ndarray:
    """The same equation as one linear system: ``(I kron A^T + A^T kron I) vec P = -vec Q``
    (column stacking, Appendix A).  ``n^2`` unknowns: the textbook derivation, for
    small ``n`` and as an independent check of :func:`lyapunov`."""
    A = as_matrix("A", A, square=True)
    Q = as_matrix("Q", Q, shape=A.shape)
    _check_lyapunov_unique(A)
    n = A.shape[0]
    I = np.eye(n)
    L = np.kron(I, A.T) + np.kron(A.T, I)
    p = np.linalg.solve(L, -Q.reshape(-1, order="F"))
    return p.reshape((n, n), order="F")


@dataclass(frozen=True)
class LyapunovTest:
    """``A^T P + P A = -Q``: the solution, its eigenvalues and those of ``A``, and the two
    verdicts that Lyapunov's theorem says agree (for ``Q > 0``)."""

    P: np.ndarray
    P_eigenvalues: np.ndarray
    A_eigenvalues: np.ndarray

    @property
    def P_positive_definite(self) -> bool:
        return bool(self.P_eigenvalues[0] > 0)

    @property
    def hurwitz(self) -> bool:
        return bool(np.max(self.A_eigenvalues.real) < 0)


def lyapunov_stability(A, Q=None) -> LyapunovTest:
    """Lyapunov's test: for any ``Q = Q^T > 0``, ``A`` is Hurwitz iff the solution ``P`` of
    ``A^T P + P A = -Q`` is positive definite (then ``V = x^T P x`` decreases along every
    trajectory, ``V' = -x^T Q x``).  Default ``Q = I``."""
    A = as_matrix("A", A, square=True)
    Q = np.eye(A.shape[0]) if Q is None else check_definite("Q", as_matrix("Q", Q, shape=A.shape), strict=True)
    P = lyapunov(A, Q)
    return LyapunovTest(P, np.linalg.eigvalsh(P), np.linalg.eigvals(A))


def gramian(A, B, *, kind: str = "c", T: float | None = None) -> np.ndarray:
    """Controllability (``kind="c"``) or observability (``"o"``, pass ``C`` as ``B``) Gramian.

    ``W_c(T) = int_0^T e^{A t} B B^T e^{A^T t} dt``, ``W_o(T) = int_0^T e^{A^T t} C^T C e^{A t} dt``.

    * ``T`` finite, ``A`` Hurwitz: ``W_c(T) = W - e^{AT} W e^{A^T T}`` with ``W`` the
      infinite-horizon Gramian (both sides solve ``W' = A W + W A^T + B B^T``, ``W(0) = 0``).
    * ``T`` finite, other ``A`` (also unstable or marginal, e.g. a double integrator):
      Van Loan's block exponential [VL78], ``F = expm([[-A, B B^T], [0, A^T]] T)``,
      ``W_c(T) = F_22^T F_12``.  (For a Hurwitz ``A`` and a long ``T`` this would cancel
      the huge ``e^{-AT}``, hence the first formula there.)
      ``(A, B)`` is controllable iff ``W_c(T) > 0`` for some (then every) ``T > 0``.
    * ``T=None`` (infinite horizon): the Lyapunov equation ``A W_c + W_c A^T + B B^T = 0``
      (``A^T W_o + W_o A + C^T C = 0``); needs a Hurwitz ``A`` (refused otherwise: the
      integral diverges).

    python-control's ``gram(sys, 'c' | 'o')`` is the infinite-horizon case.
    """
    if kind not in ("c", "o"):
        raise ValueError(f"kind: must be 'c' or 'o', got {kind!r}")
    if kind == "c":
        A, B = _pair(A, B)
        Aw, G = A, B @ B.T
    else:
        A, C = _pair(A, B, "C")
        Aw, G = A.T, C.T @ C
    n = A.shape[0]
    lam = np.linalg.eigvals(A)
    hurwitz = np.max(lam.real) < 0
    if T is None and not hurwitz:
        raise ValueError(f"A: must be Hurwitz for the infinite-horizon Gramian (eigenvalue "
                         f"{fmt_complex(lam[np.argmax(lam.real)])} has Re >= 0, the integral diverges); give a finite T")
    if T is not None:
        T = check_scalar("T", T, low=0.0, low_open=True)
    if hurwitz:
        W = lyapunov(Aw.T, G)
        if T is not None:
            E = scipy.linalg.expm(Aw * T)
            W = W - E @ W @ E.T
        return 0.5 * (W + W.T)
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -Aw
    M[:n, n:] = G
    M[n:, n:] = Aw.T
    F = scipy.linalg.expm(M * T)
    W = F[n:, n:].T @ F[:n, n:]
    return 0.5 * (W + W.T)


def min_energy_input(A, B, x0, xf, T: float, t) -> tuple[np.ndarray, float]:
    """The input of least energy ``int_0^T |u|^2 dt`` that steers ``x0`` to ``xf`` in time ``T``.

    ``u(t) = B^T e^{A^T (T - t)} W_c(T)^{-1} (xf - e^{AT} x0)``, energy
    ``d^T W_c(T)^{-1} d`` with ``d = xf - e^{AT} x0`` ([AM] 7.2 exercise; Kailath): a
    nearly singular Gramian means directions that need a huge input.  Returns ``u`` at
    the times ``t`` (N, m) and the energy.
    """
    A, B = _pair(A, B)
    n = A.shape[0]
    x0 = as_vector("x0", x0, size=n)
    xf = as_vector("xf", xf, size=n)
    T = check_scalar("T", T, low=0.0, low_open=True)
    t = as_vector("t", np.atleast_1d(t))
    W = gramian(A, B, T=T)
    d = xf - scipy.linalg.expm(A * T) @ x0
    eta = np.linalg.solve(W, d)
    u = propagate(A.T, eta, T - t) @ B      # rows: (e^{A^T (T - t_k)} eta)^T B
    return u, float(d @ eta)


# ----------------------------------------------------------------------------------------
# 5. Pole placement, observers, the separation principle, tracking
# ----------------------------------------------------------------------------------------


def check_poles(poles, n: int, *, name: str = "poles") -> np.ndarray:
    """``n`` finite desired poles, complex ones in conjugate pairs (so that ``K`` is real)."""
    p = np.atleast_1d(as_complex(name, poles))
    if p.ndim != 1:
        raise ValueError(f"{name}: must be a 1-D list of poles, got shape {p.shape}")
    if p.size != n:
        raise ValueError(f"{name}: must have n = {n} entries (one per state), got {p.size}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name}: must be finite (contains NaN or inf)")
    scale = max(1.0, float(np.max(np.abs(p))))
    rest = list(p)
    while rest:
        q = rest.pop(0)
        if abs(q.imag) <= 1e-12 * scale:
            continue
        k = int(np.argmin([abs(r - np.conj(q)) for r in rest])) if rest else -1
        if k < 0 or abs(rest[k] - np.conj(q)) > 1e-9 * scale:
            raise ValueError(f"{name}: complex poles must come in conjugate pairs (so that K is real); "
                             f"{fmt_complex(q)} has no partner {fmt_complex(np.conj(q))}")
        rest.pop(k)
    return p


def _char_poly(poles):
    return np.real(np.poly(poles))


def acker(A, B, poles) -> np.ndarray:
    """Ackermann's formula ``K = [0 ... 0 1] ctrb(A, B)^{-1} phi(A)`` (single input).

    ``phi(s) = prod (s - p_i)`` is the desired characteristic polynomial, evaluated at
    ``A`` by Horner's rule ([Ogata] 10-2, [FPE] 7.5).  Exact in exact arithmetic and fine
    for repeated poles, but it inverts the Kalman matrix, whose condition number grows
    exponentially with ``n``: the achieved poles drift for ``n`` beyond about 10 (see
    :func:`place` for the robust method).  Returns ``K`` of shape (1, n), ``u = -K x``.
    """
    A, B = _pair(A, B)
    n, m = B.shape
    if m != 1:
        raise ValueError(f"B: Ackermann's formula needs a single input (one column), got {m}; use place")
    p = check_poles(poles, n)
    _refuse_uncontrollable(A, B)
    coef = _char_poly(p)
    phi = np.zeros((n, n))
    for c in coef:  # Horner: phi = (...((A + a1 I) A + a2 I) A + ...)
        phi = phi @ A + c * np.eye(n)
    en = np.zeros(n)
    en[-1] = 1.0
    row = np.linalg.solve(ctrb(A, B).T, en)
    return (row @ phi)[None, :]


@dataclass(frozen=True)
class Placement:
    """Result of :func:`place`: gain ``K`` (m, n) with ``u = -K x``, the poles asked for and
    the computed eigenvalues of ``A - B K``, the condition number ``cond_X`` of its
    eigenvector matrix (the Bauer-Fike bound of the pole sensitivity), the method, and whether
    place_poles' eigenvector iteration converged within ``maxiter`` (its warning, caught)."""

    K: np.ndarray
    requested: np.ndarray
    achieved: np.ndarray
    cond_X: float
    method: str
    converged: bool = True


def _refuse_repeated(p, rank_B: int, name: str, what: str):
    scale = max(1.0, float(np.max(np.abs(p))))
    for q in _distinct(p):
        count = int(np.sum(np.abs(p - q) <= 1e-9 * scale))
        if count > rank_B:
            raise ValueError(
                f"{name}: the pole {fmt_complex(q)} is repeated {count} times but rank {what} = {rank_B}; "
                f"state feedback can give a pole at most rank {what} independent eigenvectors, so "
                f"place_poles refuses it (use distinct poles, or acker for a single "
                f"{'input' if what == 'B' else 'output'})")


def place(A, B, poles, *, method: str = "YT", maxiter: int = 30, rtol: float = 1e-3) -> Placement:
    """Robust pole placement by ``scipy.signal.place_poles`` ([KNV], Tits-Yang), validated.

    Refused with a ``ValueError`` naming the cause: an uncontrollable pair (the message
    names the mode that no gain can move), a pole repeated more often than ``rank B``
    (state feedback cannot give an eigenvalue more independent eigenvectors than there
    are independent inputs, so the method, which assigns eigenvectors, cannot place it),
    poles not in conjugate pairs, non-finite entries.  Among all ``K`` that place the
    poles (there are many when ``m > 1``) the method picks eigenvectors that are as
    orthogonal as it can (small ``cond_X``), hence poles that move least under
    perturbations of ``A``, ``B`` or ``K``.  ``method="acker"`` (single input) uses
    :func:`acker` instead, with the same checks (repeated poles allowed).
    """
    return _place(A, B, poles, method=method, maxiter=maxiter, rtol=rtol, what="B")


def _place(A, B, poles, *, method, maxiter, rtol, what):
    """``place`` on ``(A, B)``; ``what="C"``: ``B`` is ``C`` and the pair is ``(A^T, C^T)``."""
    if what == "C":
        A, C = _pair(A, B, "C")
        A, B = A.T, C.T
    else:
        A, B = _pair(A, B)
    if method not in METHODS:
        raise ValueError(f"method: must be one of {METHODS}, got {method!r}")
    n = A.shape[0]
    p = check_poles(poles, n)
    _refuse_uncontrollable(A, B, what=what)
    if method == "acker":
        if B.shape[1] != 1:
            raise ValueError(f"method: 'acker' needs a single {'input' if what == 'B' else 'output'}, "
                             f"got {B.shape[1]}; use 'YT' or 'KNV0'")
        K = acker(A, B, p)
    else:
        if method == "KNV0" and np.any(np.abs(p.imag) > 0):
            raise ValueError("method: 'KNV0' does not support complex poles; use 'YT'")
        _refuse_repeated(p, numerical_rank(B).rank, "poles", what)
        real = p.real if not np.any(p.imag) else p        # as scipy is called with real poles
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = scipy.signal.place_poles(A, B, real, method=method, maxiter=maxiter, rtol=rtol)
        K = np.asarray(res.gain_matrix, float)
        # place_poles warns when its eigenvector iteration stops at maxiter: the poles are placed
        # all the same (checked below in `achieved`), only cond_X may not be the best reachable
        converged = not any("Convergence was not reached" in str(w.message) for w in caught)
        achieved, _, cond_X = eigenvalue_condition(A - B @ K)
        return Placement(K, p, achieved, cond_X, method, converged)
    achieved, _, cond_X = eigenvalue_condition(A - B @ K)
    return Placement(K, p, achieved, cond_X, method)


def observer_gain(A, C, poles, *, method: str = "YT") -> Placement:
    """Observer gain ``L`` (n, p) with ``eig(A - L C)`` = ``poles``, by duality:
    ``L = place(A^T, C^T, poles).K^T`` ([Ogata] 10-5, [FPE] 7.7).  Refused, naming the
    mode, when ``(A, C)`` is not observable.  The returned ``Placement.K`` is ``L``.
    ``method="acker"`` (single output) is Ackermann's formula on the dual, which allows
    repeated poles."""
    A = as_matrix("A", A, square=True)
    C = as_matrix("C", C)
    res = _place(A, C, poles, method=method, maxiter=30, rtol=1e-3, what="C")
    L = res.K.T
    return Placement(L, res.requested, np.linalg.eigvals(A - L @ C), res.cond_X, method, res.converged)


def eigenvalue_condition(M) -> tuple[np.ndarray, np.ndarray, float]:
    """Eigenvalues, their condition numbers ``kappa_i = ||w_i|| ||v_i|| / |w_i^H v_i|`` and
    ``cond(V)``: to first order a perturbation ``E`` moves ``lambda_i`` by at most
    ``kappa_i ||E||`` (Wilkinson), and every eigenvalue of ``M + E`` lies within
    ``cond(V) ||E||`` of one of ``M`` (Bauer-Fike)."""
    M = as_matrix("M", M, square=True)
    lam, W, V = scipy.linalg.eig(M, left=True, right=True)
    num = np.linalg.norm(W, axis=0) * np.linalg.norm(V, axis=0)
    den = np.abs(np.sum(W.conj() * V, axis=0))
    kappa = np.where(den > 0, num / np.maximum(den, np.finfo(float).tiny), np.inf)
    return lam, kappa, float(np.linalg.cond(V))


def perturbed_eigenvalues(M, rng: np.random.Generator, *, rel: float = 1e-3, trials: int = 200) -> np.ndarray:
    """Eigenvalues of ``M + E`` for ``trials`` random ``E`` with ``||E||_F = rel ||M||_F``
    (one batched ``eigvals``): the cloud around each pole shows its sensitivity."""
    M = as_matrix("M", M, square=True)
    rel = check_scalar("rel", rel, low=0.0)
    trials = check_int("trials", trials, low=1)
    E = rng.standard_normal((trials,) + M.shape)
    E *= rel * np.linalg.norm(M) / np.linalg.norm(E, axis=(1, 2))[:, None, None]
    return np.linalg.eigvals(M[None] + E)


@dataclass(frozen=True)
class ObserverController:
    """Observer-based controller ``u = -K xhat + N r`` on ``(A, B, C)`` with observer gain ``L``.

    ``A_xx`` acts on ``[x; xhat]``: ``[[A, -B K], [L C, A - B K - L C]]``; ``A_xe`` on
    ``[x; e]`` with ``e = x - xhat``: ``[[A - B K, B K], [0, A - L C]]`` -- block
    triangular, so its eigenvalues are those of ``A - B K`` and of ``A - L C`` (the
    separation principle).  ``B_r`` is the reference input matrix of ``A_xx``."""

    A_xx: np.ndarray
    A_xe: np.ndarray
    B_r: np.ndarray
    T: np.ndarray

    @property
    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.A_xx)


def observer_controller(A, B, C, K, L, N=None, *, plant=None) -> ObserverController:
    """The closed loop of plant, observer and controller ([FPE] 7.8, [AM] 8.3, [Ogata] 10-6).

    Plant ``x' = A_p x + B_p u``, ``y = C x``; observer (built on the model ``A, B``)
    ``xhat' = A xhat + B u + L (y - C xhat)``; control ``u = -K xhat + N r`` (``N``
    default 0).  ``plant=(A_p, B_p)`` is the true plant when it differs from the model
    (default: the model itself, and then ``A_xe`` is block triangular).  ``T`` maps
    ``[x; e]`` to ``[x; xhat]`` (``xhat = x - e``); it is its own inverse.
    """
    sys = check_ss(A, B, C)
    n, m, p = sys.n, sys.m, sys.p
    K = as_matrix("K", K, shape=(m, n))
    L = as_matrix("L", L, shape=(n, p))
    N = np.zeros((m, 1)) if N is None else as_matrix("N", np.atleast_2d(N), shape=(m, None))
    A, B, C = sys.A, sys.B, sys.C
    if plant is None:
        Ap, Bp = A, B
    else:
        Ap = as_matrix("plant", plant[0], shape=(n, n))
        Bp = as_matrix("plant", plant[1], shape=(n, m))
    A_xx = np.block([[Ap, -Bp @ K], [L @ C, A - B @ K - L @ C]])
    B_r = np.vstack([Bp @ N, B @ N])
    T = np.block([[np.eye(n), np.zeros((n, n))], [np.eye(n), -np.eye(n)]])
    return ObserverController(A_xx, T @ A_xx @ T, B_r, T)


@dataclass(frozen=True)
class IntegralDesign:
    """Integral action ``u = -K_x x - K_i q``, ``q' = r - y``: gains and the augmented pair."""

    K_x: np.ndarray
    K_i: np.ndarray
    A_aug: np.ndarray
    B_aug: np.ndarray
    B_r: np.ndarray


def integral_action(A, B, C, poles, *, method: str = "YT") -> IntegralDesign:
    """Pole placement on the plant augmented with the integral of the error ([FPE] 7.10,
    [AM] 7.4, [Ogata] 10-7).

    ``[x; q]' = [[A, 0], [-C, 0]] [x; q] + [B; 0] u + [0; I] r``; ``n + p`` poles.  The
    augmented pair is controllable iff ``(A, B)`` is and ``rank [[A, B], [C, 0]] = n + p``
    (no plant zero at ``s = 0``); otherwise the message names the mode.  A constant
    reference is tracked and a constant input disturbance rejected without error, for
    any plant parameters that keep the loop stable.  ``method`` as in :func:`place`
    (``"acker"`` for a single input allows repeated poles).
    """
    sys = check_ss(A, B, C)
    n, m, p = sys.n, sys.m, sys.p
    if p != m:
        raise ValueError(f"C: integral action needs as many outputs as inputs ({m}), got {p}")
    Aa = np.block([[sys.A, np.zeros((n, p))], [-sys.C, np.zeros((p, p))]])
    Ba = np.vstack([sys.B, np.zeros((p, m))])
    Br = np.vstack([np.zeros((n, p)), np.eye(p)])
    M = np.block([[sys.A, sys.B], [sys.C, np.zeros((p, m))]])
    if numerical_rank(M).rank < n + p:
        raise ValueError("C: the plant has a transmission zero at s = 0 (rank [[A, B], [C, 0]] < n + p), "
                         "which cancels the integrator: the augmented pair is not controllable "
                         "(mode lambda = 0) and integral action cannot work")
    Ka = place(Aa, Ba, poles, method=method).K
    return IntegralDesign(Ka[:, :n], Ka[:, n:], Aa, Ba, Br)
