"""Presentation of chapter 10 (``notebooks/10_state_estimation.ipynb``): the Q/R tracking scenario
and the unscented-transform comparison, their figures, widgets and exercises. The algorithms are in
:mod:`helpers.kalman` and :mod:`helpers.unscented`."""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass

import numpy as np

from ..exercises import Exercise, as_answer_array, matrix_feedback, spec_feedback, wrong
from ..kalman import (RECURSION_FORMS, KFResult, chi2_band, consistency_verdict, constant_velocity_batch_covariance,
                      constant_velocity_model, covariance_for_gain, covariance_recursion, gain_monte_carlo, kalman_filter,
                      kf_predict, kf_update, nees, nees_band, nis, simulate, steady_state, steady_state_for_gain, wls)
from ..plotting import fast_axes, fixed_figure, new_figure
from ..unscented import (PENDULUM_DT, UT_MU, UT_P, Moments, check_mean_covariance, pendulum_f, pendulum_g,
                         polar_exact_moments, polar_to_cartesian, polar_to_cartesian_jacobian, sigma_points,
                         simulate_pendulum, ukf_step, unscented_kalman_filter, unscented_transform, ut_lambda,
                         ut_weights)
from ..validation import DefinitenessWarning, as_matrix, as_vector, check_int, check_scalar
from ..widgets import FloatControl, IntControl, LogControl, Refused, ViewResult, Widget


QR_STEPS = 200


QR_DT = 1.0


#: The filter's q/r on the grid of the expected-RMSE curve (the slider's range).
QR_RATIOS = np.logspace(-4, 2, 13)


@dataclass
class TrackingRun:
    """Everything the Q/R widget draws."""

    t: np.ndarray
    xs: np.ndarray
    ys: np.ndarray
    kf: KFResult
    nees: np.ndarray
    nis: np.ndarray
    nees_band: tuple
    nis_band: tuple
    rmse: np.ndarray
    verdict: str
    gain: np.ndarray          #: the filter's steady-state gain K (depends on q/r only)


def tracking_run(q_filter=0.01, r_filter=1.0, q_true=0.01, r_true=1.0, seed=0, n_steps=QR_STEPS):
    """Simulate the constant-velocity target with the true noise and filter it with (q, r)_filter.

    The true initial state is drawn from ``N(x0, P^-_true)`` and the filter starts from
    ``x0`` with its own steady-state prior covariance ``P^-(q_filter, r_filter)``: so the
    filter has no start-up transient, and scaling ``q_filter`` and ``r_filter`` by the same
    factor ``c`` scales every ``P(k)`` by ``c`` and leaves the gains, hence the estimates,
    unchanged.  The NEES/NIS averages skip the first 10 steps.
    """
    for name, v in (("q_filter", q_filter), ("q_true", q_true)):
        check_scalar(name, v, low=0.0, low_open=True)
    for name, v in (("r_filter", r_filter), ("r_true", r_true)):
        check_scalar(name, v, low=0.0, low_open=True)
    seed = check_int("seed", seed, low=0)
    filt = constant_velocity_model(QR_DT, q_filter, r_filter)
    xs, ys, kf, gain = _simulate_and_filter(q_filter, r_filter, q_true, r_true, seed, n_steps)
    e = kf.x - xs
    skip = 10
    ne = nees(e, kf.P)
    ni = nis(kf.innovation, kf.S)
    nb = nees_band(filt["A"], filt["C"], filt["Q"], filt["R"], n_steps - skip, G=filt["G"])   # correlated errors
    ib = chi2_band(1, n_steps - skip)                                                          # white innovations
    v1 = consistency_verdict(float(ne[skip:].mean()), nb)
    v2 = consistency_verdict(float(ni[skip:].mean()), ib)
    verdict = "consistent" if v1 == v2 == "consistent" else (v1 if v1 != "consistent" else v2)
    rmse = np.sqrt(np.mean(e[skip:] ** 2, axis=0))
    return TrackingRun(np.arange(n_steps) * QR_DT, xs, ys, kf, ne, ni, nb, ib, rmse, verdict, gain[:, 0].copy())


@functools.lru_cache(maxsize=64)
def _cv_steady_state(q: float, r: float):
    """:func:`helpers.kalman.steady_state` of the constant-velocity model (a pure function of q, r)."""
    m = constant_velocity_model(QR_DT, q, r)
    return steady_state(m["A"], m["C"], m["Q"], m["R"], G=m["G"])


def _simulate_and_filter(q_filter, r_filter, q_true, r_true, seed, n_steps):
    rng = np.random.default_rng(seed)
    true = constant_velocity_model(QR_DT, q_true, r_true)
    filt = constant_velocity_model(QR_DT, q_filter, r_filter)
    x0 = np.array([0.0, 1.0])
    P_true = _cv_steady_state(float(q_true), float(r_true))[0]
    P0, _, gain = _cv_steady_state(float(q_filter), float(r_filter))
    x_start = x0 + np.linalg.cholesky(P_true) @ rng.standard_normal(2)    # truth drawn from its prior
    xs, ys = simulate(true["A"], true["C"], true["Q"], true["R"], x_start, n_steps, rng, G=true["G"])
    kf = kalman_filter(ys, x0, P0, filt["A"], filt["C"], filt["Q"], filt["R"], G=filt["G"])
    return xs, ys, kf, gain


def nees_false_alarm_rates(n_runs: int = 200, q: float = 0.01, r: float = 1.0, n_steps: int = QR_STEPS):
    """How often a perfectly tuned filter (filter noise = true noise) falls outside the 95 % band of
    its time-averaged NEES, on ``n_runs`` seeded runs: with the band of correlated errors
    (:func:`helpers.kalman.nees_band`) and with the chi-square band of independent values
    (:func:`helpers.kalman.chi2_band`). Returns ``(rate, naive_rate, band, naive_band)``."""
    n_runs = check_int("n_runs", n_runs, low=1)
    skip = 10
    m = constant_velocity_model(QR_DT, q, r)
    band = nees_band(m["A"], m["C"], m["Q"], m["R"], n_steps - skip, G=m["G"])
    naive = chi2_band(2, n_steps - skip)
    values = []
    for seed in range(n_runs):
        xs, _, kf, _ = _simulate_and_filter(q, r, q, r, seed, n_steps)
        values.append(float(nees(kf.x - xs, kf.P)[skip:].mean()))
    v = np.array(values)
    return (float(np.mean((v < band[0]) | (v > band[1]))), float(np.mean((v < naive[0]) | (v > naive[1]))),
            band, naive)


