"""Presentation of chapter 9 (``notebooks/09_parameter_and_state_estimation.ipynb``): scenarios,
figures, the filter-comparison and particle-filter-at-one-step widgets, and the exercises.

The seed leaves chapter 9 empty; the algorithms and their references are in
:mod:`helpers.nonlinear_estimation` (Kalman filter and UKF reused from :mod:`helpers.kalman` and
:mod:`helpers.unscented`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.stats

from .. import identification as idf
from .. import kalman as km
from .. import nonlinear_estimation as ne
from .. import state_space as ss
from ..exercises import Exercise, as_answer_array, matrix_feedback, scalar_feedback, spec_feedback, wrong
from ..plotting import fast_axes, fixed_figure, new_figure
from ..widgets import Choice, FloatControl, IntControl, LogControl, Refused, ViewResult, Widget

FILTERS = ("EKF", "IEKF", "UKF", "PF")


def _no_minor_ticks(axes):
    """Static figures: no minor ticks on log axes (a third of the drawing time of a log-axes figure)."""
    from matplotlib.ticker import NullLocator

    for ax in np.ravel(axes):
        ax.xaxis.set_minor_locator(NullLocator())
        ax.yaxis.set_minor_locator(NullLocator())
PARTICLE_COUNTS = (100, 300, 1000, 3000, 5000)
TRACK_STEPS = 40
#: Prior of the tracking scenario: a vague first fix, 80 m at 400 m range.
TRACK_P0 = np.diag([80.0**2, 80.0**2, 3.0**2, 3.0**2])
NEES_BAND_1 = km.chi2_band(4, 1)          # per-step 95 % interval of chi2(4): [0.484, 11.1]

# ------------------------------------------------------------------------------------------
# 1. Bayesian filtering on a grid: prediction and update of a density
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BayesGridData:
    model: ne.StateSpaceModel
    xs: np.ndarray
    ys: np.ndarray
    grid: ne.GridFilterResult
    kf: km.KFResult
    step: int


def scalar_linear_model():
    """``x_k = 0.9 x_{k-1} + w``, ``Q = 0.5``; ``y = x + v``, ``R = 0.8``; prior ``N(1, 2)``."""
    return ne.linear_model([[0.9]], [[1.0]], [[0.5]], [[0.8]], [1.0], [[2.0]], name="scalar linear-Gaussian")


def bayes_grid_run(N: int = 30, seed: int = 0, step: int = 6) -> BayesGridData:
    """The grid (point-mass) filter and the Kalman filter on the same scalar linear-Gaussian data."""
    model = scalar_linear_model()
    xs, ys, _ = ne.simulate_model(model, N, np.random.default_rng(seed))
    g = ne.grid_filter(model, ys, np.linspace(-15, 15, 1201))
    A, Q = 0.9, 0.5
    kf = km.kalman_filter(ys, [A * 1.0], [[A * 2.0 * A + Q]], [[A]], [[1.0]], [[Q]], [[0.8]])
    return BayesGridData(model, xs, ys, g, kf, step)


def bayes_grid_figure(d: BayesGridData):
    """One step of the Bayesian filter: prior, likelihood and posterior densities, with the KF's Gaussians."""
    fig, (ax, ax2) = new_figure(1, 2, figsize=(11.0, 4.2), gridspec_kw={"width_ratios": [1.3, 1]})
    j, grid = d.step - 1, d.grid.grid
    prior, post = d.grid.prior[j], d.grid.posterior[j]
    lik = np.exp(d.model.log_likelihood(d.ys[j], grid[None, :]))
    lik = lik / (lik.sum() * (grid[1] - grid[0]))
    kp = scipy.stats.norm.pdf(grid, d.kf.x_prior[j, 0], math.sqrt(d.kf.P_prior[j, 0, 0]))
    kq = scipy.stats.norm.pdf(grid, d.kf.x[j, 0], math.sqrt(d.kf.P[j, 0, 0]))
    ax.plot(grid, prior, color="tab:blue", lw=2.5, label=r"prior $p(x_k\mid y_{1:k-1})$ (grid)")
    ax.plot(grid, lik, color="tab:orange", lw=2, ls="--", label=r"likelihood $p(y_k\mid x_k)$, normalized")
    ax.plot(grid, post, color="tab:green", lw=2.5, label=r"posterior $p(x_k\mid y_{1:k})$ (grid)")
    ax.plot(grid, kp, color="black", lw=1, ls=":", label="KF prior / posterior (Gaussians)")
    ax.plot(grid, kq, color="black", lw=1, ls=":")
    ax.axvline(d.xs[j, 0], color="gray", lw=1)
    ax.set_ylim(0.0, 1.75 * max(prior.max(), lik.max(), post.max(), kq.max()))   # the legend above the curves
    ax.text(d.xs[j, 0], ax.get_ylim()[1] * 0.02, " true $x_k$", color="gray", fontsize=10)
    lo, hi = d.kf.x[j, 0] - 6 * math.sqrt(d.kf.P_prior[j, 0, 0]), d.kf.x[j, 0] + 6 * math.sqrt(d.kf.P_prior[j, 0, 0])
    ax.set_xlim(lo, hi)
    ax.set_xlabel("state $x$")
    ax.set_ylabel("density")
    ax.set_title(f"step k = {d.step}: predict (Chapman-Kolmogorov), then update (Bayes)")
    ax.legend(loc="upper left", fontsize=10)
    k = np.arange(1, d.ys.shape[0] + 1)
    ax2.plot(k, d.grid.mean - d.kf.x[:, 0], "o-", ms=3, label="mean: grid - KF")
    ax2.plot(k, np.sqrt(d.grid.var) - np.sqrt(d.kf.P[:, 0, 0]), "s-", ms=3, label="std: grid - KF")
    ax2.axhline(0, color="gray", lw=0.8)
    ax2.set_xlabel("step k")
    ax2.set_ylabel("difference (state units)")
    ax2.set_title("grid filter minus Kalman filter")
    ax2.legend(fontsize=10)
    return fig


# ------------------------------------------------------------------------------------------
# 2. Observers: pole placement and the steady-state Kalman filter
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ObserverStudy:
    A: np.ndarray
    C: np.ndarray
    G: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    radii: np.ndarray           #: double observer pole at this radius (real, positive)
    trace: np.ndarray           #: trace of the steady-state predictor error covariance
    L_kf: np.ndarray
    poles_kf: np.ndarray
    trace_kf: float
    xs: np.ndarray
    errors: dict                #: name -> (N, n) predictor errors on one run


def observer_study(q: float = 0.05, r: float = 1.0, N: int = 150, seed: int = 1) -> ObserverStudy:
    """Constant-velocity target (chapter 10's model): observers with a double pole at radius rho vs the KF."""
    m = km.constant_velocity_model(1.0, q, r)
    A, C, G, Q, R = m["A"], m["C"], m["G"], m["Q"], m["R"]
    radii = np.linspace(0.05, 0.97, 24)
    trace = np.array([np.trace(ne.observer_error_covariance(A, C, Q, R, ss.observer_gain(A, C, [rho, rho * 0.999]).K,
                                                            G=G)) for rho in radii])
    L_kf = ne.kalman_observer_gain(A, C, Q, R, G=G)
    P_kf = ne.observer_error_covariance(A, C, Q, R, L_kf, G=G)
    rng = np.random.default_rng(seed)
    xs, ys = km.simulate(A, C, Q, R, [0.0, 1.0], N, rng, G=G)
    errors = {}
    for name, L in (("fast observer, poles 0.2", ss.observer_gain(A, C, [0.2, 0.2 * 0.999]).K),
                    ("slow observer, poles 0.95", ss.observer_gain(A, C, [0.95, 0.95 * 0.999]).K),
                    ("steady-state KF, L = A K", L_kf)):
        errors[name] = xs - ne.luenberger_observer(ys, [10.0, 0.0], A, C, L)
    return ObserverStudy(A, C, G, Q, R, radii, trace, L_kf, np.linalg.eigvals(A - L_kf @ C), float(np.trace(P_kf)),
                         xs, errors)


def observer_figure(s: ObserverStudy):
    fig, (ax, ax2) = new_figure(1, 2, figsize=(11.0, 4.2))
    ax.semilogy(s.radii, s.trace, color="tab:blue", lw=2, label="pole placement, double pole at radius ρ")
    ax.axhline(s.trace_kf, color="tab:red", ls="--", lw=1.5, label=f"steady-state KF: trace = {s.trace_kf:.3g}")
    rho_kf = float(np.max(np.abs(s.poles_kf)))
    ax.plot([rho_kf], [s.trace_kf], "o", color="tab:red", ms=8)
    ax.set_xlabel("observer pole radius ρ (|eigenvalues of A - LC|)")
    ax.set_ylabel(r"trace of steady-state error covariance (m$^2$, m$^2$/s$^2$)")
    ax.set_title("the KF is the observer of least error covariance")
    ax.legend(fontsize=10, loc="upper center")
    k = np.arange(s.xs.shape[0])
    for (name, e), c in zip(s.errors.items(), ("tab:orange", "tab:purple", "tab:red")):
        ax2.plot(k, e[:, 0], color=c, lw=1.2, label=name)
    ax2.axhline(0, color="gray", lw=0.6)
    ax2.set_ylim(-13, 13)
    ax2.set_xlabel("time step k")
    ax2.set_ylabel("position error (m)")
    ax2.set_title("one run from a 10 m initial error")
    ax2.legend(fontsize=10, loc="upper right")
    _no_minor_ticks(fig.axes)
    return fig


# ------------------------------------------------------------------------------------------
# 3. EKF: Jacobians, the iterated EKF, where linearization fails
# ------------------------------------------------------------------------------------------


