"""Chapter 11, *Adaptive State Estimation* (empty in the seed), made executable.

The seed's chapter 11 has a title and nothing else; chapter 10 points to it ("discussed in
Section ??", ERRATA 10-4).  This module is built from the standard references:

* Mehra, R. K., "On the identification of variances and adaptive Kalman filtering",
  IEEE Trans. Automatic Control 15(2), 175-184, 1970 -- the whiteness test of the
  innovations and the correlation method for Q and R of a steady-state filter;
* Mehra, R. K., "Approaches to adaptive filtering", IEEE Trans. Automatic Control 17(5),
  693-698, 1972 -- the four families (Bayesian, maximum likelihood, correlation,
  covariance matching);
* Bar-Shalom, Y., Li, X. R. and Kirubarajan, T., *Estimation with Applications to Tracking
  and Navigation*, Wiley, 2001 (BLK below) -- consistency tests (Sec. 5.4), adjustable
  level process noise (Sec. 11.2), the static multiple-model estimator (Sec. 11.6.2) and
  the IMM estimator (Sec. 11.6.6);
* Blom, H. A. P. and Bar-Shalom, Y., "The interacting multiple model algorithm for systems
  with Markovian switching coefficients", IEEE Trans. Automatic Control 33(8), 780-783, 1988;
* Sage, A. P. and Husa, G. W., "Adaptive filtering with unknown prior statistics", Proc.
  Joint Automatic Control Conference, 760-769, 1969 (with the forgetting-factor weights
  ``d_k = (1 - lam) / (1 - lam^(k+1))`` of its later "modified" form);
* Myers, K. A. and Tapley, B. D., "Adaptive sequential estimation with unknown noise
  statistics", IEEE Trans. Automatic Control 21(4), 520-523, 1976, and Mohamed, A. H. and
  Schwarz, K. P., "Adaptive Kalman filtering for INS/GPS", Journal of Geodesy 73, 193-203,
  1999 -- windowed covariance matching;
* Labbe, R., *Kalman and Bayesian Filters in Python*, chapter 14 "Adaptive Filtering" --
  continuous Q adjustment, the fading-memory filter, MMAE, the IMM worked example
  (``mu = [0.7, 0.3]``, ``M = [[0.97, 0.03], [0.05, 0.95]]``) and the 600-s turning target.

Layers
------
1. **Consistency**: innovation autocovariances and Mehra's whiteness test
   (:func:`innovation_autocovariance`, :func:`whiteness_test`); the NIS/NEES statistics and
   their chi-square bands are those of :mod:`helpers.kalman` (``nis``, ``nees``,
   ``chi2_band``, ``nees_band``), reused, not written again.
2. **Compensation**: NIS-driven process-noise adjustment (:func:`nis_adaptive_filter`,
   rules ``"scale"`` and ``"band"``) and the fading-memory filter
   (:func:`fading_memory_filter`).
3. **Noise estimation**: Mehra's correlation method (:func:`fixed_gain_innovations`,
   :func:`fixed_gain_autocovariance`, :func:`mehra_estimate`, :func:`mehra_track`),
   windowed covariance matching (:func:`covariance_matching_filter`) and the Sage-Husa
   estimator with its forgetting factor (:func:`sage_husa_filter`), both with the
   positive-definiteness safeguard.
4. **Multiple models**: :class:`Mode`, the transition matrix and mode probabilities, the IMM
   worked-example pieces (:func:`imm_mixing`, :func:`mode_probability_update`), the static
   bank (:func:`mmae_filter`, every model run by :func:`helpers.kalman.kalman_filter`) and
   the IMM (:func:`imm_filter`).
5. **The manoeuvring-target benchmark**: tracks (:func:`coordinated_turn_track`,
   :func:`turning_target_track`), models (:func:`cv_model_2d`, :func:`ca_model_2d`),
   measurements (:func:`measure_positions`) and metrics (:func:`track_metrics`).

Conventions
-----------
As in :func:`helpers.kalman.kalman_filter`, ``x0, P0`` are the estimate and covariance at
step 0 *before* ``ys[0]``: step 0 only updates, step ``k >= 1`` predicts
``x^-(k) = A x(k-1)`` and updates with ``ys[k]`` (:func:`imm_filter` also offers
``start="predict"``, filterpy's convention).  The measurement update is the Joseph form of
:mod:`helpers.kalman`.  Measurements ``ys`` have shape ``(N, m)`` (or ``(N,)`` when
``m = 1``); a 3-D ``(B, N, m)`` array is a batch of ``B`` independent runs (Monte Carlo),
and every result then has a leading run axis.  The filters that adapt Q or R step by step,
and the IMM, run their mode-matched predict/update for all runs and modes at once
(``numpy.matmul`` on stacked matrices, :func:`_predict`, :func:`_update`); with adaptation
switched off they equal :func:`helpers.kalman.kalman_filter` to rounding (tested).

Symbols: ``nu`` innovation, ``S`` its covariance (the seed's ``P_yy``, (10.27)), ``eps`` the
NIS ``nu^T S^-1 nu``, ``lam`` a forgetting factor ``0 < lam <= 1``, ``alpha >= 1`` the
fading-memory factor, ``W`` a window length, ``mu`` mode probabilities, ``Pi`` the Markov
transition matrix ``Pi[i, j] = P(mode j at k | mode i at k-1)`` (filterpy calls it ``M``),
``r`` the number of modes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.signal
import scipy.stats

from . import kalman as km
from .validation import as_matrix, as_vector, check_covariance, check_int, check_scalar

LOG_2PI = math.log(2.0 * math.pi)
#: Rows of a transition matrix and mode probabilities must sum to 1 within this tolerance.
SUM_TOL = 1e-9

# ----------------------------------------------------------------------------------------
# 0. Argument checks
# ----------------------------------------------------------------------------------------


def check_forgetting(lam) -> float:
    """A forgetting factor ``0 < lam <= 1`` (``lam = 1``: no forgetting)."""
    if isinstance(lam, bool) or not isinstance(lam, (int, float, np.floating, np.integer)):
        raise ValueError(f"lam: must be a real number in (0, 1], got {lam!r}")
    lam = float(lam)
    if not (0.0 < lam <= 1.0):
        raise ValueError(f"lam: forgetting factor must be in (0, 1], got {lam}")
    return lam


def check_window(W, n: int) -> int:
    """A window length ``W >= n`` (the state dimension)."""
    W = check_int("W", W, low=1)
    if W < n:
        raise ValueError(f"W: window must be >= the state dimension n = {n}, got {W}")
    return W


def transition_matrix(Pi, r: int | None = None) -> np.ndarray:
    """A Markov transition matrix: square, entries ``>= 0``, every row summing to 1.

    ``Pi[i, j]`` is the probability that the mode at step ``k`` is ``j`` given that it was
    ``i`` at step ``k - 1`` (BLK Sec. 11.6.1).  (filterpy's docstring states the transpose,
    "M[i, j] is the probability of switching from filter j to filter i"; its code computes
    ``cbar = mu @ M``, which is this convention.)
    """
    Pi = _mat("Pi", Pi, square=True)
    if r is not None and Pi.shape[0] != r:
        raise ValueError(f"Pi: must be {r} x {r} (one row and column per mode), got {Pi.shape}")
    if np.any(Pi < 0):
        i, j = np.argwhere(Pi < 0)[0]
        raise ValueError(f"Pi: entries must be >= 0, got Pi[{i}, {j}] = {Pi[i, j]:g}")
    sums = Pi.sum(axis=1)
    bad = np.flatnonzero(np.abs(sums - 1.0) > SUM_TOL)
    if bad.size:
        raise ValueError(f"Pi: every row must sum to 1, row {bad[0]} sums to {sums[bad[0]]:.12g}")
    return Pi


def mode_probabilities(name: str, mu, r: int | None = None) -> np.ndarray:
    """A probability vector: entries ``>= 0`` summing to 1."""
    mu = _vec(name, mu, size=r)
    if np.any(mu < 0):
        raise ValueError(f"{name}: probabilities must be >= 0, got {mu}")
    if abs(mu.sum() - 1.0) > SUM_TOL:
        raise ValueError(f"{name}: mode probabilities must sum to 1, got sum {mu.sum():.12g}")
    return mu


def _as_array(name: str, value, dtype=float) -> np.ndarray:
    """``np.asarray(value, dtype)`` with a conversion error that names the argument."""
    try:
        return np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: must be numeric array_like, got {type(value).__name__} ({exc})") from None


def _mat(name: str, value, **kw) -> np.ndarray:
    """:func:`helpers.validation.as_matrix`, with conversion errors naming the argument."""
    return as_matrix(name, _as_array(name, value), **kw)


def _vec(name: str, value, **kw) -> np.ndarray:
    """:func:`helpers.validation.as_vector`, with conversion errors naming the argument."""
    return as_vector(name, _as_array(name, value), **kw)


def _measurements(ys, m: int):
    """``ys`` as a ``(B, N, m)`` array and whether the caller passed a batch."""
    Y = _as_array("ys", ys)
    if Y.ndim == 1 and m == 1:
        Y = Y[:, None]
    if Y.ndim == 2:
        batched, Y = False, Y[None]
    elif Y.ndim == 3:
        batched = True
    else:
        raise ValueError(f"ys: must have shape (N, m), (N,) for m = 1, or (B, N, m), got {Y.shape}")
    if Y.shape[2] != m:
        raise ValueError(f"ys: must have m = {m} columns (rows of C), got shape {Y.shape}")
    if Y.shape[1] < 1 or Y.shape[0] < 1:
        raise ValueError(f"ys: must not be empty, got shape {Y.shape}")
    if not np.all(np.isfinite(Y)):
        raise ValueError("ys: must be finite (contains NaN or inf)")
    return Y, batched


def _single_model(A, C, Q, R, G):
    """Validated ``A, C, Q, R, G`` of (10.9)/(10.10) (``G`` defaults to the identity)."""
    A = _mat("A", A, square=True)
    n = A.shape[0]
    G = np.eye(n) if G is None else _mat("G", G, shape=(n, None))
    Q = check_covariance("Q", _as_array("Q", Q), G.shape[1], strict=False)
    C = _mat("C", C, shape=(None, n))
    R = check_covariance("R", _as_array("R", R), C.shape[0])
    return A, C, Q, R, G


def _initial(x0, P0, n):
    x0 = _vec("x0", x0, size=n)
    P0 = check_covariance("P0", _as_array("P0", P0), n)
    return x0, P0


def _unbatch(batched, *arrays):
    return arrays if batched else tuple(a[0] for a in arrays)


def _psd_floor(M, floor: float):
    """Symmetric part of ``M`` with every eigenvalue raised to at least ``floor``.

    The nearest (Frobenius norm) symmetric matrix with eigenvalues ``>= floor``; returns the
    matrix and whether anything was clipped.  ``M`` may be a stack ``(..., d, d)``.
    """
    M = 0.5 * (M + M.swapaxes(-1, -2))
    if M.shape[-1] == 1:
        clipped = M[..., 0, 0] < floor
        return np.maximum(M, floor), clipped
    w, V = np.linalg.eigh(M)
    clipped = np.any(w < floor, axis=-1)
    if not np.any(clipped):
        return M, clipped
    w = np.maximum(w, floor)
    return (V * w[..., None, :]) @ V.swapaxes(-1, -2), clipped


# ----------------------------------------------------------------------------------------
# The mode-matched predict / update on stacked arrays (runs x modes)
# ----------------------------------------------------------------------------------------


def _predict(X, P, A, AT, GQG):
    """Time update (10.20)/(10.21) for stacked columns ``X (..., n, 1)``, ``P (..., n, n)``."""
    return A @ X, A @ P @ AT + GQG


def _update(Xp, Pp, Y, C, CT, R, I):
    """Measurement update (10.25)-(10.27), Joseph form, for stacked priors.

    ``Y`` has shape ``(..., m, 1)``.  Returns ``X, P, nu, S, d2, logdet`` where ``d2`` is
    the NIS ``nu^T S^-1 nu`` and ``logdet = log det S`` (both ``(...)``).  ``S`` must be
    positive definite; callers that can make it indefinite check ``logdet`` for NaN.
    """
    nu = Y - C @ Xp
    PCt = Pp @ CT
    S = C @ PCt + R
    if S.shape[-1] == 1:
        s = S[..., 0, 0]
        K = PCt / S
        d2 = nu[..., 0, 0] ** 2 / s
        logdet = np.log(np.where(s > 0, s, np.nan))          # NaN (no warning) if S is not PD
    else:
        Si = np.linalg.inv(S)
        K = PCt @ Si
        d2 = (nu.swapaxes(-1, -2) @ Si @ nu)[..., 0, 0]
        sign, logdet = np.linalg.slogdet(S)
        logdet = np.where(sign > 0, logdet, np.nan)
    X = Xp + K @ nu
    IKC = I - K @ C
    P = IKC @ Pp @ IKC.swapaxes(-1, -2) + K @ R @ K.swapaxes(-1, -2)
    P = 0.5 * (P + P.swapaxes(-1, -2))
    return X, P, nu, S, K, d2, logdet


def _check_finite_step(k, **arrays):
    for name, a in arrays.items():
        if not math.isfinite(float(a.sum())):          # a NaN or inf anywhere makes the sum non-finite
            raise ValueError(f"{name}: became non-finite at step {k} (the filter diverged)")


# ----------------------------------------------------------------------------------------
# 1. Consistency: innovation autocovariance and the whiteness test
# ----------------------------------------------------------------------------------------


def innovation_autocovariance(innovations, n_lags: int) -> np.ndarray:
    """Sample autocovariances ``C_l = (1/N) sum_{k=l}^{N-1} nu_k nu_{k-l}^T``, ``l = 0..n_lags``.

    Mehra (1970): the biased (divide by ``N``) estimate, which keeps the sequence a valid
    autocovariance.  ``innovations`` is ``(N, m)`` or a batch ``(B, N, m)``; returns
    ``(n_lags + 1, m, m)`` or ``(B, n_lags + 1, m, m)``.
    """
    nu = _as_array("innovations", innovations)
    batched = nu.ndim == 3
    if nu.ndim == 1:
        nu = nu[:, None]
    if nu.ndim == 2:
        nu = nu[None]
    if nu.ndim != 3 or not np.all(np.isfinite(nu)):
        raise ValueError(f"innovations: must be a finite (N, m) or (B, N, m) array, got shape {np.shape(innovations)}")
    N = nu.shape[1]
    n_lags = check_int("n_lags", n_lags, low=0, high=N - 1)
    out = np.stack([np.einsum("bki,bkj->bij", nu[:, l:], nu[:, :N - l]) for l in range(n_lags + 1)], axis=1) / N
    return out if batched else out[0]


@dataclass(frozen=True)
class WhitenessTest:
    """Mehra's whiteness test of an innovation sequence."""

    rho: np.ndarray        #: (n_lags, m) normalized autocorrelations C_l[i, i] / C_0[i, i], l = 1..n_lags
    band: float            #: half-width z / sqrt(N) of the band of a white sequence
    n_outside: int         #: number of rho values outside the band
    fraction: float        #: n_outside / rho.size
    level: float           #: two-sided level of the band (0.95: z = 1.96)
    verdict: str           #: "white" if fraction <= 1 - level, else "not white"