@functools.lru_cache(maxsize=16)
def expected_rmse_curve(q_true: float, r_true: float, ratios: tuple = tuple(QR_RATIOS)):
    """Expected steady-state position RMSE (m) of the filter with gain ``K(q/r)`` on the target
    with the true noise, for each filter ratio ``q/r`` in ``ratios``: ``sqrt(P(K)_11)`` with
    ``P(K)`` from :func:`helpers.kalman.steady_state_for_gain`.  Its minimum is at the true ratio."""
    true = constant_velocity_model(QR_DT, q_true, r_true)
    out = []
    for ratio in ratios:
        K = _cv_steady_state(float(ratio), 1.0)[2]
        P = steady_state_for_gain(true["A"], true["C"], true["Q"], true["R"], K, G=true["G"])[1]
        out.append(float(np.sqrt(P[0, 0])))
    return np.array(ratios), np.array(out)


def qr_figure(run: TrackingRun, *, q_over_r: float, r_filter: float, q_true: float, r_true: float,
              title: str = ""):
    """Six panels. Top: position and velocity errors (truth - estimate, +-2 sigma), innovations.
    Bottom: NEES/NIS against their bands; the same two statistics for every other filter r at
    this q/r (they scale like 1/r, the estimates do not change); the expected position RMSE
    against the filter's q/r (it depends on nothing else)."""
    fig, axes = fixed_figure(2, 3, figsize=(11.0, 7.4), left=0.075, right=0.985, bottom=0.085,
                             top=0.9, wspace=0.42, hspace=0.5)
    t, kf = run.t, run.kf
    skip = 10
    for i, (ax, name, unit) in enumerate(zip(axes[0, :2], ("position", "velocity"), ("m", "m/s"))):
        err = run.xs[:, i] - kf.x[:, i]
        sd = np.sqrt(kf.P[:, i, i])
        ax.fill_between(t, -2 * sd, 2 * sd, color="tab:blue", alpha=0.25, label=r"$\pm 2\sigma$ of filter")
        ax.plot(t, err, color="black", lw=1.0, label=r"error $x - \hat{x}$")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{name} error ({unit})")
        ax.set_title(f"{name}: RMSE {run.rmse[i]:.3g} {unit}")
        lim = max(float(np.max(np.abs(err))), 2 * float(np.max(sd)), 1e-6)
        ax.set_ylim(-1.6 * lim, 1.6 * lim)       # the top third is kept free for the legend
        ax.legend(loc="upper left", fontsize=10, ncol=2, frameon=False, handlelength=1.5, columnspacing=1.0)
    ax = axes[0, 2]
    s = np.sqrt(kf.S[:, 0, 0])
    ax.fill_between(t, -2 * s, 2 * s, color="tab:orange", alpha=0.3, label=r"$\pm 2\sqrt{P_{yy}}$")
    ax.plot(t, kf.innovation[:, 0], color="tab:red", lw=0.9, label=r"$y - C\hat x^-$")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("innovation (m)")
    ax.set_title("innovation sequence")
    lim = max(float(np.max(np.abs(kf.innovation[:, 0]))), 2 * float(np.max(s)))
    ax.set_ylim(-1.6 * lim, 1.6 * lim)
    ax.legend(loc="upper left", fontsize=10, ncol=2, frameon=False)
    # consistency bars
    ax = axes[1, 0]
    values = [run.nees[skip:].mean() / 2, run.nis[skip:].mean()]
    bands = [np.array(run.nees_band) / 2, np.array(run.nis_band)]
    for j, (v, b) in enumerate(zip(values, bands)):
        ok = b[0] <= v <= b[1]
        ax.bar(j, v, color="tab:green" if ok else "tab:red", width=0.5)
        ax.plot([j - 0.35, j + 0.35, np.nan, j - 0.35, j + 0.35], [b[0], b[0], np.nan, b[1], b[1]], "k--", lw=1.2)
    ax.set_xticks([0, 1], [f"NEES/2\n= {values[0]:.2f}", f"NIS\n= {values[1]:.2f}"])
    ax.set_ylabel("time average per dof (-)")
    ax.set_title(f"{run.verdict} (dashed: 95% bands)")
    ax.set_ylim(0, max(max(values) * 1.25, 2.0))
    # the same q/r, every other scale: the estimates are the same, NEES and NIS scale like 1/r
    ax = axes[1, 1]
    r_grid = np.logspace(-3, 2, 51)
    for v, b, color, name in ((values[0], bands[0], "tab:blue", "NEES/2"), (values[1], bands[1], "tab:orange", "NIS")):
        ax.plot(r_grid, v * r_filter / r_grid, color=color, lw=2, label=name)
        ax.fill_between(r_grid, b[0], b[1], color=color, alpha=0.15)
    ax.plot([r_filter, r_filter], values, "k*", ms=11)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("filter r (m²) at this q/r")
    ax.set_ylabel("time average per dof (-)")
    ax.set_title(f"same estimates, RMSE {run.rmse[0]:.3g} m all along", fontsize=11)
    ax.legend(loc="lower left", fontsize=10, frameon=False)
    # the expected RMSE depends on q/r only
    ax = axes[1, 2]
    ratios, curve = expected_rmse_curve(float(q_true), float(r_true))
    ax.plot(ratios, curve, "o-", color="tab:purple", ms=4, lw=2, label="expected (steady state)")
    ax.plot([q_over_r], [run.rmse[0]], "k*", ms=13, label="this run")
    ax.axvline(q_true / r_true, color="gray", ls=":", lw=1.5, label="true q/r")
    ax.set_xscale("log")
    ax.set_xlabel("filter q/r (s⁻⁴)")
    ax.set_ylabel("position RMSE (m)")
    ax.set_title("the estimate depends on q/r only", fontsize=11)
    ax.set_ylim(0, 1.6 * max(float(np.max(curve)), float(run.rmse[0])))      # room for the legend
    ax.legend(loc="upper left", fontsize=10, ncol=1, frameon=False)
    fast_axes(axes)
    if title:
        fig.suptitle(title)
    return fig