def jacobian_table(seed: int = 0) -> str:
    """Largest relative error of every analytic Jacobian against central differences, at random points."""
    rng = np.random.default_rng(seed)
    models = [ne.tracking_model("range-bearing"), ne.tracking_model("bearing-only"), ne.growth_model(),
              ne.augmented_first_order_model(rng.standard_normal(5))]
    lines = [f"{'model':42} {'max rel. err F':>15} {'max rel. err H':>15}"]
    for model in models:
        errs = np.array([ne.jacobian_errors(model, model.x0 + rng.standard_normal(model.n) *
                                            np.sqrt(np.diag(model.P0) + 1.0), k=3) for _ in range(20)])
        lines.append(f"{model.name:42} {errs[:, 0].max():15.1e} {errs[:, 1].max():15.1e}")
    return "\n".join(lines)


@dataclass(frozen=True)
class OneUpdate:
    """One range-bearing update from a vague prior: the exact posterior by importance sampling vs the filters."""

    sigma_b_deg: float
    prior_mean: np.ndarray
    prior_cov: np.ndarray
    y: np.ndarray
    x_true: np.ndarray
    samples: np.ndarray        #: (2, M) posterior samples (resampled prior draws)
    exact_mean: np.ndarray
    exact_cov: np.ndarray
    gaussians: dict            #: name -> (mean, cov) of the position


def one_update(sigma_b_deg: float = 20.0, seed: int = 4, n_samples: int = 200000) -> OneUpdate:
    """Prior N((400, 100), 80^2 I) on the position; one range-bearing measurement (sigma_r = 2 m)."""
    model = ne.tracking_model("range-bearing", sigma_b_deg=sigma_b_deg, P0=TRACK_P0)
    rng = np.random.default_rng(seed)
    m0, P = model.x0, model.P0
    x_true = m0 + np.sqrt(np.diag(P)) * np.array([0.6, -0.9, 0.0, 0.0])
    y = model.h(x_true[:, None])[:, 0] + model._LR @ rng.standard_normal(2)
    X = m0[:, None] + np.sqrt(np.diag(P))[:, None] * rng.standard_normal((4, n_samples))
    lw = model.log_likelihood(y, X)
    w = np.exp(lw - lw.max())
    w /= w.sum()
    mean = X @ w
    D = X - mean[:, None]
    cov = (D * w) @ D.T
    idx = ne.resample(w, "systematic", rng)[::20]
    hx, Hx = (lambda x: model.h(x[:, None])[:, 0]), model.H
    res = lambda a, b: model.diff(a[:, None], b[:, None])[:, 0]  # noqa: E731
    ekf = ne.ekf_update(m0, P, y, hx, Hx, model.R, residual=res)
    iekf = ne.ekf_update(m0, P, y, hx, Hx, model.R, residual=res, iterations=20, tol=1e-10)
    ukf = ne.unscented_filter(ne.StateSpaceModel(f=lambda Z, k: Z, F=lambda z, k: np.eye(4), h=model.h, H=model.H,
                                                 Q=np.zeros((4, 4)), R=model.R, x0=m0, P0=P,
                                                 residual=model.residual), y[None, :])
    g = {"EKF": (ekf.x[:2], ekf.P[:2, :2]), "IEKF": (iekf.x[:2], iekf.P[:2, :2]),
         "UKF": (ukf.x[0, :2], ukf.P[0, :2, :2])}
    return OneUpdate(sigma_b_deg, m0[:2], P[:2, :2], y, x_true, X[:2, idx], mean[:2], cov[:2, :2], g)


def _ellipse(mean, cov, n_sigma=2.0, num=80):
    t = np.linspace(0, 2 * np.pi, num)
    eig, V = np.linalg.eigh((cov + cov.T) / 2)
    return mean[:, None] + n_sigma * (V * np.sqrt(np.maximum(eig, 0))) @ np.vstack([np.cos(t), np.sin(t)])


def position_nees(mean, cov, x):
    d = np.asarray(x)[:2] - mean
    return float(d @ np.linalg.solve(cov, d))


def one_update_figure(u: OneUpdate):
    fig, ax = new_figure(figsize=(8.5, 6.0))
    ax.scatter(u.samples[0], u.samples[1], s=2, color="tab:gray", alpha=0.3, label="exact posterior (samples)")
    e = _ellipse(u.exact_mean, u.exact_cov)
    ax.plot(e[0], e[1], color="black", lw=2.5, label="2σ of the exact posterior")
    for (name, (m, P)), c in zip(u.gaussians.items(), ("tab:red", "tab:purple", "tab:blue")):
        e = _ellipse(m, P)
        ax.plot(e[0], e[1], color=c, lw=2, label=f"2σ of the {name}")
        ax.plot(*m, "x", color=c, ms=10, mew=2)
    ax.plot(*u.exact_mean, "+", color="black", ms=14, mew=2)
    ax.plot(*u.x_true[:2], "*", color="gold", mec="black", ms=16, label="true position")
    t = np.linspace(u.y[1] - 0.7, u.y[1] + 0.7, 50)
    ax.plot(u.y[0] * np.cos(t), u.y[0] * np.sin(t), color="tab:orange", lw=1, ls="--", label="measured range (arc)")
    ax.set_xlim(u.exact_mean[0] - 230, u.exact_mean[0] + 170)
    ax.set_ylim(u.exact_mean[1] - 300, u.exact_mean[1] + 300)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("east position $p_x$ (m)")
    ax.set_ylabel("north position $p_y$ (m)")
    ax.set_title(f"one range-bearing update, bearing noise {u.sigma_b_deg:g}°, prior 80 m")
    ax.legend(fontsize=10, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return fig


# --- Monte Carlo comparison on the tracking scenario ---------------------------------------


@dataclass(frozen=True)
class TrackingMonteCarlo:
    sigma_b_deg: float
    n_trials: int
    n_particles: int
    run: ne.MonteCarloRun
    band: tuple

    def summary(self) -> str:
        lo, hi = self.band
        lines = [f"{self.n_trials} runs x {TRACK_STEPS} steps, bearing noise {self.sigma_b_deg:g} deg; "
                 f"95% band of the average NEES over the runs: [{lo:.2f}, {hi:.2f}]",
                 f"{'filter':6} {'median pos. RMSE (m)':>21} {'ANEES (mean over k)':>20} {'steps outside band':>19}"]
        for m in self.run.methods:
            an = self.run.anees(m)
            out = int(np.sum((an < lo) | (an > hi)))
            lines.append(f"{m:6} {np.nanmedian(self.run.rmse(m, (0, 1))):21.1f} {an.mean():20.2f} "
                         f"{out:12d} of {an.size}")
        return "\n".join(lines)


def tracking_monte_carlo(sigma_b_deg: float = 20.0, n_trials: int = 25, n_particles: int = 3000,
                         seed: int = 0, methods=("EKF", "UKF", "PF")) -> TrackingMonteCarlo:
    model = ne.tracking_model("range-bearing", sigma_b_deg=sigma_b_deg, P0=TRACK_P0)
    run = ne.monte_carlo_filters(model, TRACK_STEPS, n_trials, np.random.default_rng(seed), methods=methods,
                                 n_particles=n_particles)
    return TrackingMonteCarlo(sigma_b_deg, n_trials, n_particles, run, km.chi2_band(4, n_trials))


def first_step_ess(sigma_b_deg: float, n_trials: int = 12, n_particles: int = 3000, seed: int = 0) -> np.ndarray:
    """Effective sample size of the particle filter after its first measurement, per run, on the simulated
    runs of :func:`tracking_monte_carlo` with the same ``seed`` (the same data; the filter's own draws differ)."""
    model = ne.tracking_model("range-bearing", sigma_b_deg=sigma_b_deg, P0=TRACK_P0)
    data_rng, filter_rng = np.random.default_rng(seed).spawn(2)
    ess = np.empty(n_trials)
    for t in range(n_trials):
        _, ys, _ = ne.simulate_model(model, TRACK_STEPS, data_rng)
        ess[t] = ne.particle_filter(model, ys[:1], n_particles, filter_rng).ess[0]
    return ess


def tracking_monte_carlo_figure(mcs):
    """ANEES per step for each filter and setting, with the 95 % band of a consistent filter."""
    fig, axes = new_figure(1, len(mcs), figsize=(5.5 * len(mcs), 4.2), squeeze=False)
    colors = {"EKF": "tab:red", "IEKF": "tab:purple", "UKF": "tab:blue", "PF": "tab:green"}
    for ax, mc in zip(axes[0], mcs):
        k = np.arange(1, TRACK_STEPS + 1)
        lo, hi = mc.band
        ax.fill_between(k, lo, hi, color="gray", alpha=0.25, label=f"95% band ({mc.n_trials} runs)")
        for m in mc.run.methods:
            ax.semilogy(k, mc.run.anees(m), color=colors[m], lw=1.8, label=m)
        ax.axhline(4, color="gray", lw=0.8)
        ax.set_ylim(1, max(200, float(np.nanmax([mc.run.anees(m).max() for m in mc.run.methods])) * 1.3))
        ax.set_xlabel("time step k")
        ax.set_ylabel("average NEES over the runs (n = 4)")
        ax.set_title(f"bearing noise {mc.sigma_b_deg:g}°")
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="outside lower center", ncol=5, fontsize=10,
               frameon=False)                  # below the panels: the curves fill the upper half of each
    _no_minor_ticks(fig.axes)
    return fig


# ------------------------------------------------------------------------------------------
# Widget 1: filter comparison on the tracking scenario
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ComparisonData:
    measurement: str
    sigma_b_deg: float
    filter: str
    n_particles: int
    resampling: str
    threshold: float
    seed: int
    xs: np.ndarray
    meas_xy: np.ndarray
    x: np.ndarray
    P: np.ndarray
    nees: np.ndarray
    rmse: float
    n_outside: int
    particles: np.ndarray | None
    ess: np.ndarray | None
    resampled: int