def whiteness_test(innovations, n_lags: int = 20, *, level: float = 0.95) -> WhitenessTest:
    """Whiteness test of the innovations (Mehra 1970; BLK Sec. 5.4.2).

    For a white sequence the normalized sample autocorrelations
    ``rho_l = C_l[i, i] / C_0[i, i]`` (``l >= 1``) are asymptotically independent
    ``N(0, 1/N)``: about ``level`` of them fall inside ``+- z / sqrt(N)``
    (``z = 1.96`` for 95 %).  The verdict "white" means at most ``1 - level`` of them are
    outside.  Passing is necessary for an optimal filter, not sufficient (a few lags
    see only part of the correlation structure).
    """
    level = check_scalar("level", level, low=0.0, high=1.0, low_open=True, high_open=True)
    Cl = innovation_autocovariance(innovations, n_lags)
    if Cl.ndim != 3:
        raise ValueError("innovations: the whiteness test takes one run (N, m), not a batch")
    nu = _as_array("innovations", innovations)
    N = nu.shape[0]
    d = np.diagonal(Cl, axis1=1, axis2=2)                      # (n_lags + 1, m)
    if np.any(d[0] <= 0):
        raise ValueError("innovations: a channel has zero variance")
    rho = d[1:] / d[0]
    band = float(scipy.stats.norm.ppf(0.5 + level / 2) / math.sqrt(N))
    n_out = int(np.sum(np.abs(rho) > band))
    frac = n_out / max(rho.size, 1)
    return WhitenessTest(rho, band, n_out, frac, level, "white" if frac <= 1 - level else "not white")


# ----------------------------------------------------------------------------------------
# 2. Compensation: NIS-driven process noise, fading memory
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class FilterRun:
    """Arrays of a single-model run whose Q is adjusted on line (leading run axis for a batch)."""

    x: np.ndarray            #: (N, n) posterior estimates
    P: np.ndarray            #: (N, n, n) posterior covariances (of the filter's own model)
    innovation: np.ndarray   #: (N, m)
    S: np.ndarray            #: (N, m, m)
    nis: np.ndarray          #: (N,) nu^T S^-1 nu
    q_scale: np.ndarray      #: (N,) factor on Q in the prediction to step k (1 at step 0)