def qr_view(q_over_r=0.01, r_filter=1.0, q_true=0.01, r_true=1.0, seed=0) -> ViewResult:
    """Pure view of the Q/R widget: the filter is given by its ratio ``q/r`` (which sets the gain
    and the estimates) and its scale ``r`` (which sets only the covariances it reports)."""
    q_filter = q_over_r * r_filter
    run = tracking_run(q_filter, r_filter, q_true, r_true, seed)
    skip = 10
    readout = (f"filter q/r={q_over_r:.3g} r={r_filter:.3g} (q={q_filter:.3g}), true q={q_true:.3g} r={r_true:.3g}: "
               f"K=[{run.gain[0]:.3g}, {run.gain[1]:.3g}]; RMSE position {run.rmse[0]:.3g} m, "
               f"velocity {run.rmse[1]:.3g} m/s; NEES/2 {run.nees[skip:].mean() / 2:.2f}, "
               f"NIS {run.nis[skip:].mean():.2f} -> {run.verdict}")
    fig = qr_figure(run, q_over_r=q_over_r, r_filter=r_filter, q_true=q_true, r_true=r_true,
                    title="Constant-velocity tracking: filter (q/r, r) against the true noise")
    return ViewResult(readout=readout, figure=fig, data=run)


QR = Widget(
    view=qr_view,
    controls={"q_over_r": LogControl("filter q/r", -4, 2), "r_filter": LogControl("filter r", -3, 2),
              "q_true": LogControl("true q", -4, 2), "r_true": LogControl("true r", -4, 2),
              "seed": IntControl("seed", 0, 99)},
    data_type=TrackingRun,
    title="Kalman filter Q and R",
    try_this="Set filter r to 10, then to 0.1: K and the RMSE stay exactly the same, but NEES/2 and NIS "
             "fall tenfold (underconfident), then rise tenfold (overconfident); then move filter q/r away "
             "from 0.01: now the RMSE grows.",
    moves=({"r_filter": 10.0}, {"q_over_r": 1e-4, "seed": 7}, {"q_true": 10.0, "r_true": 0.01}),
)


UT_MC = 2000


def ellipse(mean, cov, n_sigma: float = 2.0, num: int = 100):
    """Points of the ``n_sigma`` ellipse ``{m + n_sigma S u : |u| = 1}`` of a 2-D Gaussian."""
    mean = as_vector("mean", mean, size=2)
    cov = as_matrix("cov", cov, shape=(2, 2))
    eig, V = np.linalg.eigh((cov + cov.T) / 2)
    if eig[0] < -1e-12 * max(abs(eig[-1]), 1e-300):
        raise ValueError(f"cov: indefinite (smallest eigenvalue {eig[0]:.2g}); it has no ellipse")
    t = np.linspace(0, 2 * np.pi, num)
    return mean[:, None] + n_sigma * (V * np.sqrt(np.maximum(eig, 0.0))) @ np.vstack([np.cos(t), np.sin(t)])


@dataclass
class UTComparison:
    """What the alpha/beta/kappa widget shows."""

    alpha: float
    beta: float
    kappa: float
    lam: float | None
    X: np.ndarray | None
    Y: np.ndarray | None
    Wm: np.ndarray | None
    Wc: np.ndarray | None
    ut: Moments | None
    mc: Moments
    mc_points: np.ndarray
    exact_mean: np.ndarray
    exact_cov: np.ndarray
    error: str = ""
    cov_eigs: np.ndarray | None = None      #: eigenvalues of the UT covariance (m^2)

    @property
    def indefinite(self) -> bool:
        """The UT covariance has a negative eigenvalue (possible once ``w_0^c < 0``)."""
        return self.cov_eigs is not None and bool(self.cov_eigs[0] < 0)


def ut_comparison(alpha=1.0, beta=2.0, kappa=0.0, mu=UT_MU, P=UT_P, seed=0, n_mc=UT_MC):
    """UT of the polar map for (alpha, beta, kappa) next to a Monte-Carlo cloud and the exact moments.

    An invalid ``L + lambda <= 0`` does not raise: the result carries ``error`` with the
    explanation and no UT part, so the widget can say why.
    """
    rng = np.random.default_rng(seed)
    mu, P = check_mean_covariance(mu, P)
    eig, V = np.linalg.eigh(P)
    Xmc = mu[:, None] + (V * np.sqrt(eig)) @ rng.standard_normal((2, n_mc))
    Ymc = polar_to_cartesian(Xmc)
    mc = Moments("Monte Carlo", Ymc.mean(axis=1), np.cov(Ymc), n_mc)
    em, ec = polar_exact_moments(mu, P)
    try:
        X = sigma_points(mu, P, alpha, kappa)
        Wm, Wc = ut_weights(2, alpha, beta, kappa)
    except ValueError as err:
        return UTComparison(alpha, beta, kappa, None, None, None, None, None, None, mc, Ymc, em, ec, str(err))
    lam = ut_lambda(2, alpha, kappa)
    ut = unscented_transform(polar_to_cartesian, mu, P, alpha, beta, kappa)
    return UTComparison(alpha, beta, kappa, lam, X, polar_to_cartesian(X), Wm, Wc, ut, mc, Ymc, em, ec,
                        cov_eigs=np.linalg.eigvalsh((ut.cov + ut.cov.T) / 2))


