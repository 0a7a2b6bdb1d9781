"""Chapter 10.1-10.2: weighted least squares (WLS/MLE), Lemma 1 and the Kalman filter.

The module follows the project's three layers:

1. **Estimators** (pure functions): :func:`wls` (10.6)/(10.8) and the cost
   :func:`wls_cost` (10.3) with its gradient :func:`wls_gradient` (10.4)/(10.5);
   :func:`lemma1_update` (10.11)/(10.12) and the stacked batch problem
   :func:`stacked_wls` (10.14)-(10.16); the Kalman filter time update :func:`kf_predict`
   (10.20)/(10.21) with the control term ``B u`` and the measurement update
   :func:`kf_update` in three algebraically equal forms -- ``"information"``
   (10.22)/(10.23), ``"gain"`` (10.24)-(10.30) and ``"joseph"`` -- and the whole
   recursion :func:`kalman_filter`.
2. **Analysis**: the steady state from the discrete algebraic Riccati equation
   (:func:`steady_state`), the error covariance of an arbitrary gain
   (:func:`covariance_for_gain`, :func:`steady_state_for_gain`), consistency statistics
   (:func:`nees`, :func:`nis`, :func:`chi2_band`), and the constant-velocity tracking
   example (:func:`constant_velocity_model`, :func:`simulate`).
3. **Widget**: :func:`tracking_figure` -> :func:`qr_view` -> :func:`qr_widget`, the
   filter's Q/R against the true noise levels.

Default measurement update
--------------------------
``form="joseph"``: ``P = (I - K C) P^- (I - K C)^T + K R K^T`` with ``K`` from (10.26).
It is a sum of two positive semidefinite terms, so rounding can not make ``P``
indefinite, and it is the right covariance for *any* gain ``K`` (the optimality check
uses exactly that).  The gain form (10.30) subtracts two nearly equal matrices: its
rounding error is about ``eps |P^-|``, which exceeds ``P`` itself when ``R`` is small
compared with ``C P^- C^T``, so ``P`` goes indefinite; the information form (10.23)
inverts ``P^-`` and fails when ``P^-`` is numerically singular.  Every form returns
``(P + P^T) / 2``, so that the comparison of the forms is not a comparison of their
symmetry.  :func:`covariance_recursion` also runs the two classical remedies, the
square-root filter (propagates a factor ``S``, ``P = S S^T``) and the information filter
(propagates ``Y = P^-1``).  The notebook shows the failures and the remedies.

Errata of the chapter are listed in ``ERRATA.md`` (entries 10-x).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.stats

from .validation import (COVARIANCE_HINT, as_array, as_matrix, as_vector, check_covariance, check_int,
                         check_scalar, cholesky, warn_if_indefinite)

FORMS = ("joseph", "gain", "information")
#: The update forms of :func:`covariance_recursion`: :data:`FORMS` and two covariance-only filters.
RECURSION_FORMS = FORMS + ("square-root", "information filter")

#: What each measurement-update form is called in a :class:`helpers.validation.DefinitenessWarning`
#: and what to do about it.
_FORM_TEXT = {"gain": "the gain-form update P = P^- - K P_yy K^T (10.30)",
              "joseph": "the Joseph-form update",
              "information": "the information-form update (10.23)"}
_REMEDY = {"gain": "use form='joseph' (the default), a sum of positive semidefinite terms",
           "joseph": "the problem is too badly conditioned for double precision: rescale the states "
                     "or raise the smallest entries of Q and R",
           "information": "use form='joseph' (the default)"}


def _warn_indefinite(name, P, form, step=lambda k: k):
    """:func:`helpers.validation.warn_if_indefinite` with the form's wording; warns from the caller's caller."""
    return warn_if_indefinite(name, P, what=_FORM_TEXT[form], remedy=_REMEDY[form], step=step, stacklevel=4)

# ----------------------------------------------------------------------------------------
# Shared checks
# ----------------------------------------------------------------------------------------


_covariance = check_covariance


def _chol(name, M):
    """Lower Cholesky factor with a message naming the matrix (:func:`helpers.validation.cholesky`)."""
    return cholesky(name, M, hint=COVARIANCE_HINT)


def _process_model(n, A, Q, G):
    """Validated ``A`` (n x n), ``G`` (n x l_w, default I) and ``Q`` (l_w x l_w, PSD) of (10.9)."""
    A = as_matrix("A", A, shape=(n, n))
    G = np.eye(n) if G is None else as_matrix("G", G, shape=(n, None))
    return A, G, _covariance("Q", Q, G.shape[1], strict=False)


def _measurement_model(n, C, R):
    """Validated ``C`` (m x n) and ``R`` (m x m, positive definite) of (10.10)."""
    C = as_matrix("C", C, shape=(None, n))
    return C, _covariance("R", R, C.shape[0])


# ----------------------------------------------------------------------------------------
# 10.1 Weighted least squares
# ----------------------------------------------------------------------------------------


def _wls_args(H, R, y):
    H = as_matrix("H", H)
    m, n = H.shape
    if m < n:
        raise ValueError(f"H: needs m >= n rows (m={m}, n={n}) for instantaneous observability")
    R = _covariance("R", R, m)
    y = as_vector("y", y, size=m)
    return H, R, y


def wls(H, R, y):
    """Weighted least squares / maximum likelihood estimate of ``theta`` in (10.1).

    ``y = H theta + v``, ``v ~ N(0, R)``.  Returns the estimate (10.6)
    ``theta = (H^T R^-1 H)^-1 H^T R^-1 y`` and its error covariance (10.8)
    ``P = (H^T R^-1 H)^-1``.  ``R`` may be any symmetric positive definite matrix (not
    only the diagonal one of the derivation).

    Parameters
    ----------
    H : array_like, shape (m, n), m >= n, full column rank
    R : array_like, shape (m, m), symmetric positive definite
    y : array_like, shape (m,)

    Returns
    -------
    theta : ndarray, shape (n,)
    P : ndarray, shape (n, n)
    """
    H, R, y = _wls_args(H, R, y)
    Lr = _chol("R", R)
    Hw = scipy.linalg.solve_triangular(Lr, H, lower=True)     # R^-1/2 H
    yw = scipy.linalg.solve_triangular(Lr, y, lower=True)
    info = Hw.T @ Hw                                          # H^T R^-1 H
    if np.linalg.cond(info) > 1e12:
        raise ValueError("H: H^T R^-1 H is singular (H must have full column rank n)")
    P = np.linalg.inv(info)
    P = (P + P.T) / 2
    theta = np.linalg.solve(info, Hw.T @ yw)
    return theta, P


def wls_cost(theta, H, R, y, *, sign: str = "seed") -> float:
    """The cost of (10.3).

    ``sign="seed"`` returns the seed's ``J = -sum_i (y_i - H_i theta)^2 / (2 sigma_i^2)``
    (the log-likelihood up to a constant, which is *concave* and must be **maximized**);
    ``sign="convex"`` returns ``+sum ...``, the convex cost that is minimized.  For a
    non-diagonal ``R`` the sum is the quadratic form ``(y - H theta)^T R^-1 (y - H theta) / 2``.
    """
    H, R, y = _wls_args(H, R, y)
    theta = as_vector("theta", theta, size=H.shape[1])
    r = y - H @ theta
    value = 0.5 * float(r @ np.linalg.solve(R, r))
    if sign == "seed":
        return -value
    if sign == "convex":
        return value
    raise ValueError(f"sign: must be 'seed' or 'convex', got {sign!r}")


def wls_gradient(theta, H, R, y, *, sign: str = "seed") -> np.ndarray:
    """Gradient (denominator layout, a column) of :func:`wls_cost`.

    For the seed's ``J`` this is (10.4)/(10.5): ``H^T R^-1 (y - H theta)``; for the convex
    cost it is the negative of that.  Both vanish at the WLS estimate (10.6).
    """
    H, R, y = _wls_args(H, R, y)
    theta = as_vector("theta", theta, size=H.shape[1])
    g = H.T @ np.linalg.solve(R, y - H @ theta)
    if sign == "seed":
        return g
    if sign == "convex":
        return -g
    raise ValueError(f"sign: must be 'seed' or 'convex', got {sign!r}")


def wls_gradient_sum(theta, H, R, y) -> np.ndarray:
    """(10.4) literally: ``sum_i H_i^T (y_i - H_i theta) / sigma_i^2`` for a **diagonal** R."""
    H, R, y = _wls_args(H, R, y)
    theta = as_vector("theta", theta, size=H.shape[1])
    if np.any(np.abs(R - np.diag(np.diag(R))) > 0):
        raise ValueError("R: must be diagonal for the sum form (10.4)")
    sigma2 = np.diag(R)
    return sum(H[i] * (y[i] - H[i] @ theta) / sigma2[i] for i in range(H.shape[0]))


def wls_monte_carlo(H, R, theta, n_trials: int, rng):
    """Estimation errors ``theta_hat - theta`` (10.7) of :func:`wls` on ``n_trials`` draws.

    Returns
    -------
    errors : ndarray, shape (n_trials, n)
    P : ndarray, shape (n, n), the predicted covariance (10.8)
    """
    H = as_matrix("H", H)
    m, n = H.shape
    R = _covariance("R", R, m)
    theta = as_vector("theta", theta, size=n)
    n_trials = check_int("n_trials", n_trials, low=2)
    V = rng.standard_normal((n_trials, m)) @ _chol("R", R).T
    Y = theta @ H.T + V
    _, P = wls(H, R, Y[0])
    # all trials at once: the estimator is linear in y, theta_hat = M y
    M = P @ H.T @ np.linalg.inv(R)
    return Y @ M.T - theta, P


# ----------------------------------------------------------------------------------------
# Lemma 1: sequential update == stacked batch WLS
# ----------------------------------------------------------------------------------------


def _prior_args(theta_prior, P_prior, H, R, y):
    theta_prior = as_vector("theta_prior", theta_prior)
    n = theta_prior.size
    P_prior = _covariance("P_prior", P_prior, n)
    H = as_matrix("H", H, shape=(None, n))
    m = H.shape[0]
    R = _covariance("R", R, m)
    y = as_vector("y", y, size=m)
    return theta_prior, P_prior, H, R, y


def lemma1_update(theta_prior, P_prior, H, R, y):
    """Lemma 1, (10.11)/(10.12): fuse a prior estimate with new measurements.

    ``P = ((P^-)^-1 + H^T R^-1 H)^-1`` and
    ``theta = theta^- + P H^T R^-1 (y - H theta^-)``.  (The seed prints the prior's
    inverse as ``P^-1``; it is ``(P^-)^-1``, see ERRATA 10-2.)  Here ``m < n`` is allowed:
    the prior makes the problem observable.
    """
    theta_prior, P_prior, H, R, y = _prior_args(theta_prior, P_prior, H, R, y)
    Rinv = np.linalg.inv(R)
    P = np.linalg.inv(np.linalg.inv(P_prior) + H.T @ Rinv @ H)
    P = (P + P.T) / 2
    theta = theta_prior + P @ H.T @ Rinv @ (y - H @ theta_prior)
    return theta, P


def stacked_wls(theta_prior, P_prior, H, R, y):
    """The proof of Lemma 1: the prior as a measurement (10.13), stacked as in (10.14).

    ``[theta^-; y] = [I; H] theta + [eps; v]`` with ``Cov = diag(P^-, R)``, solved by the
    batch WLS (10.6)/(10.8); this gives (10.15)/(10.16).  The transpose of ``[I; H]`` is
    ``[I  H^T]`` (the seed prints ``[I  H]``, ERRATA 10-3).
    """
    theta_prior, P_prior, H, R, y = _prior_args(theta_prior, P_prior, H, R, y)
    n = theta_prior.size
    Hs = np.vstack([np.eye(n), H])
    Rs = scipy.linalg.block_diag(P_prior, R)
    return wls(Hs, Rs, np.concatenate([theta_prior, y]))


# ----------------------------------------------------------------------------------------
# 10.2 Kalman filter
# ----------------------------------------------------------------------------------------


def kf_predict(x, P, A, Q, *, G=None, B=None, u=None):
    """Time update (10.20)/(10.21) with the control term the seed says is easy to add.

    ``x^- = A x + B u`` and ``P^- = A P A^T + G Q G^T``; the known input ``B u`` moves
    the mean only.  ``G`` defaults to the identity (then ``Q`` is ``n x n``).

    Returns
    -------
    x_prior : ndarray, shape (n,)
    P_prior : ndarray, shape (n, n)
    """
    x = as_vector("x", x)
    n = x.size
    P = _covariance("P", P, n, strict=False)
    A, G, Q = _process_model(n, A, Q, G)
    x_prior = A @ x
    if B is not None or u is not None:
        if B is None or u is None:
            raise ValueError("B: B and u must be given together")
        B = as_matrix("B", B, shape=(n, None))
        u = as_vector("u", u, size=B.shape[1])
        x_prior = x_prior + B @ u
    P_prior = A @ P @ A.T + G @ Q @ G.T
    return x_prior, (P_prior + P_prior.T) / 2


@dataclass
class KFUpdate:
    """Result of one measurement update."""

    x: np.ndarray          #: posterior estimate x(k)
    P: np.ndarray          #: posterior covariance P(k)
    K: np.ndarray          #: gain K(k), (10.24)/(10.26)
    innovation: np.ndarray  #: y(k) - C x^-(k)
    S: np.ndarray          #: innovation covariance P_yy(k), (10.27)


def _information_inverse(P_prior, CtRinvC):
    """``((P^-)^-1 + C^T R^-1 C)^-1`` of (10.23), refusing a numerically singular ``P^-``.

    ``(P^-)^-1`` is meaningless once ``cond(P^-) > 1e14`` (within 50x of ``1/eps``); the
    information matrix itself may be far worse conditioned (``diag(1e10, 1e-6)`` is inverted
    exactly), so it is only required to be numerically positive definite.
    """
    cond = np.linalg.cond(P_prior)
    if cond > 1e14:
        raise ValueError(f"P_prior: numerically singular (condition number {cond:.2g} > 1e14); "
                         "the information form (10.23) needs (P^-)^-1 -- use form='joseph'")
    info = np.linalg.inv(P_prior) + CtRinvC
    info = (info + info.T) / 2
    try:
        np.linalg.cholesky(info)
    except np.linalg.LinAlgError:
        raise ValueError("P_prior: (P^-)^-1 + C^T R^-1 C is not numerically positive definite; "
                         "the information form (10.23) fails here -- use form='joseph'") from None
    P = np.linalg.inv(info)
    return (P + P.T) / 2


def _update(x_prior, P_prior, y, C, R, form, I=None):
    """Measurement update on validated arrays (the inner loop of :func:`kalman_filter`)."""
    n = x_prior.size
    innovation = y - C @ x_prior
    PCt = P_prior @ C.T                                        # P_xy, (10.28)
    S = C @ PCt + R                                            # P_yy, (10.27)
    if form == "information":
        Rinv = np.linalg.inv(R)
        P = _information_inverse(P_prior, C.T @ Rinv @ C)            # (10.23)
        K = P @ C.T @ Rinv                                     # (10.24)
        x = x_prior + K @ innovation                           # (10.22)
    else:
        K = np.linalg.solve(S, PCt.T).T                        # (10.26)
        x = x_prior + K @ innovation                           # (10.25)
        if form == "gain":
            P = P_prior - K @ S @ K.T                          # (10.30)
        else:
            IKC = (I if I is not None else np.eye(n)) - K @ C
            P = IKC @ P_prior @ IKC.T + K @ R @ K.T            # Joseph form
        P = (P + P.T) / 2                                      # every form alike
    return KFUpdate(x, P, K, innovation, S)


def kf_update(x_prior, P_prior, y, C, R, *, form: str = "joseph") -> KFUpdate:
    """Measurement update of the Kalman filter in one of three equal forms.

    Parameters
    ----------
    x_prior, P_prior : prior estimate ``x^-(k)`` and covariance ``P^-(k)``
    y : array_like, shape (m,), the measurement ``y(k)``; NaN/inf is refused
    C : array_like, shape (m, n)
    R : array_like, shape (m, m), symmetric positive definite
    form : {"joseph", "gain", "information"}
        ``"information"``: (10.22)/(10.23), needs ``P^-`` nonsingular.
        ``"gain"``: ``K = P^- C^T P_yy^-1`` (10.26)-(10.28), (10.25), ``P = P^- - K P_yy K^T`` (10.30).
        ``"joseph"`` (default): same ``K``, ``P = (I-KC) P^- (I-KC)^T + K R K^T``.

    Returns
    -------
    KFUpdate
    Warns
    -----
    helpers.validation.DefinitenessWarning
        when the posterior ``P`` is not symmetric positive semidefinite (the gain form, on a badly
        conditioned update), with the remedy.
    """
    if form not in FORMS:
        raise ValueError(f"form: must be one of {FORMS}, got {form!r}")
    x_prior = as_vector("x_prior", x_prior)
    n = x_prior.size
    P_prior = _covariance("P_prior", P_prior, n, strict=(form == "information"))
    C = as_matrix("C", C, shape=(None, n))
    R = _covariance("R", R, C.shape[0])
    y = as_vector("y", y, size=C.shape[0])
    result = _update(x_prior, P_prior, y, C, R, form)
    _warn_indefinite("P", result.P, form, step=None)
    return result


@dataclass
class KFResult:
    """Arrays of a Kalman filter run over ``N`` steps (index k = 0..N-1)."""

    x_prior: np.ndarray   #: (N, n)
    P_prior: np.ndarray   #: (N, n, n)
    x: np.ndarray         #: (N, n) posterior estimates
    P: np.ndarray         #: (N, n, n)
    K: np.ndarray         #: (N, n, m)
    innovation: np.ndarray  #: (N, m)
    S: np.ndarray         #: (N, m, m)


def kalman_filter(ys, x0, P0, A, C, Q, R, *, G=None, B=None, us=None, form: str = "joseph") -> KFResult:
    """Run the Kalman filter (10.20)-(10.30) over measurements ``ys``.

    ``x0, P0`` are the estimate and covariance at time 0 *before* the first measurement:
    step 0 only updates with ``ys[0]``; step ``k >= 1`` predicts with
    ``x^-(k) = A x(k-1) + B u(k-1)`` and then updates with ``ys[k]``.

    Parameters
    ----------
    ys : array_like, shape (N, m); every entry finite
    x0 : (n,), P0 : (n, n)
    A : (n, n), C : (m, n), Q : (l, l) with G : (n, l) (default ``G = I``), R : (m, m)
    B : (n, p) and us : (N, p), optional; ``us[k-1]`` drives the step to ``k``
    form : see :func:`kf_update`

    Warns
    -----
    helpers.validation.DefinitenessWarning
        ``"P: the gain-form update ... lost positive semidefiniteness at step k ..."`` naming the
        first step whose posterior ``P(k)`` is indefinite or asymmetric (one batched check of all
        ``P(k)`` after the loop, a few percent of its time) and the remedy. On a stiff problem
        (constant acceleration, dt = 0.1, Q = diag(1e-12, 1e-10, 1e2), R = 1e-10) the gain form
        (10.30) loses definiteness after a few thousand steps; the Joseph form does not.
    """
    if form not in FORMS:
        raise ValueError(f"form: must be one of {FORMS}, got {form!r}")
    x = as_vector("x0", x0)
    n = x.size
    P = _covariance("P0", P0, n)
    A, G, Q = _process_model(n, A, Q, G)
    C, R = _measurement_model(n, C, R)
    m = C.shape[0]
    ys = np.asarray(ys, dtype=float)
    if ys.ndim == 1 and m == 1:
        ys = ys[:, None]
    ys = as_matrix("ys", ys, shape=(None, m))
    N = ys.shape[0]
    Bu = np.zeros((N, n))
    control = B is not None or us is not None
    if control:
        if B is None or us is None:
            raise ValueError("B: B and us must be given together")
        B = as_matrix("B", B, shape=(n, None))
        us = np.asarray(us, dtype=float)
        if us.ndim == 1 and B.shape[1] == 1:
            us = us[:, None]
        us = as_matrix("us", us, shape=(N, B.shape[1]))
        Bu = us @ B.T
    GQG = G @ Q @ G.T
    out = KFResult(np.empty((N, n)), np.empty((N, n, n)), np.empty((N, n)), np.empty((N, n, n)),
                   np.empty((N, n, m)), np.empty((N, m)), np.empty((N, m, m)))
    xp, Pp = x, P
    I = np.eye(n)
    AT, CT = A.T, C.T
    o_xp, o_Pp, o_x, o_P, o_K, o_nu, o_S = (out.x_prior, out.P_prior, out.x, out.P, out.K,
                                            out.innovation, out.S)
    inv, dot = np.linalg.inv, np.dot          # np.dot is faster than @ on tiny arrays
    for k in range(N):
        if k > 0:
            xp = dot(A, x) + Bu[k - 1] if control else dot(A, x)      # (10.20) + B u
            Pp = dot(dot(A, P), AT) + GQG                            # (10.21)
        if form == "information":
            r = _update(xp, Pp, ys[k], C, R, form, I)
            x, P, K, nu, S = r.x, r.P, r.K, r.innovation, r.S
        else:
            nu = ys[k] - dot(C, xp)
            PCt = dot(Pp, CT)                                        # P_xy (10.28)
            S = dot(C, PCt) + R                                      # P_yy (10.27)
            K = PCt / S[0, 0] if m == 1 else dot(PCt, inv(S))        # (10.26)
            x = xp + dot(K, nu)                                      # (10.25)
            if form == "gain":
                P = Pp - dot(dot(K, S), K.T)                         # (10.30)
            else:
                IKC = I - dot(K, C)
                P = dot(dot(IKC, Pp), IKC.T) + dot(dot(K, R), K.T)   # Joseph form
            P = (P + P.T) * 0.5                                      # every form alike
        o_xp[k], o_Pp[k], o_x[k], o_P[k], o_K[k], o_nu[k], o_S[k] = xp, Pp, x, P, K, nu, S
    _warn_indefinite("P", o_P, form)      # one batched check after the loop; names the first bad step
    return out


def _sqrt_psd(M):
    """A factor ``F`` with ``F F^T = M`` for a positive semidefinite ``M`` (eigen-decomposition)."""
    w, V = np.linalg.eigh((M + M.T) / 2)
    return V * np.sqrt(np.maximum(w, 0.0))


def covariance_recursion(P0, A, C, Q, R, n_steps: int, *, G=None, form: str = "joseph"):
    """The covariance recursion alone (it does not depend on the data).

    ``form`` is one of :data:`RECURSION_FORMS`: the three measurement updates of
    :func:`kf_update` (each result symmetrised, ``(P + P^T)/2``), or

    * ``"square-root"``: propagates a factor ``S`` with ``P = S S^T``; the time update
      triangularizes ``[A S, G Q^1/2]``, the measurement update the array
      ``[[R^1/2, C S^-], [0, S^-]]`` (QR), so ``P`` is positive semidefinite by
      construction and ``cond(S) = cond(P)^1/2``;
    * ``"information filter"``: propagates ``Y = P^-1``: ``Y = Y^- + C^T R^-1 C``, and
      ``Y^- = M - M G (Q^-1 + G^T M G)^-1 G^T M`` with ``M = A^-T Y A^-1`` (``Y^- = M`` for
      ``Q = 0``); it needs ``A`` nonsingular and ``Q`` zero or positive definite, and
      handles a vague prior (``Y ~ 0``) exactly.

    Returns
    -------
    P : ndarray, (n, n), the posterior covariance after ``n_steps`` steps
    min_eig : float, the smallest eigenvalue of any posterior P seen (checked every step)
    max_asym : float, the largest ``max|P - P^T|`` seen

    Warns
    -----
    helpers.validation.DefinitenessWarning
        at the first step whose ``P`` is indefinite or asymmetric, as :func:`kalman_filter`.
    """
    if form not in RECURSION_FORMS:
        raise ValueError(f"form: must be one of {RECURSION_FORMS}, got {form!r}")
    n_steps = check_int("n_steps", n_steps, low=1)
    P0 = np.asarray(P0, dtype=float)
    n = _covariance("P0", P0).shape[0]
    A, G, Q = _process_model(n, A, Q, G)
    C, R = _measurement_model(n, C, R)
    GQG = G @ Q @ G.T
    if form == "square-root":
        return _square_root_recursion(P0, A, C, _sqrt_psd(Q), R, n_steps, G)
    if form == "information filter":
        return _information_filter_recursion(P0, A, C, Q, R, n_steps, G)
    I = np.eye(n)
    P = P0.copy()
    Ps = np.empty((n_steps, n, n))
    CtRinvC = C.T @ np.linalg.solve(R, C)
    for k in range(n_steps):
        Pp = A @ P @ A.T + GQG if k > 0 else P
        if form == "information":
            try:
                P = _information_inverse(Pp, CtRinvC)
            except ValueError as err:
                name, rest = str(err).split(": ", 1)
                raise ValueError(f"{name}: at step k = {k}, {rest}") from None
        else:
            S = C @ Pp @ C.T + R
            K = np.linalg.solve(S, C @ Pp).T
            if form == "gain":
                P = Pp - K @ S @ K.T
            else:
                IKC = I - K @ C
                P = IKC @ Pp @ IKC.T + K @ R @ K.T
            P = (P + P.T) / 2
        Ps[k] = P
    # every step is checked, in one batched call each after the loop (the same LAPACK routine per matrix)
    min_eig = float(np.linalg.eigvalsh(Ps)[:, 0].min())
    max_asym = float(np.max(np.abs(Ps - Ps.transpose(0, 2, 1))))
    _warn_indefinite("P", Ps, form)
    return P, min_eig, max_asym


def _square_root_recursion(P0, A, C, Qh, R, n_steps, G):
    n, m = P0.shape[0], C.shape[0]
    S = _chol("P0", P0)
    Rh = _chol("R", R)
    GQh = G @ Qh
    min_eig = np.inf
    for k in range(n_steps):
        if k > 0:                                   # S^- S^-T = A S S^T A^T + G Q G^T
            S = np.linalg.qr(np.hstack([A @ S, GQh]).T, mode="r").T
        pre = np.zeros((m + n, m + n))
        pre[:m, :m], pre[:m, m:], pre[m:, m:] = Rh, C @ S, S
        L = np.linalg.qr(pre.T, mode="r").T         # [[P_yy^1/2, 0], [K P_yy^1/2, S]]
        S = L[m:, m:]
        min_eig = min(min_eig, float(np.linalg.eigvalsh(S @ S.T)[0]))
    return S @ S.T, min_eig, 0.0


def _information_filter_recursion(P0, A, C, Q, R, n_steps, G):
    if np.linalg.cond(A) > 1e12:
        raise ValueError("A: the information filter needs A nonsingular")
    q_zero = not np.any(Q)
    if not q_zero:
        Q = _covariance("Q", Q, Q.shape[0], strict=True)
    Ainv = np.linalg.inv(A)
    Y = np.linalg.inv(P0)
    CtRinvC = C.T @ np.linalg.solve(R, C)
    min_eig = np.inf
    for k in range(n_steps):
        if k > 0:
            M = Ainv.T @ Y @ Ainv
            Y = M if q_zero else M - M @ G @ np.linalg.solve(np.linalg.inv(Q) + G.T @ M @ G, G.T @ M)
        Y = Y + CtRinvC
        Y = (Y + Y.T) / 2
        w = np.linalg.eigvalsh(Y)                   # eigenvalues of P = Y^-1 are 1/w
        min_eig = min(min_eig, float(np.min(1.0 / w)) if np.all(w != 0) else -np.inf)
    P = np.linalg.inv(Y)
    return (P + P.T) / 2, min_eig, 0.0


def constant_velocity_batch_covariance(n_meas: int, r: float, dt: float = 1.0, P0=None) -> np.ndarray:
    """Exact posterior covariance of the constant-velocity state after ``n_meas`` position
    measurements with **no** process noise, from the stacked WLS of (10.14).

    With ``Q = 0`` every measurement is ``y_j = C A^{j-k} x_k + v_j``, ``C A^{-i} = [1, -i dt]``,
    so the information matrix is ``(1/r) sum_i [1, -i dt]^T [1, -i dt]`` (integer sums, done
    exactly) plus the prior's, ``A^{-(N-1)T} P0^-1 A^{-(N-1)}``.  The reference for the
    ill-conditioned comparison of the three update forms.
    """
    from fractions import Fraction

    n_meas = check_int("n_meas", n_meas, low=1)
    r = check_scalar("r", r, low=0.0, low_open=True)
    dt = check_scalar("dt", dt, low=0.0, low_open=True)
    F = Fraction
    s0, s1, s2 = n_meas, n_meas * (n_meas - 1) // 2, (n_meas - 1) * n_meas * (2 * n_meas - 1) // 6
    rf, dtf = F(r), F(dt)
    info = [[F(s0) / rf, -F(s1) * dtf / rf], [-F(s1) * dtf / rf, F(s2) * dtf * dtf / rf]]
    if P0 is not None:
        P0 = _covariance("P0", P0, 2)
        Ainv = np.array([[1.0, -(n_meas - 1) * dt], [0.0, 1.0]])
        prior = Ainv.T @ np.linalg.inv(P0) @ Ainv
        info = [[info[i][j] + F(float(prior[i, j])) for j in range(2)] for i in range(2)]
    det = info[0][0] * info[1][1] - info[0][1] * info[1][0]      # exact rational arithmetic
    P = np.array([[float(info[1][1] / det), float(-info[0][1] / det)],
                  [float(-info[1][0] / det), float(info[0][0] / det)]])
    return (P + P.T) / 2


# ----------------------------------------------------------------------------------------
# Steady state and optimality
# ----------------------------------------------------------------------------------------


def steady_state(A, C, Q, R, *, G=None):
    """Steady-state covariances and gain from the filter's discrete algebraic Riccati equation.

    The prior covariance ``P^-`` of (10.21)/(10.29) converges (for (A, C) detectable and
    (A, G Q^1/2) stabilizable) to the solution of
    ``P^- = A (P^- - P^- C^T (C P^- C^T + R)^-1 C P^-) A^T + G Q G^T``, the control DARE
    with the transposed arguments ``A^T, C^T``: ``scipy.linalg.solve_discrete_are(A.T, C.T, GQG^T, R)``.

    Returns
    -------
    P_prior : (n, n), P_post : (n, n), K : (n, m)
    """
    A = as_matrix("A", A, square=True)
    n = A.shape[0]
    A, G, Q = _process_model(n, A, Q, G)
    C, R = _measurement_model(n, C, R)
    GQG = G @ Q @ G.T
    P_prior = scipy.linalg.solve_discrete_are(A.T, C.T, GQG, R)
    P_prior = (P_prior + P_prior.T) / 2
    S = C @ P_prior @ C.T + R
    K = np.linalg.solve(S, C @ P_prior).T
    P_post = P_prior - K @ S @ K.T
    return P_prior, (P_post + P_post.T) / 2, K


def covariance_for_gain(P_prior, C, R, K):
    """Posterior error covariance of ``x = x^- + K (y - C x^-)`` for an **arbitrary** gain K.

    ``P(K) = (I - K C) P^- (I - K C)^T + K R K^T`` (the Joseph form).  With
    ``S = C P^- C^T + R`` and the Kalman gain ``K* = P^- C^T S^-1`` (10.26),
    ``P(K) = P(K*) + (K - K*) S (K - K*)^T``, so ``trace P(K) >= trace P(K*)``.
    """
    P_prior = _covariance("P_prior", P_prior, strict=False)
    n = P_prior.shape[0]
    C = as_matrix("C", C, shape=(None, n))
    R = _covariance("R", R, C.shape[0])
    K = as_matrix("K", K, shape=(n, C.shape[0]))
    IKC = np.eye(n) - K @ C
    P = IKC @ P_prior @ IKC.T + K @ R @ K.T
    return (P + P.T) / 2


def steady_state_for_gain(A, C, Q, R, K, *, G=None):
    """Steady-state prior and posterior covariances of a filter run with a **fixed** gain K.

    The prior obeys ``P^- = A P(K) A^T + G Q G^T`` with ``P(K)`` from
    :func:`covariance_for_gain`, a discrete Lyapunov equation in ``P^-`` with the matrix
    ``A (I - K C)``, which must be stable (spectral radius < 1).
    """
    A = as_matrix("A", A, square=True)
    n = A.shape[0]
    A, G, Q = _process_model(n, A, Q, G)
    C, R = _measurement_model(n, C, R)
    GQG = G @ Q @ G.T
    K = as_matrix("K", K, shape=(n, C.shape[0]))
    F = A @ (np.eye(n) - K @ C)
    rho = float(np.max(np.abs(np.linalg.eigvals(F))))
    if rho >= 1:
        raise ValueError(f"K: A (I - K C) must be stable, spectral radius {rho:.3g} >= 1")
    P_prior = scipy.linalg.solve_discrete_lyapunov(F, A @ K @ R @ K.T @ A.T + GQG)
    P_prior = (P_prior + P_prior.T) / 2
    return P_prior, covariance_for_gain(P_prior, C, R, K)


def gain_monte_carlo(x_prior, P_prior, C, R, gains, n_draws: int, rng):
    """Monte-Carlo estimate of ``trace P(K)`` for each gain in ``gains``.

    Draws ``x ~ N(x^-, P^-)`` and ``y = C x + v`` ``n_draws`` times (the same draws for every
    gain: common random numbers), updates with ``x^- + K (y - C x^-)`` and returns, per gain,
    the sample mean of ``|x_hat - x|^2`` and its standard error ``sd / sqrt(n_draws)``.
    """
    x_prior = as_vector("x_prior", x_prior)
    n = x_prior.size
    P_prior = _covariance("P_prior", P_prior, n)
    C = as_matrix("C", C, shape=(None, n))
    R = _covariance("R", R, C.shape[0])
    n_draws = check_int("n_draws", n_draws, low=2)
    X = x_prior + rng.standard_normal((n_draws, n)) @ _chol("P_prior", P_prior).T
    nu = X @ C.T + rng.standard_normal((n_draws, C.shape[0])) @ _chol("R", R).T - C @ x_prior
    means, ses = [], []
    for K in gains:
        K = as_matrix("K", K, shape=(n, C.shape[0]))
        sq = np.sum((x_prior + nu @ K.T - X) ** 2, axis=1)
        means.append(float(sq.mean()))
        ses.append(float(sq.std(ddof=1) / np.sqrt(n_draws)))
    return np.array(means), np.array(ses)


# ----------------------------------------------------------------------------------------
# Consistency statistics
# ----------------------------------------------------------------------------------------


def nees(errors, P) -> np.ndarray:
    """Normalized estimation error squared ``e_k^T P_k^-1 e_k`` for each step (chi2 with n dof)."""
    return _normalized_squared(errors, P, "errors", "P")


def _normalized_squared(e, P, e_name: str, P_name: str) -> np.ndarray:
    e = as_array(e_name, e)
    P = as_array(P_name, P)
    if e.ndim != 2 or P.shape != e.shape + e.shape[1:]:
        raise ValueError(f"{P_name}: must have shape (N, n, n) matching {e_name} {e.shape}, got {P.shape}")
    return np.einsum("ki,ki->k", e, np.linalg.solve(P, e[..., None])[..., 0])


def nis(innovations, S) -> np.ndarray:
    """Normalized innovation squared ``nu_k^T S_k^-1 nu_k`` (chi2 with m dof)."""
    return _normalized_squared(innovations, S, "innovations", "S")


def chi2_band(dof: int, n_steps: int, level: float = 0.95):
    """Two-sided ``level`` band of the time average of ``n_steps`` independent chi2(dof) values."""
    dof = check_int("dof", dof, low=1)
    n_steps = check_int("n_steps", n_steps, low=1)
    level = check_scalar("level", level, low=0.0, high=1.0, low_open=True, high_open=True)
    a = (1 - level) / 2
    lo, hi = scipy.stats.chi2.ppf([a, 1 - a], dof * n_steps) / n_steps
    return float(lo), float(hi)


def nees_band(A, C, Q, R, n_steps: int, *, G=None, level: float = 0.95):
    """Two-sided ``level`` band of the **time average** of the NEES of a correct filter in steady state.

    Unlike the innovations, the estimation errors of a Kalman filter are correlated in time:
    in steady state ``e_k = F e_{k-1} + (noise)`` with ``F = (I - K C) A``, so
    ``Cov(e_{k+l}, e_k) = F^l P`` (``P``, ``K`` from :func:`steady_state`).  For Gaussian
    errors ``Cov(NEES_{k+l}, NEES_k) = c_l = 2 tr(P^-1 F^l P F^lT)``, and the time average
    of ``N`` values has mean ``n`` and variance
    ``V = (c_0 + 2 sum_{l=1}^{N-1} (1 - l/N) c_l) / N``.  The band is that of the scaled
    chi-square ``g chi2(nu)`` with the same mean and variance (``g = V / 2n``,
    ``nu = 2 n^2 / V``); with ``F = 0`` it is :func:`chi2_band`.  :func:`chi2_band` applied to a
    time average of NEES is too narrow: on the tracking example it flags a perfectly tuned
    filter one time in three (``tests/test_kalman.py::test_nees_band_false_alarm_rate``).
    """
    n_steps = check_int("n_steps", n_steps, low=1)
    level = check_scalar("level", level, low=0.0, high=1.0, low_open=True, high_open=True)
    A = as_matrix("A", A, square=True)
    n = A.shape[0]
    C = as_matrix("C", C, shape=(None, n))
    _, P, K = steady_state(A, C, Q, R, G=G)
    F = (np.eye(n) - K @ C) @ A
    Pinv = np.linalg.inv(P)
    c = np.empty(n_steps)
    Fl = np.eye(n)
    for lag in range(n_steps):
        c[lag] = 2.0 * np.trace(Pinv @ Fl @ P @ Fl.T)
        Fl = F @ Fl
    lags = np.arange(1, n_steps)
    V = (c[0] + 2.0 * np.sum((1.0 - lags / n_steps) * c[1:])) / n_steps
    g, nu = V / (2.0 * n), 2.0 * n**2 / V
    a = (1 - level) / 2
    lo, hi = g * scipy.stats.chi2.ppf([a, 1 - a], nu)
    return float(lo), float(hi)


def consistency_verdict(value: float, band) -> str:
    """``"consistent"``, ``"overconfident"`` (statistic above the band) or ``"underconfident"``."""
    value = check_scalar("value", value)
    lo, hi = as_vector("band", band, size=2)
    if value > hi:
        return "overconfident"
    if value < lo:
        return "underconfident"
    return "consistent"


# ----------------------------------------------------------------------------------------
# Example: constant-velocity tracking from noisy positions
# ----------------------------------------------------------------------------------------


def constant_velocity_model(dt: float = 1.0, q: float = 0.01, r: float = 1.0):
    """Constant-velocity target, position measured: the example of the notebook.

    State ``x = [position (m), velocity (m/s)]``; ``A = [[1, dt], [0, 1]]``; the process
    noise is a random acceleration ``w`` (m/s^2) of variance ``q`` per step entering through
    ``G = [dt^2/2, dt]^T``; ``y = [1, 0] x + v`` with ``Var v = r`` (m^2).  ``B = G``
    lets a known acceleration command ``u`` be added.

    Returns
    -------
    dict with A, B, C, G, Q, R
    """
    dt = check_scalar("dt", dt, low=0.0, low_open=True)
    q = check_scalar("q", q, low=0.0)
    r = check_scalar("r", r, low=0.0, low_open=True)
    G = np.array([[dt**2 / 2], [dt]])
    return {"A": np.array([[1.0, dt], [0.0, 1.0]]), "B": G.copy(), "C": np.array([[1.0, 0.0]]),
            "G": G, "Q": np.array([[q]]), "R": np.array([[r]])}


def simulate(A, C, Q, R, x0, n_steps: int, rng, *, G=None, B=None, us=None):
    """Simulate (10.9)/(10.10) (with optional ``B u``) from the true initial state ``x0``.

    Returns
    -------
    xs : (N, n) true states x(0..N-1); ys : (N, m) measurements y(k) = C x(k) + v(k)
    """
    x = as_vector("x0", x0)
    n = x.size
    A, G, Q = _process_model(n, A, Q, G)
    C, R = _measurement_model(n, C, R)
    n_steps = check_int("n_steps", n_steps, low=1)
    eq, Vq = np.linalg.eigh(Q)
    Lq = Vq * np.sqrt(np.maximum(eq, 0.0))            # Lq Lq^T = Q, also for singular Q
    Lr = _chol("R", R)
    W = rng.standard_normal((n_steps, Q.shape[0])) @ Lq.T
    V = rng.standard_normal((n_steps, C.shape[0])) @ Lr.T
    Bu = np.zeros((n_steps, n))
    if B is not None:
        B = as_matrix("B", B, shape=(n, None))
        us = np.asarray(us, dtype=float).reshape(n_steps, B.shape[1])
        Bu = us @ B.T
    xs = np.empty((n_steps, n))
    for k in range(n_steps):
        xs[k] = x
        x = A @ x + G @ W[k] + Bu[k]
    return xs, xs @ C.T + V


# ----------------------------------------------------------------------------------------
# Widget: the filter's Q and R against the true noise levels
# ----------------------------------------------------------------------------------------


