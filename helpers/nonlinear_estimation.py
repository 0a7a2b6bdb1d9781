"""Chapter 9: nonlinear state estimation and parameter estimation beyond least squares.

The seed leaves chapter 9 ("Parameter and State Estimation") empty; this module is built
from the standard references and cites them by section:

* **Simon** -- D. Simon, *Optimal State Estimation: Kalman, H-infinity and Nonlinear
  Approaches*, Wiley, 2006: Ch. 13 (13.2 EKF, 13.3 iterated EKF, 13.4 parameter
  estimation), Ch. 14 (UKF), Ch. 15 (particle filter; Example 15.1 is the growth model).
* **Sarkka** -- S. Sarkka, *Bayesian Filtering and Smoothing*, Cambridge University
  Press, 2013: Sec. 4.2 (Bayesian filtering equations), Sec. 4.3 (Kalman filter,
  Theorem 4.2), Sec. 5.2 (EKF), Ch. 7 (importance sampling, SIR, resampling),
  Sec. 8.2 (RTS smoother, Theorem 8.2), Ch. 12 (parameter estimation; 12.3.1 the
  Kalman-filter energy function = negative log-likelihood).
* **Ljung** -- L. Ljung, *System Identification: Theory for the User*, 2nd ed.,
  Prentice Hall, 1999: Sec. 7.4 (maximum likelihood and the Cramer-Rao bound).
* **Labbe** -- R. Labbe, *Kalman and Bayesian Filters in Python*, ch. 11 (EKF),
  ch. 12 (particle filters, resampling methods), ch. 13 (smoothing).
* Resampling schemes: R. Douc, O. Cappe, E. Moulines, "Comparison of resampling
  schemes for particle filtering", ISPA 2005; residual resampling: J. S. Liu and
  R. Chen, JASA 93 (1998).  The growth model: N. Gordon, D. Salmond, A. Smith, IEE
  Proc. F 140 (1993).

What it holds (the Kalman filter, its steady state, NEES/NIS and the UKF are reused from
:mod:`helpers.kalman` and :mod:`helpers.unscented`, never re-implemented):

1. **Models**: :class:`StateSpaceModel` ``x_k = f(x_{k-1}, k) + w_k``,
   ``y_k = h(x_k) + v_k`` with Gaussian ``w ~ N(0, Q)``, ``v ~ N(0, R)``, functions
   vectorized over column points (the convention of :mod:`helpers.unscented`) and
   analytic Jacobians (checked against :mod:`helpers.numdiff` by
   :func:`jacobian_errors`); builders :func:`linear_model`, :func:`tracking_model`
   (range-bearing or two-sensor bearing-only), :func:`growth_model` (the univariate
   nonstationary growth model), :func:`augmented_first_order_model` (joint
   state-parameter estimation); :func:`simulate_model`.
2. **Gaussian filters**: :func:`ekf_predict`, :func:`ekf_update` (with Gauss-Newton
   iterations: the iterated EKF), :func:`extended_kalman_filter`,
   :func:`unscented_filter` (the UKF of :mod:`helpers.unscented` run on a model);
   :func:`grid_filter`, the point-mass solution of the Bayesian filtering equations in
   one dimension (the exact reference for the others).
3. **Particle filter**: :func:`effective_sample_size`, :func:`resample` (multinomial,
   stratified, systematic, residual), the exact per-particle count variances
   :func:`resampling_count_variance`, :func:`particle_filter` (SIR, vectorized over
   particles, adaptive resampling, roughening, a documented recovery from all-zero
   weights).
4. **Smoothing**: :func:`rts_smoother` and the batch least-squares trajectory estimate
   :func:`batch_smoother` that it equals.
5. **Parameter estimation**: the prediction-error decomposition
   :func:`innovation_log_likelihood` / :func:`kf_log_likelihood`, the exact stacked
   Gaussian likelihood :func:`batch_log_likelihood` (equal to it), :func:`ml_estimate`,
   the Fisher information and Cramer-Rao bound :func:`fisher_information`.
6. **Observers** (the gains of pole placement are chapter 2's :func:`helpers.state_space.observer_gain`):
   :func:`luenberger_observer`, :func:`kalman_observer_gain` (the steady-state Kalman
   filter as an observer), :func:`observer_error_covariance`.

Time convention
---------------
The prior ``N(x0, P0)`` describes ``x_0``; measurements ``ys[j]`` are ``y_k`` at
``k = j + 1 = 1..N``; every filter step predicts with ``f(., k)`` and then updates (as
Simon's Example 15.1 and filterpy).  :func:`helpers.kalman.kalman_filter` instead updates
first; the linear tests pass it the predicted prior ``(A x0, A P0 A^T + Q)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.linalg
import scipy.optimize

from . import kalman as km
from . import numdiff
from . import unscented as ut
from .validation import check_instance
from .validation import (COVARIANCE_HINT, as_array, as_matrix, as_vector, check_covariance, check_int, check_scalar,
                         cholesky)

RESAMPLING_METHODS = ("multinomial", "stratified", "systematic", "residual")
MEASUREMENTS = ("range-bearing", "bearing-only")

# ----------------------------------------------------------------------------------------
# Models
# ----------------------------------------------------------------------------------------


def wrap_angle(a):
    """Angles mapped to ``[-pi, pi]`` (``a - 2 pi round(a / 2 pi)``; ``+-pi`` both possible)."""
    a = as_array("a", a)
    return a - (2 * np.pi) * np.round(a / (2 * np.pi))     # 6x faster than the modulo form here


def _chol(name, M):
    return cholesky(name, M, hint=COVARIANCE_HINT)


def _psd_factor(M):
    """``S`` (``n x r``, ``r = rank M``) with ``S S^T = M`` for a symmetric PSD ``M`` (singular allowed).

    Only the ``r`` nonzero directions are kept, so sampling ``S z`` draws ``r`` normals, not ``n``.
    """
    eig, V = np.linalg.eigh(M)
    keep = eig > 1e-12 * max(float(eig.max()), 0.0)
    return V[:, keep] * np.sqrt(eig[keep])


@dataclass(frozen=True, eq=False)
class StateSpaceModel:
    """``x_k = f(x_{k-1}, k) + w_k``, ``y_k = h(x_k) + v_k``, ``w ~ N(0, Q)``, ``v ~ N(0, R)``.

    Attributes
    ----------
    f : callable ``f(X, k) -> (n, N)``, the mean of ``x_k`` for the columns ``X`` of
        ``x_{k-1}`` (shape ``(n, N)``); ``k = 1, 2, ...``.
    F : callable ``F(x, k) -> (n, n)``, the Jacobian of ``f`` at one point ``x``.
    h : callable ``h(X) -> (m, N)``; ``H(x) -> (m, n)`` its Jacobian at one point.
    Q, R : process and measurement noise covariances (``Q`` may be singular).
    x0, P0 : the prior ``N(x0, P0)`` of ``x_0``.
    residual : callable ``residual(Y, Yhat) -> (m, N)`` or ``None`` (plain difference);
        wraps bearing differences to ``[-pi, pi)``.
    name : a label.
    """

    f: Callable
    F: Callable
    h: Callable
    H: Callable
    Q: np.ndarray
    R: np.ndarray
    x0: np.ndarray
    P0: np.ndarray
    residual: Callable | None = None
    name: str = ""
    _LQ: np.ndarray = field(init=False, repr=False, compare=False)
    _LR: np.ndarray = field(init=False, repr=False, compare=False)
    _LRinv: np.ndarray = field(init=False, repr=False, compare=False)
    _L0: np.ndarray = field(init=False, repr=False, compare=False)
    _logdet_R: float = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        x0 = as_vector("x0", self.x0)
        n = x0.size
        P0 = check_covariance("P0", self.P0, n, strict=False)
        Q = check_covariance("Q", self.Q, n, strict=False)
        R = check_covariance("R", self.R, strict=True)
        for name in ("f", "F", "h", "H"):
            if not callable(getattr(self, name)):
                raise ValueError(f"{name}: must be callable")
        LR = _chol("R", R)
        set_ = object.__setattr__
        set_(self, "x0", x0)
        set_(self, "P0", P0)
        set_(self, "Q", Q)
        set_(self, "R", R)
        set_(self, "_LQ", _psd_factor(Q))
        set_(self, "_LR", LR)
        set_(self, "_LRinv", scipy.linalg.solve_triangular(LR, np.eye(LR.shape[0]), lower=True))
        set_(self, "_L0", _psd_factor(P0))
        set_(self, "_logdet_R", 2.0 * float(np.sum(np.log(np.diag(LR)))))

    @property
    def n(self) -> int:
        return self.x0.size

    @property
    def m(self) -> int:
        return self.R.shape[0]

    def diff(self, Y, Yhat) -> np.ndarray:
        """``Y - Yhat`` through :attr:`residual` (angle wrapping) when the model has one."""
        return self.residual(Y, Yhat) if self.residual is not None else Y - Yhat

    def log_likelihood(self, y, X) -> np.ndarray:
        """``log N(y; h(x_i), R)`` for each column ``x_i`` of ``X`` (shape ``(N,)``)."""
        r = self.diff(np.asarray(y, dtype=float).reshape(-1, 1), self.h(X))
        z = self._LRinv @ r            # (a small matrix product: faster than a triangular solve per call)
        return -0.5 * np.einsum("ij,ij->j", z, z) - 0.5 * (self.m * math.log(2 * math.pi) + self._logdet_R)


def _jacobian(name, J, shape):
    J = np.asarray(J, dtype=float)
    if J.shape != shape:
        raise ValueError(f"{name}: Jacobian must have shape {shape}, got {J.shape}")
    if not np.all(np.isfinite(J)):
        raise ValueError(f"{name}: Jacobian must be finite (contains NaN or inf)")
    return J


def _point(name, value, size):
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.size != size:
        raise ValueError(f"{name}: must return {size} values, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: returned NaN or inf")
    return v


def jacobian_errors(model: StateSpaceModel, x, k: int = 1) -> tuple[float, float]:
    """Largest relative error of the analytic ``F(x, k)`` and ``H(x)`` against central differences.

    The reference is :func:`helpers.numdiff.jacobian` (step ``eps**(1/3)``, truncation
    ``O(h^2)``), so agreement to about 1e-8 relative shows the analytic Jacobian is right.
    """
    x = as_vector("x", x, size=_check_model(model).n)
    F = _jacobian("F", model.F(x, k), (model.n, model.n))
    H = _jacobian("H", model.H(x), (model.m, model.n))
    Fn = numdiff.jacobian(lambda z: model.f(z[:, None], k)[:, 0], x)
    Hn = numdiff.jacobian(lambda z: model.h(z[:, None])[:, 0], x)
    rel = lambda a, b: float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1.0))  # noqa: E731
    return rel(F, Fn), rel(H, Hn)


def linear_model(A, C, Q, R, x0, P0, *, name: str = "linear-Gaussian") -> StateSpaceModel:
    """``x_k = A x_{k-1} + w``, ``y_k = C x_k + v`` as a :class:`StateSpaceModel`."""
    A = as_matrix("A", A, square=True)
    n = A.shape[0]
    C = as_matrix("C", C, shape=(None, n))
    return StateSpaceModel(f=lambda X, k: A @ X, F=lambda x, k: A, h=lambda X: C @ X, H=lambda x: C,
                           Q=Q, R=R, x0=x0, P0=P0, name=name)


def simulate_model(model: StateSpaceModel, N: int, rng, *, x_start=None):
    """Simulate ``N`` steps of ``model``.

    Returns
    -------
    xs : (N, n), the true states ``x_1..x_N``
    ys : (N, m), the measurements ``y_1..y_N``
    x_start : (n,), the true ``x_0`` (drawn from the prior ``N(x0, P0)`` unless given)
    """
    N = check_int("N", N, low=1)
    n, m = model.n, model.m
    if x_start is None:
        x = model.x0 + model._L0 @ rng.standard_normal(model._L0.shape[1])
    else:
        x = as_vector("x_start", x_start, size=n)
    x_start = x.copy()
    W = rng.standard_normal((N, model._LQ.shape[1])) @ model._LQ.T
    V = rng.standard_normal((N, m)) @ model._LR.T
    xs = np.empty((N, n))
    for j in range(N):
        x = _point("f", model.f(x[:, None], j + 1), n) + W[j]
        xs[j] = x
    ys = model.h(xs.T).T + V
    if not np.all(np.isfinite(ys)):
        raise ValueError("h: returned NaN or inf on the simulated states")
    return xs, ys, x_start


# --- constant-velocity target, range-bearing or bearing-only sensors --------------------


def _cv_matrices(dt, q):
    """The planar constant-velocity model from :func:`helpers.kalman.constant_velocity_model` per axis.

    State ``[p_x, p_y, v_x, v_y]`` (positions first): ``A = A_1 (x) I_2``,
    ``Q = G_1 q G_1^T (x) I_2`` with ``G_1 = [dt^2/2, dt]^T`` (a random acceleration of
    variance ``q`` per step and axis, rank 2).
    """
    cv = km.constant_velocity_model(dt, q, 1.0)
    return np.kron(cv["A"], np.eye(2)), np.kron(cv["G"] @ cv["Q"] @ cv["G"].T, np.eye(2))


def tracking_model(measurement: str = "range-bearing", *, sigma_r: float = 2.0, sigma_b_deg: float = 2.0,
                   q: float = 1.0, dt: float = 1.0, x0=(400.0, 100.0, -5.0, 5.0), P0=None,
                   sensors=((0.0, 0.0), (400.0, 0.0))) -> StateSpaceModel:
    """A constant-velocity target in the plane, seen by range-bearing or bearing-only sensors.

    State ``x = [p_x, p_y, v_x, v_y]`` (m, m/s); ``A = [[I, dt I], [0, I]]``; a random
    acceleration of variance ``q`` (m^2/s^4) per step and axis, ``Q = q G G^T (x) I`` with
    ``G = [dt^2/2, dt]^T`` (the model of chapter 10, :func:`helpers.kalman.constant_velocity_model`).

    * ``"range-bearing"``: one sensor at ``sensors[0]`` measures
      ``[|p - s|, atan2(p_y - s_y, p_x - s_x)]`` with ``R = diag(sigma_r^2, sigma_b^2)``.
    * ``"bearing-only"``: two sensors measure a bearing each, ``R = sigma_b^2 I``
      (triangulation; one fixed sensor alone could not see the range).

    Bearing residuals are wrapped to ``[-pi, pi]``.  ``P0`` defaults to
    ``diag(80^2, 80^2, 3^2, 3^2)`` (a vague first fix: 80 m at 400 m range).  The default track (from (400, 100) m at (-5, 5) m/s)
    keeps every bearing well inside ``(-pi, pi)`` for 60 steps.
    """
    if measurement not in MEASUREMENTS:
        raise ValueError(f"measurement: must be one of {MEASUREMENTS}, got {measurement!r}")
    sigma_r = check_scalar("sigma_r", sigma_r, low=0.0, low_open=True)
    sigma_b = math.radians(check_scalar("sigma_b_deg", sigma_b_deg, low=0.0, low_open=True))
    q = check_scalar("q", q, low=0.0)
    dt = check_scalar("dt", dt, low=0.0, low_open=True)
    S = as_matrix("sensors", sensors, shape=(None, 2))
    A, Q = _cv_matrices(dt, q)
    P0 = np.diag([80.0**2, 80.0**2, 3.0**2, 3.0**2]) if P0 is None else P0

    if measurement == "range-bearing":
        s = S[0]

        def h(X):
            dx, dy = X[0] - s[0], X[1] - s[1]
            out = np.empty((2, dx.size))
            np.sqrt(dx * dx + dy * dy, out=out[0])
            np.arctan2(dy, dx, out=out[1])
            return out

        def H(x):
            dx, dy = x[0] - s[0], x[1] - s[1]
            r2 = dx * dx + dy * dy
            r = math.sqrt(r2)
            return np.array([[dx / r, dy / r, 0.0, 0.0], [-dy / r2, dx / r2, 0.0, 0.0]])

        R = np.diag([sigma_r**2, sigma_b**2])

        def residual(Y, Yhat):
            d = np.array(Y - Yhat, dtype=float, ndmin=2)
            d[1] = wrap_angle(d[1])
            return d
    else:
        if S.shape[0] < 2:
            raise ValueError("sensors: bearing-only tracking needs two sensors (one sees no range)")
        S2 = S[:2]

        def h(X):
            return np.arctan2(X[1][None, :] - S2[:, 1:2], X[0][None, :] - S2[:, 0:1])

        def H(x):
            dx, dy = x[0] - S2[:, 0], x[1] - S2[:, 1]
            r2 = dx * dx + dy * dy
            J = np.zeros((2, 4))
            J[:, 0], J[:, 1] = -dy / r2, dx / r2
            return J

        R = sigma_b**2 * np.eye(2)

        def residual(Y, Yhat):
            return wrap_angle(Y - Yhat)

    return StateSpaceModel(f=lambda X, k: A @ X, F=lambda x, k: A, h=h, H=H, Q=Q, R=R, x0=x0, P0=P0,
                           residual=residual, name=f"constant velocity, {measurement}")


def measurement_positions(model: StateSpaceModel, ys, measurement: str, sensors=((0.0, 0.0), (400.0, 0.0))):
    """The positions the measurements point to: polar-to-Cartesian or the two-bearing intersection.

    For plotting only.  Bearing pairs that are (nearly) parallel have no intersection and give NaN.
    """
    _check_model(model)
    ys = as_array("ys", ys)
    S = as_array("sensors", sensors)
    if measurement == "range-bearing":
        return np.column_stack([S[0, 0] + ys[:, 0] * np.cos(ys[:, 1]), S[0, 1] + ys[:, 0] * np.sin(ys[:, 1])])
    c1, s1, c2, s2 = np.cos(ys[:, 0]), np.sin(ys[:, 0]), np.cos(ys[:, 1]), np.sin(ys[:, 1])
    det = -c1 * s2 + s1 * c2
    d = S[1] - S[0]
    ok = np.abs(det) > 1e-3
    t = np.where(ok, (-d[0] * s2 + d[1] * c2) / np.where(ok, det, 1.0), np.nan)
    return np.column_stack([S[0, 0] + t * c1, S[0, 1] + t * s1])


# --- the univariate nonstationary growth model --------------------------------------------


def growth_model(Q: float = 1.0, R: float = 1.0, x0: float = 0.1, P0: float = 2.0) -> StateSpaceModel:
    """The univariate nonstationary growth model (Gordon, Salmond & Smith 1993).

    ``x_k = x_{k-1}/2 + 25 x_{k-1}/(1 + x_{k-1}^2) + 8 cos(1.2 (k-1)) + w_k``,
    ``y_k = x_k^2 / 20 + v_k``.  The defaults ``Q = R = 1``, ``x_0 = 0.1``, ``P0 = 2`` are
    Simon's Example 15.1 (Gordon et al. use ``Q = 10``).  ``y`` depends on ``x^2``: the
    sign of ``x`` is not measured and the posterior is often bimodal, which no Gaussian
    filter can represent.  (Written with ``cos(1.2 k)`` the same model counts time from 0.)
    """
    Q = check_scalar("Q", Q, low=0.0, low_open=True)
    R = check_scalar("R", R, low=0.0, low_open=True)
    x0 = check_scalar("x0", x0)
    P0 = check_scalar("P0", P0, low=0.0)

    def f(X, k):
        return 0.5 * X + 25.0 * X / (1.0 + X * X) + 8.0 * math.cos(1.2 * (k - 1))

    def F(x, k):
        x2 = x[0] * x[0]
        return np.array([[0.5 + 25.0 * (1.0 - x2) / (1.0 + x2) ** 2]])

    return StateSpaceModel(f=f, F=F, h=lambda X: X * X / 20.0, H=lambda x: np.array([[x[0] / 10.0]]),
                           Q=[[Q]], R=[[R]], x0=[x0], P0=[[P0]], name="nonstationary growth")


# --- joint state-parameter estimation: a first-order plant with unknown a, b --------------


def augmented_first_order_model(us, *, q: float = 0.01, r: float = 0.04, q_theta: float = 0.0,
                                x0=(0.0, 0.5, 0.0), P0=(1.0, 0.25, 1.0), a=None, b=None) -> StateSpaceModel:
    """The plant ``x_k = a x_{k-1} + b u_{k-1} + w_k``, ``y_k = x_k + v_k`` with unknown ``a, b``.

    Joint estimation by state augmentation (Simon 2006, Sec. 13.4; Sarkka 2013, Ch. 12):
    ``z = [x, a, b]``, ``f(z, k) = [a x + b u_{k-1}, a, b]`` (the parameters follow a random
    walk of variance ``q_theta`` per step, 0 for constants), ``F = [[a, x, u],[0,1,0],[0,0,1]]``,
    ``h(z) = x``.  The product ``a x`` makes the augmented model nonlinear although the plant
    is linear.  ``P0`` holds the prior variances of ``x, a, b``.

    With ``a`` and ``b`` given (floats) the same builder returns the *known-parameter* plant
    (state ``x`` only) used to simulate the data.
    """
    us = as_vector("us", us)
    q = check_scalar("q", q, low=0.0)
    r = check_scalar("r", r, low=0.0, low_open=True)
    q_theta = check_scalar("q_theta", q_theta, low=0.0)

    def u_at(k):
        return us[min(k - 1, us.size - 1)]

    if a is not None or b is not None:
        a = check_scalar("a", a)
        b = check_scalar("b", b)
        return StateSpaceModel(f=lambda X, k: a * X + b * u_at(k), F=lambda x, k: np.array([[a]]),
                               h=lambda X: X, H=lambda x: np.eye(1), Q=[[q]], R=[[r]], x0=[x0[0]],
                               P0=[[P0[0]]], name="first-order plant")

    def f(Z, k):
        u = u_at(k)
        return np.vstack([Z[1] * Z[0] + Z[2] * u, Z[1], Z[2]])

    def F(z, k):
        return np.array([[z[1], z[0], u_at(k)], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])

    return StateSpaceModel(f=f, F=F, h=lambda Z: Z[:1], H=lambda z: np.array([[1.0, 0.0, 0.0]]),
                           Q=np.diag([q, q_theta, q_theta]), R=[[r]], x0=x0, P0=np.diag(P0),
                           name="first-order plant, augmented with (a, b)")


# ----------------------------------------------------------------------------------------
# Gaussian filters: EKF, iterated EKF, UKF on a model
# ----------------------------------------------------------------------------------------


def ekf_predict(x, P, fx, Fx, Q):
    """EKF time update: ``x^- = f(x)``, ``P^- = F P F^T + Q`` with ``F = df/dx`` at ``x``.

    (Simon 2006, Sec. 13.2.3; Sarkka 2013, Sec. 5.2.)  ``fx(x) -> (n,)`` and
    ``Fx(x) -> (n, n)`` act on one point.  The covariance propagation is
    :func:`helpers.kalman.kf_predict` with ``A = F``.
    """
    x = as_vector("x", x)
    n = x.size
    F = _jacobian("F", Fx(x), (n, n))
    x_prior = _point("f", fx(x), n)
    _, P_prior = km.kf_predict(x, P, F, Q)
    return x_prior, P_prior


def ekf_update(x_prior, P_prior, y, hx, Hx, R, *, residual=None, iterations: int = 1,
               tol: float = 0.0) -> km.KFUpdate:
    """EKF measurement update; with ``iterations > 1`` the iterated EKF (Gauss-Newton).

    Iterate ``x_{i+1} = x^- + K_i (y - h(x_i) - H_i (x^- - x_i))``,
    ``K_i = P^- H_i^T (H_i P^- H_i^T + R)^-1`` from ``x_0 = x^-`` (Simon 2006,
    Sec. 13.3.1; Bell & Cathey 1993); one iteration is the EKF.  Each iteration **is**
    the Kalman update :func:`helpers.kalman.kf_update` (Joseph form) of the linearized
    measurement ``y_eff = H_i x_i + (y - h(x_i))``, since then ``y_eff - H_i x^-`` is the
    bracket above.  ``P`` is the Joseph covariance with the last ``H_i``.

    Parameters
    ----------
    hx : callable ``hx(x) -> (m,)``; Hx : callable ``Hx(x) -> (m, n)``
    residual : callable ``residual(y, yhat) -> (m,)``, optional (angle wrapping)
    iterations : int >= 1
    tol : stop early when ``|x_{i+1} - x_i| <= tol (1 + |x_i|)``
    """
    x_prior = as_vector("x_prior", x_prior)
    n = x_prior.size
    y = as_vector("y", y)
    iterations = check_int("iterations", iterations, low=1)
    tol = check_scalar("tol", tol, low=0.0)
    xi = x_prior
    for _ in range(iterations):
        H = _jacobian("H", Hx(xi), (y.size, n))
        yhat = _point("h", hx(xi), y.size)
        nu = np.asarray(residual(y, yhat), dtype=float) if residual is not None else y - yhat
        upd = km.kf_update(x_prior, P_prior, H @ xi + nu, H, R, form="joseph")
        step = float(np.max(np.abs(upd.x - xi)))
        xi = upd.x
        if step <= tol * (1.0 + float(np.max(np.abs(xi)))):
            break
    return upd


@dataclass(frozen=True)
class GaussianFilterResult:
    """Arrays of a Gaussian (EKF, IEKF, UKF) filter run over ``N`` steps ``k = 1..N``."""

    method: str
    x: np.ndarray          #: (N, n) posterior means
    P: np.ndarray          #: (N, n, n) posterior covariances
    x_prior: np.ndarray    #: (N, n) predicted means
    P_prior: np.ndarray    #: (N, n, n)
    innovation: np.ndarray  #: (N, m) ``y_k - h(x^-_k)`` (wrapped)
    S: np.ndarray          #: (N, m, m) innovation covariances
    F: np.ndarray | None = None  #: (N, n, n) Jacobians ``df/dx`` at ``x_{k-1}`` (EKF only)


def _check_model(model) -> StateSpaceModel:
    check_instance("model", model, StateSpaceModel, "a StateSpaceModel (helpers.nonlinear_estimation)")
    return model


def _measurements(ys, m):
    ys = np.asarray(ys, dtype=float)
    if ys.ndim == 1 and m == 1:
        ys = ys[:, None]
    return as_matrix("ys", ys, shape=(None, m))


def extended_kalman_filter(model: StateSpaceModel, ys, *, iterations: int = 1, tol: float = 0.0,
                           x0=None, P0=None) -> GaussianFilterResult:
    """Run the EKF (``iterations = 1``) or the iterated EKF over ``ys`` (Simon 2006, 13.2-13.3).

    Inputs are validated once; the loop then uses the Kalman update of
    :mod:`helpers.kalman` on the linearized measurement (see :func:`ekf_update`) and checks
    the shape of every Jacobian it gets; a NaN or inf anywhere (a model or Jacobian that
    returned one) is reported with the first step where it appeared.  ``x0, P0`` override
    the model's prior.
    """
    n, m = _check_model(model).n, model.m
    ys = _measurements(ys, m)
    iterations = check_int("iterations", iterations, low=1)
    tol = check_scalar("tol", tol, low=0.0)
    x = model.x0 if x0 is None else as_vector("x0", x0, size=n)
    P = model.P0 if P0 is None else check_covariance("P0", P0, n, strict=False)
    N = ys.shape[0]
    Q, R, I = model.Q, model.R, np.eye(n)
    xs, Ps, xps, Pps = np.empty((N, n)), np.empty((N, n, n)), np.empty((N, n)), np.empty((N, n, n))
    nus, Ss, Fs = np.empty((N, m)), np.empty((N, m, m)), np.empty((N, n, n))
    shape_F, shape_H = (n, n), (m, n)
    update = km._update                      # the Kalman measurement update on validated arrays
    for j in range(N):
        k = j + 1
        F = np.asarray(model.F(x, k), dtype=float)
        if F.shape != shape_F:
            _jacobian("F", F, shape_F)
        xp = np.asarray(model.f(x[:, None], k), dtype=float).reshape(n)
        Pp = F @ P @ F.T + Q
        Pp = (Pp + Pp.T) * 0.5
        xi = xp
        for it in range(iterations):
            H = np.asarray(model.H(xi), dtype=float)
            if H.shape != shape_H:
                _jacobian("H", H, shape_H)
            hx = np.asarray(model.h(xi[:, None]), dtype=float).reshape(m, 1)
            nu = model.diff(ys[j][:, None], hx)[:, 0]
            upd = update(xp, Pp, H @ xi + nu, H, R, "joseph", I)
            if it == 0:
                nus[j] = upd.innovation
            if iterations > 1:
                step = float(np.max(np.abs(upd.x - xi)))
                xi = upd.x
                if step <= tol * (1.0 + float(np.max(np.abs(xi)))):
                    break
        x, P = upd.x, upd.P
        xs[j], Ps[j], xps[j], Pps[j], Ss[j], Fs[j] = x, P, xp, Pp, upd.S, F
    first = []
    for order, (name, arr) in enumerate((("f", xps), ("F", Fs), ("h or H", nus), ("P", Ps))):
        bad = ~np.isfinite(arr.reshape(N, -1)).all(axis=1)
        if bad.any():
            first.append((int(np.argmax(bad)), order, name))
    if first:
        step, _, name = min(first)
        raise ValueError(f"{name}: the model returned NaN or inf at step k={step + 1}")
    name = "EKF" if iterations == 1 else f"IEKF ({iterations} iterations)"
    return GaussianFilterResult(name, xs, Ps, xps, Pps, nus, Ss, Fs)


def unscented_filter(model: StateSpaceModel, ys, *, alpha: float = 1.0, beta: float = 2.0,
                     kappa: float = 0.0, x0=None, P0=None) -> GaussianFilterResult:
    """The additive-noise UKF :func:`helpers.unscented.ukf_step_additive` run on a model.

    Bearings: the predicted measurements of the sigma points are unwrapped to within
    ``pi`` of the measurement (``y + residual(h(X), y)``), so ``y - y_hat`` never jumps
    by ``2 pi`` at the branch cut of ``atan2``.  Defaults ``alpha = 1, beta = 2, kappa = 0``
    (``alpha = 1e-3`` gives a large negative ``w0c`` that can make ``P_yy`` indefinite,
    see :func:`helpers.unscented.ukf_step_additive`).
    """
    n, m = _check_model(model).n, model.m
    ys = _measurements(ys, m)
    x = model.x0 if x0 is None else as_vector("x0", x0, size=n)
    P = model.P0 if P0 is None else check_covariance("P0", P0, n, strict=False)
    N = ys.shape[0]
    xs, Ps = np.empty((N, n)), np.empty((N, n, n))
    xps, Pps = np.empty((N, n)), np.empty((N, n, n))
    nus, Ss = np.empty((N, m)), np.empty((N, m, m))
    for j in range(N):
        k = j + 1
        y = ys[j]
        fx = lambda X, k=k: model.f(X, k)  # noqa: E731
        if model.residual is None:
            hx = model.h
        else:
            hx = lambda X, y=y: y[:, None] + model.residual(model.h(X), y[:, None])  # noqa: E731
        s = ut.ukf_step_additive(x, P, y, fx, hx, model.Q, model.R, alpha, beta, kappa)
        x, P = s.x, s.P
        xs[j], Ps[j], xps[j], Pps[j], nus[j], Ss[j] = x, P, s.x_prior, s.P_prior, y - s.y_hat, s.Pyy
    return GaussianFilterResult("UKF", xs, Ps, xps, Pps, nus, Ss)


# ----------------------------------------------------------------------------------------
# The Bayesian filtering equations on a grid (one dimension): the exact reference
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class GridFilterResult:
    """Point-mass filter densities on a fixed grid, ``k = 1..N``."""

    grid: np.ndarray       #: (G,) grid points
    prior: np.ndarray      #: (N, G) predicted densities p(x_k | y_1:k-1)
    posterior: np.ndarray  #: (N, G) filtering densities p(x_k | y_1:k)
    mean: np.ndarray       #: (N,) posterior means (the MMSE estimates)
    var: np.ndarray        #: (N,) posterior variances
    log_likelihood: float  #: log p(y_1:N) on the grid


def _grid_predict_dense(p, grid, fj, q, dx):
    """``p^-(x_i) = sum_j N(x_i; f(x_j), q) p(x_j) dx``: the Chapman-Kolmogorov sum, O(G^2)."""
    T = np.exp(-0.5 * (grid[:, None] - fj[None, :]) ** 2 / q) / math.sqrt(2 * math.pi * q)
    return T @ p * dx


def _grid_predict_fast(p, grid, fj, q, dx):
    """The same sum in O(G K): deposit each cell's mass at ``f(x_j)`` (linear "cloud in cell"
    weights on the two neighbouring grid points), then convolve with the sampled Gaussian
    ``N(0, q)`` truncated at 8 standard deviations.  Differs from the dense sum by
    ``O(dx^2)`` (the deposit keeps mass and mean exactly)."""
    G = grid.size
    pos = (fj - grid[0]) / dx
    i0 = np.floor(pos).astype(np.intp)
    frac = pos - i0
    mass = p * dx
    inside0 = (i0 >= 0) & (i0 < G)
    inside1 = (i0 + 1 >= 0) & (i0 + 1 < G)
    dep = np.bincount(i0[inside0], weights=(mass * (1 - frac))[inside0], minlength=G)
    dep += np.bincount(i0[inside1] + 1, weights=(mass * frac)[inside1], minlength=G)
    half = int(math.ceil(8.0 * math.sqrt(q) / dx))
    half = min(half, G - 1)
    kern = np.exp(-0.5 * (np.arange(-half, half + 1) * dx) ** 2 / q) / math.sqrt(2 * math.pi * q)
    return np.convolve(dep, kern, mode="same")


def grid_filter(model: StateSpaceModel, ys, grid, *, dense: bool = False) -> GridFilterResult:
    """The Bayesian filtering equations (Sarkka 2013, Sec. 4.2) on a grid, for a scalar state.

    Prediction (Chapman-Kolmogorov): ``p^-(x_i) = sum_j N(x_i; f(x_j, k), Q) p(x_j) dx``;
    update (Bayes): ``p(x_i) ∝ N(y; h(x_i), R) p^-(x_i)``.  With a grid wide and fine
    enough it is the exact filter (point-mass filter, Bucy & Senne 1971; Kitagawa 1987),
    against which the EKF, UKF and particle filter are judged.  Probability mass that the
    prediction moves off the grid is lost (the density is renormalized).

    ``dense=True`` evaluates the prediction sum as a ``G x G`` matrix; the default deposits
    and convolves (:func:`_grid_predict_fast`, ``O(dx^2)`` from it, 50-100x faster).

    Parameters
    ----------
    grid : array_like, shape (G,), equally spaced, increasing
    """
    if _check_model(model).n != 1:
        raise ValueError(f"model: the grid filter needs a scalar state, got n = {model.n}")
    grid = as_vector("grid", grid)
    if grid.size < 3:
        raise ValueError(f"grid: needs at least 3 points, got {grid.size}")
    dx = np.diff(grid)
    if np.any(dx <= 0) or np.max(np.abs(dx - dx[0])) > 1e-9 * max(1.0, abs(dx[0])):
        raise ValueError("grid: must be equally spaced and increasing")
    dx = float(dx[0])
    ys = _measurements(ys, model.m)
    N, G = ys.shape[0], grid.size
    q = float(model.Q[0, 0])
    if q <= 0:
        raise ValueError("Q: must be > 0 for the grid filter (the transition density is a Gaussian)")
    predict = _grid_predict_dense if dense else _grid_predict_fast
    X = grid[None, :]
    if model.P0[0, 0] > 0:
        p = np.exp(-0.5 * (grid - model.x0[0]) ** 2 / model.P0[0, 0])
    else:
        p = np.zeros(G)
        p[np.argmin(np.abs(grid - model.x0[0]))] = 1.0
    p = p / (p.sum() * dx)
    prior, post = np.empty((N, G)), np.empty((N, G))
    loglik = 0.0
    for j in range(N):
        fj = np.asarray(model.f(X, j + 1), dtype=float)[0]
        pp = np.maximum(predict(p, grid, fj, q, dx), 0.0)
        total = float(pp.sum() * dx)
        if not total > 0:
            raise ValueError(f"grid: the prediction at step k={j + 1} left the grid entirely; widen the grid")
        pp = pp / total
        ll = model.log_likelihood(ys[j], X)
        c = float(ll.max())
        w = pp * np.exp(ll - c)
        s = float(w.sum() * dx)
        if not s > 0:
            raise ValueError(f"grid: the measurement at step k={j + 1} has zero likelihood on the whole grid; "
                             "widen the grid")
        loglik += c + math.log(s)
        p = w / s
        prior[j], post[j] = pp, p
    mean = post @ grid * dx
    var = post @ grid**2 * dx - mean**2
    return GridFilterResult(grid, prior, post, mean, np.maximum(var, 0.0), loglik)


# ----------------------------------------------------------------------------------------
# Particle filter: weights, effective sample size, resampling
# ----------------------------------------------------------------------------------------


def _normalized_weights(name, w):
    w = as_array(name, w)
    if w.ndim != 1 or w.size == 0:
        raise ValueError(f"{name}: must be a non-empty 1-D array of weights, got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError(f"{name}: weights must be finite (contains NaN or inf)")
    if np.any(w < 0):
        raise ValueError(f"{name}: weights must be >= 0, got min {float(w.min()):.3g}")
    s = float(w.sum())
    if not s > 0:
        raise ValueError(f"{name}: weights are all zero; there is nothing to resample "
                         "(see particle_filter(on_degenerate=...))")
    return w / s


def effective_sample_size(w) -> float:
    """``N_eff = 1 / sum_i w_i^2`` of the normalized weights (Kong, Liu & Wong 1994;
    Sarkka 2013, Ch. 7): ``N`` for equal weights, 1 when one particle has all the weight."""
    w = _normalized_weights("w", w)
    return float(1.0 / (w @ w))


def _cumsum1(w):
    c = np.cumsum(w)
    c[-1] = 1.0                       # exactly one: no uniform can fall past the last particle
    return c


def _resample(w, method, rng):
    """Indices on normalized ``w``; uniforms drawn exactly as filterpy.monte_carlo draws them.

    Stratified and systematic positions are sorted, so instead of a binary search per
    position the cumulative count ``K_i = #{positions < c_i}`` is computed in closed form
    (systematic: ``ceil(N c_i - u)``; stratified: ``floor(N c_i) + [u_f < N c_i - f]``,
    ``f = floor(N c_i)``) and the indices are ``repeat(arange(N), diff(K))``: the same
    indices as ``searchsorted(c, positions, side="right")``, in O(N).
    """
    N = w.size
    if method == "multinomial":
        return np.searchsorted(_cumsum1(w), rng.random(N), side="right")
    if method in ("stratified", "systematic"):
        t = N * _cumsum1(w)
        t[-1] = N
        if method == "systematic":
            K = np.clip(np.ceil(t - rng.random()), 0, N)
        else:
            u = rng.random(N)
            f = np.minimum(np.floor(t), N - 1).astype(np.intp)
            K = f + (u[f] < t - f)
            K[-1] = N
        counts = np.diff(np.concatenate([[0], K.astype(np.intp)]))
        return np.repeat(np.arange(N), counts)
    # residual: floor(N w) deterministic copies, the remaining draws multinomial on N w - floor(N w)
    Nw = N * w
    copies = np.floor(Nw).astype(np.intp)
    idx = np.repeat(np.arange(N), copies)
    rest = N - idx.size
    if rest > 0:
        res = Nw - copies
        c = np.cumsum(res) / res.sum()
        c[-1] = 1.0
        idx = np.concatenate([idx, np.searchsorted(c, rng.random(rest), side="right")])
    return idx


def _gather(X, idx):
    """``X[:, idx]`` row by row (4x faster than 2-D fancy indexing for ``n << N``)."""
    out = np.empty((X.shape[0], idx.size))
    for i in range(X.shape[0]):
        np.take(X[i], idx, out=out[i])
    return out


def resample(w, method: str = "systematic", rng=None) -> np.ndarray:
    """Indices of ``N`` particles drawn with probabilities ``w`` (each method unbiased).

    * ``"multinomial"``: ``N`` independent uniforms (``rng.random(N)``), inverse CDF.
    * ``"stratified"``: one uniform in each stratum ``[j/N, (j+1)/N)``.
    * ``"systematic"``: one uniform ``u``, points ``(u + j)/N``.
    * ``"residual"``: ``floor(N w_i)`` copies of particle ``i``, then ``N - sum floor``
      multinomial draws on the residual weights ``N w_i - floor(N w_i)``.

    ``E[count_i] = N w_i`` for all four (:func:`resampling_count_variance` gives the
    variances).  The uniforms are drawn as in ``filterpy.monte_carlo`` (same number, same
    order), so with the same uniforms the indices agree, except that filterpy's residual
    resampling normalizes ``w - floor(N w)`` instead of ``N w - floor(N w)``
    (rlabbe/filterpy issue #290): it agrees only when every ``N w_i < 1``.

    Parameters
    ----------
    w : array_like, shape (N,), weights >= 0, not all zero (normalized here)
    method : one of :data:`RESAMPLING_METHODS`
    rng : numpy.random.Generator
    """
    if method not in RESAMPLING_METHODS:
        raise ValueError(f"method: must be one of {RESAMPLING_METHODS}, got {method!r}")
    if rng is None:
        raise ValueError("rng: a numpy.random.Generator is required (np.random.default_rng(seed))")
    return _resample(_normalized_weights("w", w), method, rng)


def resample_counts(w, method: str, rng) -> np.ndarray:
    """How many copies of each particle :func:`resample` makes (an integer array summing to N)."""
    idx = resample(w, method, rng)
    return np.bincount(idx, minlength=np.size(w))


def resampling_count_variance(w, method: str) -> np.ndarray:
    """Exact variance of each particle's copy count ``n_i`` (mean ``N w_i`` for all methods).

    * multinomial: ``N w (1 - w)``;
    * residual: ``(N - R) r (1 - r)`` with ``r_i = (N w_i - floor(N w_i)) / (N - R)``,
      ``R = sum floor(N w_i)``;
    * stratified: ``sum_j p_ij (1 - p_ij)`` with ``p_ij`` the fraction of stratum ``j``
      covered by particle ``i``'s interval of the CDF;
    * systematic: ``f (1 - f)`` with ``f = frac(N w_i)`` (the count is ``floor`` or
      ``ceil`` of ``N w_i``: the smallest variance any unbiased integer count can have).

    Hence per particle: systematic <= stratified <= multinomial and
    systematic <= residual <= multinomial (Douc, Cappe & Moulines 2005).
    """
    if method not in RESAMPLING_METHODS:
        raise ValueError(f"method: must be one of {RESAMPLING_METHODS}, got {method!r}")
    w = _normalized_weights("w", w)
    N = w.size
    Nw = N * w
    if method == "multinomial":
        return Nw * (1 - w)
    if method == "residual":
        fl = np.floor(Nw)
        rest = N - fl.sum()
        if rest < 0.5:
            return np.zeros(N)
        r = (Nw - fl) / rest
        return rest * r * (1 - r)
    if method == "systematic":
        f = Nw - np.floor(Nw)
        return f * (1 - f)
    c = N * np.concatenate([[0.0], np.cumsum(w)])
    c[-1] = N
    a, b = c[:-1], c[1:]
    same = np.floor(a) == np.floor(b)
    p1 = np.ceil(a) - a
    p2 = b - np.floor(b)
    full = np.floor(b) - np.ceil(a)
    sq = np.where(same, (b - a) ** 2, p1**2 + p2**2 + np.maximum(full, 0.0))
    return np.maximum(Nw - sq, 0.0)


# ----------------------------------------------------------------------------------------
# The SIR particle filter
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ParticleFilterResult:
    """A particle filter run over ``k = 1..N`` with ``n_particles`` particles."""

    method: str
    x: np.ndarray          #: (N, n) weighted posterior means
    P: np.ndarray          #: (N, n, n) weighted posterior covariances
    ess: np.ndarray        #: (N,) effective sample size after weighting (before resampling)
    resampled: np.ndarray  #: (N,) bool, whether step k resampled
    unique: np.ndarray     #: (N,) distinct particle values after the step (sample impoverishment)
    log_likelihood: float  #: estimate of log p(y_1:N): sum of log mean weights
    particles: np.ndarray  #: (n, n_particles) final particles
    weights: np.ndarray    #: (n_particles,) their normalized weights
    reinitialized: tuple = ()  #: steps at which all weights were zero and the filter restarted
    history: np.ndarray | None = None   #: (N, n, n_particles) weighted particles before resampling
    history_weights: np.ndarray | None = None  #: (N, n_particles)


def particle_filter(model: StateSpaceModel, ys, n_particles: int, rng, *, resampling: str = "systematic",
                    threshold: float = 0.5, roughening: float = 0.0, store: bool = False,
                    on_degenerate: str = "raise") -> ParticleFilterResult:
    """The SIR (bootstrap) particle filter, vectorized over particles.

    Per step ``k`` (Gordon, Salmond & Smith 1993; Sarkka 2013, Ch. 7; Simon 2006, 15.2):
    propagate every particle through the process model with its own noise draw (the
    proposal is the prior ``p(x_k | x_{k-1})``), multiply its weight by the likelihood
    ``N(y_k; h(x_k), R)`` (in logarithms, normalized with log-sum-exp), report the weighted
    mean and covariance, and resample with ``resampling`` when the effective sample size
    falls below ``threshold * n_particles`` (``threshold = 1``: every step; ``resampling =
    "none"``: never, i.e. sequential importance sampling, whose weights degenerate).

    ``roughening = K > 0`` adds ``N(0, (K E_i N^{-1/n})^2)`` jitter to component ``i`` after
    resampling, ``E_i`` the spread of the particles (Gordon et al. 1993; Simon 2006,
    15.3), against sample impoverishment.

    All-zero weights (every particle has zero likelihood, e.g. an impossible measurement)
    cannot be normalized.  ``on_degenerate="raise"`` raises ``ValueError`` naming the step;
    ``"reinitialize"`` redraws the particles from the model's prior ``N(x0, P0)``, weights
    them with the same measurement, records the step in ``reinitialized``, and raises only
    if that fails too.

    Parameters
    ----------
    n_particles : int >= 1
    rng : numpy.random.Generator
    resampling : one of :data:`RESAMPLING_METHODS` or ``"none"``
    threshold : float in (0, 1]
    store : keep every step's weighted particles (memory ``N n n_particles``)
    """
    n, m = _check_model(model).n, model.m
    ys = _measurements(ys, m)
    Np = check_int("n_particles", n_particles, low=1)
    if resampling not in RESAMPLING_METHODS + ("none",):
        raise ValueError(f"resampling: must be one of {RESAMPLING_METHODS + ('none',)}, got {resampling!r}")
    threshold = check_scalar("threshold", threshold, low=0.0, high=1.0, low_open=True)
    roughening = check_scalar("roughening", roughening, low=0.0)
    if on_degenerate not in ("raise", "reinitialize"):
        raise ValueError(f"on_degenerate: must be 'raise' or 'reinitialize', got {on_degenerate!r}")
    if rng is None:
        raise ValueError("rng: a numpy.random.Generator is required (np.random.default_rng(seed))")
    N = ys.shape[0]
    LQ = model._LQ
    noisy = bool(np.any(LQ))
    X = model.x0[:, None] + model._L0 @ rng.standard_normal((model._L0.shape[1], Np))
    logw = np.full(Np, -math.log(Np))
    xs, Ps = np.empty((N, n)), np.empty((N, n, n))
    ess, resampled, unique = np.empty(N), np.zeros(N, bool), np.empty(N, np.intp)
    hist = np.empty((N, n, Np)) if store else None
    hist_w = np.empty((N, Np)) if store else None
    loglik, restarts = 0.0, []
    jitter = roughening * Np ** (-1.0 / n)
    label = np.arange(Np)          # particles with equal labels are exact copies of each other
    for j in range(N):
        k = j + 1
        X = np.asarray(model.f(X, k), dtype=float)
        if noisy:
            X = X + LQ @ rng.standard_normal((LQ.shape[1], Np))
            label = np.arange(Np)
        ll = model.log_likelihood(ys[j], X)
        if np.isnan(ll).any() or np.isposinf(ll).any() or not np.isfinite(X).all():
            raise ValueError(f"model: the process or measurement model returned NaN or inf at step k={k}")
        lw = logw + ll
        c = float(lw.max())
        if not np.isfinite(c):
            if on_degenerate == "raise":
                raise ValueError(f"weights: all {Np} particle weights are zero at step k={k} (the measurement "
                                 f"y = {np.array2string(ys[j], precision=4)} has zero likelihood under every "
                                 "particle); use more particles, a larger R, or on_degenerate='reinitialize'")
            restarts.append(k)
            label = np.arange(Np)
            X = model.x0[:, None] + model._L0 @ rng.standard_normal((model._L0.shape[1], Np))
            lw = model.log_likelihood(ys[j], X) - math.log(Np)
            c = float(lw.max())
            if not np.isfinite(c):
                raise ValueError(f"weights: all particle weights are zero at step k={k} even after "
                                 "reinitializing from the prior N(x0, P0)")
        w = np.exp(lw - c)
        s = float(w.sum())
        w /= s
        loglik += c + math.log(s)
        mean = X @ w
        D = X - mean[:, None]
        xs[j], Ps[j] = mean, (D * w) @ D.T
        ess[j] = 1.0 / float(w @ w)
        if store:
            hist[j], hist_w[j] = X, w
        if resampling != "none" and ess[j] < threshold * Np:
            idx = _resample(w, resampling, rng)
            X = _gather(X, idx)
            label = label[idx]
            if jitter > 0:
                E = X.max(axis=1) - X.min(axis=1)
                X = X + (jitter * E)[:, None] * rng.standard_normal((n, Np))
                label = np.arange(Np)
            logw = np.full(Np, -math.log(Np))
            resampled[j] = True
        else:
            logw = lw - (c + math.log(s))
        unique[j] = np.count_nonzero(np.bincount(label, minlength=Np))
    w_final = np.exp(logw)
    w_final /= w_final.sum()
    name = f"PF ({Np} particles, {resampling})"
    return ParticleFilterResult(name, xs, Ps, ess, resampled, unique, loglik, X, w_final, tuple(restarts),
                                hist, hist_w)


def run_filter(method: str, model: StateSpaceModel, ys, *, rng=None, n_particles: int = 1000,
               resampling: str = "systematic", threshold: float = 0.5, iterations: int = 5):
    """One of ``"EKF"``, ``"IEKF"``, ``"UKF"``, ``"PF"`` on ``ys``; returns an object with ``x`` and ``P``."""
    if method == "EKF":
        return extended_kalman_filter(model, ys)
    if method == "IEKF":
        return extended_kalman_filter(model, ys, iterations=iterations, tol=1e-9)
    if method == "UKF":
        return unscented_filter(model, ys)
    if method == "PF":
        return particle_filter(model, ys, n_particles, rng, resampling=resampling, threshold=threshold)
    raise ValueError(f"method: must be one of ('EKF', 'IEKF', 'UKF', 'PF'), got {method!r}")


@dataclass(frozen=True)
class MonteCarloRun:
    """Errors and NEES of several filters on the same simulated runs."""

    methods: tuple
    errors: dict           #: method -> (n_trials, N, n) truth - estimate
    nees: dict             #: method -> (n_trials, N)
    failures: dict         #: method -> number of trials in which the filter raised
    n: int

    def anees(self, method) -> np.ndarray:
        """Average NEES over the trials, per step (NaN-free: failed trials are excluded)."""
        return np.nanmean(self.nees[method], axis=0)

    def rmse(self, method, components) -> np.ndarray:
        """Root-mean-square error over steps and components, per trial."""
        e = self.errors[method][:, :, list(components)]
        return np.sqrt(np.nanmean(e**2, axis=(1, 2)))


def monte_carlo_filters(model: StateSpaceModel, N: int, n_trials: int, rng, methods=("EKF", "UKF", "PF"),
                        **options) -> MonteCarloRun:
    """Run ``methods`` on the same ``n_trials`` simulated runs of ``N`` steps.

    The average NEES over ``M`` independent trials at one step is ``chi^2(M n) / M`` for a
    consistent filter: its band is :func:`helpers.kalman.chi2_band` ``(n, M)`` (Bar-Shalom,
    Li & Kirubarajan 2001, Sec. 5.4).  A filter that raises on a trial (e.g. a UKF whose
    ``P_yy`` is not positive definite) is counted in ``failures`` and its row is NaN.
    """
    N = check_int("N", N, low=1)
    n_trials = check_int("n_trials", n_trials, low=1)
    n = model.n
    errors = {mth: np.full((n_trials, N, n), np.nan) for mth in methods}
    nees = {mth: np.full((n_trials, N), np.nan) for mth in methods}
    failures = {mth: 0 for mth in methods}
    data_rng, filter_rng = rng.spawn(2)       # the same runs whatever the filters draw
    for t in range(n_trials):
        xs, ys, _ = simulate_model(model, N, data_rng)
        for mth in methods:
            try:
                r = run_filter(mth, model, ys, rng=filter_rng, **options)
                e = xs - r.x
                nees[mth][t] = km.nees(e, r.P)
                errors[mth][t] = e
            except (ValueError, np.linalg.LinAlgError):
                failures[mth] += 1
    return MonteCarloRun(tuple(methods), errors, nees, failures, n)


# ----------------------------------------------------------------------------------------
# Smoothing
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SmootherResult:
    x: np.ndarray   #: (N, n) smoothed means
    P: np.ndarray   #: (N, n, n) smoothed covariances
    G: np.ndarray   #: (N-1, n, n) smoother gains


def rts_smoother(x, P, x_prior, P_prior, A) -> SmootherResult:
    """Rauch-Tung-Striebel smoother (Rauch, Tung & Striebel 1965; Sarkka 2013, Theorem 8.2).

    Backward from ``x^s_{N-1} = x_{N-1}``: ``G_k = P_k A_k^T (P^-_{k+1})^-1``,
    ``x^s_k = x_k + G_k (x^s_{k+1} - x^-_{k+1})``,
    ``P^s_k = P_k + G_k (P^s_{k+1} - P^-_{k+1}) G_k^T``.

    Parameters
    ----------
    x, P : (N, n), (N, n, n), the filter's posterior means and covariances
    x_prior, P_prior : (N, n), (N, n, n), its predictions; ``x_prior[k+1]`` comes from ``x[k]``
    A : (n, n), or (N-1, n, n) with ``A[k]`` the transition (or the EKF Jacobian) from
        step ``k`` to ``k+1`` (for an EKF result ``r``: ``r.F[1:]``: the extended RTS smoother)
    """
    x = as_array("x", x)
    if x.ndim != 2:
        raise ValueError(f"x: must have shape (N, n), got {x.shape}")
    N, n = x.shape
    P = as_array("P", P)
    x_prior = as_array("x_prior", x_prior)
    P_prior = as_array("P_prior", P_prior)
    for name, arr, shape in (("P", P, (N, n, n)), ("x_prior", x_prior, (N, n)), ("P_prior", P_prior, (N, n, n))):
        if arr.shape != shape:
            raise ValueError(f"{name}: must have shape {shape}, got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: must be finite (contains NaN or inf)")
    A = as_array("A", A)
    if A.shape == (n, n):
        A = np.broadcast_to(A, (max(N - 1, 0), n, n))
    elif A.shape != (N - 1, n, n):
        raise ValueError(f"A: must have shape ({n}, {n}) or ({N - 1}, {n}, {n}), got {A.shape}")
    xs, Ps = x.copy(), P.copy()
    Gs = np.empty((max(N - 1, 0), n, n))
    for k in range(N - 2, -1, -1):
        Pp = P_prior[k + 1]
        try:
            G = scipy.linalg.solve(Pp, A[k] @ P[k], assume_a="pos").T     # P_k A^T (P^-)^-1
        except (np.linalg.LinAlgError, ValueError):
            raise ValueError(f"P_prior: the predicted covariance at step {k + 1} is singular; "
                             "the RTS gain needs it invertible") from None
        xs[k] = x[k] + G @ (xs[k + 1] - x_prior[k + 1])
        Pk = P[k] + G @ (Ps[k + 1] - Pp) @ G.T
        Ps[k] = (Pk + Pk.T) / 2
        Gs[k] = G
    return SmootherResult(xs, Ps, Gs)


def batch_smoother(ys, x0, P0, A, C, Q, R, *, G=None):
    """The whole trajectory ``x_0..x_{N-1}`` as one weighted least-squares problem.

    Rows: the prior ``x_0 = x0 + e_0`` (covariance ``P0``), the dynamics
    ``0 = x_{k+1} - A x_k - G w_k`` (covariance ``G Q G^T``, which must be nonsingular here) and
    the measurements ``y_k = C x_k + v_k`` (``R``), stacked and solved by
    :func:`helpers.kalman.wls`.  For the linear-Gaussian model this is the MAP (and MMSE)
    estimate of the trajectory given all data, so its mean equals the RTS smoother and the
    diagonal blocks of its covariance equal ``P^s_k`` (conventions of
    :func:`helpers.kalman.kalman_filter`: ``ys[k]`` measures ``x_k``).

    Returns
    -------
    x : (N, n), P : (N, n, n) the diagonal blocks, P_full : (N n, N n)
    """
    A = as_matrix("A", A, square=True)
    n = A.shape[0]
    C = as_matrix("C", C, shape=(None, n))
    m = C.shape[0]
    ys = _measurements(ys, m)
    N = ys.shape[0]
    G = np.eye(n) if G is None else as_matrix("G", G, shape=(n, None))
    Q = check_covariance("Q", Q, G.shape[1], strict=False)
    GQG = G @ Q @ G.T
    if N > 1 and np.linalg.eigvalsh((GQG + GQG.T) / 2)[0] <= 1e-12 * max(1.0, float(np.abs(GQG).max())):
        raise ValueError("Q: G Q G^T must be nonsingular for the batch form (a state noise in every direction)")
    x0 = as_vector("x0", x0, size=n)
    P0 = check_covariance("P0", P0, n, strict=True)
    R = check_covariance("R", R, m, strict=True)
    rows = n + (N - 1) * n + N * m
    Hs = np.zeros((rows, N * n))
    zs = np.zeros(rows)
    Hs[:n, :n] = np.eye(n)
    zs[:n] = x0
    r = n
    for k in range(N - 1):
        Hs[r:r + n, k * n:(k + 1) * n] = -A
        Hs[r:r + n, (k + 1) * n:(k + 2) * n] = np.eye(n)
        r += n
    for k in range(N):
        Hs[r:r + m, k * n:(k + 1) * n] = C
        zs[r:r + m] = ys[k]
        r += m
    blocks = [P0] + [GQG] * (N - 1) + [R] * N
    theta, P_full = km.wls(Hs, scipy.linalg.block_diag(*blocks), zs)
    Pd = np.stack([P_full[k * n:(k + 1) * n, k * n:(k + 1) * n] for k in range(N)])
    return theta.reshape(N, n), Pd, P_full


# ----------------------------------------------------------------------------------------
# Maximum likelihood via the prediction-error decomposition; Cramer-Rao bound
# ----------------------------------------------------------------------------------------


def innovation_log_likelihood(innovations, S) -> float:
    """``log p(y_1..y_N) = -1/2 sum_k (m log 2 pi + log det S_k + nu_k^T S_k^-1 nu_k)``.

    The prediction-error decomposition ``p(y_1:N) = prod_k p(y_k | y_1:k-1)`` with the
    Gaussian one-step predictive densities ``N(y_k; C x^-_k, S_k)`` of the Kalman filter
    (Sarkka 2013, Sec. 12.3.1, the energy function is its negative; Ljung 1999, Sec. 7.4;
    Schweppe 1965).
    """
    nu = as_array("innovations", innovations)
    S = as_array("S", S)
    if nu.ndim != 2 or S.shape != nu.shape + nu.shape[1:]:
        raise ValueError(f"S: must have shape (N, m, m) matching innovations {nu.shape}, got {S.shape}")
    sign, logdet = np.linalg.slogdet(S)
    if np.any(sign <= 0):
        raise ValueError("S: every innovation covariance must be positive definite")
    quad = np.einsum("ki,ki->k", nu, np.linalg.solve(S, nu[..., None])[..., 0])
    m = nu.shape[1]
    return float(-0.5 * np.sum(m * math.log(2 * math.pi) + logdet + quad))


def kf_log_likelihood(ys, x0, P0, A, C, Q, R, *, G=None, B=None, us=None) -> float:
    """Exact Gaussian log-likelihood of ``ys`` from one run of :func:`helpers.kalman.kalman_filter`.

    Conventions of ``kalman_filter``: ``x0, P0`` is the prior of the state that ``ys[0]``
    measures.  See :func:`innovation_log_likelihood`.
    """
    r = km.kalman_filter(ys, x0, P0, A, C, Q, R, G=G, B=B, us=us)
    return innovation_log_likelihood(r.innovation, r.S)


def output_moments(x0, P0, A, C, Q, R, N: int, *, G=None):
    """Mean and covariance of the stacked measurements ``[y_0; ...; y_{N-1}]`` of the linear model.

    ``Cov(x_k, x_j) = A^{k-j} Cov(x_j)`` for ``k >= j``, ``Cov(x_j)`` from the Lyapunov
    recursion, ``Sigma = (I (x) C) Sigma_x (I (x) C)^T + I (x) R``; ``mu_k = C A^k x0``.
    """
    A = as_matrix("A", A, square=True)
    n = A.shape[0]
    C = as_matrix("C", C, shape=(None, n))
    m = C.shape[0]
    N = check_int("N", N, low=1)
    G = np.eye(n) if G is None else as_matrix("G", G, shape=(n, None))
    Q = check_covariance("Q", Q, G.shape[1], strict=False)
    R = check_covariance("R", R, m, strict=True)
    x0 = as_vector("x0", x0, size=n)
    P0 = check_covariance("P0", P0, n, strict=False)
    GQG = G @ Q @ G.T
    Apow = np.empty((N, n, n))
    Px = np.empty((N, n, n))
    Apow[0], Px[0] = np.eye(n), P0
    for k in range(1, N):
        Apow[k] = A @ Apow[k - 1]
        Px[k] = A @ Px[k - 1] @ A.T + GQG
    kk, jj = np.tril_indices(N)                               # k >= j
    blocks = np.einsum("pab,pbc->pac", Apow[kk - jj], Px[jj])  # Cov(x_k, x_j)
    yb = np.einsum("ia,pab,jb->pij", C, blocks, C)
    Sigma = np.zeros((N, m, N, m))
    Sigma[kk, :, jj, :] = yb
    Sigma[jj, :, kk, :] = np.transpose(yb, (0, 2, 1))
    Sigma = Sigma.reshape(N * m, N * m)
    Sigma += np.kron(np.eye(N), R)
    mu = np.einsum("ia,pab,b->pi", C, Apow, x0).reshape(-1)
    return mu, (Sigma + Sigma.T) / 2


def batch_log_likelihood(ys, x0, P0, A, C, Q, R, *, G=None) -> float:
    """``log N(y; mu, Sigma)`` of all measurements at once (:func:`output_moments`).

    Equal to :func:`kf_log_likelihood` (the prediction-error decomposition is the
    triangular factorization of ``Sigma``); ``O(N^3)`` instead of ``O(N)``.
    """
    C = as_matrix("C", C)
    ys = _measurements(ys, C.shape[0])
    mu, Sigma = output_moments(x0, P0, A, C, Q, R, ys.shape[0], G=G)
    L = _chol("Sigma", Sigma)
    z = scipy.linalg.solve_triangular(L, ys.reshape(-1) - mu, lower=True)
    return float(-0.5 * (z @ z) - np.sum(np.log(np.diag(L))) - 0.5 * z.size * math.log(2 * math.pi))


def fisher_information(moments: Callable, theta) -> np.ndarray:
    """Fisher information of ``theta`` for ``y ~ N(mu(theta), Sigma(theta))``.

    ``I_ij = 1/2 tr(Sigma^-1 dSigma_i Sigma^-1 dSigma_j) + dmu_i^T Sigma^-1 dmu_j``
    (the Gaussian case of Ljung 1999, Sec. 7.4; Kay 1993, Sec. 3.9), with the derivatives
    by central differences (:func:`helpers.numdiff.time_derivative`; exact up to rounding
    when ``Sigma`` is linear in ``theta``, as it is in ``Q`` and ``R``).  The Cramer-Rao
    bound is ``inv(I)``: no unbiased estimator has a smaller covariance, and the ML
    estimate reaches it as the data grow.

    Parameters
    ----------
    moments : callable ``moments(theta) -> (mu, Sigma)``, e.g. a closure over :func:`output_moments`
    theta : array_like, shape (p,)
    """
    theta = as_vector("theta", theta)
    mu, Sigma = moments(theta)
    L = _chol("Sigma", Sigma)
    dmu, dS = [], []
    for i in range(theta.size):
        h = 1e-4 * max(abs(theta[i]), 1e-3)

        def mu_i(t, i=i):
            th = theta.copy()
            th[i] = t
            return moments(th)[0]

        def S_i(t, i=i):
            th = theta.copy()
            th[i] = t
            return moments(th)[1]

        dmu.append(numdiff.time_derivative(mu_i, theta[i], h=h))
        dS.append(numdiff.time_derivative(S_i, theta[i], h=h))
    W = [scipy.linalg.cho_solve((L, True), d) for d in dS]          # Sigma^-1 dSigma_i
    I = np.empty((theta.size, theta.size))
    for i in range(theta.size):
        for j in range(theta.size):
            I[i, j] = 0.5 * np.sum(W[i] * W[j].T) + dmu[i] @ scipy.linalg.cho_solve((L, True), dmu[j])
    return (I + I.T) / 2


@dataclass(frozen=True)
class MLEstimate:
    theta: np.ndarray        #: the maximizer
    log_likelihood: float    #: its log-likelihood
    n_evaluations: int
    success: bool
    message: str


def ml_estimate(log_likelihood: Callable, theta0, *, bounds=None, positive: bool = True) -> MLEstimate:
    """Maximize ``log_likelihood(theta)`` (e.g. :func:`kf_log_likelihood` over Q, R or a parameter).

    ``positive=True`` optimizes over ``log theta`` (variances stay positive); ``bounds``
    (a ``(low, high)`` pair per parameter, in ``theta`` units) limit the search.  One
    parameter: bounded Brent search (``scipy.optimize.minimize_scalar``); several:
    L-BFGS-B.  The likelihood at ``theta0`` must evaluate (its error is raised as is);
    elsewhere a failed or non-finite evaluation counts as ``-inf``.
    """
    theta0 = as_vector("theta0", theta0)
    first = float(log_likelihood(theta0))
    if not np.isfinite(first):
        raise ValueError(f"theta0: the log-likelihood at the starting point is {first}, not finite")
    p = theta0.size
    if positive and np.any(theta0 <= 0):
        raise ValueError("theta0: must be > 0 with positive=True (the search runs over log theta)")
    if bounds is not None:
        bounds = np.asarray(bounds, dtype=float).reshape(p, 2)
        if np.any(bounds[:, 0] >= bounds[:, 1]) or (positive and np.any(bounds[:, 0] <= 0)):
            raise ValueError("bounds: need low < high (and low > 0 with positive=True) for every parameter")
    to_theta = np.exp if positive else (lambda z: z)
    count = [0]

    def cost(z):
        count[0] += 1
        try:
            v = float(log_likelihood(to_theta(np.atleast_1d(z))))
        except (ValueError, np.linalg.LinAlgError):
            return 1e300
        return -v if np.isfinite(v) else 1e300

    zb = None if bounds is None else (np.log(bounds) if positive else bounds)
    if p == 1:
        if zb is None:
            z0 = math.log(theta0[0]) if positive else theta0[0]
            zb = np.array([[z0 - 10.0, z0 + 10.0]]) if positive else np.array([[z0 - 1e3, z0 + 1e3]])
        r = scipy.optimize.minimize_scalar(lambda z: cost(np.array([z])), bounds=tuple(zb[0]), method="bounded",
                                           options={"xatol": 1e-8})
        z = np.array([r.x])
    else:
        z0 = np.log(theta0) if positive else theta0
        r = scipy.optimize.minimize(cost, z0, method="L-BFGS-B", bounds=None if zb is None else [tuple(b) for b in zb])
        z = r.x
    theta = to_theta(z)
    return MLEstimate(theta, -float(r.fun), count[0], bool(r.success), str(getattr(r, "message", "")))


def ml_noise_variance(Y, Sigma0, *, bounds=(1e-6, 1e6)) -> np.ndarray:
    """ML estimate of ``r`` when the data covariance is ``Sigma0 + r I`` (white measurement noise of
    variance ``r``, everything else known), for many data sets at once.

    With ``Sigma0 = V diag(lam) V^T`` and ``z = V^T (y - mu)`` the log-likelihood is
    ``-1/2 sum_i (log(lam_i + r) + z_i^2 / (lam_i + r))`` + const: one eigendecomposition
    serves every data set and every ``r``.  It is the same likelihood as
    :func:`kf_log_likelihood` (the prediction-error decomposition) in another factorization;
    the maximizer is found by bisection on the sign of the score ``d loglik / d r`` in ``log r``
    (positive below the maximum, negative above it when the likelihood has one maximum in
    ``bounds``, as here; ``tests`` compare it with :func:`ml_estimate` on the KF likelihood).

    Parameters
    ----------
    Y : array_like, shape (M, N), M data sets ``y - mu`` (mean removed)
    Sigma0 : array_like, shape (N, N), symmetric positive semidefinite
    """
    Y = np.atleast_2d(as_array("Y", Y))
    Sigma0 = check_covariance("Sigma0", Sigma0, Y.shape[1], strict=False)
    if not np.all(np.isfinite(Y)):
        raise ValueError("Y: must be finite (contains NaN or inf)")
    lam, V = np.linalg.eigh(Sigma0)
    lam = np.maximum(lam, 0.0)
    Z2 = (Y @ V) ** 2
    lo = np.full(Y.shape[0], math.log(bounds[0]))
    hi = np.full(Y.shape[0], math.log(bounds[1]))

    def score(log_r):                                   # d loglik / d r, up to a positive factor
        d = lam[None, :] + np.exp(log_r)[:, None]
        return np.sum(Z2 / d**2 - 1.0 / d, axis=1)

    for _ in range(80):                                 # bisection in log r: 80 halvings of ~30 decades
        mid = 0.5 * (lo + hi)
        up = score(mid) > 0
        lo, hi = np.where(up, mid, lo), np.where(up, hi, mid)
    return np.exp(0.5 * (lo + hi))


# ----------------------------------------------------------------------------------------
# Observers
# ----------------------------------------------------------------------------------------


def luenberger_observer(ys, xhat0, A, C, L) -> np.ndarray:
    """Predictor observer ``xhat_{k+1} = A xhat_k + L (y_k - C xhat_k)`` (a known input would add ``B u_k``).

    Returns the estimates ``xhat_0..xhat_{N-1}``, each made *before* its measurement ``y_k``
    (shape ``(N, n)``).  The error obeys ``e_{k+1} = (A - L C) e_k`` plus noise terms.
    """
    A = as_matrix("A", A, square=True)
    n = A.shape[0]
    C = as_matrix("C", C, shape=(None, n))
    m = C.shape[0]
    L = as_matrix("L", L, shape=(n, m))
    ys = _measurements(ys, m)
    x = as_vector("xhat0", xhat0, size=n)
    out = np.empty((ys.shape[0], n))
    for k in range(ys.shape[0]):
        out[k] = x
        x = A @ x + L @ (ys[k] - C @ x)
    return out


def kalman_observer_gain(A, C, Q, R, *, G=None) -> np.ndarray:
    """The steady-state Kalman filter as a predictor observer: ``L = A K_inf``.

    From ``x^-_{k+1} = A x_k`` and ``x_k = x^-_k + K (y_k - C x^-_k)``:
    ``x^-_{k+1} = A x^-_k + A K (y_k - C x^-_k)``; ``K`` from :func:`helpers.kalman.steady_state`.
    """
    _, _, K = km.steady_state(A, C, Q, R, G=G)
    return as_matrix("A", A, square=True) @ K


def observer_error_covariance(A, C, Q, R, L, *, G=None) -> np.ndarray:
    """Steady-state covariance of the predictor-observer error ``x_k - xhat_k`` for the gain ``L``.

    ``P = (A - L C) P (A - L C)^T + G Q G^T + L R L^T``; computed by
    :func:`helpers.kalman.steady_state_for_gain` with the filter gain ``K = A^-1 L`` (the
    same Lyapunov equation), which needs ``A`` nonsingular.  Smallest (in trace and in the
    positive-semidefinite order) for ``L = A K_inf``.
    """
    A = as_matrix("A", A, square=True)
    try:
        K = np.linalg.solve(A, as_matrix("L", L, shape=(A.shape[0], None)))
    except np.linalg.LinAlgError:
        raise ValueError("A: must be nonsingular to express the observer gain as a filter gain") from None
    P_prior, _ = km.steady_state_for_gain(A, C, Q, R, K, G=G)
    return P_prior


def loglog_slope(x, y) -> float:
    """Least-squares slope of ``log y`` on ``log x`` (a convergence rate or a cost exponent)."""
    x = as_vector("x", x)
    y = as_vector("y", y, size=x.size)
    if np.any(x <= 0) or np.any(y <= 0):
        raise ValueError("x: x and y must be > 0 for a log-log slope")
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])