def ut_figure(c: UTComparison):
    """Input plane with sigma points, output plane with UT vs Monte Carlo ellipses, and the weights."""
    fig, axes = fixed_figure(1, 3, figsize=(11.0, 4.4), left=0.085, right=0.99, bottom=0.12, top=0.92, wspace=0.36,
                             width_ratios=[1, 1.25, 0.9])
    ax = axes[0]
    if c.X is not None:
        ax.scatter(np.degrees(c.X[1]), c.X[0], c=["black"] + ["tab:red"] * (c.X.shape[1] - 1), s=40, zorder=3,
                   label="sigma points")
    ax.axhline(UT_MU[0], color="gray", lw=0.5)
    ax.axvline(np.degrees(UT_MU[1]), color="gray", lw=0.5)
    sd = np.sqrt(np.diag(UT_P))
    ax.set_xlim(np.degrees(UT_MU[1] - 3 * sd[1]), np.degrees(UT_MU[1] + 3 * sd[1]))
    ax.set_ylim(UT_MU[0] - 3 * sd[0], UT_MU[0] + 3 * sd[0])
    ax.set_xlabel("bearing theta (deg)")
    ax.set_ylabel("range r (m)")
    if c.lam is not None:
        ax.set_title(f"input: spread sqrt(L+λ) = {np.sqrt(2 + c.lam):.3g}", fontsize=10)
    else:
        ax.set_title("input: no sigma points (L + λ <= 0)", fontsize=10)
    if c.X is not None:
        ax.legend(loc="upper right", fontsize=10)
    ax = axes[1]
    ax.scatter(c.mc_points[0], c.mc_points[1], s=2, color="tab:gray", alpha=0.35, label="MC samples")
    e = ellipse(c.exact_mean, c.exact_cov)
    ax.plot(e[0], e[1], color="black", lw=2, label="exact 2-sigma")
    e = ellipse(c.mc.mean, c.mc.cov)
    ax.plot(e[0], e[1], color="tab:green", lw=1.5, ls="--", label=f"MC ({c.mc.n_evals}) 2-sigma")
    ax.plot(*c.exact_mean, "k+", ms=12, mew=2)
    if c.ut is not None:
        if c.indefinite:       # no ellipse exists; clamping the negative eigenvalue would hide it
            ax.text(0.5, 0.97, f"UT covariance indefinite:\neigenvalue {c.cov_eigs[0]:.2g} m²",
                    transform=ax.transAxes, ha="center", va="top", color="tab:red", fontsize=11)
        else:
            e = ellipse(c.ut.mean, c.ut.cov)
            ax.plot(e[0], e[1], color="tab:red", lw=2, label="UT 2-sigma")
        ax.plot(*c.ut.mean, "x", color="tab:red", ms=10, mew=2, label="UT mean")
        ax.scatter(c.Y[0], c.Y[1], color="tab:red", s=30, zorder=3, marker="o", facecolors="none",
                   label="f(σ points)")
    ax.set_xlabel("x = r cos(theta) (m)")
    ax.set_ylabel("y = r sin(theta) (m)")
    ax.set_title("output: UT vs Monte Carlo")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="lower center", fontsize=10, ncol=2, handlelength=1.5, columnspacing=0.8)
    ax = axes[2]
    if c.Wm is not None:
        idx = np.arange(c.Wm.size)
        ax.bar(idx - 0.2, c.Wm, width=0.4, label=r"$w^m_i$", color="tab:blue")
        ax.bar(idx + 0.2, c.Wc, width=0.4, label=r"$w^c_i$", color="tab:orange")
        ax.set_yscale("symlog", linthresh=0.1)
        ax.set_xticks(idx)
        ax.set_xlabel("sigma point index i")
        ax.set_ylabel("weight (symlog scale)")
        ax.legend(fontsize=10, loc="upper right")
        ax.set_title(f"weights, lambda = {c.lam:.4g}")
        ax.axhline(0, color="gray", lw=0.6)
    else:
        ax.set_axis_off()
        ax.text(0.5, 0.5, "invalid parameters:\nL + lambda = alpha^2 (L + kappa) <= 0\n"
                f"(L = 2, kappa = {c.kappa:g})\nno sigma points exist;\nchoose kappa > -2",
                ha="center", va="center", fontsize=11, color="tab:red", transform=ax.transAxes)
        axes[1].set_title("output: Monte Carlo only (UT undefined)")
    fast_axes(axes)
    return fig


def ut_view(alpha=1.0, beta=2.0, kappa=0.0) -> ViewResult:
    """Pure view of the alpha/beta/kappa widget; refuses ``L + lambda <= 0`` with an explanation."""
    c = ut_comparison(alpha, beta, kappa)
    if c.ut is None:
        raise Refused(f"kappa: L + lambda = alpha^2 (L + kappa) = {alpha**2 * (2 + kappa):.3g} must be > 0 "
                      f"(L = 2), got kappa = {kappa:.3g}; use kappa > -2")
    else:
        em = float(np.linalg.norm(c.ut.mean - c.exact_mean))
        ec = float(np.linalg.norm(c.ut.cov - c.exact_cov) / np.linalg.norm(c.exact_cov))
        flag = (f"; UT covariance INDEFINITE (eigenvalue {c.cov_eigs[0]:.2g} m^2, w0c < 0): no ellipse"
                if c.indefinite else "")
        readout = (f"alpha={alpha:.3g} beta={beta:.3g} kappa={kappa:.3g}: lambda={c.lam:.4g}, "
                   f"w0m={c.Wm[0]:.4g}, w0c={c.Wc[0]:.4g}; UT mean error {em:.2e} m, "
                   f"relative covariance error {ec:.2e} (exact moments as reference){flag}")
    return ViewResult(readout=readout, figure=ut_figure(c), data=c)


UT = Widget(
    view=ut_view,
    controls={"alpha": LogControl("alpha", -3, 0, step=0.05), "beta": FloatControl("beta", 0.0, 4.0, 0.1),
              "kappa": FloatControl("kappa", -3.0, 3.0, 0.1)},
    data_type=UTComparison,
    title="unscented transform alpha, beta, kappa",
    try_this="Set kappa to 1 (= 3 - L): the mean error falls from 1.9e-4 to 2.6e-6 m; set beta to 0 and kappa to "
             "-1.9: w0 = -19 and the UT covariance is indefinite (flagged, no ellipse); alpha = 1e-3 collapses the "
             "sigma points onto the mean; kappa <= -2 is refused.",
    moves=({"alpha": 1e-3}, {"beta": 0.0, "kappa": -1.9}, {"kappa": -2.5}, {"alpha": 0.3, "beta": 0.0, "kappa": 1.0}),
)

WIDGETS = (QR, UT)


# --- scenarios and figures of the notebook -------------------------------------------------------

def wls_error_figure(errors, P_pred, *, n_shown: int = 3000):
    """Scatter of WLS estimation errors with the predicted (10.8) and the sample 2-sigma ellipses."""
    fig, ax = new_figure(figsize=(6.5, 4.6))
    ax.scatter(errors[:n_shown, 0], errors[:n_shown, 1], s=3, alpha=0.3, color="tab:gray",
               label=f"WLS errors ({n_shown} of {len(errors)} trials)")
    e = ellipse([0, 0], P_pred)
    ax.plot(e[0], e[1], color="tab:red", lw=2, label=r"2-sigma ellipse of $(H^TR^{-1}H)^{-1}$ (10.8)")
    e = ellipse(errors.mean(axis=0), np.cov(errors.T))
    ax.plot(e[0], e[1], "k--", lw=1.5, label="2-sigma ellipse of the sample covariance")
    ax.set_xlabel(r"error in $p_0$ (m)")
    ax.set_ylabel(r"error in $v$ (m/s)")
    ax.set_title("WLS estimation errors: unbiased, covariance as predicted")
    y0, y1 = ax.get_ylim()
    ax.set_ylim(y0, y1 + 0.45 * (y1 - y0))             # the legend above the cloud
    ax.legend(loc="upper right", fontsize=10)
    return fig