def nis_fading_band(lam: float, m: int, level: float):
    """Band of the fading NIS sum ``eps_bar = lam eps_bar + eps`` of a consistent filter.

    ``eps_bar`` has mean ``m / (1 - lam)`` and variance ``2 m / (1 - lam^2)``; it is matched
    by ``chi2(nu) / (1 + lam)`` with ``nu = m (1 + lam) / (1 - lam)`` (same two moments).
    """
    lam = check_scalar("lam", lam, low=0.0, high=1.0, high_open=True)
    m = check_int("m", m, low=1)
    level = check_scalar("level", level, low=0.0, high=1.0, low_open=True, high_open=True)
    dof = m * (1 + lam) / (1 - lam)
    a = (1 - level) / 2
    lo, hi = scipy.stats.chi2.ppf([a, 1 - a], dof) / (1 + lam)
    return float(lo), float(hi), m / (1 - lam)


def nis_adaptive_filter(ys, x0, P0, A, C, Q, R, *, G=None, rule: str = "scale", eps_max: float | None = None,
                        scale: float = 10.0, lam: float = 0.9, n_levels: int = 5, level: float = 0.99) -> FilterRun:
    """Kalman filter whose process noise ``phi_k Q`` is adjusted from the NIS (BLK Sec. 11.2).

    ``rule="scale"`` (continuous adjustment, BLK Sec. 11.2.1; Labbe ch. 14): after step
    ``k``, if ``eps_k > eps_max`` the next prediction uses ``phi <- scale * phi`` and a
    counter goes up; otherwise, while the counter is positive, ``phi <- phi / scale`` and
    the counter goes down (so ``phi`` returns to 1 after the manoeuvre).
    ``eps_max`` defaults to the 99 % point of chi2(m) (6.63 for ``m = 1``).

    ``rule="band"`` (several discrete levels, BLK Sec. 11.2.2): ``phi`` takes the levels
    ``scale**i``, ``i = 0..n_levels-1``; the fading NIS sum ``eps_bar_k = lam eps_bar_{k-1} +
    eps_k`` (effective window ``1 / (1 - lam)``) is compared with its two-sided ``level``
    band for a consistent filter (:func:`nis_fading_band`): above it the level goes up,
    below it down, and ``eps_bar`` restarts from its mean ``m / (1 - lam)``.

    With ``scale = 1`` both rules are the plain Kalman filter.
    """
    A, C, Q, R, G = _single_model(A, C, Q, R, G)
    n, m = A.shape[0], C.shape[0]
    x0, P0 = _initial(x0, P0, n)
    Y, batched = _measurements(ys, m)
    if rule not in ("scale", "band"):
        raise ValueError(f"rule: must be 'scale' or 'band', got {rule!r}")
    scale = check_scalar("scale", scale, low=1.0)
    level = check_scalar("level", level, low=0.0, high=1.0, low_open=True, high_open=True)
    if eps_max is None:
        eps_max = float(scipy.stats.chi2.ppf(0.99, m))
    eps_max = check_scalar("eps_max", eps_max, low=0.0, low_open=True)
    if rule == "band":
        lam = check_forgetting(lam)
        if lam == 1.0:
            raise ValueError("lam: the band rule needs lam < 1 (a fading sum with a finite window)")
        n_levels = check_int("n_levels", n_levels, low=1)
        lo, hi, mean = nis_fading_band(lam, m, level)
    B, N, _ = Y.shape
    GQG = G @ Q @ G.T
    AT, CT, I = A.T, C.T, np.eye(n)
    Yc = Y[..., None]
    X = np.broadcast_to(x0[:, None], (B, n, 1))
    P = np.broadcast_to(P0, (B, n, n))
    phi = np.ones(B)
    count = np.zeros(B, dtype=int)
    lvl = np.zeros(B, dtype=int)
    ebar = np.full(B, mean) if rule == "band" else None
    out_x, out_P = np.empty((B, N, n)), np.empty((B, N, n, n))
    out_nu, out_S, out_e, out_phi = np.empty((B, N, m)), np.empty((B, N, m, m)), np.empty((B, N)), np.empty((B, N))
    for k in range(N):
        out_phi[:, k] = phi if k > 0 else 1.0
        if k > 0:
            X, P = _predict(X, P, A, AT, GQG * phi[:, None, None])
        X, P, nu, S, _, eps, _ = _update(X, P, Yc[:, k], C, CT, R, I)
        out_x[:, k], out_P[:, k], out_nu[:, k], out_S[:, k], out_e[:, k] = X[..., 0], P, nu[..., 0], S, eps
        if rule == "scale":
            up = eps > eps_max
            down = ~up & (count > 0)
            phi = np.where(up, phi * scale, np.where(down, phi / scale, phi))
            count = count + up - down
        else:
            ebar = lam * ebar + eps
            up = (ebar > hi) & (lvl < n_levels - 1)
            down = (ebar < lo) & (lvl > 0)
            lvl = lvl + up - down
            ebar = np.where(up | down, mean, ebar)
            phi = scale ** lvl.astype(float)
    return FilterRun(*_unbatch(batched, out_x, out_P, out_nu, out_S, out_e, out_phi))


def fading_memory_filter(ys, x0, P0, A, C, Q, R, alpha: float, *, G=None) -> FilterRun:
    """Fading-memory Kalman filter: ``P^-(k) = alpha^2 A P(k-1) A^T + G Q G^T``, ``alpha >= 1``.

    Simon, *Optimal State Estimation* (2006), Sec. 7.4, as used in Labbe ch. 14.  Inflating
    the prior by ``alpha^2`` weights a measurement ``j`` steps old by about ``alpha^(-2j)``
    relative to the newest (exponential forgetting with ``lam = 1/alpha^2``, cf. chapter 7).
    ``alpha = 1`` is the Kalman filter.  ``P`` is then *not* the covariance of the
    estimation error (it is larger): do not use it for NEES.
    """
    A, C, Q, R, G = _single_model(A, C, Q, R, G)
    alpha = check_scalar("alpha", alpha, low=1.0)
    n, m = A.shape[0], C.shape[0]
    x0, P0 = _initial(x0, P0, n)
    Y, batched = _measurements(ys, m)
    B, N, _ = Y.shape
    GQG = G @ Q @ G.T
    a2A = alpha * A                       # alpha^2 A P A^T = (alpha A) P (alpha A)^T
    a2AT, CT, I = a2A.T, C.T, np.eye(n)
    Yc = Y[..., None]
    X = np.broadcast_to(x0[:, None], (B, n, 1))
    P = np.broadcast_to(P0, (B, n, n))
    out_x, out_P = np.empty((B, N, n)), np.empty((B, N, n, n))
    out_nu, out_S, out_e = np.empty((B, N, m)), np.empty((B, N, m, m)), np.empty((B, N))
    for k in range(N):
        if k > 0:
            X, P = A @ X, a2A @ P @ a2AT + GQG    # the mean is propagated by A, the covariance inflated
        X, P, nu, S, _, eps, _ = _update(X, P, Yc[:, k], C, CT, R, I)
        out_x[:, k], out_P[:, k], out_nu[:, k], out_S[:, k], out_e[:, k] = X[..., 0], P, nu[..., 0], S, eps
    return FilterRun(*_unbatch(batched, out_x, out_P, out_nu, out_S, out_e, np.ones((B, N))))


# ----------------------------------------------------------------------------------------
# 3. Innovation-based estimation of Q and R
# ----------------------------------------------------------------------------------------


def _fixed_gain_args(A, C, K):
    A = _mat("A", A, square=True)
    n = A.shape[0]
    C = _mat("C", C, shape=(None, n))
    K = _mat("K", K, shape=(n, C.shape[0]))
    F = A @ (np.eye(n) - K @ C)
    rho = float(np.max(np.abs(np.linalg.eigvals(F))))
    if rho >= 1:
        raise ValueError(f"K: the fixed-gain filter needs A (I - K C) stable, spectral radius {rho:.3g} >= 1")
    return A, C, K, F