def comparison_figure(d: ComparisonData):
    fig, (ax, ax2, ax3) = fixed_figure(1, 3, figsize=(11.0, 4.8), left=0.075, right=0.99, bottom=0.12, top=0.9,
                                       wspace=0.3, width_ratios=[1.15, 1, 1])
    ax.plot(d.meas_xy[:, 0], d.meas_xy[:, 1], ".", color="tab:orange", ms=4, label="measurements")
    ax.plot(d.xs[:, 0], d.xs[:, 1], color="black", lw=2, label="truth")
    ax.plot(d.x[:, 0], d.x[:, 1], color="tab:blue", lw=1.5, label=f"{d.filter} estimate")
    if d.particles is not None:
        ax.plot(d.particles[0, ::4], d.particles[1, ::4], ",", color="tab:green", alpha=0.5)
    for j in range(0, TRACK_STEPS, 8):
        e = _ellipse(d.x[j, :2], d.P[j, :2, :2])
        ax.plot(e[0], e[1], color="tab:blue", lw=1)
    ax.plot([0.0], [0.0], "^", color="black", ms=9, label="sensor")
    cx, cy = float(np.mean(d.xs[:, 0])), float(np.mean(d.xs[:, 1]))
    x_lo, x_hi = min(-20.0, cx - 330), cx + 330
    box = ax.get_position()                     # equal scales on both axes: ellipses keep their shape
    half_y = 0.5 * (x_hi - x_lo) * (box.height * fig.get_figheight()) / (box.width * fig.get_figwidth())
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(cy - half_y, cy + half_y)
    ax.set_xlabel("east $p_x$ (m)")
    ax.set_ylabel("north $p_y$ (m)")
    ax.set_title("track, estimate, 2σ every 8 steps")
    ax.legend(fontsize=10, loc="upper right")
    k = np.arange(1, TRACK_STEPS + 1)
    err = np.linalg.norm(d.xs[:, :2] - d.x[:, :2], axis=1)
    sd = np.sqrt(np.einsum("kii->k", d.P[:, :2, :2]))
    ax2.fill_between(k, 0, 2 * sd, color="tab:blue", alpha=0.25, label=r"$2\sqrt{P_{xx} + P_{yy}}$ of the filter")
    ax2.plot(k, err, color="black", lw=1.5, label="|position error|")
    ax2.set_ylim(0, max(float(np.max(err[3:])) * 1.15, float(np.median(2 * sd)) * 2, 1.0))
    ax2.set_xlabel("time step k")
    ax2.set_ylabel("position error (m)")
    ax2.set_title(f"position RMSE {d.rmse:.1f} m")
    ax2.legend(fontsize=10, loc="upper right")
    lo, hi = NEES_BAND_1
    ax3.fill_between(k, lo, hi, color="gray", alpha=0.3, label="95% interval of χ²(4)")
    ax3.semilogy(k, np.maximum(d.nees, 1e-3), "o-", color="tab:red", ms=3, lw=1, label="NEES")
    ax3.set_ylim(0.05, max(1000.0, float(np.max(d.nees)) * 2))
    ax3.set_xlabel("time step k")
    ax3.set_ylabel("NEES (n = 4)")
    ax3.set_title(f"{d.n_outside} of {TRACK_STEPS} steps outside (expect ~2)")
    ax3.legend(fontsize=10, loc="upper right")
    fast_axes((ax, ax2, ax3))
    _no_minor_ticks(ax3)
    return fig


def robust_nees(errors, P) -> np.ndarray:
    """NEES per step that stays finite when a covariance is (numerically) singular.

    A particle filter whose particles have all collapsed onto one reports a singular
    covariance: its NEES is then huge, which is the honest verdict (overconfident).
    Eigenvalues below ``1e-12`` of the largest (and below 1e-30) are raised to that level, and the NEES is
    capped at ``1e9`` (``helpers.kalman.nees`` solves with ``P`` and would return garbage).
    """
    out = np.empty(len(errors))
    for k, (e, Pk) in enumerate(zip(errors, P)):
        lam, V = np.linalg.eigh((Pk + Pk.T) / 2)
        lam = np.maximum(lam, max(1e-12 * float(lam.max()), 1e-30))
        out[k] = min(float(np.sum((V.T @ e) ** 2 / lam)), 1e9)
    return out


def comparison_view(measurement: str = "range-bearing", sigma_b_deg: float = 20.0, filter: str = "EKF",
                    n_particles: int = 3000, resampling: str = "systematic", threshold: float = 0.5,
                    seed: int = 2) -> ViewResult:
    """EKF, iterated EKF, UKF or particle filter on one run of the tracking scenario.

    The data depend only on ``seed`` (and the measurement settings); the particle filter draws
    from its own generator ``default_rng(seed + 1000)``.
    """
    if measurement not in ne.MEASUREMENTS:
        raise ValueError(f"measurement: must be one of {ne.MEASUREMENTS}, got {measurement!r}")
    if filter not in FILTERS:
        raise ValueError(f"filter: must be one of {FILTERS}, got {filter!r}")
    if n_particles not in PARTICLE_COUNTS:
        raise ValueError(f"n_particles: must be one of {PARTICLE_COUNTS}, got {n_particles!r}")
    model = ne.tracking_model(measurement, sigma_b_deg=sigma_b_deg, P0=TRACK_P0)
    xs, ys, _ = ne.simulate_model(model, TRACK_STEPS, np.random.default_rng(seed))
    try:
        r = ne.run_filter(filter, model, ys, rng=np.random.default_rng(seed + 1000), n_particles=n_particles,
                          resampling=resampling, threshold=threshold)
    except ValueError as err:
        raise Refused(f"filter: the {filter} failed on this run ({err})") from None
    e = xs - r.x
    nees = robust_nees(e, r.P)
    lo, hi = NEES_BAND_1
    out = int(np.sum((nees < lo) | (nees > hi)))
    rmse = float(np.sqrt(np.mean(e[:, :2] ** 2) * 2))
    is_pf = filter == "PF"
    data = ComparisonData(measurement, sigma_b_deg, filter, n_particles, resampling, threshold, seed, xs,
                          ne.measurement_positions(model, ys, measurement), r.x, r.P, nees, rmse, out,
                          r.particles if is_pf else None, r.ess if is_pf else None,
                          int(r.resampled.sum()) if is_pf else 0)
    pf = (f" ({n_particles} particles, {resampling}, threshold {threshold:g}: resampled at {data.resampled} steps, "
          f"median ESS {np.median(r.ess):.0f})") if is_pf else ""
    unused = "" if is_pf else f"; PF settings unused ({n_particles} particles, {resampling}, threshold {threshold:g})"
    readout = (f"{measurement}, bearing noise {sigma_b_deg:.3g} deg, {filter}{pf}: position RMSE {rmse:.1f} m, "
               f"mean NEES {np.mean(nees):.3g} (4 if consistent), {out}/{TRACK_STEPS} steps outside the 95% interval{unused}")
    return ViewResult(readout=readout, figure=comparison_figure(data), data=data)


COMPARISON = Widget(
    view=comparison_view,
    controls={"measurement": Choice("measurement", ne.MEASUREMENTS),
              "sigma_b_deg": LogControl("bearing noise (deg)", -0.5, 1.5, step=0.05),
              "filter": Choice("filter", FILTERS),
              "n_particles": Choice("particles (PF)", PARTICLE_COUNTS),
              "resampling": Choice("resampling (PF)", ne.RESAMPLING_METHODS),
              "threshold": FloatControl("resample if ESS/N <", 0.1, 1.0, 0.1),
              "seed": IntControl("seed", 0, 20)},
    data_type=ComparisonData,
    title="EKF, UKF and particle filter on the tracking scenario",
    try_this="At 20° bearing noise switch the filter from EKF to UKF and PF: the EKF's NEES sits far above the "
             "95 % interval at most steps (it is overconfident), the UKF's and the PF's stay inside.",
    moves=({"filter": "PF"}, {"filter": "UKF"}, {"sigma_b_deg": 1.0}, {"measurement": "bearing-only"},
           {"filter": "PF", "n_particles": 5000, "resampling": "multinomial"}),
)


# ------------------------------------------------------------------------------------------
# 4. The particle filter: resampling, degeneracy, impoverishment, convergence, particle count
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ResamplingStudy:
    w: np.ndarray
    exact: dict          #: method -> exact per-particle count variance
    sampled: dict        #: method -> sample variance over the draws
    mean_err: dict       #: method -> max |mean count - N w| / its standard error
    n_draws: int


def resampling_study(N: int = 12, n_draws: int = 600, seed: int = 3) -> ResamplingStudy:
    rng = np.random.default_rng(seed)
    w = rng.dirichlet(np.full(N, 0.6))
    exact, sampled, mean_err = {}, {}, {}
    for m in ne.RESAMPLING_METHODS:
        c = np.stack([ne.resample_counts(w, m, rng) for _ in range(n_draws)])
        exact[m] = ne.resampling_count_variance(w, m)
        sampled[m] = c.var(axis=0, ddof=1)
        se = np.sqrt(np.maximum(exact[m], 1e-300) / n_draws)
        mean_err[m] = float(np.max(np.where(exact[m] > 0, np.abs(c.mean(axis=0) - N * w) / se, 0.0)))
    return ResamplingStudy(w, exact, sampled, mean_err, n_draws)


def resampling_table(s: ResamplingStudy) -> str:
    lines = [f"{'method':12} {'sum of exact Var(n_i)':>22} {'sum of sample Var':>18} {'max |mean - Nw| / SE':>21}"]
    for m in ne.RESAMPLING_METHODS:
        lines.append(f"{m:12} {s.exact[m].sum():22.3f} {s.sampled[m].sum():18.3f} {s.mean_err[m]:21.2f}")
    return "\n".join(lines)