@dataclass(frozen=True)
class InputScenario:
    """The constant-velocity target with a known acceleration input, filtered with and without ``B u``."""

    model: dict
    t: np.ndarray
    u: np.ndarray
    xs: np.ndarray
    ys: np.ndarray
    x0: np.ndarray
    P0: np.ndarray
    with_input: KFResult
    without_input: KFResult


def input_scenario(seed: int = 2, n_steps: int = 200) -> InputScenario:
    """Simulate a manoeuvre (u = +0.2 m/s^2 on 50-100 s, -0.2 on 100-150 s) and filter it both ways."""
    mdl = constant_velocity_model(dt=1.0, q=0.01, r=1.0)
    t = np.arange(n_steps) * 1.0
    u = np.where((t >= 50) & (t < 100), 0.2, 0.0) - np.where((t >= 100) & (t < 150), 0.2, 0.0)
    rng = np.random.default_rng(seed)
    xs, ys = simulate(mdl["A"], mdl["C"], mdl["Q"], mdl["R"], [0.0, 1.0], n_steps, rng, G=mdl["G"],
                      B=mdl["B"], us=u[:, None])
    x0, P0 = np.array([0.0, 0.0]), np.diag([4.0, 4.0])
    kf_u = kalman_filter(ys, x0, P0, mdl["A"], mdl["C"], mdl["Q"], mdl["R"], G=mdl["G"], B=mdl["B"], us=u[:, None])
    kf_no = kalman_filter(ys, x0, P0, mdl["A"], mdl["C"], mdl["Q"], mdl["R"], G=mdl["G"])
    return InputScenario(mdl, t, u, xs, ys, x0, P0, kf_u, kf_no)


def input_figure(sc: InputScenario):
    """Position error with its ±2σ band, for the filter with and without the known input."""
    fig, axes = new_figure(1, 2, figsize=(11.0, 4.0))
    for ax, run, name in zip(axes, (sc.with_input, sc.without_input), ("with B u", "without B u")):
        err, sd = sc.xs[:, 0] - run.x[:, 0], np.sqrt(run.P[:, 0, 0])
        ax.fill_between(sc.t, -2 * sd, 2 * sd, color="tab:blue", alpha=0.25, label=r"$\pm2\sigma$ from $P(k)$")
        ax.plot(sc.t, err, color="black", lw=1, label="truth - estimate")
        ax.axvspan(50, 150, color="tab:orange", alpha=0.08, label="manoeuvre (u != 0)")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("position error (m)")
        ax.set_title(f"Kalman filter {name}")
        ax.set_ylim(-12, 12)
        ax.legend(loc="lower left", fontsize=10)
    return fig


@dataclass(frozen=True)
class ConditioningStudy:
    """The update forms on a vague prior and accurate measurements (Q = 0). ``results[(R, form)]``
    is ``(error after the first update, error after N steps, min eig / trace)`` -- errors against
    the exact batch covariance in units of its standard deviations -- or ``None`` if the form fails (message in ``failures``);
    ``cond_prior[R]`` is ``cond(P^-(1))``."""

    rs: tuple
    forms: tuple
    results: dict
    failures: dict
    cond_prior: dict
    table: str


def _relative_error(P, exact):
    """``max_ij |P - exact|_ij / sqrt(exact_ii exact_jj)``: the error in units of the standard
    deviations, so that a small variance counts as much as a large one."""
    d = np.sqrt(np.diag(exact))
    return float(np.max(np.abs(P - exact) / np.outer(d, d)))


def conditioning_study(rs=(1e-2, 1e-6, 1e-10), n_steps: int = 2000, p0: float = 1e6) -> ConditioningStudy:
    """Every form of :data:`helpers.kalman.RECURSION_FORMS` on ``P^-(0) = p0 I`` (before the first measurement), ``Q = 0``, ``R`` in ``rs``."""
    mdl = constant_velocity_model(dt=1.0, q=0.01, r=1.0)
    A, Cm, G = mdl["A"], mdl["C"], mdl["G"]
    Q0, P0_ill = np.array([[0.0]]), p0 * np.eye(2)
    lines = [f"{'form':20} {'error, 1 step':>13} {f'{n_steps} steps':>11}  every P(k) PSD"]
    results, failures, cond_prior = {}, {}, {}
    for r_ in rs:
        P_first = kf_update(np.zeros(2), P0_ill, [0.0], Cm, [[r_]]).P
        cond_prior[r_] = float(np.linalg.cond(A @ P_first @ A.T))
        lines.append(f"R = {r_:.0e} m^2 (cond P^-(1) = {cond_prior[r_]:.1e}):")
        exact_1 = constant_velocity_batch_covariance(1, r_, 1.0, P0_ill)
        exact = constant_velocity_batch_covariance(n_steps, r_, 1.0, P0_ill)
        for form in RECURSION_FORMS:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DefinitenessWarning)
                first = _relative_error(covariance_recursion(P0_ill, A, Cm, Q0, [[r_]], 1, G=G, form=form)[0], exact_1)
            try:
                with warnings.catch_warnings():   # the loss is the point of the study: the table shows it
                    warnings.simplefilter("ignore", DefinitenessWarning)
                    P_end, min_eig, _ = covariance_recursion(P0_ill, A, Cm, Q0, [[r_]], n_steps, G=G, form=form)
            except ValueError as err:
                results[(r_, form)], failures[(r_, form)] = None, str(err)
                at = str(err).split(", ")[0].split(": ")[-1]
                lines.append(f"  {form:18} {first:13.1e}   fails {at}: P^- numerically singular")
                continue
            results[(r_, form)] = (first, _relative_error(P_end, exact), float(min_eig / np.trace(exact)))
            lines.append(f"  {form:18} {first:13.1e} {results[(r_, form)][1]:11.1e}  "
                         f"{'yes' if min_eig >= 0 else f'NO (min eig {min_eig:.1e})'}")
    return ConditioningStudy(tuple(rs), RECURSION_FORMS, results, failures, cond_prior, "\n".join(lines))