def simulate_batch(A, C, Q, R, n_runs: int, n_steps: int, rng, *, G=None):
    """``n_runs`` independent runs of (10.9)/(10.10) from ``x(0) = 0``, by linear filtering.

    ``x(k+1) = A x(k) + G w(k)``, ``y(k) = C x(k) + v(k)``; the draws are ``W`` of shape
    ``(n_runs, n_steps, l)`` then ``V`` of shape ``(n_runs, n_steps, m)`` from ``rng``.  The
    state is the output of the transfer functions ``(zI - A)^-1 G`` applied to ``w`` with
    ``scipy.signal.lfilter`` (all runs at once), the same numbers as the recursion of
    :func:`helpers.kalman.simulate` to rounding (tested).  Returns ``xs (B, N, n)`` and
    ``ys (B, N, m)``.
    """
    A, C, Q, R, G = _single_model(A, C, Q, R, G)
    n, m, l = A.shape[0], C.shape[0], G.shape[1]
    n_runs = check_int("n_runs", n_runs, low=1)
    n_steps = check_int("n_steps", n_steps, low=1)
    eq, Vq = np.linalg.eigh(Q)
    Lq = Vq * np.sqrt(np.maximum(eq, 0.0))
    W = rng.standard_normal((n_runs, n_steps, l)) @ Lq.T
    V = rng.standard_normal((n_runs, n_steps, m)) @ np.linalg.cholesky(R).T
    xs = np.zeros((n_runs, n_steps, n))
    for j in range(l):
        num, den = scipy.signal.ss2tf(A, G[:, j:j + 1], np.eye(n), np.zeros((n, 1)))
        for i in range(n):
            xs[:, :, i] += scipy.signal.lfilter(num[i], den, W[:, :, j], axis=1)
    return xs, xs @ C.T + V


def fixed_gain_innovations(ys, A, C, K, *, x0=None) -> np.ndarray:
    """Innovations of the steady-state (fixed-gain) filter, by linear filtering.

    ``nu_k = y_k - C x^-_k``, ``x^-_{k+1} = A (x^-_k + K nu_k)``, ``x^-_0 = x0`` (default 0):
    the Kalman filter of (10.20)/(10.25) with its gain frozen at ``K``, the filter Mehra's
    method assumes.  It is a linear time-invariant map ``y -> nu`` with state matrix
    ``F = A (I - K C)``, evaluated with ``scipy.signal.lfilter`` for all runs of a batch at
    once (no loop over time).  With ``K`` the steady-state gain of
    :func:`helpers.kalman.steady_state` it equals :func:`helpers.kalman.kalman_filter`
    started from the steady-state prior covariance (tested).
    """
    A, C, K, F = _fixed_gain_args(A, C, K)
    n, m = A.shape[0], C.shape[0]
    Y, batched = _measurements(ys, m)
    x0 = np.zeros(n) if x0 is None else _vec("x0", x0, size=n)
    AK = A @ K
    nu = np.array(Y, copy=True)                      # the direct term D = I
    den = None
    for j in range(m):
        num, den = scipy.signal.ss2tf(F, AK, -C, np.zeros((m, m)), input=j)
        for i in range(m):
            nu[:, :, i] += scipy.signal.lfilter(num[i], den, Y[:, :, j], axis=1)
    if np.any(x0):
        # free response -C F^k x0: the impulse response of (F, F x0, -C, -C x0)
        num, den = scipy.signal.ss2tf(F, (F @ x0)[:, None], -C, (-C @ x0)[:, None])
        impulse = np.zeros(Y.shape[1])
        impulse[0] = 1.0
        for i in range(m):
            nu[:, :, i] += scipy.signal.lfilter(num[i], den, impulse)
    return nu if batched else nu[0]


def fixed_gain_autocovariance(A, C, Q, R, K, n_lags: int, *, G=None) -> np.ndarray:
    """Theoretical innovation autocovariances of the fixed-gain filter (Mehra 1970).

    With ``M`` the steady-state prior error covariance of the filter with gain ``K``
    (:func:`helpers.kalman.steady_state_for_gain`; Mehra's ``M``, our ``P^-``) and
    ``F = A (I - K C)``::

        C_0 = C M C^T + R,      C_l = C F^(l-1) A (M C^T - K C_0),   l >= 1.

    ``M C^T - K C_0 = 0`` exactly for the optimal gain, so the optimal filter's innovations
    are white, and only then.  Returns ``(n_lags + 1, m, m)``.
    """
    A, C, K, F = _fixed_gain_args(A, C, K)
    n_lags = check_int("n_lags", n_lags, low=0)
    M, _ = km.steady_state_for_gain(A, C, Q, R, K, G=G)
    R = _mat("R", R)
    C0 = C @ M @ C.T + R
    out = [C0]
    T = A @ (M @ C.T - K @ C0)
    for _ in range(n_lags):
        out.append(C @ T)
        T = F @ T
    return np.array(out)


@dataclass(frozen=True)
class MehraEstimate:
    """Mehra's estimates from innovation autocovariances (leading axis for a batch)."""

    Q: np.ndarray       #: (l, l) estimate of the process-noise covariance (not clipped)
    R: np.ndarray       #: (m, m) estimate of the measurement-noise covariance (not clipped)
    PCt: np.ndarray     #: (n, m) estimate of M C^T (M: the filter's steady prior covariance)
    n_lags: int         #: lags 1..n_lags used


def _symmetric_basis(l):
    basis = []
    for a in range(l):
        for b in range(a, l):
            E = np.zeros((l, l))
            E[a, b] = E[b, a] = 1.0
            basis.append(E)
    return basis


def mehra_estimate(C_hat, A, C, K, *, G=None, n_lags: int | None = None) -> MehraEstimate:
    """Mehra's correlation method: ``M C^T``, ``R`` and ``Q`` from innovation autocovariances.

    ``C_hat`` are the autocovariances ``C_0..C_L`` (:func:`innovation_autocovariance`, or
    the exact ones of :func:`fixed_gain_autocovariance`) of the filter with the fixed gain
    ``K``; a leading batch axis is allowed.  Mehra (1970):

    1. ``[C_1; ...; C_L] = O (M C^T - K C_0)`` with ``O = [C A; C F A; ...; C F^(L-1) A]``, so
       ``M C^T = K C_0 + O^+ [C_1; ...; C_L]`` (``O`` must have rank ``n``);
    2. ``R = C_0 - C (M C^T)``;
    3. ``M = A M A^T + Omega + G Q G^T`` with ``Omega = A (K C_0 K^T - K (M C^T)^T - (M C^T) K^T) A^T``
       (the Joseph form of the fixed-gain Riccati equation); unrolled ``k`` times and
       multiplied by ``C`` and ``A^(-k)^T C^T`` it gives, for ``k = 1..L``,
       ``sum_{j<k} C A^j G Q G^T A^(j-k)^T C^T = (M C^T)^T A^(-k)^T C^T - C A^k (M C^T)
       - sum_{j<k} C A^j Omega A^(j-k)^T C^T``, linear in the entries of ``Q`` (solved by
       least squares; ``A`` must be nonsingular, and at most ``n m`` entries of ``Q`` are
       identifiable).

    ``n_lags`` defaults to ``n`` (Mehra's choice).  The estimates are consistent: their
    error falls like ``1/sqrt(N)`` with the data length ``N`` (tested); for short records
    ``R`` or ``Q`` can come out indefinite -- they are returned as computed.
    """
    A, C, K, F = _fixed_gain_args(A, C, K)
    n, m = A.shape[0], C.shape[0]
    G = np.eye(n) if G is None else _mat("G", G, shape=(n, None))
    l = G.shape[1]
    Ch = _as_array("C_hat", C_hat)
    batched = Ch.ndim == 4
    if Ch.ndim == 3:
        Ch = Ch[None]
    if Ch.ndim != 4 or Ch.shape[2:] != (m, m) or not np.all(np.isfinite(Ch)):
        raise ValueError(f"C_hat: must be finite autocovariances of shape (L+1, {m}, {m}) or (B, L+1, {m}, {m}), "
                         f"got {np.shape(C_hat)}")
    L = n if n_lags is None else check_int("n_lags", n_lags, low=1)
    if Ch.shape[1] < L + 1:
        raise ValueError(f"C_hat: needs lags 0..{L} ({L + 1} entries), got {Ch.shape[1]}")
    if abs(np.linalg.det(A)) < 1e-12 * max(1.0, float(np.abs(A).max())) ** n:
        raise ValueError("A: Mehra's Q equations use A^-k; A must be nonsingular")
    Fp = [np.eye(n)]
    for _ in range(L):
        Fp.append(F @ Fp[-1])
    O = np.vstack([C @ Fp[k] @ A for k in range(L)])                  # (L m, n)
    if np.linalg.matrix_rank(O) < n:
        raise ValueError(f"C: the stacked C F^(l-1) A, l = 1..{L}, must have rank n = {n} (observability); "
                         f"use more lags")
    C0 = Ch[:, 0]
    stack = Ch[:, 1:L + 1].reshape(Ch.shape[0], L * m, m)
    PCt = K @ C0 + np.linalg.pinv(O) @ stack                          # step 1
    R = C0 - C @ PCt                                                   # step 2
    R = 0.5 * (R + np.swapaxes(R, -1, -2))
    # step 3: Q from the unrolled Lyapunov-type equation
    Ainv = np.linalg.inv(A)
    Ap, Aip = [np.eye(n)], [np.eye(n)]
    for _ in range(L):
        Ap.append(A @ Ap[-1])
        Aip.append(Ainv @ Aip[-1])
    basis = _symmetric_basis(l)
    rows, rhs = [], []
    HM = np.swapaxes(PCt, -1, -2)                                      # C M (B, m, n)
    Omega = A @ (K @ C0 @ K.T - K @ HM - PCt @ K.T) @ A.T              # (B, n, n)
    for k in range(1, L + 1):
        coeff = [sum(C @ Ap[j] @ G @ E @ (C @ Aip[k - j] @ G).T for j in range(k)) for E in basis]
        rows.append(np.stack([c.ravel() for c in coeff], axis=1))     # (m m, p)
        b = HM @ Aip[k].T @ C.T - C @ Ap[k] @ PCt
        b = b - sum(C @ Ap[j] @ Omega @ (C @ Aip[k - j]).T for j in range(k))
        rhs.append(b.reshape(b.shape[0], m * m))
    D = np.vstack(rows)                                                # (L m m, p)
    if np.linalg.matrix_rank(D) < len(basis):
        raise ValueError(f"Q: its {len(basis)} free entries are not identifiable from lags 1..{L} "
                         f"(at most n m = {n * m}); use a G with fewer columns or more lags")
    theta = np.concatenate(rhs, axis=1) @ np.linalg.pinv(D).T          # (B, p)
    Q = np.einsum("bp,pij->bij", theta, np.array(basis))
    out = (Q, R, PCt)
    if not batched:
        out = tuple(a[0] for a in out)
    return MehraEstimate(*out, n_lags=L)