def resampling_figure(s: ResamplingStudy):
    fig, ax = new_figure(figsize=(11.0, 4.0))
    N = s.w.size
    x = np.arange(N)
    width = 0.2
    colors = dict(zip(ne.RESAMPLING_METHODS, ("tab:red", "tab:orange", "tab:green", "tab:blue")))
    for i, m in enumerate(ne.RESAMPLING_METHODS):
        ax.bar(x + (i - 1.5) * width, s.exact[m], width, color=colors[m], label=f"{m} (exact)")
        ax.plot(x + (i - 1.5) * width, s.sampled[m], "k_", ms=9, mew=2, label="sample variance" if i == 0 else None)
    ax.set_xticks(x, [f"{N * wi:.2f}" for wi in s.w], fontsize=10)
    ax.set_xlabel("expected copies N w_i of each particle (N = 12)")
    ax.set_ylabel("variance of the number of copies")
    ax.set_title(f"resampling: every method is unbiased; the variances differ ({s.n_draws} draws)")
    ax.legend(fontsize=10, ncol=5, loc="upper center", bbox_to_anchor=(0.5, -0.2))
    return fig


@dataclass(frozen=True)
class DegeneracyStudy:
    ess_sis: np.ndarray
    ess_sir: np.ndarray
    unique_plain: np.ndarray
    unique_rough: np.ndarray
    final_plain: np.ndarray     #: final particles, resampling only
    final_rough: np.ndarray     #: final particles, with roughening
    kf_mean: float
    kf_sd: float
    n_particles: int


def degeneracy_study(n_particles: int = 1000, seed: int = 2) -> DegeneracyStudy:
    rng = np.random.default_rng(seed)
    model = ne.growth_model()
    _, ys, _ = ne.simulate_model(model, 50, rng, x_start=[0.1])
    sis = ne.particle_filter(model, ys, n_particles, rng, resampling="none")
    sir = ne.particle_filter(model, ys, n_particles, rng)
    const = ne.linear_model([[1.0]], [[1.0]], [[0.0]], [[0.01]], [0.0], [[1.0]], name="constant")
    _, yc, _ = ne.simulate_model(const, 50, rng)
    plain = ne.particle_filter(const, yc, n_particles, rng, threshold=1.0)
    rough = ne.particle_filter(const, yc, n_particles, rng, threshold=1.0, roughening=0.2)
    kf = km.kalman_filter(yc, [0.0], [[1.0]], [[1.0]], [[1.0]], [[0.0]], [[0.01]])
    return DegeneracyStudy(sis.ess, sir.ess, plain.unique, rough.unique, plain.particles[0], rough.particles[0],
                           float(kf.x[-1, 0]), float(np.sqrt(kf.P[-1, 0, 0])), n_particles)


def degeneracy_figure(d: DegeneracyStudy):
    fig, (ax, ax2, ax3) = new_figure(1, 3, figsize=(11.0, 4.0))
    k = np.arange(1, d.ess_sis.size + 1)
    ax.semilogy(k, d.ess_sis, color="tab:red", lw=2, label="no resampling (SIS)")
    ax.semilogy(k, d.ess_sir, color="tab:green", lw=2, label="resample when ESS < N/2")
    ax.axhline(d.n_particles / 2, color="gray", ls="--", lw=1)
    ax.set_xlabel("time step k")
    ax.set_ylabel("effective sample size")
    ax.set_title(f"growth model, N = {d.n_particles}: weight degeneracy")
    ax.set_ylim(0.5, 60 * d.n_particles)               # the legend above N, where no curve goes
    ax.legend(fontsize=10, loc="upper right")
    k2 = np.arange(1, d.unique_plain.size + 1)
    ax2.semilogy(k2, d.unique_plain, color="tab:red", lw=2, label="resampling only")
    ax2.semilogy(k2, d.unique_rough, color="tab:green", lw=2, ls="--", label="with roughening γ = 0.2")
    ax2.set_xlabel("time step k")
    ax2.set_ylabel("distinct particle values")
    ax2.set_title("a constant (Q = 0): impoverishment")
    ax2.legend(fontsize=10)
    lo, hi = d.kf_mean - 4 * d.kf_sd, d.kf_mean + 4 * d.kf_sd
    for vals, c, ls, label in ((d.final_plain, "tab:red", "-", f"resampling only: {np.unique(d.final_plain).size} "
                                                              "distinct values"),
                               (d.final_rough, "tab:green", "--", "with roughening")):
        v = np.sort(vals)
        ax3.step(v, np.arange(1, v.size + 1) / v.size, where="post", color=c, ls=ls, lw=2, label=label)
    t = np.linspace(lo, hi, 200)
    ax3.plot(t, scipy.stats.norm.cdf(t, d.kf_mean, d.kf_sd), color="black", lw=1.5, ls=":",
             label="exact posterior (KF)")
    ax3.set_xlim(lo, hi)
    ax3.set_xlabel("value of the constant")
    ax3.set_ylabel("fraction of particles below")
    ax3.set_ylim(-0.03, 1.6)                       # the legend above the distribution functions
    ax3.set_yticks(np.linspace(0.0, 1.0, 6))
    ax3.set_title("particles at k = 50 (distribution fn.)")
    ax3.legend(fontsize=10, loc="upper left")
    _no_minor_ticks(fig.axes)
    return fig


@dataclass(frozen=True)
class Convergence:
    sizes: np.ndarray
    mean_err: np.ndarray    #: RMS of (PF mean - KF mean) / KF std
    var_err: np.ndarray     #: RMS of PF var / KF var - 1
    slope_mean: float
    slope_var: float


def pf_kf_convergence(sizes=(100, 300, 1000, 3000, 10000), n_seeds: int = 6, N: int = 20) -> Convergence:
    """PF vs KF on the constant-velocity model observed in position noise (chapter 10's example)."""
    m = km.constant_velocity_model(1.0, 0.1, 1.0)
    A, C, GQG, R = m["A"], m["C"], m["G"] @ m["Q"] @ m["G"].T, m["R"]
    model = ne.linear_model(A, C, GQG, R, [0.0, 1.0], np.diag([4.0, 1.0]))
    sizes = np.asarray(sizes)
    me, ve = np.zeros(sizes.size), np.zeros(sizes.size)
    for seed in range(n_seeds):
        rng = np.random.default_rng(seed)
        _, ys, _ = ne.simulate_model(model, N, rng)
        kf = km.kalman_filter(ys, A @ model.x0, A @ model.P0 @ A.T + GQG, A, C, GQG, R)
        sd = np.sqrt(np.einsum("kii->ki", kf.P))
        for i, Np in enumerate(sizes):
            pf = ne.particle_filter(model, ys, int(Np), rng)
            me[i] += np.mean(((pf.x - kf.x) / sd) ** 2)
            ve[i] += np.mean((pf.P[:, 0, 0] / kf.P[:, 0, 0] - 1) ** 2)
    me, ve = np.sqrt(me / n_seeds), np.sqrt(ve / n_seeds)
    return Convergence(sizes, me, ve, ne.loglog_slope(sizes, me), ne.loglog_slope(sizes, ve))


def convergence_figure(c: Convergence):
    fig, ax = new_figure(figsize=(7.5, 4.3))
    ax.loglog(c.sizes, c.mean_err, "o-", color="tab:blue", lw=2, label=f"mean (fitted slope {c.slope_mean:.2f})")
    ax.loglog(c.sizes, c.var_err, "s-", color="tab:orange", lw=2, label=f"variance (fitted slope {c.slope_var:.2f})")
    ref = c.mean_err[0] * (c.sizes / c.sizes[0]) ** -0.5
    ax.loglog(c.sizes, ref, "k:", lw=1.2, label=r"$\propto N^{-1/2}$")
    ax.set_xlabel("number of particles N")
    ax.set_ylabel("RMS error relative to the KF")
    ax.set_title("linear-Gaussian model: the PF converges to the KF")
    ax.legend(fontsize=10)
    _no_minor_ticks(fig.axes)
    return fig


# --- the growth model -------------------------------------------------------------------------

GROWTH_GRID = np.linspace(-40.0, 40.0, 1601)
GROWTH_SEED = 7


@dataclass(frozen=True)
class GrowthRun:
    xs: np.ndarray
    ys: np.ndarray
    grid: ne.GridFilterResult
    estimates: dict          #: name -> (N,) estimate
    rmse: dict


@functools.lru_cache(maxsize=4)
def growth_run(seed: int = GROWTH_SEED, n_particles: int = 1000) -> GrowthRun:
    """Simon (2006) Example 15.1: 50 steps; EKF, UKF, PF and the exact grid filter."""
    model = ne.growth_model()
    rng = np.random.default_rng(seed)
    xs, ys, _ = ne.simulate_model(model, 50, rng, x_start=[0.1])
    g = ne.grid_filter(model, ys, GROWTH_GRID)
    est = {"EKF": ne.extended_kalman_filter(model, ys).x[:, 0], "UKF": ne.unscented_filter(model, ys).x[:, 0],
           f"PF ({n_particles})": ne.particle_filter(model, ys, n_particles, rng).x[:, 0],
           "exact posterior mean (grid)": g.mean}
    rmse = {k: float(np.sqrt(np.mean((xs[:, 0] - v) ** 2))) for k, v in est.items()}
    return GrowthRun(xs, ys, g, est, rmse)