def convergence_figure(P, P_inf, *, k_max: int = 40):
    """Entries of P(k) against the DARE steady state (dashed), log scale."""
    fig, ax = new_figure(figsize=(7.5, 3.8))
    for (i, j), c in zip([(0, 0), (0, 1), (1, 1)], ["tab:blue", "tab:orange", "tab:green"]):
        ax.plot(np.arange(1, k_max), P[1:k_max, i, j], "o-", ms=3, color=c, label=f"$P_{{{i + 1}{j + 1}}}(k)$")
        ax.axhline(P_inf[i, j], color=c, ls="--", lw=1)
    ax.set_yscale("log")
    ax.set_xlabel("step k")
    ax.set_ylabel("covariance entry (m², m²/s, m²/s²)")
    ax.set_title("Convergence of P(k) to the DARE solution (dashed); P(0) = diag(4, 4)")
    ax.legend()
    return fig


@dataclass(frozen=True)
class GainStudy:
    """Trace of the error covariance for the gains c K*: closed form, Monte Carlo and steady state,
    and the steady state's two variances (position m², velocity m²/s²) separately."""

    scales: np.ndarray
    closed: np.ndarray
    mc_mean: np.ndarray
    mc_se: np.ndarray
    steady: np.ndarray
    steady_diag: np.ndarray      #: (n_scales, 2): P_11 (m²), P_22 (m²/s²) in steady state


def gain_study(K_inf, seed: int = 15, n_draws: int = 40000) -> GainStudy:
    """Scale the optimal gain by c in 0.2..2 on one update (P^- = [[2, .6], [.6, 1]]) and on the
    constant-velocity filter in steady state (gain c K_inf)."""
    mdl = constant_velocity_model(dt=1.0, q=0.01, r=1.0)
    Pm = np.array([[2.0, 0.6], [0.6, 1.0]]); Cg = np.array([[1.0, 0.5]]); Rg = np.array([[0.8]])
    K_star = Pm @ Cg.T / (Cg @ Pm @ Cg.T + Rg)
    scales = np.linspace(0.2, 2.0, 19)
    closed = [np.trace(covariance_for_gain(Pm, Cg, Rg, c * K_star)) for c in scales]
    mc_mean, mc_se = gain_monte_carlo([1.0, -1.0], Pm, Cg, Rg, [c * K_star for c in scales], n_draws,
                                      np.random.default_rng(seed))
    steady_P = [steady_state_for_gain(mdl["A"], mdl["C"], mdl["Q"], mdl["R"], c * K_inf, G=mdl["G"])[1]
                for c in scales]
    return GainStudy(scales, np.array(closed), np.asarray(mc_mean), np.asarray(mc_se),
                     np.array([np.trace(P) for P in steady_P]), np.array([np.diag(P) for P in steady_P]))


def gain_figure(g: GainStudy):
    """Trace of P against the gain scale c on one update (closed form and Monte Carlo); the steady
    state's position and velocity variances, each with its minimum at c = 1."""
    fig, axes = new_figure(1, 2, figsize=(11.0, 4.0))
    axes[0].plot(g.scales, g.closed, color="tab:blue", lw=2, label="closed form trace P(cK*)")
    axes[0].errorbar(g.scales, g.mc_mean, yerr=2 * g.mc_se, fmt="o", ms=4, color="black",
                     label="Monte Carlo (40 000 draws)")
    axes[0].set_title("one measurement update")
    axes[0].set_ylabel("trace of P (units of P⁻)")
    axes[1].plot(g.scales, g.steady_diag[:, 0], color="tab:green", lw=2, label="position variance P₁₁ (m²)")
    axes[1].plot(g.scales, g.steady_diag[:, 1], color="tab:purple", lw=2, ls="--",
                 label="velocity variance P₂₂ (m²/s²)")
    axes[1].set_title(r"constant-velocity filter, fixed gain $cK_\infty$, steady state")
    axes[1].set_ylabel("variance (m², m²/s²), log scale")
    axes[1].set_yscale("log")
    axes[1].set_ylim(0.5 * float(g.steady_diag.min()), 30 * float(g.steady_diag.max()))
    for ax in axes:
        ax.axvline(1.0, color="gray", ls=":", lw=1.5, label="c = 1 (Kalman gain)")
        ax.set_xlabel("gain scale factor c")
        ax.legend(fontsize=10, loc="upper center")
    axes[0].set_ylim(0, 1.35 * float(max(g.closed.max(), g.mc_mean.max())))
    return fig


def non_gaussian_example(seed: int = 0, n_draws: int = 100_000):
    """The Kalman update is the best *linear* estimator; it is the best of all only for Gaussian noise.

    ``x ~ N(0, 1)`` observed as ``y = x + v`` with ``v = +-1`` (equally likely: mean 0, variance 1,
    not Gaussian) or ``v ~ N(0, 1)``.  The Kalman (linear) estimate is ``y / 2`` for both; the
    conditional mean for the binary noise is ``y - tanh(y)``.  Returns ``{noise: (mse_linear,
    mse_tanh, standard error)}`` from ``n_draws`` Monte-Carlo draws.
    """
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(n_draws)
    out = {}
    for name, v in (("binary +-1", rng.choice([-1.0, 1.0], n_draws)), ("Gaussian", rng.standard_normal(n_draws))):
        y = x + v
        e_lin, e_nl = (y / 2 - x) ** 2, (y - np.tanh(y) - x) ** 2
        out[name] = (float(e_lin.mean()), float(e_nl.mean()), float(np.std(e_lin - e_nl) / np.sqrt(n_draws)))
    return out