def mehra_track(innovations, A, C, K, times, *, G=None, n_lags: int | None = None, window: int | None = None):
    """Mehra's estimates from the data up to each of ``times`` (for plots against time).

    At time ``t`` the autocovariances use the innovations ``nu_k`` with
    ``t - window <= k < t`` (all of ``k < t`` when ``window`` is None), computed for every
    ``t`` at once from cumulative sums of the lag products.  Returns ``(Q, R)`` with a
    leading axis over ``times``.
    """
    nu = _as_array("innovations", innovations)
    if nu.ndim == 1:
        nu = nu[:, None]
    if nu.ndim != 2 or not np.all(np.isfinite(nu)):
        raise ValueError(f"innovations: must be a finite (N, m) array, got shape {np.shape(innovations)}")
    N, m = nu.shape
    A = _mat("A", A, square=True)
    L = A.shape[0] if n_lags is None else check_int("n_lags", n_lags, low=1)
    times = _as_array("times", times, int)
    if times.ndim != 1 or np.any(times < L + 1) or np.any(times > N):
        raise ValueError(f"times: must be integers in [{L + 1}, {N}] (data counts), got {times}")
    if window is not None:
        window = check_int("window", window, low=L + 1)
    cums = []
    for l in range(L + 1):
        prod = np.einsum("ki,kj->kij", nu[l:], nu[:N - l])             # nu_k nu_{k-l}^T, k >= l
        cums.append(np.concatenate([np.zeros((l + 1, m, m)), np.cumsum(prod, axis=0)]))   # index: k + 1
    t0 = np.zeros_like(times) if window is None else np.maximum(times - window, 0)
    count = (times - t0).astype(float)
    C_hat = np.stack([(c[times] - c[np.maximum(t0 + l, l)]) for l, c in enumerate(cums)], axis=1) / count[:, None, None, None]
    est = mehra_estimate(C_hat, A, C, K, G=G, n_lags=L)
    return est.Q, est.R


@dataclass(frozen=True)
class NoiseEstimateRun:
    """A filter run that estimates Q and/or R on line (leading run axis for a batch)."""

    x: np.ndarray           #: (N, n) posterior estimates
    P: np.ndarray           #: (N, n, n) posterior covariances
    innovation: np.ndarray  #: (N, m)
    S: np.ndarray           #: (N, m, m)
    nis: np.ndarray         #: (N,)
    Q: np.ndarray           #: (N, l, l) estimate after step k (used to predict step k + 1)
    R: np.ndarray           #: (N, m, m) estimate used in the update at step k
    clipped: np.ndarray     #: (N,) bool, the safeguard changed an estimate at step k
    min_eig_P: np.ndarray   #: (N,) smallest eigenvalue of P(k)


def _estimate_flags(estimate):
    if estimate not in ("Q", "R", "both"):
        raise ValueError(f"estimate: must be 'Q', 'R' or 'both', got {estimate!r}")
    return estimate in ("Q", "both"), estimate in ("R", "both")


def _noise_adaptive(method, ys, x0, P0, A, C, Q0, R0, G, *, lam=None, W=None, estimate="both",
                    safeguard=True, r_floor=None):
    """The loop shared by Sage-Husa and covariance matching (see those functions)."""
    A, C, Q, R, G = _single_model(A, C, Q0, R0, G)
    n, m, l = A.shape[0], C.shape[0], G.shape[1]
    x0, P0 = _initial(x0, P0, n)
    Y, batched = _measurements(ys, m)
    est_Q, est_R = _estimate_flags(estimate)
    if not isinstance(safeguard, (bool, np.bool_)):
        raise ValueError(f"safeguard: must be True or False, got {safeguard!r}")
    r_floor = 1e-6 * float(np.trace(R)) / m if r_floor is None else check_scalar("r_floor", r_floor, low=0.0, low_open=True)
    B, N, _ = Y.shape
    Gp = np.linalg.pinv(G)
    AT, CT, I = A.T, C.T, np.eye(n)
    Yc = Y[..., None]
    X = np.broadcast_to(x0[:, None], (B, n, 1))
    P = np.broadcast_to(P0, (B, n, n))
    Qh = np.broadcast_to(Q, (B, l, l)).copy()
    Rh = np.broadcast_to(R, (B, m, m)).copy()
    if method == "matching":
        buf = np.zeros((B, W, m, m))
        total = np.zeros((B, m, m))
    o_x, o_P, o_nu, o_S = np.empty((B, N, n)), np.empty((B, N, n, n)), np.empty((B, N, m)), np.empty((B, N, m, m))
    o_e, o_Q, o_R, o_clip = np.empty((B, N)), np.empty((B, N, l, l)), np.empty((B, N, m, m)), np.zeros((B, N), bool)
    GT, KT = G.T, None
    for k in range(N):
        P_prev = P
        if k > 0:
            X, P = _predict(X, P, A, AT, G @ Qh @ GT)
        nu = Yc[:, k] - C @ X
        nnT = nu @ nu.swapaxes(-1, -2)
        CPC = C @ P @ CT
        clip = np.zeros(B, dtype=bool)
        if method == "sage_husa":
            d = 1.0 / (k + 1) if lam == 1.0 else (1 - lam) / (1 - lam ** (k + 1))
            if est_R:
                Rh = (1 - d) * Rh + d * (nnT - CPC)
        else:
            total = total + nnT - buf[:, k % W]
            buf[:, k % W] = nnT
            full = k >= W - 1
            Cw = total / W
            if est_R and full:
                Rh = Cw - CPC
        if est_R and safeguard:
            Rh, c = _psd_floor(Rh, r_floor)
            clip |= c
        X, P, nu, S, K, eps, _ = _update(X, P, Yc[:, k], C, CT, Rh, I)
        if est_Q and k > 0:
            KT = K.swapaxes(-1, -2)
            if method == "sage_husa":
                cand = K @ nnT @ KT + P - A @ P_prev @ AT
                Qh = (1 - d) * Qh + d * (Gp @ cand @ Gp.T)
            elif full:
                Qh = Gp @ (K @ Cw @ KT) @ Gp.T
            if safeguard:
                Qh, c = _psd_floor(Qh, 0.0)
                clip |= c
            else:
                Qh = 0.5 * (Qh + Qh.swapaxes(-1, -2))
        _check_finite_step(k, x=X, P=P)
        o_x[:, k], o_P[:, k], o_nu[:, k], o_S[:, k], o_e[:, k] = X[..., 0], P, nu[..., 0], S, eps
        o_Q[:, k], o_R[:, k], o_clip[:, k] = Qh, Rh, clip
    ev = np.linalg.eigvalsh(o_P)[..., 0]
    return NoiseEstimateRun(*_unbatch(batched, o_x, o_P, o_nu, o_S, o_e, o_Q, o_R, o_clip, ev))


