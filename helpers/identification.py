"""Chapter 7.2, *Parameter Estimation*: least squares, recursive LS, forgetting, simplified
estimators, FIR/ARX/ARMAX model structures and the excitation condition, made executable.

Layers, as in every chapter module:

1. **Least squares** (7.1)-(7.16): the regression model ``y = Phi theta + eps`` (7.2), the
   cost (7.3)/(7.6)/(7.8), its gradient ``-e^T Phi`` (7.9)/(7.10), the LS/WLS estimate (7.12)
   with the excitation condition checked, the residual projector (7.14) and the noise
   variance estimate ``sigma^2 = 2 V / (m - n)`` from (7.16); a vectorised, seeded Monte
   Carlo of the statistics of 7.2.2.
2. **Recursive LS** (7.17)-(7.19) with exponential forgetting (7.20), the information
   form (7.18), covariance wind-up and the constant-trace remedy, and abrupt-change
   detection from the normalised innovations with a covariance reset.
3. **Simplified estimators** (7.21)-(7.30): the projection algorithm (7.28)/(7.29),
   stochastic approximation (7.30) and LMS.
4. **Model structures** (7.31)-(7.34): FIR, ARX and the nonlinear-in-the-regressor model
   as regressions, ARMAX simulation, extended LS and recursive maximum likelihood.
5. **Excitation** (7.2.7, which the seed leaves unfinished): the FIR excitation matrix
   and the persistent-excitation order of an input.
6. **Widgets**: the forgetting-factor view and the projection-algorithm view.

Conventions.  ``Phi`` has one row ``phi(k)^T`` per measurement (7.5); estimates are
returned as 1-D arrays; a recursive run returns the estimate *after* each sample, row
``k`` being ``theta_hat(k)`` built from samples ``0..k``.  Signals are indexed from 0 and
are zero before time 0.  Corrections of the seed are listed in ``ERRATA.md`` (7-1 ...).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.stats

from .validation import check_instance
from .validation import as_array, as_matrix, as_vector, check_definite, check_int, check_scalar, warn_if_indefinite

#: Default largest admissible condition number of ``Phi^T W Phi`` (excitation condition).
MAX_COND = 1e12

# ----------------------------------------------------------------------------------------
# 0. Argument checks specific to this chapter
# ----------------------------------------------------------------------------------------


def _regression_data(Phi, y):
    Phi = as_matrix("Phi", Phi)
    y = as_vector("y", y)
    if y.size != Phi.shape[0]:
        raise ValueError(f"y: must have one entry per row of Phi ({Phi.shape[0]}), got {y.size}")
    return Phi, y


def check_lambda(lam) -> float:
    """Forgetting factor of (7.20): ``0 < lambda <= 1`` (``lambda = 1`` is plain RLS)."""
    return check_scalar("lam", lam, low=0.0, high=1.0, low_open=True)


def check_gamma(gamma, strict: bool) -> float:
    """The projection step size: 0 < gamma < 2 (``strict``, the convergence condition of (7.29)), else > 0."""
    if strict:
        return check_scalar("gamma", gamma, low=0.0, high=2.0, low_open=True, high_open=True)
    return check_scalar("gamma", gamma, low=0.0, low_open=True)


# ----------------------------------------------------------------------------------------
# 1. Least squares (7.1)-(7.16)
# ----------------------------------------------------------------------------------------


def residuals(theta, Phi, y) -> np.ndarray:
    """Residual vector ``e = y - Phi theta_hat``, eqs. (7.4) and (7.7)."""
    Phi, y = _regression_data(Phi, y)
    theta = as_vector("theta", theta, size=Phi.shape[1])
    return y - Phi @ theta


def ls_cost(theta, Phi, y, w=None) -> float:
    """LS cost ``V = 1/2 sum w(i) e(i)^2`` (7.3)/(7.6)/(7.8); ``w=None`` means all ones."""
    e = residuals(theta, Phi, y)
    if w is None:
        return 0.5 * float(e @ e)
    w = _weights(w, e.size)
    return 0.5 * float(e @ (w * e))


def ls_gradient(theta, Phi, y) -> np.ndarray:
    """Gradient of (7.8) in numerator layout, ``dV/dtheta = -e^T Phi`` (7.9)/(7.10).

    Returned as a 1-D array (the row vector ``-e^T Phi``).  The chain rule of (7.9)
    uses ``dV/de = e^T`` and ``de/dtheta = -Phi`` (the seed's "quick note").
    """
    Phi, y = _regression_data(Phi, y)
    return -(residuals(theta, Phi, y) @ Phi)


def _weights(w, m):
    w = as_vector("w", w)
    if w.size != m:
        raise ValueError(f"w: must have one weight per measurement ({m}), got {w.size}")
    if np.any(w <= 0):
        raise ValueError("w: all weights must be > 0")
    return w


def excitation_check(Phi, w=None, *, max_cond: float = MAX_COND) -> np.ndarray:
    """Return ``Phi^T W Phi`` after checking the excitation condition of (7.12).

    Raises
    ------
    ValueError
        ``"Phi: ..."`` if there are fewer rows than parameters (the seed's ``m >= n``) or
        ``Phi^T W Phi`` is singular (rank below ``n``) or has condition number above
        ``max_cond`` -- the excitation condition fails, so (7.12) has no unique solution.
    """
    Phi = as_matrix("Phi", Phi)
    m, n = Phi.shape
    if m < n:
        raise ValueError(f"Phi: needs at least as many rows as parameters (m >= n), got m={m}, n={n}")
    N = Phi.T @ Phi if w is None else (Phi * _weights(w, m)[:, None]).T @ Phi
    N = 0.5 * (N + N.T)
    lam = np.linalg.eigvalsh(N)
    cond = np.inf if lam[0] <= 0 else float(lam[-1] / lam[0])
    if not cond <= max_cond:
        rank = int(np.sum(lam > lam[-1] / max_cond)) if lam[-1] > 0 else 0
        raise ValueError(f"Phi: excitation condition fails: Phi^T Phi is singular or nearly so "
                         f"(numerical rank {rank} of n={n}, condition number {cond:.3g} > {max_cond:.0e})")
    return N


def ls_estimate(Phi, y, w=None, *, max_cond: float = MAX_COND) -> np.ndarray:
    """LS estimate (7.12) ``(Phi^T Phi)^-1 Phi^T y`` or WLS ``(Phi^T W Phi)^-1 Phi^T W y``.

    Parameters
    ----------
    Phi : array_like, shape (m, n)
        Regression matrix of (7.2), ``m >= n``.
    y : array_like, shape (m,)
        Measurements.
    w : array_like, shape (m,), optional
        Positive weights ``w(i)`` of the WLS cost (``W = diag(w)``).
    max_cond : float
        Largest admissible condition number of the normal matrix.

    Returns
    -------
    ndarray, shape (n,)

    Notes
    -----
    The normal equations are solved by a Cholesky factorisation, exactly the seed's
    formula; the tests compare with ``numpy.linalg.lstsq`` (an SVD) on the same data.
    A rank-deficient ``Phi`` raises ``ValueError`` (see :func:`excitation_check`).
    """
    Phi, y = _regression_data(Phi, y)
    N = excitation_check(Phi, w, max_cond=max_cond)
    rhs = Phi.T @ (y if w is None else _weights(w, y.size) * y)
    return scipy.linalg.cho_solve(scipy.linalg.cho_factor(N), rhs)


def residual_projector(Phi) -> np.ndarray:
    """``I - Phi (Phi^T Phi)^-1 Phi^T`` of (7.14): symmetric, idempotent, trace ``m - n``."""
    Phi = as_matrix("Phi", Phi)
    N = excitation_check(Phi)
    return np.eye(Phi.shape[0]) - Phi @ np.linalg.solve(N, Phi.T)


def sigma2_estimate(theta, Phi, y) -> float:
    """Noise variance estimate ``sigma^2 = 2 V(theta_hat) / (m - n)`` from (7.8), (7.16)."""
    Phi, y = _regression_data(Phi, y)
    m, n = Phi.shape
    if m <= n:
        raise ValueError(f"Phi: sigma^2 needs m > n rows, got m={m}, n={n}")
    return 2.0 * ls_cost(theta, Phi, y) / (m - n)


def ls_monte_carlo(Phi, theta, sigma: float, trials: int, rng) -> dict:
    """Seeded Monte Carlo of the LS statistics of 7.2.2 (vectorised over the trials).

    Draws ``y = Phi theta + sigma * eps`` with ``eps ~ N(0, I)`` ``trials`` times.

    Returns
    -------
    dict
        ``theta_hat`` (trials, n); ``eTe`` (trials,) the residual sums of squares;
        ``sigma2_hat`` (trials,) ``= eTe / (m - n)``; ``cov_theory`` ``sigma^2 (Phi^T Phi)^-1``;
        ``eTe_theory`` ``(m - n) sigma^2`` (7.16).
    """
    Phi = as_matrix("Phi", Phi)
    m, n = Phi.shape
    theta = as_vector("theta", theta, size=n)
    sigma = check_scalar("sigma", sigma, low=0.0, low_open=True)
    trials = check_int("trials", trials, low=2)
    check_instance("rng", rng, np.random.Generator, "a numpy.random.Generator (np.random.default_rng(seed))")
    if m <= n:
        raise ValueError(f"Phi: the statistics need m > n rows, got m={m}, n={n}")
    N = excitation_check(Phi)
    Y = (Phi @ theta)[:, None] + sigma * rng.standard_normal((m, trials))
    cf = scipy.linalg.cho_factor(N)
    Theta = scipy.linalg.cho_solve(cf, Phi.T @ Y)
    E = Y - Phi @ Theta
    eTe = np.einsum("ij,ij->j", E, E)
    return {"theta_hat": Theta.T, "eTe": eTe, "sigma2_hat": eTe / (m - n),
            "cov_theory": sigma**2 * scipy.linalg.cho_solve(cf, np.eye(n)),
            "eTe_theory": (m - n) * sigma**2}


# ----------------------------------------------------------------------------------------
# 2. Recursive LS (7.17)-(7.19) and forgetting (7.20)
# ----------------------------------------------------------------------------------------


@dataclass
class RLSResult:
    """History of a recursive run; row ``k`` refers to the estimate after sample ``k``.

    Attributes
    ----------
    theta : ndarray, shape (N, n)
        ``theta_hat(k)``.
    P : ndarray, shape (N, n, n)
        ``P(k)``.
    innovation : ndarray, shape (N,)
        ``epsilon(k) = y(k) - phi(k)^T theta_hat(k-1)`` (the a priori residual).
    trace_P : ndarray, shape (N,)
    alarms : list of int
        Samples at which a change was detected and ``P`` reset (detection runs only).
    statistic : ndarray or None
        The windowed test statistic (detection runs only).
    """

    theta: np.ndarray
    P: np.ndarray
    innovation: np.ndarray
    trace_P: np.ndarray
    alarms: list
    statistic: np.ndarray | None = None


def rls_init_batch(Phi, y, lam: float = 1.0):
    """Consistent start of RLS: ``theta_hat(k0)`` and ``P(k0)`` from a (weighted) batch.

    ``P(k0) = (Phi^T Lambda Phi)^-1`` and ``theta_hat(k0) = P(k0) Phi^T Lambda y`` with
    ``Lambda = diag(lam^(k0-1), ..., lam, 1)`` over the ``k0`` given rows.
    """
    Phi, y = _regression_data(Phi, y)
    lam = check_lambda(lam)
    w = lam ** np.arange(y.size - 1, -1, -1.0)
    N = excitation_check(Phi, w)
    P = np.linalg.inv(N)
    return P @ (Phi.T @ (w * y)), (P + P.T) / 2


def _initial_theta(theta0, n):
    """The estimators' starting point: ``theta0`` (checked, copied) or zeros."""
    return np.zeros(n) if theta0 is None else as_vector("theta0", theta0, size=n).copy()


def _rls_step(theta, P, phi, eps, lam, gain_phi=None):
    """One RLS update with forgetting, (7.17)-(7.19)/(7.20), in the inversion-lemma form.

    ``eps`` is the a-priori prediction error; ``gain_phi`` (default ``phi``) is the regressor
    used in the gain and covariance update (the filtered one in :func:`recursive_ml`).
    Returns the new ``theta`` and the symmetrized ``P``.
    """
    g = phi if gain_phi is None else gain_phi
    Pg = P @ g
    K = Pg / (lam + g @ Pg)
    P = (P - np.outer(K, Pg)) / lam
    return theta + K * eps, 0.5 * (P + P.T)


def _rls_step_directional(theta, P, phi, eps, lam):
    """One RLS update with **directional** forgetting: only the information along ``phi`` is discounted.

    Forgetting step: the variance of ``phi^T theta`` is divided by ``lam`` and every direction
    ``d`` with ``d^T P phi = 0`` keeps its variance, ``P_bar = P + (1 - lam)/lam P phi phi^T P / r``
    with ``r = phi^T P phi``; then the ordinary update (``lam = 1``) with ``P_bar``.  In closed form::

        K(k)     = P phi / (lam + r)                   (the gain of exponential forgetting)
        P(k)     = P - (r + lam - 1) / (r (lam + r)) P phi phi^T P

    i.e. ``P(k) = P - P phi phi^T P / (1/e + r)`` with ``e = 1 - (1 - lam)/r``, the
    directional forgetting of Hägglund (1983) and Kulhavý (1987).  Unexcited directions are
    left alone, so ``P`` cannot wind up; along a constantly repeated ``phi``, ``r`` tends to
    ``1 - lam``.  With ``lam = 1`` it is plain RLS.  ``phi = 0`` changes nothing.
    """
    Pphi = P @ phi
    r = float(phi @ Pphi)
    if r <= 0.0:
        return theta, P
    K = Pphi / (lam + r)
    P = P - np.outer(Pphi, Pphi) * ((r + lam - 1.0) / (r * (lam + r)))
    return theta + K * eps, 0.5 * (P + P.T)


#: The forgetting schemes of :func:`rls`.
FORGETTING = ("exponential", "directional")
#: :func:`rls` checks the definiteness of ``P(k)`` in batches of this many samples when it does not store them.
_RLS_CHECK_EVERY = 512
_RLS_WHAT = "the RLS covariance update P = (P - K phi^T P) / lam (7.18)"
_RLS_REMEDY = ("rounding in the subtraction, amplified by 1/lam when phi stops exciting some direction; "
               "bound P with trace_P, use forgetting='directional', or rls_information")


def rls(Phi, y, *, lam: float = 1.0, theta0=None, P0=None, p0: float = 1e4,
        trace_P: float | None = None, store_P: bool = True, forgetting: str = "exponential") -> RLSResult:
    """Recursive least squares with exponential forgetting, (7.18)/(7.19)/(7.20).

    For each sample ``k``::

        eps(k)   = y(k) - phi(k)^T theta(k-1)                      (innovation)
        K(k)     = P(k-1) phi(k) / (lam + phi(k)^T P(k-1) phi(k))
        theta(k) = theta(k-1) + K(k) eps(k)                        (7.19)
        P(k)     = (P(k-1) - K(k) phi(k)^T P(k-1)) / lam           (7.18 via the inversion lemma)

    Parameters
    ----------
    Phi, y : regression data, shapes (N, n) and (N,).
    lam : float
        Forgetting factor ``0 < lam <= 1`` (7.20); 1 gives plain RLS.
    theta0 : array_like, shape (n,), optional
        Initial estimate (zeros).
    P0 : array_like, shape (n, n), optional
        Initial covariance (symmetric positive definite); default ``p0 * I``.
    p0 : float
        Scale of the default ``P0``.
    trace_P : float, optional
        Constant-trace remedy against wind-up: after each update ``P`` is rescaled to this
        trace (only ever scaled *down*, so it bounds ``trace P``).
    store_P : bool
        Keep ``P(k)`` for every ``k`` (``N n^2`` floats).  With ``False`` only the final ``P``
        is kept (``RLSResult.P`` has shape ``(1, n, n)``); ``trace_P`` is always recorded.
    forgetting : {"exponential", "directional"}
        ``"exponential"``: the update above, all of ``P`` divided by ``lam`` (7.20).
        ``"directional"``: only the information along ``phi(k)`` is forgotten
        (:func:`_rls_step_directional`), the second remedy against wind-up: no bound to
        choose, and directions the data stop exciting keep their covariance.

    Returns
    -------
    RLSResult

    Raises
    ------
    ValueError
        ``"lam: covariance wind-up ..."`` if ``P`` overflows (``lam < 1`` and a direction
        stays unexcited for thousands of samples), instead of returning NaN estimates.

    Warns
    -----
    helpers.validation.DefinitenessWarning
        ``"P: the RLS covariance update ... lost positive semidefiniteness at step k ..."`` at the
        first sample whose ``P(k)`` is indefinite (checked in batches, also with ``store_P=False``).

    Notes
    -----
    Started from a consistent batch solution (:func:`rls_init_batch`), the recursion
    reproduces the (weighted) batch estimate at every ``k``.  Started from
    ``theta0, P0`` it reproduces the regularised batch estimate
    ``(P0^-1 lam^k + Phi^T Lambda Phi)^-1 (lam^k P0^-1 theta0 + Phi^T Lambda y)``.
    """
    Phi, y = _regression_data(Phi, y)
    N, n = Phi.shape
    lam = check_lambda(lam)
    if forgetting not in FORGETTING:
        raise ValueError(f"forgetting: must be one of {FORGETTING}, got {forgetting!r}")
    step = _rls_step_directional if forgetting == "directional" else _rls_step
    theta = _initial_theta(theta0, n)
    if P0 is None:
        P = check_scalar("p0", p0, low=0.0, low_open=True) * np.eye(n)
    else:
        P = check_definite("P0", P0).copy()
    if trace_P is not None:
        trace_P = check_scalar("trace_P", trace_P, low=0.0, low_open=True)
    thetas = np.empty((N, n))
    Ps = np.empty((N if store_P else 1, n, n))
    traces = np.empty(N)
    innov = np.empty(N)
    # Definiteness of P(k) is checked in batches (every P when store_P, else a ring of the last
    # _RLS_CHECK_EVERY), so the first bad sample is named at a cost of a few percent.
    ring = Ps if store_P else np.empty((min(N, _RLS_CHECK_EVERY), n, n))
    checked = 0                                       # samples 0..checked-1 are known to be fine

    def check_up_to(stop):
        nonlocal checked
        if stop > checked:
            bad = warn_if_indefinite("P", ring[checked - base:stop - base], what=_RLS_WHAT, remedy=_RLS_REMEDY,
                                     step=lambda i: checked + i, stacklevel=4)
            checked = stop if bad is None else N      # warn once per run
    base = 0
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is detected and reported below
        for k in range(N):
            phi = Phi[k]
            eps = y[k] - phi @ theta
            theta, P = step(theta, P, phi, eps, lam)
            if trace_P is not None:
                tr = np.trace(P)
                if tr > trace_P:
                    P = P * (trace_P / tr)
            thetas[k], innov[k], traces[k] = theta, eps, np.trace(P)
            if not np.isfinite(traces[k]):
                check_up_to(k)
                raise ValueError(f"lam: covariance wind-up: trace P overflowed at sample {k} (lam={lam} < 1 "
                                 "with too little excitation); bound it with trace_P")
            if store_P:
                Ps[k] = P
            else:
                ring[k - base] = P
                if k - base == ring.shape[0] - 1:
                    check_up_to(k + 1)
                    base = k + 1
    check_up_to(N)
    if not store_P:
        Ps[0] = P
    return RLSResult(thetas, Ps, innov, traces, [])


def rls_information(Phi, y, *, lam: float = 1.0, theta0=None, P0=None, p0: float = 1e4):
    """RLS in information form: ``P(k)^-1 = lam P(k-1)^-1 + phi phi^T`` (7.18 with (7.20)).

    The estimate is updated by (7.19) with ``P(k) = (P(k)^-1)^-1`` from a fresh inverse.
    Slower than :func:`rls`; used to check the inversion-lemma form against (7.18) itself.

    Returns
    -------
    theta : ndarray, shape (N, n)
    Pinv : ndarray, shape (N, n, n)
    """
    Phi, y = _regression_data(Phi, y)
    N, n = Phi.shape
    lam = check_lambda(lam)
    theta = _initial_theta(theta0, n)
    Pinv = np.eye(n) / p0 if P0 is None else np.linalg.inv(as_matrix("P0", P0, shape=(n, n)))
    thetas, Pinvs = np.empty((N, n)), np.empty((N, n, n))
    for k in range(N):
        phi = Phi[k]
        Pinv = lam * Pinv + np.outer(phi, phi)
        theta = theta + np.linalg.solve(Pinv, phi) * (y[k] - phi @ theta)
        thetas[k], Pinvs[k] = theta, Pinv
    return thetas, Pinvs


def rls_equals_batch(Phi, y, *, lam: float = 1.0, k0: int | None = None) -> dict:
    """Run RLS from a consistent batch start at ``k0`` and compare with batch (W)LS at every k.

    Returns
    -------
    dict
        ``k`` (sample counts ``k0..N``), ``recursive`` and ``batch`` estimates, and
        ``max_rel_diff`` -- the largest ``|theta_rls(k) - theta_batch(k)| / max(|theta_batch(k)|, 1)``.
    """
    Phi, y = _regression_data(Phi, y)
    N, n = Phi.shape
    k0 = n if k0 is None else check_int("k0", k0, low=n, high=N - 1)
    theta0, P0 = rls_init_batch(Phi[:k0], y[:k0], lam)
    res = rls(Phi[k0:], y[k0:], lam=lam, theta0=theta0, P0=P0)
    rec = np.vstack([theta0, res.theta])
    batch = np.array([ls_estimate(Phi[:k], y[:k], lam ** np.arange(k - 1, -1, -1.0)) for k in range(k0, N + 1)])
    diff = np.linalg.norm(rec - batch, axis=1) / np.maximum(np.linalg.norm(batch, axis=1), 1.0)
    return {"k": np.arange(k0, N + 1), "recursive": rec, "batch": batch, "max_rel_diff": float(diff.max())}


def rls_detect(Phi, y, sigma2: float, *, window: int = 10, alpha: float = 1e-4,
               p_reset: float = 1e3, theta0=None, p0: float = 1e4) -> RLSResult:
    """RLS (``lam = 1``) with abrupt-change detection from the innovations and a reset (7.2.4 a).

    Under constant parameters and Gaussian noise of variance ``sigma2`` the normalised
    innovations ``z(k) = eps(k)^2 / (sigma2 (1 + phi(k)^T P(k-1) phi(k)))`` are
    independent chi-square(1) variables (``P`` is the unscaled ``(Phi^T Phi)^-1``).  The sum
    of the last ``window`` of them is compared with the chi-square(``window``) quantile
    ``1 - alpha``; an alarm resets ``P`` to ``p_reset * I`` -- the seed's "reset ... to a
    diagonal matrix with large elements" -- and restarts the window.

    Returns
    -------
    RLSResult
        ``alarms`` lists the alarm samples, ``statistic`` the windowed sum (NaN until the
        window is full).
    """
    Phi, y = _regression_data(Phi, y)
    N, n = Phi.shape
    sigma2 = check_scalar("sigma2", sigma2, low=0.0, low_open=True)
    window = check_int("window", window, low=1, high=N)
    alpha = check_scalar("alpha", alpha, low=0.0, high=1.0, low_open=True, high_open=True)
    p_reset = check_scalar("p_reset", p_reset, low=0.0, low_open=True)
    threshold = float(scipy.stats.chi2.ppf(1.0 - alpha, window))
    theta = _initial_theta(theta0, n)
    P = check_scalar("p0", p0, low=0.0, low_open=True) * np.eye(n)
    thetas, Ps, innov = np.empty((N, n)), np.empty((N, n, n)), np.empty(N)
    stat = np.full(N, np.nan)
    z_hist: list[float] = []
    alarms = []
    warm = 2 * n  # the first samples only pin the estimate down
    for k in range(N):
        phi = Phi[k]
        Pphi = P @ phi
        r = phi @ Pphi
        eps = y[k] - phi @ theta
        if k >= warm:
            z_hist.append(eps**2 / (sigma2 * (1.0 + r)))
            if len(z_hist) >= window:
                stat[k] = float(np.sum(z_hist[-window:]))
                if stat[k] > threshold:
                    alarms.append(k)
                    z_hist = []
                    P = p_reset * np.eye(n)
                    Pphi = P @ phi
                    r = phi @ Pphi
        K = Pphi / (1.0 + r)
        theta = theta + K * eps
        P = P - np.outer(K, Pphi)
        P = 0.5 * (P + P.T)
        thetas[k], Ps[k], innov[k] = theta, P, eps
    warn_if_indefinite("P", Ps, what="the RLS covariance update P = P - K phi^T P (7.18)",
                       remedy="rounding in the subtraction after a reset to p_reset I; lower p_reset or use "
                              "rls_information")
    return RLSResult(thetas, Ps, innov, np.trace(Ps, axis1=1, axis2=2), alarms, stat)


# ----------------------------------------------------------------------------------------
# 3. Simplified estimators (7.21)-(7.30)
# ----------------------------------------------------------------------------------------


def projection_step(theta, phi, y: float) -> np.ndarray:
    """One step of the projection algorithm (7.28), ``gamma = 1, alpha = 0``.

    Solves (7.26)/(7.27): the ``theta`` closest to ``theta(k)`` that fits the new
    measurement exactly.  Raises ``ValueError`` for ``phi = 0`` (the problem (7.29) avoids).
    """
    theta = as_vector("theta", theta)
    phi = as_vector("phi", phi, size=theta.size)
    y = check_scalar("y", y)
    pp = float(phi @ phi)
    if pp == 0.0:
        raise ValueError("phi: must be nonzero for (7.28); use alpha > 0 in (7.29)")
    return theta + phi * (y - phi @ theta) / pp


def projection(Phi, y, *, gamma: float = 1.0, alpha: float = 1.0, theta0=None,
               strict: bool = True) -> np.ndarray:
    """Projection algorithm (7.29).

    ``theta(k) = theta(k-1) + gamma phi(k) (y(k) - phi(k)^T theta(k-1)) / (alpha + phi(k)^T phi(k))``.

    Parameters
    ----------
    gamma : float
        Step factor, ``0 < gamma < 2`` (the convergence condition).  With
        ``strict=False`` any ``gamma > 0`` is accepted -- used only to show that
        ``gamma >= 2`` fails.
    alpha : float
        Regularisation, ``alpha > 0``.

    Returns
    -------
    ndarray, shape (N, n)
        ``theta_hat(k)`` after each sample.
    """
    Phi, y = _regression_data(Phi, y)
    gamma = check_gamma(gamma, strict)
    alpha = check_scalar("alpha", alpha, low=0.0, low_open=True)
    N, n = Phi.shape
    theta = _initial_theta(theta0, n)
    out = np.empty((N, n))
    for k in range(N):
        phi = Phi[k]
        theta = theta + gamma * phi * (y[k] - phi @ theta) / (alpha + phi @ phi)
        out[k] = theta
    return out


def stochastic_approximation(Phi, y, *, theta0=None) -> np.ndarray:
    """Stochastic approximation (7.30): the gain is ``phi(k) / sum_{i<=k} phi(i)^T phi(i)``."""
    Phi, y = _regression_data(Phi, y)
    N, n = Phi.shape
    theta = _initial_theta(theta0, n)
    out = np.empty((N, n))
    S = 0.0
    for k in range(N):
        phi = Phi[k]
        S += float(phi @ phi)
        if S > 0:
            theta = theta + phi * (y[k] - phi @ theta) / S
        out[k] = theta
    return out


def lms(Phi, y, *, gamma: float, theta0=None) -> np.ndarray:
    """Least mean squares: ``theta(k) = theta(k-1) + gamma phi(k) (y(k) - phi(k)^T theta(k-1))``.

    ``gamma > 0``.  Unlike (7.29) the step is not normalised: LMS converges (in the mean)
    only for ``0 < gamma < 2 / lambda_max(E[phi phi^T])``, so the admissible ``gamma``
    depends on the signal level.
    """
    Phi, y = _regression_data(Phi, y)
    gamma = check_scalar("gamma", gamma, low=0.0, low_open=True)
    N, n = Phi.shape
    theta = _initial_theta(theta0, n)
    out = np.empty((N, n))
    for k in range(N):
        phi = Phi[k]
        theta = theta + gamma * phi * (y[k] - phi @ theta)
        out[k] = theta
    return out


# ----------------------------------------------------------------------------------------
# 4. Model structures (7.31)-(7.34)
# ----------------------------------------------------------------------------------------


def _signals(**named):
    out = {name: as_vector(name, v) for name, v in named.items()}
    sizes = {name: v.size for name, v in out.items()}
    if len(set(sizes.values())) > 1:
        raise ValueError(f"{next(iter(sizes))}: signals must have equal lengths, got {sizes}")
    return list(out.values())


def _lagged(x, lags, start):
    """Matrix with columns x(k - l) for l in lags, rows k = start..N-1 (zero before 0)."""
    N = x.size
    cols = []
    for lag in lags:
        col = np.zeros(N - start)
        idx = np.arange(start, N) - lag
        ok = idx >= 0
        col[ok] = x[idx[ok]]
        cols.append(col)
    return np.column_stack(cols) if cols else np.zeros((N - start, 0))


def fir_regression(u, y, n: int):
    """FIR model (7.31) as a regression: rows ``phi(k)^T = [u(k-1) ... u(k-n)]``, ``k = n..N-1``.

    Returns
    -------
    Phi : ndarray, shape (N - n, n)
    Y : ndarray, shape (N - n,)  -- ``y(n), ..., y(N-1)``
    """
    u, y = _signals(u=u, y=y)
    n = check_int("n", n, low=1, high=u.size - 1)
    return _lagged(u, range(1, n + 1), n), y[n:]


def arx_regression(y, u, na: int, nb: int):
    """ARX model (7.32): ``phi(k)^T = [-y(k-1) ... -y(k-na), u(k-1) ... u(k-nb)]``.

    ``theta = [a_1 ... a_na, b_1 ... b_nb]``; rows ``k = max(na, nb) .. N-1``.
    """
    y, u = _signals(y=y, u=u)
    na = check_int("na", na, low=0)
    nb = check_int("nb", nb, low=0)
    if na + nb == 0:
        raise ValueError("na: na + nb must be >= 1")
    start = max(na, nb)
    if start >= y.size:
        raise ValueError(f"y: needs more than max(na, nb) = {start} samples, got {y.size}")
    return np.hstack([-_lagged(y, range(1, na + 1), start), _lagged(u, range(1, nb + 1), start)]), y[start:]


def nonlinear_regression(y, u):
    """The seed's example ``y(k) + a y(k-1) = b1 u(k-1) + b2 sin(u(k-2))``, linear in
    ``theta = [a, b1, b2]``: ``phi(k)^T = [-y(k-1), u(k-1), sin(u(k-2))]``, ``k = 2..N-1``."""
    y, u = _signals(y=y, u=u)
    if y.size < 3:
        raise ValueError("y: needs at least 3 samples")
    U = _lagged(u, (1, 2), 2)
    return np.column_stack([-_lagged(y, (1,), 2)[:, 0], U[:, 0], np.sin(U[:, 1])]), y[2:]


def simulate_armax(a, b, u, e=None, c=None) -> np.ndarray:
    """Simulate ``A(q) y = B(q) u + C(q) eps`` as the difference equation (7.32)/(7.33).

    ``y(k) = -sum a_i y(k-i) + sum b_i u(k-i) + e(k) + sum c_i e(k-i)``, zero before ``k = 0``.
    Note the term ``e(k)`` with coefficient 1: ``C`` is monic (erratum 7-7).

    Parameters
    ----------
    a, b, c : array_like
        ``[a_1..a_na]``, ``[b_1..b_nb]``, ``[c_1..c_nc]`` (may be empty).
    u, e : array_like, shape (N,)
        Input and white noise (``e=None``: noise free).
    """
    a = np.atleast_1d(as_array("a", a)).ravel()
    b = np.atleast_1d(as_array("b", b)).ravel()
    c = np.zeros(0) if c is None else np.atleast_1d(as_array("c", c)).ravel()
    for name, v in (("a", a), ("b", b), ("c", c)):
        if not np.all(np.isfinite(v)):
            raise ValueError(f"{name}: must be finite (contains NaN or inf)")
    u = as_vector("u", u)
    e = np.zeros(u.size) if e is None else _signals(u=u, e=e)[1]
    N = u.size
    y = np.zeros(N)
    na, nb, nc = a.size, b.size, c.size
    for k in range(N):
        acc = e[k]
        for i in range(1, na + 1):
            if k - i >= 0:
                acc -= a[i - 1] * y[k - i]
        for i in range(1, nb + 1):
            if k - i >= 0:
                acc += b[i - 1] * u[k - i]
        for i in range(1, nc + 1):
            if k - i >= 0:
                acc += c[i - 1] * e[k - i]
        y[k] = acc
    return y


def ls_limit_first_order_armax(a1: float, b1: float, c1: float, sigma_e: float = 1.0,
                               sigma_u: float = 1.0) -> np.ndarray:
    """Large-sample limit of *plain* LS (an ARX(1, 1) fit) on the ARMAX(1, 1, 1) plant
    ``y(k) + a1 y(k-1) = b1 u(k-1) + e(k) + c1 e(k-1)`` with white ``u`` and ``e``.

    The equation error ``v(k) = e(k) + c1 e(k-1)`` is correlated with the regressor
    ``-y(k-1)`` (``E[y(k-1) v(k)] = c1 sigma_e^2``), so LS converges to
    ``[a1 - c1 sigma_e^2 / E[y^2], b1]`` with
    ``E[y^2] = (b1^2 sigma_u^2 + sigma_e^2 (1 - 2 a1 c1 + c1^2)) / (1 - a1^2)``.
    """
    a1, b1, c1 = (check_scalar(nm, v) for nm, v in (("a1", a1), ("b1", b1), ("c1", c1)))
    if not abs(a1) < 1:
        raise ValueError(f"a1: the plant must be stable (|a1| < 1), got {a1}")
    se = check_scalar("sigma_e", sigma_e, low=0.0)
    su = check_scalar("sigma_u", sigma_u, low=0.0)
    Ey2 = (b1**2 * su**2 + se**2 * (1 - 2 * a1 * c1 + c1**2)) / (1 - a1**2)
    return np.array([a1 - c1 * se**2 / Ey2, b1])


@dataclass
class ELSResult:
    """Extended LS / RML run: estimates ``theta = [a.., b.., c..]`` after each sample."""

    theta: np.ndarray
    residual: np.ndarray
    na: int
    nb: int
    nc: int

    @property
    def final(self) -> np.ndarray:
        return self.theta[-1]


def _armax_orders(na, nb, nc):
    na = check_int("na", na, low=0)
    nb = check_int("nb", nb, low=0)
    nc = check_int("nc", nc, low=0)
    if na + nb + nc == 0:
        raise ValueError("na: na + nb + nc must be >= 1")
    return na, nb, nc


def _past(x, k, n):
    """[x(k-1), ..., x(k-n)] with zeros before time 0."""
    out = np.zeros(n)
    for i in range(1, n + 1):
        if k - i >= 0:
            out[i - 1] = x[k - i]
    return out


def extended_ls(y, u, na: int, nb: int, nc: int, *, lam: float = 1.0, p0: float = 1e3,
                residual: str = "posterior") -> ELSResult:
    """Recursive extended least squares for ARMAX (7.33)/(7.34).

    The regressor ``psi(k-1) = [-y(k-1).. -y(k-na), u(k-1).. u(k-nb), e(k-1).. e(k-nc)]``
    uses the residuals ``e`` in place of the unknown noise.  ``residual="prior"`` takes the
    seed's ``e(k) = y(k) - psi(k-1)^T theta(k-1)`` (7.34); ``"posterior"`` takes
    ``e(k) = y(k) - psi(k-1)^T theta(k)``, which is what Astrom & Wittenmark use and which
    converges more reliably.  The update itself is RLS (7.19).
    """
    y, u = _signals(y=y, u=u)
    na, nb, nc = _armax_orders(na, nb, nc)
    lam = check_lambda(lam)
    if residual not in ("prior", "posterior"):
        raise ValueError(f"residual: must be 'prior' or 'posterior', got {residual!r}")
    n = na + nb + nc
    N = y.size
    theta = np.zeros(n)
    P = p0 * np.eye(n)
    e = np.zeros(N)
    out = np.empty((N, n))
    for k in range(N):
        psi = np.concatenate([-_past(y, k, na), _past(u, k, nb), _past(e, k, nc)])
        eps = y[k] - psi @ theta
        theta, P = _rls_step(theta, P, psi, eps, lam)
        e[k] = eps if residual == "prior" else y[k] - psi @ theta
        out[k] = theta
    return ELSResult(out, e, na, nb, nc)


def _stable_poly(c) -> bool:
    """True if ``z^nc + c_1 z^(nc-1) + ... + c_nc`` has all roots strictly inside the unit circle.

    The Schur-Cohn (Jury) step-down test: the polynomial is stable iff every reflection coefficient
    ``k`` met while reducing its degree has ``|k| < 1``, reducing ``a`` to ``(a_i - k a_(n-i)) / (1 - k^2)``.
    A few float operations per degree in place of the eigenvalues of the companion matrix that
    ``np.roots`` computes: RML calls this at every sample (tested against ``np.roots`` in tests/test_identification.py).
    """
    a = [1.0, *(float(v) for v in c)]
    while len(a) > 1:
        k = a[-1]
        if not abs(k) < 1.0:
            return False
        d = 1.0 - k * k
        a = [(a[i] - k * a[-1 - i]) / d for i in range(len(a) - 1)]
    return True


def recursive_ml(y, u, na: int, nb: int, nc: int, *, lam: float = 1.0, p0: float = 1e3) -> ELSResult:
    """Recursive maximum likelihood (recursive prediction error) for ARMAX.

    As :func:`extended_ls` with posterior residuals, but the gain uses the regressor
    filtered through ``1 / C_hat(q)``: ``psi_f(k) = psi(k) - c_1 psi_f(k-1) - ... - c_nc psi_f(k-nc)``,
    which is the gradient of the prediction error.  The filter is used only while
    ``C_hat`` is stable; otherwise the step falls back to the unfiltered regressor.

    The seed describes RML only by ``C_hat(q) e(k) = A_hat(q) y(k) - B_hat(q) u(k)``; that
    relation alone gives back the posterior residuals of ELS -- the difference is this
    filtering of the regressor (erratum 7-9).
    """
    y, u = _signals(y=y, u=u)
    na, nb, nc = _armax_orders(na, nb, nc)
    lam = check_lambda(lam)
    n = na + nb + nc
    N = y.size
    theta = np.zeros(n)
    P = p0 * np.eye(n)
    e = np.zeros(N)
    out = np.empty((N, n))
    filt_hist = np.zeros((max(nc, 1), n))  # psi_f(k-1), ..., psi_f(k-nc)
    for k in range(N):
        psi = np.concatenate([-_past(y, k, na), _past(u, k, nb), _past(e, k, nc)])
        c_hat = theta[na + nb:]
        if nc and _stable_poly(c_hat):
            psi_f = psi - c_hat @ filt_hist[:nc]
        else:
            psi_f = psi.copy()
        eps = y[k] - psi @ theta
        theta, P = _rls_step(theta, P, psi, eps, lam, gain_phi=psi_f)
        e[k] = y[k] - psi @ theta
        if nc:
            filt_hist = np.vstack([psi_f, filt_hist[:-1]])
        out[k] = theta
    return ELSResult(out, e, na, nb, nc)


# ----------------------------------------------------------------------------------------
# 5. Excitation (7.2.7, completed)
# ----------------------------------------------------------------------------------------


def prbs(n_bits: int, periods: int = 1) -> np.ndarray:
    """Maximal-length pseudo-random binary sequence (values +-1) of period ``2^n_bits - 1``.

    Generated by a Fibonacci linear-feedback shift register with a primitive polynomial,
    starting from the all-ones state; deterministic.
    """
    taps = {2: (2, 1), 3: (3, 2), 4: (4, 3), 5: (5, 3), 6: (6, 5), 7: (7, 6), 8: (8, 6, 5, 4),
            9: (9, 5), 10: (10, 7), 11: (11, 9)}
    n_bits = check_int("n_bits", n_bits, low=2, high=11)
    periods = check_int("periods", periods, low=1)
    M = 2**n_bits - 1
    state = [1] * n_bits
    seq = np.empty(M)
    for k in range(M):
        seq[k] = state[-1]
        fb = 0
        for t in taps[n_bits]:
            fb ^= state[t - 1]
        state = [fb] + state[:-1]
    return np.tile(2.0 * seq - 1.0, periods)


def excitation_matrix(u, n: int) -> np.ndarray:
    """The FIR excitation matrix ``(1/M) Phi^T Phi`` for (7.31), ``M = N - n`` rows.

    Its entry ``(i, j)`` is ``(1/M) sum_k u(k-i) u(k-j)``, which tends to the input's
    autocovariance ``c(i-j)``: the matrix is (asymptotically) the ``n x n`` Toeplitz matrix
    ``[c(|i-j|)]``.  The FIR excitation condition is that it is nonsingular.
    """
    u = as_vector("u", u)
    Phi, _ = fir_regression(u, u, n)
    return Phi.T @ Phi / Phi.shape[0]


def pe_order(u, max_order: int = 10, *, rtol: float = 1e-8) -> int:
    """Persistent-excitation order of ``u``: the largest ``n <= max_order`` for which
    :func:`excitation_matrix` ``(u, n)`` is nonsingular (smallest eigenvalue above ``rtol``
    times the largest).  A signal that is PE of order ``n`` lets LS identify an FIR model
    with ``n`` coefficients.  Returns 0 if even ``n = 1`` fails (``u = 0``).
    """
    u = as_vector("u", u)
    max_order = check_int("max_order", max_order, low=1, high=u.size - 2)
    order = 0
    for n in range(1, max_order + 1):
        lam = np.linalg.eigvalsh(excitation_matrix(u, n))
        if lam[-1] <= 0 or lam[0] <= rtol * lam[-1]:
            break
        order = n
    return order


# ----------------------------------------------------------------------------------------
# 6. Widgets: forgetting factor and projection algorithm
# ----------------------------------------------------------------------------------------