def nonlinear_cases():
    """The three test functions of the moment-propagation comparison with their exact moments and
    Jacobians: ``{name: (f, mu, P, exact_mean, exact_cov, jacobian)}``."""
    mu_s, s2_s = 0.5, 0.3**2
    e_sin = np.exp(-s2_s / 2) * np.sin(mu_s)
    v_sin = 0.5 * (1 - np.exp(-2 * s2_s) * np.cos(2 * mu_s)) - e_sin**2
    mu_q, s2_q = 0.8, 0.5**2
    return {
        "sin x": (np.sin, [mu_s], [[s2_s]], [e_sin], [[v_sin]], lambda x: np.array([[np.cos(x[0])]])),
        "x^2": (lambda X: X**2, [mu_q], [[s2_q]], [mu_q**2 + s2_q], [[4 * mu_q**2 * s2_q + 2 * s2_q**2]],
                lambda x: np.array([[2 * x[0]]])),
        "polar -> Cartesian": (polar_to_cartesian, UT_MU, UT_P, *polar_exact_moments(UT_MU, UT_P),
                               polar_to_cartesian_jacobian),
    }


def ukf_kf_agreement(seed: int = 47, alphas=(1e-3, 0.5, 1.0), n_steps: int = 20):
    """The corrected augmented UKF against the KF on a random linear 3-state model: worst relative
    difference per alpha, and the model (for the seed's literal variant)."""
    rng = np.random.default_rng(seed)
    A3 = rng.standard_normal((3, 3)) * 0.5; G3 = rng.standard_normal((3, 2)); C3 = rng.standard_normal((2, 3))
    Qw, R2 = np.diag([0.2, 0.4]), np.diag([0.5, 0.8])

    def f_lin(X, W):
        return A3 @ X + G3 @ W

    def g_lin(X, V):
        return C3 @ X + V

    worst = {}
    for alpha in alphas:
        x_, P_ = np.zeros(3), np.eye(3)
        w = 0.0
        for y_ in rng.standard_normal((n_steps, 2)):
            s = ukf_step(x_, P_, y_, f_lin, g_lin, Qw, R2, alpha, 2.0, 0.0)
            r_ = kf_update(*kf_predict(x_, P_, A3, Qw, G=G3), y_, C3, R2)
            w = max(w, np.abs(s.x - r_.x).max() / np.abs(r_.x).max(), np.abs(s.P - r_.P).max() / np.abs(r_.P).max())
            x_, P_ = s.x, s.P
        worst[alpha] = w
    return worst, dict(A=A3, G=G3, C=C3, Q=Qw, R=R2, f=f_lin, g=g_lin)


@dataclass(frozen=True)
class PendulumStudy:
    """The pendulum observed through sin(angle), filtered by the augmented and the additive UKF."""

    t: np.ndarray
    x_true: np.ndarray
    y: np.ndarray
    est_aug: np.ndarray
    P_aug: np.ndarray
    est_add: np.ndarray
    P_add: np.ndarray


def pendulum_study(seed: int = 31, q: float = 0.5, r: float = 0.01, n_steps: int = 400) -> PendulumStudy:
    """Simulate the pendulum and run both UKF forms with alpha = 0.5 from a wrong prior."""
    rng = np.random.default_rng(seed)
    x_true, y_p = simulate_pendulum([0.8, 0.0], n_steps, q, r, rng)
    x0_p, P0_p = np.array([0.5, 0.5]), np.diag([0.3, 0.5])
    dt = PENDULUM_DT
    Q_add = q * np.outer([dt**2, dt], [dt**2, dt])   # G q G^T, G = [dt^2, dt]^T
    est_aug, P_aug = unscented_kalman_filter(y_p, x0_p, P0_p, pendulum_f, pendulum_g, [[q]], [[r]],
                                             augmented=True, alpha=0.5)
    est_add, P_add = unscented_kalman_filter(y_p, x0_p, P0_p, pendulum_f, pendulum_g, Q_add, [[r]],
                                             augmented=False, alpha=0.5)
    return PendulumStudy(np.arange(1, n_steps + 1) * dt, x_true, y_p, est_aug, P_aug, est_add, P_add)


def pendulum_figure(p: PendulumStudy):
    """Estimates of the angle, and the angle errors with their ±2σ bands, for both UKF forms."""
    fig, axes = new_figure(2, 1, figsize=(11.0, 6.0), sharex=True)
    axes[0].plot(p.t, np.degrees(np.arcsin(np.clip(p.y[:, 0], -1, 1))), ".", ms=2, color="tab:gray",
                 label="arcsin(y): angle from the raw measurement")
    axes[0].plot(p.t, np.degrees(p.x_true[:, 0]), color="black", lw=1.5, label="true angle")
    axes[0].plot(p.t, np.degrees(p.est_aug[:, 0]), color="tab:red", lw=1, label="augmented UKF")
    axes[0].set_ylabel("angle (deg)")
    axes[0].set_title("Pendulum observed through sin(angle): estimates")
    axes[0].set_ylim(-75, 105)                         # the legend above the swings
    axes[0].legend(loc="upper center", fontsize=10, ncol=3)
    for est, Ps, c, name in ((p.est_aug, p.P_aug, "tab:red", "augmented"), (p.est_add, p.P_add, "tab:blue", "additive")):
        sd = np.degrees(np.sqrt(Ps[:, 0, 0]))
        axes[1].plot(p.t, np.degrees(p.x_true[:, 0] - est[:, 0]), color=c, lw=1, label=f"{name}: truth - estimate")
        axes[1].plot(p.t, 2 * sd, color=c, ls="--", lw=0.8)
        axes[1].plot(p.t, -2 * sd, color=c, ls="--", lw=0.8, label=rf"{name}: $\pm2\sigma$")
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("angle error (deg)")
    axes[1].set_ylim(-12, 12)
    axes[1].legend(loc="upper right", fontsize=10, ncol=2)
    return fig


# --- exercises -----------------------------------------------------------------------------------

_EX_H = np.column_stack([np.ones(4), np.arange(4.0)])
_EX_R = np.diag([0.25, 4.0, 0.25, 4.0])
_EX_Y = np.array([1.9, 3.4, 3.6, 4.1])
_EX_CV = dict(dt=1.0, q=0.01, r=1.0)


def _wls_solution():
    return wls(_EX_H, _EX_R, _EX_Y)[0]


def _gain_solution():
    m = constant_velocity_model(**_EX_CV)
    return steady_state(m["A"], m["C"], m["Q"], m["R"], G=m["G"])[2].ravel()


def _weights_solution():
    return ut_weights(2, 1.0, 2.0, 1.0)[1]


_EX_SEEDS = range(5)