def sage_husa_filter(ys, x0, P0, A, C, Q0, R0, *, G=None, lam: float = 0.98, estimate: str = "both",
                     safeguard: bool = True, r_floor: float | None = None) -> NoiseEstimateRun:
    """Kalman filter with the Sage-Husa noise estimator and forgetting factor ``lam``.

    At step ``k`` (weights ``d_k = (1 - lam) / (1 - lam^(k+1))``, ``1/(k+1)`` for
    ``lam = 1``; Sage & Husa 1969 in its forgetting-factor form)::

        R_k = (1 - d_k) R_{k-1} + d_k (nu_k nu_k^T - C P^-_k C^T)          (before the update)
        Q_k = (1 - d_k) Q_{k-1} + d_k G^+ (K_k nu_k nu_k^T K_k^T + P_k - A P_{k-1} A^T) G^+T

    ``Q_k`` predicts step ``k + 1``; ``estimate`` selects ``"Q"``, ``"R"`` or ``"both"``.
    Both updates *subtract* covariances, so an estimate can lose positive definiteness
    (with ``d_0 = 1`` the very first ``R`` is ``nu_0^2 - C P0 C^T``, negative for a vague
    prior).  ``safeguard=True`` projects each estimate onto ``R >= r_floor I`` (default
    ``1e-6 trace(R0)/m``) and ``Q >= 0`` (eigenvalue clipping, the nearest such matrix in
    the Frobenius norm); then every ``S`` is positive definite and the Joseph-form ``P``
    stays symmetric positive definite (tested over 20000 steps).  ``safeguard=False`` runs
    the raw recursions and raises ``ValueError`` only if numbers become non-finite.
    """
    lam = check_forgetting(lam)
    return _noise_adaptive("sage_husa", ys, x0, P0, A, C, Q0, R0, G, lam=lam, estimate=estimate,
                           safeguard=safeguard, r_floor=r_floor)


def covariance_matching_filter(ys, x0, P0, A, C, Q0, R0, *, G=None, W: int = 30, estimate: str = "R",
                               safeguard: bool = True, r_floor: float | None = None) -> NoiseEstimateRun:
    """Kalman filter with windowed innovation covariance matching (Mehra 1972; Mohamed & Schwarz 1999).

    With the sample covariance of the last ``W`` innovations ``C_W(k) = (1/W) sum nu_j nu_j^T``,
    once ``W`` of them exist::

        R_k = C_W(k) - C P^-_k C^T               (used in the update at step k)
        Q_k = G^+ K_k C_W(k) K_k^T G^+T          (used to predict step k + 1)

    ``W`` must be at least the state dimension ``n``.  The ``R`` rule is unbiased when ``Q``
    is right (``E[nu nu^T] = C P^- C^T + R``).  The ``Q`` rule is not: in steady state
    ``K S K^T = P^- - P``, which equals ``G Q G^T`` only when ``A = I`` (a random walk); for
    the constant-velocity model it settles at a wrong value (shown in the notebook).  The
    safeguard is that of :func:`sage_husa_filter`.
    """
    A = _mat("A", A, square=True)
    W = check_window(W, A.shape[0])
    return _noise_adaptive("matching", ys, x0, P0, A, C, Q0, R0, G, W=W, estimate=estimate,
                           safeguard=safeguard, r_floor=r_floor)


# ----------------------------------------------------------------------------------------
# 4. Multiple models: MMAE and IMM
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Mode:
    """One linear-Gaussian model (10.9)/(10.10) of a multiple-model estimator.

    ``T`` (``n x n_j``, orthonormal columns, e.g. columns of the identity) declares how the
    model's state of dimension ``n_j`` sits in the common state of dimension ``n``: model
    component ``i`` is common component ``T[:, i]``.  The components the model does not
    have are zero with zero variance after each of its predictions (the model is embedded as
    ``A_T = T A T^T``, ``C_T = C T^T``, ``G_T = T G``).  ``T = None`` means ``n_j = n``.
    """

    A: np.ndarray
    C: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    G: np.ndarray
    T: np.ndarray | None = None
    name: str = ""

    @property
    def n(self) -> int:
        """Dimension of the common state."""
        return self.A.shape[0] if self.T is None else self.T.shape[0]

    def embedded(self):
        """``(A, C, G Q G^T, R)`` in the common state space."""
        if self.T is None:
            return self.A, self.C, self.G @ self.Q @ self.G.T, self.R
        T = self.T
        GT = T @ self.G
        return T @ self.A @ T.T, self.C @ T.T, GT @ self.Q @ GT.T, self.R


def mode(A, C, Q, R, *, G=None, T=None, name: str = "") -> Mode:
    """A validated :class:`Mode` (``Q`` PSD, ``R`` PD, ``G`` defaults to the identity)."""
    A, C, Q, R, G = _single_model(A, C, Q, R, G)
    if T is not None:
        T = _mat("T", T, shape=(None, A.shape[0]))
        if T.shape[0] < A.shape[0] or not np.allclose(T.T @ T, np.eye(A.shape[0]), atol=1e-12):
            raise ValueError(f"T: must be n x {A.shape[0]} with orthonormal columns (T^T T = I), n >= {A.shape[0]}")
    return Mode(A, C, Q, R, G, T, name)


def _bank(modes):
    """Stacked embedded arrays of a list of modes, checking the common dimensions."""
    modes = list(modes)
    if len(modes) < 1 or not all(isinstance(md, Mode) for md in modes):
        raise ValueError("modes: must be a non-empty list of Mode objects (use adaptive_estimation.mode)")
    n, m = modes[0].n, modes[0].C.shape[0]
    for j, md in enumerate(modes):
        if md.n != n:
            if md.T is None and modes[0].T is None:
                raise ValueError(f"modes: mode {j} has state dimension {md.n}, mode 0 has {n}; models of different "
                                 f"dimension need a declared mapping T into a common state (mode(..., T=...))")
            raise ValueError(f"modes: mode {j} maps into a common state of dimension {md.n}, mode 0 into {n}")
        if md.C.shape[0] != m:
            raise ValueError(f"modes: mode {j} has {md.C.shape[0]} measurements, mode 0 has {m}")
    A, C, GQG, R = (np.array(a) for a in zip(*(md.embedded() for md in modes)))
    return A, C, GQG, R, n, m


@dataclass(frozen=True)
class MultipleModelResult:
    """A multiple-model run (MMAE or IMM); leading run axis for a batch."""

    x: np.ndarray               #: (N, n) combined estimate sum_j mu_j x_j
    P: np.ndarray               #: (N, n, n) combined covariance (spread of the means included)
    mu: np.ndarray              #: (N, r) mode probabilities after step k
    x_modes: np.ndarray         #: (N, r, n) mode-conditioned estimates
    P_modes: np.ndarray         #: (N, r, n, n)
    log_likelihood: np.ndarray  #: (N, r) log N(nu_j; 0, S_j) of each mode's innovation
    nis_modes: np.ndarray       #: (N, r)


def imm_mixing(mu, Pi):
    """Mixing step of the IMM (BLK Sec. 11.6.6; Blom & Bar-Shalom 1988).

    Returns the predicted mode probabilities ``cbar_j = sum_i Pi[i, j] mu_i`` and the mixing
    probabilities ``omega[i, j] = mu_{i|j} = Pi[i, j] mu_i / cbar_j`` (each column sums to 1).
    Labbe's worked example: ``mu = [0.7, 0.3]``, ``Pi = [[0.97, 0.03], [0.05, 0.95]]`` gives
    ``cbar = [0.694, 0.306]``.
    """
    Pi = transition_matrix(Pi)
    mu = mode_probabilities("mu", mu, Pi.shape[0])
    cbar = mu @ Pi
    if np.any(cbar <= 0):
        raise ValueError(f"Pi: no mode may become impossible (predicted probabilities {cbar})")
    return cbar, Pi * mu[:, None] / cbar[None, :]


def mode_probability_update(cbar, likelihoods) -> np.ndarray:
    """Mode probabilities after a measurement: ``mu_j = cbar_j L_j / sum_i cbar_i L_i`` (Bayes).

    Labbe's example: ``cbar = [0.694, 0.306]``, ``L = [1.34e-4, 7.48e-5]`` gives
    ``mu = [0.8025, 0.1975]`` (80.2 % for the first mode).
    """
    cbar = mode_probabilities("cbar", cbar)
    L = _vec("likelihoods", likelihoods, size=cbar.size)
    if np.any(L < 0):
        raise ValueError(f"likelihoods: must be >= 0, got {L}")
    w = cbar * L
    if w.sum() <= 0:
        raise ValueError("likelihoods: every mode has zero posterior weight")
    return w / w.sum()


def _mm_initial(x0, P0, r, n):
    x0 = _as_array("x0", x0)
    P0 = _as_array("P0", P0)
    X0 = _vec("x0", x0, size=n)[None].repeat(r, 0) if x0.ndim <= 1 else _mat("x0", x0, shape=(r, n))
    if P0.ndim == 2:
        P0s = np.repeat(check_covariance("P0", _as_array("P0", P0), n)[None], r, 0)
    elif P0.ndim == 3 and P0.shape == (r, n, n):
        P0s = np.array([check_covariance(f"P0[{j}]", P0[j], n) for j in range(r)])
    else:
        raise ValueError(f"P0: must be ({n}, {n}) or ({r}, {n}, {n}), got {P0.shape}")
    return X0, P0s