def growth_figure(r: GrowthRun):
    fig, (ax, ax2) = new_figure(2, 1, figsize=(11.0, 7.6), sharex=True)
    k = np.arange(1, r.xs.shape[0] + 1)
    dens = np.sqrt(r.grid.posterior.T)       # square root: both modes visible
    ax.imshow(dens, origin="lower", aspect="auto", cmap="Greys",
              extent=(0.5, k[-1] + 0.5, GROWTH_GRID[0], GROWTH_GRID[-1]))
    ax.plot(k, r.xs[:, 0], "o", color="gold", mec="black", ms=5, label="true state")
    ax.set_ylabel("state x")
    ax.set_ylim(-30, 30)
    ax.set_title("exact filtering density (grid, shaded) and the true state: often two modes, ±|x|")
    ax.legend(fontsize=10, loc="upper right")
    colors = {"EKF": "tab:red", "UKF": "tab:blue", "exact posterior mean (grid)": "black"}
    ax2.plot(k, r.xs[:, 0], "o", color="gold", mec="black", ms=5, label="true state")
    for name, v in r.estimates.items():
        ax2.plot(k, v, lw=1.8 if name.startswith("exact") else 1.4, color=colors.get(name, "tab:green"),
                 ls=":" if name.startswith("exact") else "-", label=f"{name}: RMSE {r.rmse[name]:.2f}")
    ax2.set_xlabel("time step k")
    ax2.set_ylabel("state x")
    ax2.set_ylim(-30, 30)
    ax2.set_title("estimates (posterior means)")
    ax2.legend(fontsize=10, loc="upper center", ncol=3, bbox_to_anchor=(0.5, -0.18))
    return fig


@dataclass(frozen=True)
class ParticleCountStudy:
    sizes: np.ndarray
    rmse_pf: np.ndarray       #: median over runs of the PF's RMSE
    rmse_opt: float           #: median over runs of the exact filter's RMSE
    rmse_ekf: float
    rmse_ukf: float
    dist: np.ndarray          #: median RMS distance of the PF mean from the exact mean


def particle_count_study(sizes=(10, 30, 100, 300, 1000), n_runs: int = 6) -> ParticleCountStudy:
    model = ne.growth_model()
    sizes = np.asarray(sizes)
    pf, dist = np.zeros((n_runs, sizes.size)), np.zeros((n_runs, sizes.size))
    opt, ekf, ukf = np.zeros(n_runs), np.zeros(n_runs), np.zeros(n_runs)
    rm = lambda e: float(np.sqrt(np.mean(e**2)))  # noqa: E731
    for s in range(n_runs):
        rng = np.random.default_rng(100 + s)
        xs, ys, _ = ne.simulate_model(model, 50, rng, x_start=[0.1])
        g = ne.grid_filter(model, ys, GROWTH_GRID)
        opt[s] = rm(xs[:, 0] - g.mean)
        ekf[s] = rm(xs[:, 0] - ne.extended_kalman_filter(model, ys).x[:, 0])
        ukf[s] = rm(xs[:, 0] - ne.unscented_filter(model, ys).x[:, 0])
        for i, Np in enumerate(sizes):
            x = ne.particle_filter(model, ys, int(Np), rng).x[:, 0]
            pf[s, i], dist[s, i] = rm(xs[:, 0] - x), rm(g.mean - x)
    return ParticleCountStudy(sizes, np.median(pf, axis=0), float(np.median(opt)), float(np.median(ekf)),
                              float(np.median(ukf)), np.median(dist, axis=0))


def particle_count_figure(p: ParticleCountStudy):
    fig, ax = new_figure(figsize=(8.0, 4.4))
    ax.semilogx(p.sizes, p.rmse_pf, "o-", color="tab:green", lw=2, label="PF: RMSE to the truth")
    ax.semilogx(p.sizes, p.dist, "s--", color="tab:green", lw=1.5, label="PF: RMS distance to the exact mean")
    ax.axhline(p.rmse_opt, color="black", ls=":", lw=1.5, label=f"exact filter: {p.rmse_opt:.2f}")
    ax.axhline(p.rmse_ekf, color="tab:red", lw=1.5, label=f"EKF: {p.rmse_ekf:.2f}")
    ax.axhline(p.rmse_ukf, color="tab:blue", lw=1.5, label=f"UKF: {p.rmse_ukf:.2f}")
    ax.set_ylim(0, max(p.rmse_ekf, p.rmse_ukf, float(p.rmse_pf.max())) * 1.15)
    ax.set_xlabel("number of particles N")
    ax.set_ylabel("RMSE over 50 steps (median of 6 runs)")
    ax.set_title("growth model: how many particles are needed")
    ax.legend(fontsize=10, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=3, frameon=False)
    _no_minor_ticks(fig.axes)
    return fig


# ------------------------------------------------------------------------------------------
# Widget 2: the particle filter at one step (growth model)
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class OneStepData:
    step: int
    n_particles: int
    method: str
    seed: int
    prior: np.ndarray         #: prior particles
    weights: np.ndarray
    resampled: np.ndarray     #: resampled particles
    ess: float
    distinct: int
    pf_mean: float
    exact_mean: float
    share_negative: float     #: resampled particles at x < 0
    exact_share_negative: float
    exact_prior: np.ndarray   #: grid densities
    exact_post: np.ndarray
    likelihood: np.ndarray
    y: float