def _tuning_requirements():
    runs = {}

    def run(q):
        q = float(q)
        if q not in runs:
            runs[q] = [tracking_run(q, 1.0, 1.0, 1.0, seed) for seed in _EX_SEEDS]
        return runs[q]

    def positive(q):
        q = float(np.asarray(q, dtype=float).reshape(-1)[0]) if np.size(q) == 1 else None
        return (q is not None and 1e-4 <= q <= 1e2, f"q = {q!r} (a single number in [1e-4, 1e2])")

    def consistent(q):
        verdicts = [r.verdict for r in run(float(np.ravel(q)[0]))]
        ok = sum(v == "consistent" for v in verdicts)
        return ok >= len(verdicts) - 1, f"consistent on {ok} of {len(verdicts)} seeds ({', '.join(verdicts)})"

    def accurate(q):
        worst = max(r.rmse[0] for r in run(float(np.ravel(q)[0])))
        return worst < 1.0, f"worst position RMSE {worst:.3g} m (must be < 1 m)"

    return [("a valid q", positive), ("consistency", consistent), ("accuracy", accurate)]


EXERCISES = (
    Exercise(
        id="10.1", title="weighted least squares",
        statement="A position is measured at t = 0, 1, 2, 3 s: y = [1.9, 3.4, 3.6, 4.1] m, alternately with standard "
                  "deviation 0.5 m and 2 m (R = diag(0.25, 4, 0.25, 4)). With H = [1 t], estimate "
                  "θ = [p0, v] by WLS (10.6).",
        checker=lambda a: matrix_feedback(
            a, _wls_solution(), rtol=1e-4, what="theta",
            known=[(np.linalg.lstsq(_EX_H, _EX_Y, rcond=None)[0],
                    "that is ordinary least squares: it ignores R; weight each residual by R^-1 (10.6)")]),
        solution=_wls_solution, expects="a vector [p0, v]",
        wrong=((np.linalg.lstsq(_EX_H, _EX_Y, rcond=None)[0], "ordinary least squares"), ([1.0, 2.0, 3.0], "shape")),
        worked="H_ = np.column_stack([np.ones(4), np.arange(4.0)])\n"
               "R_ = np.diag([0.25, 4.0, 0.25, 4.0]); y_ = np.array([1.9, 3.4, 3.6, 4.1])\n"
               "solution = np.linalg.solve(H_.T @ np.linalg.inv(R_) @ H_, H_.T @ np.linalg.inv(R_) @ y_)   # (10.6)\n"
               "print(np.round(solution, 4).tolist())"),
    Exercise(
        id="10.2", title="steady-state Kalman gain",
        statement="For the constant-velocity model with dt = 1 s, q = 0.01 m²/s⁴ and r = 1 m² "
                  "(`km.constant_velocity_model(1.0, 0.01, 1.0)`), compute the steady-state Kalman gain K "
                  "(2 entries) of the measurement update x = x⁻ + K (y − C x⁻).",
        checker=lambda a: matrix_feedback(
            a, _gain_solution(), rtol=1e-3, what="K",
            known=[((constant_velocity_model(**_EX_CV)["A"] @ _gain_solution()[:, None]).ravel(),
                    "that is the one-step predictor gain A K (x⁻(k+1) = A x⁻(k) + A K e(k)); the filter gain "
                    "acts on the current estimate")]),
        solution=_gain_solution, expects="a vector of 2 gains",
        wrong=(([0.44, 0.08], "predictor gain"), ([0.5, 0.5], "not right")),
        worked="m_ = km.constant_velocity_model(1.0, 0.01, 1.0)\n"
               "P_prior_, P_post_, K_ = km.steady_state(m_['A'], m_['C'], m_['Q'], m_['R'], G=m_['G'])\n"
               "solution = K_.ravel()\n"
               "print(np.round(solution, 4).tolist())"),
    Exercise(
        id="10.3", title="unscented-transform weights",
        statement="For L = 2, α = 1, β = 2, κ = 1, give the covariance weights $w_i^c$ of all sigma points "
                  "(10.44)–(10.46), in the order x̄, x̄ + δ₁, x̄ + δ₂, x̄ − δ₁, x̄ − δ₂.",
        checker=lambda a: _weights_check(a),
        solution=_weights_solution, expects="a vector of 2L + 1 = 5 weights",
        wrong=(([2.3333333, 1 / 6, 1 / 6, 1 / 6], "ERRATA 10-7"), ([1 / 3, 1 / 6, 1 / 6, 1 / 6, 1 / 6], "mean weights")),
        worked="Wm_, Wc_ = ut.ut_weights(2, 1.0, 2.0, 1.0)     # lambda = alpha^2 (L + kappa) - L = 1\n"
               "solution = Wc_\n"
               "print(np.round(solution, 4).tolist(), 'sum =', round(float(solution.sum()), 6))"),
    Exercise(
        id="10.4", title="tune q for a manoeuvring target",
        statement="The target of the Q/R widget now manoeuvres: true q = 1, true r = 1. With the filter's r = 1, choose "
                  "the filter's q so that the filter is consistent (NEES and NIS inside their 95 % bands) on at least 4 of "
                  "the seeds 0–4 (a well-tuned filter still leaves a band in about 5 % of runs) and the position RMSE stays below 1 m (use `ch.tracking_run(q, 1.0, 1.0, 1.0, seed)`).",
        checker=lambda a: spec_feedback(a, _tuning_requirements()),
        solution=lambda: 1.0, expects="one number q (m²/s⁴)",
        wrong=((0.01, "consistency is not met"), (30.0, "consistency is not met"), ([1.0, 2.0], "a valid q")),
        worked="for q in (0.1, 0.3, 1.0, 3.0):\n"
               "    runs = [ch.tracking_run(q, 1.0, 1.0, 1.0, seed) for seed in range(5)]\n"
               "    print(q, [r.verdict for r in runs], round(max(r.rmse[0] for r in runs), 3))\n"
               "solution = 1.0          # the filter's q equal to the true one"),
)


def _weights_check(answer):
    arr = as_answer_array(answer).ravel()
    if arr.size == 4:
        return wrong("4 weights: the sums stop one sigma point early; there are 2L + 1 = 5 sigma points, "
                     "i = 0 ... 2L (see ERRATA 10-7)")
    return matrix_feedback(arr, _weights_solution(), rtol=1e-4, what="the weights",
                           known=[(ut_weights(2, 1.0, 2.0, 1.0)[0], "those are the mean weights w^m; w_0^c adds "
                                                                    "1 - alpha^2 + beta (10.46)")])