def _combine(mu, Xf, Pm, nn):
    """``x = sum mu_j x_j``, ``P = sum mu_j (P_j + (x_j - x)(x_j - x)^T)`` over the mode axis."""
    B, r, n = Xf.shape
    x = (mu[:, None, :] @ Xf)[:, 0]
    E = Xf - x[:, None, :]
    P = (mu[:, None, :] @ Pm.reshape(B, r, nn)).reshape(B, n, n) + (E.swapaxes(-1, -2) * mu[:, None, :]) @ E
    return x, P


def imm_filter(ys, x0, P0, modes, Pi, mu0, *, start: str = "update") -> MultipleModelResult:
    """Interacting multiple model estimator (Blom & Bar-Shalom 1988; BLK Sec. 11.6.6).

    One cycle, from step ``k - 1`` to ``k``, with ``r`` mode-matched Kalman filters:

    1. mixing probabilities ``mu_{i|j} = Pi[i, j] mu_i / cbar_j``, ``cbar_j = sum_i Pi[i, j] mu_i``
       (:func:`imm_mixing`);
    2. mixed initial conditions ``x0_j = sum_i mu_{i|j} x_i``,
       ``P0_j = sum_i mu_{i|j} (P_i + (x_i - x0_j)(x_i - x0_j)^T)``;
    3. mode-matched filtering: predict (10.20)/(10.21) and update (Joseph form) of every mode
       from its mixed condition, with likelihood ``L_j = N(nu_j; 0, S_j)``;
    4. mode probabilities ``mu_j = cbar_j L_j / sum_i cbar_i L_i`` (log domain, no underflow);
    5. combination ``x = sum_j mu_j x_j``, ``P = sum_j mu_j (P_j + (x_j - x)(x_j - x)^T)``
       (output only; it does not feed back).

    ``x0, P0`` (common, or one per mode: ``(r, n)``, ``(r, n, n)``) and ``mu0``: with
    ``start="update"`` (default, as :func:`helpers.kalman.kalman_filter`) they are the priors
    at step 0, which only updates (``cbar = mu0``); with ``start="predict"`` they are the
    posteriors at step -1 and every step is a full cycle (filterpy's ``IMMEstimator``:
    ``predict()`` then ``update(z)``).  Identical modes give the single Kalman filter.
    """
    A, C, GQG, R, n, m = _bank(modes)
    r = A.shape[0]
    Pi = transition_matrix(Pi, r)
    mu = mode_probabilities("mu0", mu0, r)
    if start not in ("update", "predict"):
        raise ValueError(f"start: must be 'update' or 'predict', got {start!r}")
    X0, P0s = _mm_initial(x0, P0, r, n)
    Y, batched = _measurements(ys, m)
    B, N, _ = Y.shape
    nn = n * n
    AT, CT, I = np.swapaxes(A, 1, 2), np.swapaxes(C, 1, 2), np.eye(n)
    Yc = Y[:, :, None, :, None]                                   # (B, N, 1, m, 1)
    X = np.broadcast_to(X0[None, :, :, None], (B, r, n, 1))
    P = np.broadcast_to(P0s[None], (B, r, n, n))
    mu = np.broadcast_to(mu, (B, r))
    PiT = Pi.T
    out_mu, out_xm, out_Pm = np.empty((B, N, r)), np.empty((B, N, r, n)), np.empty((B, N, r, n, n))
    out_L, out_e = np.empty((B, N, r)), np.empty((B, N, r))
    for k in range(N):
        if k == 0 and start == "update":
            cbar = mu
            Xp, Pp = X, P
        else:
            cbar = mu @ Pi                                        # (B, r)
            omT = PiT * mu[:, None, :] / cbar[:, :, None]          # omT[b, j, i] = mu_{i|j}
            Xf = X[..., 0]
            X0m = omT @ Xf                                        # (B, r, n)
            D = Xf[:, None, :, :] - X0m[:, :, None, :]            # (B, j, i, n)
            P0m = (omT @ P.reshape(B, r, nn)).reshape(B, r, n, n) + (D.swapaxes(-1, -2) * omT[:, :, None, :]) @ D
            Xp, Pp = _predict(X0m[..., None], P0m, A, AT, GQG)
        X, P, _, _, _, d2, logdet = _update(Xp, Pp, Yc[:, k], C, CT, R, I)
        logL = -0.5 * (d2 + logdet + m * LOG_2PI)
        w = cbar * np.exp(logL - logL.max(axis=1, keepdims=True))
        mu = w / w.sum(axis=1, keepdims=True)
        out_mu[:, k], out_xm[:, k], out_Pm[:, k], out_L[:, k], out_e[:, k] = mu, X[..., 0], P, logL, d2
    # step 5 for all steps at once (the combination does not feed back)
    x, Pc = _combine(out_mu.reshape(B * N, r), out_xm.reshape(B * N, r, n), out_Pm.reshape(B * N, r, n, n), nn)
    return MultipleModelResult(*_unbatch(batched, x.reshape(B, N, n), Pc.reshape(B, N, n, n), out_mu, out_xm, out_Pm,
                                         out_L, out_e))


def mmae_filter(ys, x0, P0, modes, mu0, *, floor: float = 0.0) -> MultipleModelResult:
    """Static multiple-model estimator, MMAE (Magill 1965; BLK Sec. 11.6.2; Labbe ch. 14).

    The ``r`` models run as independent Kalman filters, each by
    :func:`helpers.kalman.kalman_filter` in its own state space; the probability that model
    ``j`` is *the* model follows Bayes' rule ``mu_j(k) ∝ mu_j(k-1) L_j(k)`` and the output is
    the combination of :func:`imm_filter` step 5.  Without transitions a probability that
    reaches 0 never recovers (after a manoeuvre the bank stays locked on the wrong model);
    ``floor > 0`` mixes in a little of the uniform distribution,
    ``mu <- floor + (1 - r floor) mu``, so that every probability stays ``>= floor`` (a
    common fix; it cannot undo the lag the low-noise filter itself accumulated).
    """
    modes = list(modes)
    _bank(modes)                                                  # dimension checks
    r = len(modes)
    n, m = modes[0].n, modes[0].C.shape[0]
    mu0 = mode_probabilities("mu0", mu0, r)
    floor = check_scalar("floor", floor, low=0.0, high=1.0 / r, high_open=True)
    X0, P0s = _mm_initial(x0, P0, r, n)
    Y, batched = _measurements(ys, m)
    B, N, _ = Y.shape
    xm, Pm = np.empty((B, N, r, n)), np.empty((B, N, r, n, n))
    logL, e = np.empty((B, N, r)), np.empty((B, N, r))
    for j, md in enumerate(modes):
        T = np.eye(n) if md.T is None else md.T
        x0j, P0j = T.T @ X0[j], T.T @ P0s[j] @ T
        for b in range(B):
            run = km.kalman_filter(Y[b], x0j, P0j, md.A, md.C, md.Q, md.R, G=md.G)
            xm[b, :, j] = run.x @ T.T
            Pm[b, :, j] = T @ run.P @ T.T
            e[b, :, j] = km.nis(run.innovation, run.S)
            logL[b, :, j] = -0.5 * (e[b, :, j] + np.linalg.slogdet(run.S)[1] + m * LOG_2PI)
    if floor == 0.0:
        lw = np.log(mu0) + np.cumsum(logL, axis=1)               # log of mu0 * prod L, all steps at once
        lw -= lw.max(axis=2, keepdims=True)
        mu = np.exp(lw)
        mu /= mu.sum(axis=2, keepdims=True)
    else:
        mu = np.empty((B, N, r))
        cur = np.broadcast_to(mu0, (B, r))
        for k in range(N):
            w = cur * np.exp(logL[:, k] - logL[:, k].max(axis=1, keepdims=True))
            cur = floor + (1 - r * floor) * w / w.sum(axis=1, keepdims=True)
            mu[:, k] = cur
    x, P = _combine(mu.reshape(B * N, r), xm.reshape(B * N, r, n), Pm.reshape(B * N, r, n, n), n * n)
    return MultipleModelResult(*_unbatch(batched, x.reshape(B, N, n), P.reshape(B, N, n, n), mu, xm, Pm, logL, e))


# ----------------------------------------------------------------------------------------
# 5. The manoeuvring-target benchmark
# ----------------------------------------------------------------------------------------


def cv_model_2d(dt: float = 1.0, q: float = 0.01, r: float = 1.0) -> dict:
    """Planar constant-velocity model: :func:`helpers.kalman.constant_velocity_model` per axis.

    State ``[p_x, v_x, p_y, v_y]`` (m, m/s); random acceleration of variance ``q``
    (m^2/s^4) per axis and step; positions measured with variance ``r`` (m^2) per axis.
    Returns a dict with ``A, C, G, Q, R`` (``G`` is 4 x 2).
    """
    one = km.constant_velocity_model(dt, q, r)
    return {k: np.kron(np.eye(2), one[k]) for k in ("A", "C", "G", "Q", "R")}