def one_step_figure(d: OneStepData):
    fig, axes = fixed_figure(1, 3, figsize=(11.0, 4.5), left=0.065, right=0.965, bottom=0.13, top=0.9, wspace=0.3)
    grid = GROWTH_GRID
    lo_hi = (-30.0, 30.0)
    bins = np.linspace(lo_hi[0], lo_hi[1], 121)
    ax = axes[0]
    ax.stairs(np.histogram(d.prior, bins=bins, density=True)[0], bins, fill=True, color="tab:blue", alpha=0.5,
              label="prior particles")          # one artist instead of 120 bars (a third of the redraw)
    ax.plot(grid, d.exact_prior, color="tab:blue", lw=2, label="exact prior (grid)")
    lik = d.likelihood / max(float(d.likelihood.max()), 1e-300) * float(d.exact_prior.max())
    ax.plot(grid, lik, color="tab:orange", lw=1.5, ls="--", label=f"likelihood of y = {d.y:.2f} (scaled)")
    ax.set_xlim(*lo_hi)
    ax.set_ylim(0.0, 1.8 * max(float(d.exact_prior.max()), float(np.histogram(d.prior, bins=bins, density=True)[0].max())))
    ax.set_xlabel("state x")
    ax.set_ylabel("density")
    ax.set_title(f"k = {d.step}: {d.n_particles} prior particles")
    ax.legend(fontsize=10, loc="upper left")
    ax = axes[1]
    show = slice(None, None, max(1, d.n_particles // 2000))       # at most 2000 lines (drawing time)
    xs_, ws_ = d.prior[show], d.weights[show] * d.n_particles
    seg_x = np.column_stack([xs_, xs_, np.full(xs_.size, np.nan)]).ravel()      # one line of NaN-separated
    seg_y = np.column_stack([np.zeros(xs_.size), ws_, np.full(xs_.size, np.nan)]).ravel()   # segments: fast
    ax.plot(seg_x, seg_y, color="tab:purple", lw=1.5)
    ax.set_xlim(*lo_hi)
    ax.set_ylim(0, float(np.max(d.weights * d.n_particles)) * 1.1)
    ax.set_xlabel("state x")
    ax.set_ylabel("normalized weight x N")
    ax.set_title(f"weights: ESS {d.ess:.0f} ({100 * d.ess / d.n_particles:.0f} % of N)")
    ax = axes[2]
    ax.stairs(np.histogram(d.resampled, bins=bins, density=True)[0], bins, fill=True, color="tab:green", alpha=0.5,
              label=f"resampled ({d.method})")
    ax.plot(grid, d.exact_post, color="black", lw=2, label="exact posterior (grid)")
    ax.axvline(d.exact_mean, color="black", ls=":", lw=1.5, label=f"exact mean {d.exact_mean:.2f}")
    ax.axvline(d.pf_mean, color="tab:green", ls="--", lw=1.5, label=f"weighted PF mean {d.pf_mean:.2f}")
    ax.set_xlim(*lo_hi)
    post_hist = np.histogram(d.resampled, bins=bins, density=True)[0]
    ax.set_ylim(0.0, 1.8 * max(float(d.exact_post.max()), float(post_hist.max())))
    ax.set_xlabel("state x")
    ax.set_ylabel("density")
    ax.set_title(f"resampled: {d.distinct} distinct, {100 * d.share_negative:.0f}% at x<0")
    ax.legend(fontsize=10, loc="upper left")
    fast_axes(axes)
    return fig


def _sample_density(grid, p, n, rng):
    """``n`` draws from a density tabulated on an equally spaced grid (inverse CDF, linear within cells)."""
    dx = grid[1] - grid[0]
    c = np.concatenate([[0.0], np.cumsum((p[1:] + p[:-1]) * 0.5 * dx)])
    c /= c[-1]
    return np.interp(rng.random(n), c, grid)


def one_step_view(n_particles: int = 1000, method: str = "systematic", step: int = 44, seed: int = 0) -> ViewResult:
    """The particle filter at one step of the growth model: draw from the prior, weight, resample.

    The prior particles are drawn from the **exact** predicted density of that step (the grid
    filter on the fixed data of :func:`growth_run`), so that the widget shows one step in
    isolation; ``seed`` changes the draws only.
    """
    if n_particles not in ONE_STEP_COUNTS:
        raise ValueError(f"n_particles: must be one of {ONE_STEP_COUNTS}, got {n_particles!r}")
    if method not in ne.RESAMPLING_METHODS:
        raise ValueError(f"method: must be one of {ne.RESAMPLING_METHODS}, got {method!r}")
    run = growth_run()
    if not 1 <= step <= run.ys.shape[0]:
        raise ValueError(f"step: must be in [1, {run.ys.shape[0]}], got {step}")
    model = ne.growth_model()
    j = step - 1
    rng = np.random.default_rng(seed)
    prior = _sample_density(GROWTH_GRID, run.grid.prior[j], n_particles, rng)
    ll = model.log_likelihood(run.ys[j], prior[None, :])
    w = np.exp(ll - ll.max())
    w /= w.sum()
    idx = ne.resample(w, method, rng)
    lik = np.exp(model.log_likelihood(run.ys[j], GROWTH_GRID[None, :]))
    data = OneStepData(step, n_particles, method, seed, prior, w, prior[idx], ne.effective_sample_size(w),
                       int(np.count_nonzero(np.bincount(idx, minlength=n_particles))), float(prior @ w),
                       float(run.grid.mean[j]), float(np.mean(prior[idx] < 0)),
                       float(run.grid.posterior[j, GROWTH_GRID < 0].sum() * (GROWTH_GRID[1] - GROWTH_GRID[0])),
                       run.grid.prior[j], run.grid.posterior[j], lik, float(run.ys[j, 0]))
    readout = (f"k={step}, N={n_particles}, {method}: ESS {data.ess:.1f} ({100 * data.ess / n_particles:.1f} %), "
               f"{data.distinct} distinct after resampling, {100 * data.share_negative:.0f} % of them at x < 0 "
               f"(exact {100 * data.exact_share_negative:.0f} %); weighted mean {data.pf_mean:.3f} vs exact "
               f"{data.exact_mean:.3f}")
    return ViewResult(readout=readout, figure=one_step_figure(data), data=data)


ONE_STEP_COUNTS = (10, 30, 100, 300, 1000, 3000, 10000, 30000, 100000)

ONE_STEP = Widget(
    view=one_step_view,
    controls={"n_particles": Choice("particles", ONE_STEP_COUNTS),
              "method": Choice("resampling", ne.RESAMPLING_METHODS),
              "step": IntControl("step k", 1, 50),
              "seed": IntControl("seed", 0, 20)},
    data_type=OneStepData,
    title="the particle filter at one step",
    try_this="At step 44 the posterior has two modes (42 % of it at x < 0); lower the particles to 30 and change "
             "the seed: the ESS is 7 to 10, the share of resampled particles at x < 0 swings between about 15 and "
             "65 % (seeds 0-5); at 10000 it stays within a point or two of 42 %.",
    moves=({"n_particles": 30}, {"n_particles": 100000}, {"method": "multinomial"}, {"step": 30, "seed": 5}),
)

WIDGETS = (COMPARISON, ONE_STEP)


# ------------------------------------------------------------------------------------------
# 5. Smoothing
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SmootherRun:
    xs: np.ndarray
    kf: km.KFResult
    rts: ne.SmootherResult
    batch_x: np.ndarray
    batch_P: np.ndarray


def smoother_run(N: int = 60, seed: int = 4) -> SmootherRun:
    """Constant-velocity target (chapter 10), position measured; full-rank process noise for the batch form."""
    m = km.constant_velocity_model(1.0, 0.05, 4.0)
    A, C, R = m["A"], m["C"], m["R"]
    Q = m["G"] @ m["Q"] @ m["G"].T + 1e-4 * np.eye(2)
    x0, P0 = np.array([0.0, 1.0]), np.diag([25.0, 1.0])
    rng = np.random.default_rng(seed)
    xs, ys = km.simulate(A, C, Q, R, x0 + np.sqrt(np.diag(P0)) * rng.standard_normal(2), N, rng)
    kf = km.kalman_filter(ys, x0, P0, A, C, Q, R)
    rts = ne.rts_smoother(kf.x, kf.P, kf.x_prior, kf.P_prior, A)
    bx, bP, _ = ne.batch_smoother(ys, x0, P0, A, C, Q, R)
    return SmootherRun(xs, kf, rts, bx, bP)


def smoother_figure(s: SmootherRun):
    fig, axes = new_figure(1, 2, figsize=(11.0, 4.2))
    k = np.arange(s.xs.shape[0])
    for ax, i, unit, name in zip(axes, (0, 1), ("m", "m/s"), ("position", "velocity")):
        for x, P, c, label in ((s.kf.x, s.kf.P, "tab:blue", "filter"), (s.rts.x, s.rts.P, "tab:green", "RTS smoother")):
            sd = np.sqrt(P[:, i, i])
            ax.fill_between(k, -2 * sd, 2 * sd, color=c, alpha=0.2)
            ax.plot(k, s.xs[:, i] - x[:, i], color=c, lw=1.4, label=f"{label}: RMSE "
                    f"{np.sqrt(np.mean((s.xs[:, i] - x[:, i]) ** 2)):.2f} {unit}")
        ax.axhline(0, color="gray", lw=0.6)
        ax.set_xlabel("time step k")
        ax.set_ylabel(f"{name} error ({unit})")
        ax.set_title(f"{name}: error and ±2σ")
        ax.legend(fontsize=10, loc="upper right")
    return fig


# ------------------------------------------------------------------------------------------
# 6. Maximum likelihood, the Cramer-Rao bound, joint state-parameter estimation
# ------------------------------------------------------------------------------------------

LL_Q, LL_R, LL_N = 0.1, 1.0, 100


def local_level_data(q: float = LL_Q, r: float = LL_R, N: int = LL_N, seed: int = 0) -> np.ndarray:
    """Random walk ``x_k = x_{k-1} + w`` (variance q) seen in noise (variance r): the local-level model."""
    model = ne.linear_model([[1.0]], [[1.0]], [[q]], [[r]], [0.0], [[1.0]])
    return ne.simulate_model(model, N, np.random.default_rng(seed))[1]


def local_level_batch(M: int, q: float = LL_Q, r: float = LL_R, N: int = LL_N, seed: int = 1000) -> np.ndarray:
    """``M`` independent series of the local-level model at once, shape (M, N) (x_0 ~ N(0, 1))."""
    rng = np.random.default_rng(seed)
    x0 = rng.standard_normal((M, 1))
    xs = x0 + np.cumsum(math.sqrt(q) * rng.standard_normal((M, N)), axis=1)
    return xs + math.sqrt(r) * rng.standard_normal((M, N))


def local_level_loglik(ys, q, r) -> float:
    """KF log-likelihood of the local-level model (prior of x_1: N(0, 1 + q))."""
    return ne.kf_log_likelihood(ys, [0.0], [[1.0 + q]], [[1.0]], [[1.0]], [[q]], [[r]])


def local_level_surface(y, q_grid, r_grid) -> np.ndarray:
    """The log-likelihood of one local-level series on a (r, q) grid, from the stacked Gaussian.

    ``Sigma(q, r) = S0 + q S1 + r I`` is linear in both variances (``S0`` the prior's part, ``S1``
    the process noise's, :func:`helpers.nonlinear_estimation.output_moments`): one eigendecomposition
    of ``S0 + q S1`` per ``q`` gives every ``r`` (``log det = sum log(lam + r)``); the value equals the
    Kalman-filter likelihood (Sec. 9.6.1).
    """
    N = y.size
    S0 = ne.output_moments([0.0], [[1.0]], [[1.0]], [[1.0]], [[0.0]], [[1.0]], N)[1] - np.eye(N)
    S1 = ne.output_moments([0.0], [[2.0]], [[1.0]], [[1.0]], [[1.0]], [[1.0]], N)[1] - np.eye(N) - S0
    r = np.asarray(r_grid, dtype=float)[:, None]
    out = np.empty((r.size, len(q_grid)))
    for j, q in enumerate(q_grid):
        lam, V = np.linalg.eigh(S0 + q * S1)
        z2 = (V.T @ y) ** 2
        d = np.maximum(lam, 0.0)[None, :] + r
        out[:, j] = -0.5 * np.sum(np.log(d) + z2[None, :] / d, axis=1) - 0.5 * N * math.log(2 * math.pi)
    return out


def local_level_crb(q: float = LL_Q, r: float = LL_R, N: int = LL_N) -> np.ndarray:
    """Cramer-Rao bound of (q, r) for N samples of the local-level model (inverse Fisher information)."""
    def moments(th):
        return ne.output_moments([0.0], [[1.0 + th[0]]], [[1.0]], [[1.0]], [[th[0]]], [[th[1]]], N)
    return np.linalg.inv(ne.fisher_information(moments, [q, r]))


@dataclass(frozen=True)
class MLStudy:
    ys: np.ndarray
    q_grid: np.ndarray
    r_grid: np.ndarray
    surface: np.ndarray
    ml: ne.MLEstimate
    crb: np.ndarray
    r_hat: np.ndarray         #: Monte-Carlo ML estimates of r (q known)
    crb_r: float              #: CRB of r alone (q known)


ML_N = 200


def ml_study(n_trials: int = 200, seed: int = 0) -> MLStudy:
    """(q, r) by ML on one series of ``ML_N`` samples; r alone (q known) on ``n_trials`` series of ``LL_N``.

    The Monte-Carlo part uses :func:`helpers.nonlinear_estimation.ml_noise_variance`, the same
    likelihood in its eigen-factorization (one decomposition for all series), because the
    per-series Kalman-filter optimization would cost seconds here; the notebook shows the two
    likelihoods are equal.
    """
    ys = local_level_data(seed=seed, N=ML_N)
    qg, rg = np.linspace(0.02, 0.4, 25), np.linspace(0.65, 1.6, 40)
    surf = local_level_surface(ys[:, 0], qg, rg)
    ml = ne.ml_estimate(lambda th: local_level_loglik(ys, th[0], th[1]), [0.3, 0.5])
    crb = local_level_crb(N=ML_N)
    prior = ([0.0], [[1.0 + LL_Q]], [[1.0]], [[1.0]], [[LL_Q]])
    Sigma0 = ne.output_moments(*prior, [[1.0]], LL_N)[1] - np.eye(LL_N)      # the covariance without the noise
    Y = local_level_batch(n_trials, seed=1000)
    r_hat = ne.ml_noise_variance(Y, Sigma0)

    def moments(th):
        return ne.output_moments(*prior, [[th[0]]], LL_N)
    crb_r = float(np.linalg.inv(ne.fisher_information(moments, [LL_R]))[0, 0])
    return MLStudy(ys, qg, rg, surf, ml, crb, r_hat, crb_r)


def ml_figure(s: MLStudy):
    fig, (ax, ax2) = new_figure(1, 2, figsize=(11.0, 4.6))
    levels = s.surface.max() - np.array([20, 10, 6, 3, 1, 0.3])[::-1][::-1]
    cs = ax.contour(s.q_grid, s.r_grid, s.surface, levels=np.sort(levels), colors="tab:blue", linewidths=1)
    ax.clabel(cs, fmt=lambda v: f"{v - s.surface.max():.1f}", fontsize=10)
    ax.plot([LL_Q], [LL_R], "*", color="gold", mec="black", ms=15, label="true (q, r)")
    ax.plot([s.ml.theta[0]], [s.ml.theta[1]], "x", color="tab:red", ms=11, mew=2.5, label="ML estimate")
    e = _ellipse(s.ml.theta, s.crb)
    ax.plot(e[0], e[1], color="tab:red", lw=1.5, label="2σ Cramér-Rao ellipse")
    ax.set_xlabel("process noise variance q")
    ax.set_ylabel("measurement noise variance r")
    ax.set_title(f"KF log-likelihood minus its maximum (M = {ML_N} samples)")
    ax.legend(fontsize=10, loc="upper right")
    sd = math.sqrt(s.crb_r)
    heights = ax2.hist(s.r_hat, bins=20, density=True, color="tab:blue", alpha=0.5,
                       label=f"ML estimates of r ({s.r_hat.size} runs)")[0]
    t = np.linspace(LL_R - 4 * sd, LL_R + 4 * sd, 200)
    ax2.plot(t, scipy.stats.norm.pdf(t, LL_R, sd), color="black", lw=2, label=f"N(r, CRB), sd {sd:.3f}")
    ax2.axvspan(LL_R - 2 * sd, LL_R + 2 * sd, color="gray", alpha=0.15, label="r ± 2 sqrt(CRB)")
    ax2.set_ylim(0.0, 1.5 * max(float(heights.max()), 1.0 / (sd * math.sqrt(2 * math.pi))))   # room for the legend
    ax2.set_xlabel("estimate of r")
    ax2.set_ylabel("density")
    ax2.set_title(f"q known, M = {LL_N} samples: spread of the ML estimate")
    ax2.legend(fontsize=10, loc="upper right")
    return fig


@dataclass(frozen=True)
class JointRun:
    us: np.ndarray
    xs: np.ndarray
    ys: np.ndarray
    ekf: ne.GaussianFilterResult
    ukf: ne.GaussianFilterResult
    ls: np.ndarray            #: (a, b) from the ARX least-squares fit of chapter 7
    ls_se: np.ndarray
    ml: ne.MLEstimate
    truth: tuple


JOINT = dict(a=0.9, b=0.5, q=0.01, r=0.25, N=600)


def joint_run(seed: int = 0) -> JointRun:
    a, b, q, r, N = JOINT["a"], JOINT["b"], JOINT["q"], JOINT["r"], JOINT["N"]
    rng = np.random.default_rng(seed)
    us = np.sign(rng.standard_normal(N))
    plant = ne.augmented_first_order_model(us, q=q, r=r, a=a, b=b, x0=(0.0,), P0=(0.01,))
    xs, ys, _ = ne.simulate_model(plant, N, rng, x_start=[0.0])
    model = ne.augmented_first_order_model(us, q=q, r=r)
    ekf, ukf = ne.extended_kalman_filter(model, ys), ne.unscented_filter(model, ys)
    # chapter 7's ARX fit of y_k on (y_{k-1}, u_{k-1}); us[k] drives the step into ys[k], so the input
    # sequence aligned with the outputs is us shifted by one
    Phi, y = idf.arx_regression(ys[:, 0], np.append(us[1:], 0.0), 1, 1)
    theta = idf.ls_estimate(Phi, y)
    resid = y - Phi @ theta
    se = np.sqrt(np.diag(resid.var() * np.linalg.inv(Phi.T @ Phi)))
    us_kf = np.append(us[1:], 0.0)
    ml = ne.ml_estimate(lambda th: ne.kf_log_likelihood(ys, [th[1] * us[0]], [[q]], [[th[0]]], [[1.0]], [[q]],
                                                        [[r]], B=[[th[1]]], us=us_kf),
                        ekf.x[-1, 1:], positive=False)      # started at the filter's estimate
    return JointRun(us, xs, ys, ekf, ukf, np.array([-theta[0], theta[1]]), se, ml, (a, b))


def band_share(res: ne.GaussianFilterResult, truth=(JOINT["a"], JOINT["b"]), start: int = 100) -> np.ndarray:
    """Share of the steps ``k >= start`` of one run at which ``|estimate - truth| <= 2 sd``, for ``a`` and ``b``."""
    sd = np.sqrt(np.stack([res.P[start:, 1, 1], res.P[start:, 2, 2]], axis=1))
    return np.mean(np.abs(res.x[start:, 1:3] - np.asarray(truth)) <= 2 * sd, axis=0)


def joint_coverage(n_runs: int = 20, steps=(100, 300, 600)) -> np.ndarray:
    """Over ``n_runs`` seeded runs (seeds 0, 1, ...), the share in which the truth lies inside the augmented
    EKF's ``±2 sd`` at each of ``steps`` (1-based), for ``a`` and ``b``: an array of shape (len(steps), 2)."""
    a, b, q, r, N = JOINT["a"], JOINT["b"], JOINT["q"], JOINT["r"], JOINT["N"]
    hits = np.zeros((len(steps), 2))
    for seed in range(n_runs):
        rng = np.random.default_rng(seed)          # the same draws as joint_run(seed)
        us = np.sign(rng.standard_normal(N))
        plant = ne.augmented_first_order_model(us, q=q, r=r, a=a, b=b, x0=(0.0,), P0=(0.01,))
        _, ys, _ = ne.simulate_model(plant, N, rng, x_start=[0.0])
        ekf = ne.extended_kalman_filter(ne.augmented_first_order_model(us, q=q, r=r), ys)
        for i, k in enumerate(steps):
            sd = np.sqrt([ekf.P[k - 1, 1, 1], ekf.P[k - 1, 2, 2]])
            hits[i] += np.abs(ekf.x[k - 1, 1:3] - [a, b]) <= 2 * sd
    return hits / n_runs


def joint_figure(j: JointRun):
    fig, axes = new_figure(1, 2, figsize=(11.0, 4.4))
    k = np.arange(1, j.ys.shape[0] + 1)
    for ax, i, name in zip(axes, (1, 2), ("a", "b")):
        for res, c in ((j.ekf, "tab:red"), (j.ukf, "tab:blue")):
            sd = np.sqrt(res.P[:, i, i])
            ax.fill_between(k, res.x[:, i] - 2 * sd, res.x[:, i] + 2 * sd, color=c, alpha=0.15)
            ax.plot(k, res.x[:, i], color=c, lw=1.4, label=f"augmented {res.method}: {res.x[-1, i]:.3f}")
        ax.axhline(j.truth[i - 1], color="black", lw=1.5, label=f"true {name} = {j.truth[i - 1]:g}")
        ax.axhline(j.ls[i - 1], color="tab:orange", ls="--", lw=1.5, label=f"ARX least squares: {j.ls[i - 1]:.3f}")
        ax.axhline(j.ml.theta[i - 1], color="tab:green", ls=":", lw=2, label=f"ML (KF likelihood): {j.ml.theta[i - 1]:.3f}")
        ax.set_xscale("log")
        ax.set_ylim(j.truth[i - 1] - 0.3, j.truth[i - 1] + 0.3)
        ax.set_xlabel("time step k (log scale)")
        ax.set_ylabel(f"estimate of {name}")
        ax.set_title(f"parameter {name}: estimate ±2σ")
        ax.legend(fontsize=10, loc="lower right")
    _no_minor_ticks(fig.axes)
    return fig


def rls_as_kalman(N: int = 60, sigma2: float = 0.3, p0: float = 100.0, seed: int = 2):
    """RLS (chapter 7) and the KF with A = I, Q = 0, C(k) = phi(k)^T, R = sigma^2, P_KF(0) = sigma^2 P_RLS(0)."""
    rng = np.random.default_rng(seed)
    n = 3
    Phi = rng.standard_normal((N, n))
    y = Phi @ np.array([1.0, -0.5, 2.0]) + math.sqrt(sigma2) * rng.standard_normal(N)
    rls = idf.rls(Phi, y, p0=p0)
    x, P = np.zeros(n), sigma2 * p0 * np.eye(n)
    for k in range(N):
        u = km.kf_update(x, P, [y[k]], Phi[k][None, :], [[sigma2]])
        x, P = u.x, u.P
    return rls.theta[-1], rls.P[-1], x, P


# ------------------------------------------------------------------------------------------
# Exercises
# ------------------------------------------------------------------------------------------

_EX_W = np.array([0.05, 0.4, 0.1, 0.3, 0.15])
_EX_U = 0.3
_EX_X = np.array([300.0, 400.0, -2.0, 4.0])


def _ess_solution():
    return float(1.0 / np.sum(_EX_W**2))


def _systematic_solution():
    N = _EX_W.size
    c = np.cumsum(_EX_W)
    idx = np.searchsorted(c, (_EX_U + np.arange(N)) / N, side="right")
    return np.bincount(idx, minlength=N).astype(float)


def _jacobian_solution():
    return ne.tracking_model("range-bearing").H(_EX_X)


def _rls_solution():
    _, P_rls, _, _ = rls_as_kalman()
    return 0.3 * P_rls


def _observer_spec(answer):
    m = km.constant_velocity_model(1.0, 0.05, 1.0)
    A, C, G, Q, R = m["A"], m["C"], m["G"], m["Q"], m["R"]
    L = as_answer_array(answer, "L")
    if L.shape != (2, 1):
        if L.size == 2:
            L = L.reshape(2, 1)
        else:
            return wrong(f"L has shape {L.shape}, expected (2, 1) (one column: y is a scalar)")
    rho = float(np.max(np.abs(np.linalg.eigvals(A - L @ C))))
    trace_kf = float(np.trace(ne.observer_error_covariance(A, C, Q, R, ne.kalman_observer_gain(A, C, Q, R, G=G), G=G)))

    def fast(_):
        return rho <= 0.6, f"observer poles at radius {rho:.3f} (need <= 0.6)"

    def accurate(_):
        if rho >= 1:
            return False, "the observer is unstable"
        tr = float(np.trace(ne.observer_error_covariance(A, C, Q, R, L, G=G)))
        return tr <= 3.0 * trace_kf, f"trace of the error covariance {tr:.3g} = {tr / trace_kf:.2f} x the KF's (need <= 3)"

    return spec_feedback(L, [("stability", lambda _: (rho < 1, f"spectral radius {rho:.3f}")),
                             ("speed", fast), ("accuracy", accurate)])


def _observer_solution():
    m = km.constant_velocity_model(1.0, 0.05, 1.0)
    return ss.observer_gain(m["A"], m["C"], [0.55, 0.54]).K


EXERCISES = (
    Exercise(
        id="9.1", title="effective sample size",
        statement="Five particles have the normalized weights w = [0.05, 0.4, 0.1, 0.3, 0.15]. Compute their "
                  "effective sample size $N_\\mathrm{eff} = 1/\\sum_i w_i^2$.",
        checker=lambda a: scalar_feedback(
            a, _ess_solution(), rtol=1e-6, what="N_eff",
            known=[(float(np.sum(_EX_W**2)), "that is sum w_i^2; the effective sample size is its reciprocal"),
                   (5.0, "5 is the number of particles: N_eff = N only for equal weights")]),
        solution=_ess_solution, expects="a number between 1 and 5",
        worked="w_ = np.array([0.05, 0.4, 0.1, 0.3, 0.15])\n"
               "solution = 1.0 / np.sum(w_**2)\n"
               "print(f'N_eff = {solution:.4f}; helper: {ne.effective_sample_size(w_):.4f}')",
        wrong=((float(np.sum(_EX_W**2)), "reciprocal"), (5.0, "equal weights"), ("3.5", "expected numbers"))),
    Exercise(
        id="9.2", title="systematic resampling by hand",
        statement="Resample the five particles of exercise 9.1 systematically with the single uniform $u = 0.3$: "
                  "the pointers are $(u + j)/5$, $j = 0..4$, and each selects the first particle whose cumulative "
                  "weight exceeds it. Give the number of copies of each particle (a list of five integers).",
        checker=lambda a: matrix_feedback(
            a, _systematic_solution(), rtol=1e-9, what="the copy counts",
            known=[(np.floor(5 * _EX_W), "those are floor(N w_i), only the deterministic part of residual "
                                        "resampling; the counts must sum to N = 5"),
                   (5 * _EX_W, "those are the expected counts N w_i; a resampling gives integers")]),
        solution=_systematic_solution, expects="five integers summing to 5",
        worked="w_ = np.array([0.05, 0.4, 0.1, 0.3, 0.15])\n"
               "pointers = (0.3 + np.arange(5)) / 5                  # 0.06, 0.26, 0.46, 0.66, 0.86\n"
               "idx = np.searchsorted(np.cumsum(w_), pointers, side='right')\n"
               "solution = np.bincount(idx, minlength=5)\n"
               "print('cumulative weights', np.cumsum(w_).round(2).tolist(), '-> counts', solution.tolist())",
        wrong=((np.floor(5 * _EX_W), "deterministic part"), (5 * _EX_W, "expected counts"),
               ([1, 2, 1], "shape"))),
    Exercise(
        id="9.3", title="the EKF's measurement Jacobian",
        statement="For the range-bearing sensor at the origin, $h(x) = [\\sqrt{p_x^2+p_y^2},\\ "
                  "\\mathrm{atan2}(p_y, p_x)]$ with the state $x = [p_x, p_y, v_x, v_y]$, compute the Jacobian "
                  "$H = \\partial h/\\partial x$ at $x = [300, 400, -2, 4]$ (a $2\\times4$ matrix; check it with "
                  "`numdiff.jacobian`).",
        checker=lambda a: matrix_feedback(
            a, _jacobian_solution(), rtol=1e-6, what="H",
            known=[(np.array([[0.6, 0.8, 0, 0], [-400 / 500, 300 / 500, 0, 0]]),
                    "the bearing row is missing a factor 1/d, d = sqrt(p_x^2 + p_y^2) the range: "
                    "∂ atan2(p_y, p_x)/∂(p_x, p_y) = [-p_y, p_x]/d^2"),
                   (np.array([[0.6, 0.8, 0, 0], [400 / 500**2, -300 / 500**2, 0, 0]]),
                    "the bearing row has the wrong sign: the bearing grows with p_y and falls with p_x "
                    "(in the first quadrant)")]),
        solution=_jacobian_solution, expects="a 2 x 4 matrix",
        worked="x_ = np.array([300.0, 400.0, -2.0, 4.0])\n"
               "d2 = x_[0]**2 + x_[1]**2                        # squared range d^2 (r is the noise variance)\n"
               "solution = np.array([[x_[0] / np.sqrt(d2), x_[1] / np.sqrt(d2), 0, 0], [-x_[1] / d2, x_[0] / d2, 0, 0]])\n"
               "h_ = lambda z: np.array([np.hypot(z[0], z[1]), np.arctan2(z[1], z[0])])\n"
               "print('H by central differences, to 6 decimals:', (np.round(numdiff.jacobian(h_, x_), 6) + 0.0).tolist())",
        wrong=((np.array([[0.6, 0.8, 0, 0], [-0.8, 0.6, 0, 0]]), "factor 1/d"),
               (np.array([[0.6, 0.8, 0, 0], [400 / 500**2, -300 / 500**2, 0, 0]]), "wrong sign"),
               (np.zeros((4, 2)), "transposed"))),
    Exercise(
        id="9.4", title="recursive least squares as a Kalman filter",
        statement="`theta_rls, P_rls, theta_kf, P_kf = ch.rls_as_kalman()` runs chapter 7's RLS with "
                  "$P(0) = 100I$ and the Kalman filter with $A = I$, $Q = 0$, $C(k) = \\phi(k)^T$ on the same "
                  "60 regressions with noise variance $\\sigma^2 = 0.3$. What must the KF's $R$ and $P(0)$ be "
                  "for the two estimates to agree, and what is then the KF's final covariance in terms of "
                  "`P_rls`? Give the final $3\\times3$ KF covariance.",
        checker=lambda a: matrix_feedback(
            a, _rls_solution(), rtol=1e-6, what="P_KF(N)", symmetric=True,
            known=[(rls_as_kalman()[1], "that is RLS's P(N) itself, which is the KF covariance only when "
                                        "sigma^2 = 1: with R = sigma^2 and P_KF(0) = sigma^2 P_RLS(0), "
                                        "P_KF = sigma^2 P_RLS; see ERRATA 9-1")]),
        solution=_rls_solution, expects="a symmetric 3 x 3 matrix",
        worked="theta_rls, P_rls, theta_kf, P_kf = ch.rls_as_kalman()     # R = 0.3, P_KF(0) = 0.3 * 100 I\n"
               "solution = 0.3 * P_rls\n"
               "print('theta_rls', np.round(theta_rls, 5).tolist(), ' theta_kf', np.round(theta_kf, 5).tolist())\n"
               "print(f'P_kf / P_rls elementwise: {(P_kf / P_rls).min():.6f} to {(P_kf / P_rls).max():.6f}')",
        wrong=((rls_as_kalman()[1], "ERRATA 9-1"), (np.eye(2), "shape"))),
    Exercise(
        id="9.5", title="an observer that is fast and still accurate (open)",
        statement="For the constant-velocity target of chapter 10 with $q = 0.05$, $r = 1$ "
                  "(`km.constant_velocity_model(1.0, 0.05, 1.0)`), design a predictor-observer gain $L$ "
                  "($2\\times1$) whose error poles lie inside the circle of radius 0.6 and whose steady-state "
                  "error covariance has a trace at most 3 times that of the steady-state Kalman filter "
                  "(`ne.observer_error_covariance`). Faster poles amplify the measurement noise: find the "
                  "compromise (chapter 2's `ss.observer_gain(A, C, poles).K` places the poles).",
        checker=_observer_spec,
        solution=_observer_solution, expects="a 2 x 1 gain matrix L",
        worked="m_ = km.constant_velocity_model(1.0, 0.05, 1.0)\n"
               "solution = ss.observer_gain(m_['A'], m_['C'], [0.55, 0.54]).K     # chapter 2's pole placement\n"
               "print('poles', np.round(np.linalg.eigvals(m_['A'] - solution @ m_['C']), 3).tolist())",
        wrong=((np.array([[1.0], [0.5]]), "not met"), (np.array([[0.2], [0.01]]), "not met"),
               (np.zeros(3), "shape"))),
)