def ca_model_2d(dt: float = 1.0, qc: float = 1e-3, r: float = 1.0) -> dict:
    """Planar constant-acceleration model with continuous white jerk of spectral density ``qc``.

    State ``[p_x, v_x, a_x, p_y, v_y, a_y]``; per axis ``A = [[1, dt, dt^2/2], [0, 1, dt],
    [0, 0, 1]]`` and ``Q = qc [[dt^5/20, dt^4/8, dt^3/6], [dt^4/8, dt^3/3, dt^2/2],
    [dt^3/6, dt^2/2, dt]]`` (Labbe ch. 14 after Crassidis & Junkins; ``G = I``).
    """
    dt = check_scalar("dt", dt, low=0.0, low_open=True)
    qc = check_scalar("qc", qc, low=0.0)
    r = check_scalar("r", r, low=0.0, low_open=True)
    A1 = np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    Q1 = qc * np.array([[dt**5 / 20, dt**4 / 8, dt**3 / 6], [dt**4 / 8, dt**3 / 3, dt**2 / 2],
                        [dt**3 / 6, dt**2 / 2, dt]])
    C = np.zeros((2, 6))
    C[0, 0] = C[1, 3] = 1.0
    return {"A": scipy.linalg.block_diag(A1, A1), "C": C, "G": np.eye(6), "Q": scipy.linalg.block_diag(Q1, Q1),
            "R": r * np.eye(2)}


def coordinated_turn_track(n_steps: int = 300, dt: float = 1.0, *, speed: float = 20.0, turn_rate: float = 3.0,
                           turn_start: float = 100.0, turn_angle: float = 90.0):
    """A constant-speed track: straight, a coordinated turn of ``turn_angle`` degrees, straight.

    The heading starts at 0 (along +x); from ``turn_start`` (s) it changes at ``turn_rate``
    (deg/s, left turn) until it has turned ``turn_angle``.  Positions and velocities are
    exact (the turn integrated in closed form over each step).  Returns ``(X, turn)`` with
    ``X`` ``(n_steps, 4)`` in the order ``[p_x, v_x, p_y, v_y]`` and ``turn = (k0, k1)``, the
    first step inside the turn and the first one after it.
    """
    n_steps = check_int("n_steps", n_steps, low=2)
    dt = check_scalar("dt", dt, low=0.0, low_open=True)
    speed = check_scalar("speed", speed, low=0.0, low_open=True)
    turn_rate = check_scalar("turn_rate", turn_rate, low=0.0, low_open=True)
    turn_start = check_scalar("turn_start", turn_start, low=0.0)
    turn_angle = check_scalar("turn_angle", turn_angle, low=0.0, low_open=True, high=360.0)
    t = np.arange(n_steps) * dt
    w = math.radians(turn_rate)
    t1 = turn_start + math.radians(turn_angle) / w
    tau = np.clip(t, turn_start, t1) - turn_start                 # time spent turning
    th = w * tau                                                  # heading
    # position: straight to turn_start, arc of radius speed/w, then straight
    px = speed * (np.minimum(t, turn_start) + np.sin(th) / w + np.maximum(t - t1, 0) * np.cos(w * (t1 - turn_start)))
    py = speed * ((1 - np.cos(th)) / w + np.maximum(t - t1, 0) * np.sin(w * (t1 - turn_start)))
    X = np.stack([px, speed * np.cos(th), py, speed * np.sin(th)], axis=1)
    k0 = int(np.searchsorted(t, turn_start, side="right"))
    k1 = int(np.searchsorted(t, t1, side="right"))
    return X, (k0, min(k1, n_steps))


def turning_target_track(n_steps: int = 600, turn_start: int = 400, accel: float = 0.075):
    """Labbe's 600-s turning target (after Crassidis & Junkins), as a 6-state CA truth.

    ``dt = 1`` s; starts at ``(2000, 10000)`` m with velocity ``(0, -15)`` m/s; from step
    ``turn_start`` an acceleration of ``accel`` m/s^2 acts on both axes, which turns the
    velocity by 90 degrees in 200 s (to ``(15, 0)`` m/s at step 600).  As in Labbe's code the
    state is advanced *before* it is recorded.  Returns ``(n_steps, 6)`` in the order
    ``[p_x, v_x, a_x, p_y, v_y, a_y]``.
    """
    n_steps = check_int("n_steps", n_steps, low=1)
    turn_start = check_int("turn_start", turn_start, low=0)
    k = np.arange(n_steps)
    # steps j = 0..k with j >= turn_start add accel to v and accel/2 to p after the CV move
    na = np.maximum(k - turn_start + 1, 0).astype(float)         # accelerated steps so far
    vx = accel * na
    vy = -15.0 + accel * na
    # p_k = p0 + sum_{j<=k} v_{j-1} + accel/2 [j >= turn_start]
    px = 2000.0 + np.cumsum(np.concatenate([[0.0], vx[:-1]])) + accel / 2 * na
    py = 10000.0 + np.cumsum(np.concatenate([[-15.0], vy[:-1]])) + accel / 2 * na
    a = np.where(k >= turn_start, accel, 0.0)
    return np.stack([px, vx, a, py, vy, a], axis=1)


def measure_positions(X, R, n_runs: int, rng, *, position_index=(0, 2)) -> np.ndarray:
    """Noisy position measurements ``y = (p_x, p_y) + v``, ``v ~ N(0, R)``, for ``n_runs`` runs.

    Returns ``(n_runs, N, 2)`` (a batch for the filters of this module).
    """
    X = _mat("X", X)
    R = check_covariance("R", _as_array("R", R), 2)
    n_runs = check_int("n_runs", n_runs, low=1)
    pos = X[:, list(position_index)]
    return pos[None] + rng.standard_normal((n_runs,) + pos.shape) @ np.linalg.cholesky(R).T


@dataclass(frozen=True)
class TrackMetrics:
    """Errors of position estimates against the truth, over runs (BLK Sec. 5.4)."""

    rmse: float            #: position RMSE (m) over runs and steps k >= skip
    rmse_straight: float   #: the same over the straight leg before the turn (skip <= k < k0)
    peak_turn: float       #: mean over runs of the largest position error (m) in the turn window
    nees: float            #: NEES averaged over runs and steps k >= skip
    nees_in_band: float    #: fraction of steps whose run-averaged NEES is inside its 95 % band
    err: np.ndarray        #: (B, N) position error norms (m)


def track_metrics(truth, x, P, *, turn, skip: int = 10, position_index=(0, 2), level: float = 0.95) -> TrackMetrics:
    """RMSE, peak error in the turn window and NEES of a batch of runs.

    ``truth`` ``(N, n)``; ``x`` ``(B, N, n)``, ``P`` ``(B, N, n, n)``; ``turn = (k0, k1)``:
    the peak error is taken over steps ``k0 .. k1 + 20`` (the lag after a turn counts).  The
    NEES uses the full state; the run-averaged NEES at one step is compared with the band
    ``chi2(B n) / B`` (:func:`helpers.kalman.chi2_band` with ``dof = n``, ``n_steps = B``).
    """
    truth = _mat("truth", truth)
    x = _as_array("x", x)
    P = _as_array("P", P)
    if x.ndim == 2:
        x, P = x[None], P[None]
    B, N, n = x.shape
    if truth.shape != (N, n) or P.shape != (B, N, n, n):
        raise ValueError(f"x: shapes do not match: truth {truth.shape}, x {x.shape}, P {P.shape}")
    k0, k1 = (check_int("turn", int(v), low=0, high=N) for v in turn)
    skip = check_int("skip", skip, low=0, high=N - 1)
    e = x - truth[None]
    idx = list(position_index)
    err = np.sqrt(np.sum(e[:, :, idx] ** 2, axis=2))
    inside = np.zeros(N, dtype=bool)
    inside[k0:min(k1 + 20, N)] = True
    if not inside.any():
        raise ValueError(f"turn: the window of steps {k0}..{k1 + 20} holds no step of the {N}")
    steps = np.arange(N) >= skip
    ne = km.nees(e.reshape(B * N, n), P.reshape(B * N, n, n)).reshape(B, N)
    lo, hi = km.chi2_band(n, B, level)
    avg = ne.mean(axis=0)[steps]
    return TrackMetrics(float(np.sqrt(np.mean(err[:, steps] ** 2))),
                        float(np.sqrt(np.mean(err[:, skip:max(k0, skip + 1)] ** 2))),
                        float(np.mean(err[:, inside].max(axis=1))),
                        float(ne[:, steps].mean()), float(np.mean((avg >= lo) & (avg <= hi))), err)
