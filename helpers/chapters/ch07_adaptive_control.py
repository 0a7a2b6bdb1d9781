"""Presentation of chapter 7 (``notebooks/07_adaptive_control.ipynb``): the forgetting, projection and
MRAS widgets, the gain-scheduling and STR figures, the notebook's scenarios and the exercises. The
algorithms are in :mod:`helpers.identification` and :mod:`helpers.adaptive`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import side_by_side  # noqa: F401  (the notebook prints its checks with ch.side_by_side)
from ..exercises import Exercise, as_answer_array, matrix_feedback, scalar_feedback, spec_feedback
from ..adaptive import MRASResult, STRResult, mras_mit, pole_placement, valve, valve_gain, valve_loop
from ..identification import (RLSResult, arx_regression, check_gamma, check_lambda, extended_ls, fir_regression, lms,
                              ls_estimate, ls_limit_first_order_armax, prbs, projection, recursive_ml, rls, rls_detect,
                              simulate_armax, stochastic_approximation)
from ..plotting import fast_axes, fixed_figure, new_figure
from ..validation import as_vector, check_int, check_scalar
from ..widgets import FloatControl, LogControl, ViewResult, Widget


@dataclass(frozen=True)
class ForgettingData:
    """The forgetting widget's run: the RLS result, the true parameters and the two error figures."""

    result: RLSResult
    theta_true: np.ndarray
    final_error: float
    rms_error: float


@dataclass(frozen=True)
class ProjectionData:
    """Final parameter error and the error history of each simplified estimator."""

    final: dict
    errors: dict


@dataclass(frozen=True)
class MRASData:
    """The MRAS run, its final parameter error and RMS model-following error (inf when it diverged)."""

    result: MRASResult
    final_error: float
    rms_error: float


FORGET_N = 400


FORGET_SEED = 7


def tracking_problem(N: int = FORGET_N, sigma: float = 0.1, seed: int = FORGET_SEED, *,
                     poor_excitation_from: int | None = None):
    """A regression with slowly varying and jumping parameters, for the forgetting widget.

    ``y(k) = theta_1(k) u(k) + theta_2(k) + noise`` with ``phi(k) = [u(k), 1]``,
    ``u`` white (unit variance), ``theta_1(k) = 1 + 0.5 sin(2 pi k / N)`` and ``theta_2``
    stepping from 0.5 to -0.5 at ``k = N/2``.  With ``poor_excitation_from`` the input is
    frozen to 1 from that sample on, so only the direction ``[1, 1]`` stays excited.

    Returns
    -------
    Phi (N, 2), y (N,), theta_true (N, 2)
    """
    N = check_int("N", N, low=10)
    sigma = check_scalar("sigma", sigma, low=0.0)
    rng = np.random.default_rng(seed)
    u = rng.standard_normal(N)
    if poor_excitation_from is not None:
        u[check_int("poor_excitation_from", poor_excitation_from, low=0, high=N):] = 1.0
    k = np.arange(N)
    theta = np.column_stack([1.0 + 0.5 * np.sin(2 * np.pi * k / N), np.where(k < N // 2, 0.5, -0.5)])
    Phi = np.column_stack([u, np.ones(N)])
    y = np.einsum("ij,ij->i", Phi, theta) + sigma * rng.standard_normal(N)
    return Phi, y, theta


def forgetting_figure(lam, res: RLSResult, theta_true, *, title: str = ""):
    """Three panels: parameter tracking, ``trace P`` (log) and the innovation."""
    fig, axes = fixed_figure(3, 1, figsize=(10.0, 7.5), left=0.09, right=0.80, bottom=0.07, top=0.95, hspace=0.1,
                             sharex=True)
    k = np.arange(theta_true.shape[0])
    colors = ("tab:blue", "tab:orange")
    for i in range(theta_true.shape[1]):
        axes[0].plot(k, theta_true[:, i], color=colors[i % 2], lw=2.5, alpha=0.35,
                     label=fr"true $\theta_{i + 1}$")
        axes[0].plot(k, res.theta[:, i], color=colors[i % 2], lw=1.3, label=fr"estimate $\hat\theta_{i + 1}$")
    axes[0].set_ylabel("parameter value (-)")
    axes[0].set_ylim(-1.6, 2.6)
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=10)
    axes[0].set_title(title or fr"RLS with forgetting factor $\lambda$ = {lam:.3f}")
    axes[1].semilogy(k, res.trace_P, color="tab:green")
    axes[1].set_ylabel("trace P(k) (-)")
    axes[2].plot(k, res.innovation, color="tab:red", lw=0.8)
    axes[2].set_ylabel(r"innovation $\varepsilon(k)$ (-)")
    axes[2].set_xlabel("sample k")
    for ax in axes:
        ax.grid(alpha=0.3)
    fast_axes(axes)
    return fig


def forgetting_view(lam: float = 1.0, sigma: float = 0.5) -> ViewResult:
    """Pure view of the forgetting-factor widget (tracking, trace P, innovation).

    The readout gives ``lambda``, the RMS tracking error ``sqrt(mean |theta_hat(k) - theta(k)|^2)``
    over ``k >= 20``, the final parameter error ``|theta_hat(N) - theta(N)|`` and the memory.
    At the default noise the RMS error has its minimum inside the slider's range of ``lambda``.
    """
    lam = check_lambda(lam)
    Phi, y, theta = tracking_problem(sigma=sigma)
    res = rls(Phi, y, lam=lam, p0=100.0)
    final = float(np.linalg.norm(res.theta[-1] - theta[-1]))
    rms = float(np.sqrt(np.mean(np.sum((res.theta[20:] - theta[20:]) ** 2, axis=1))))
    readout = (f"lambda={lam:.3f} sigma={sigma:.3g}: RMS tracking error {rms:.3g}, "
               f"final parameter error {final:.3g}, memory ~1/(1-lambda) = "
               f"{'inf' if lam == 1 else f'{1 / (1 - lam):.0f}'} samples")
    title = fr"RLS with forgetting factor $\lambda$ = {lam:.3f}, noise $\sigma$ = {sigma:.3g}: RMS tracking error {rms:.3f}"
    return ViewResult(readout, forgetting_figure(lam, res, theta, title=title), ForgettingData(res, theta, final, rms))


FORGETTING = Widget(
    view=forgetting_view,
    controls={"lam": FloatControl("lambda", 0.8, 1.0, 0.005, readout_format=".3f"),
              "sigma": LogControl("noise sigma", -2, 0)},
    data_type=ForgettingData,
    title="forgetting factor",
    try_this="At lambda = 1 the estimate cannot follow the jump of theta_2 at k = 200 (RMS tracking error 0.575); "
             "at lambda = 0.8 it follows but is noisy (0.254). Find the lambda in between with the smallest "
             "RMS error; then lower the noise sigma to 0.1: the best lambda moves down to the slider's end, 0.8.",
    moves=({"lam": 0.8}, {"lam": 0.92}, {"lam": 0.99, "sigma": 0.01}),
)


PROJ_N = 300


PROJ_THETA = np.array([1.0, -0.5, 0.25])


def projection_problem(N: int = PROJ_N, sigma: float = 0.05, seed: int = 3):
    """``y = phi^T theta + noise`` with ``theta = [1, -0.5, 0.25]`` and white regressors of
    unequal scales (1, 2, 0.5), for comparing RLS, projection, SA and LMS."""
    N = check_int("N", N, low=5)
    rng = np.random.default_rng(seed)
    Phi = rng.standard_normal((N, 3)) * np.array([1.0, 2.0, 0.5])
    y = Phi @ PROJ_THETA + sigma * rng.standard_normal(N)
    return Phi, y


def projection_errors(gamma: float = 1.0, alpha: float = 0.1, *, lms_gamma: float = 0.05,
                      sigma: float = 0.05, strict: bool = True) -> dict:
    """Parameter error norms ``|theta_hat(k) - theta|`` of the four estimators on one run."""
    Phi, y = projection_problem(sigma=sigma)
    runs = {
        "RLS (7.19)": rls(Phi, y, p0=100.0).theta,
        fr"projection (7.29), $\gamma$={gamma:.2f}, $\alpha$={alpha:.2g}":
            projection(Phi, y, gamma=gamma, alpha=alpha, strict=strict),
        "stochastic approx. (7.30)": stochastic_approximation(Phi, y),
        fr"LMS, $\gamma$={lms_gamma:g}": lms(Phi, y, gamma=lms_gamma),
    }
    return {name: np.linalg.norm(th - PROJ_THETA, axis=1) for name, th in runs.items()}


def projection_figure(errors: dict, *, title: str = ""):
    """Parameter error norm against the sample index (log scale) for each named estimator."""
    fig, ax = fixed_figure(figsize=(9.0, 4.5), left=0.1, right=0.98, bottom=0.11, top=0.93)
    for name, err in errors.items():
        ax.semilogy(np.arange(1, err.size + 1), np.maximum(err, 1e-6), label=name, lw=1.4)
    ax.set_xlabel("sample k")
    ax.set_ylabel(r"parameter error $\|\hat\theta(k) - \theta\|$")
    ax.set_title(title or "Simplified estimators against RLS")
    ax.grid(alpha=0.3, which="both")
    lo = min(float(np.min(np.maximum(e, 1e-6))) for e in errors.values())
    hi = max(float(np.max(np.maximum(e, 1e-6))) for e in errors.values())
    ax.set_ylim(lo / 1.5, hi * 30.0)                      # a decade and a half above the curves for the legend
    ax.legend(loc="upper right", ncol=2)
    fast_axes(ax)
    return fig


def projection_view(gamma: float = 1.0, alpha: float = 0.1) -> ViewResult:
    """Pure view of the projection-algorithm widget; readout: final parameter errors."""
    gamma = check_gamma(gamma, True)
    alpha = check_scalar("alpha", alpha, low=0.0, low_open=True)
    errors = projection_errors(gamma, alpha)
    names = list(errors)
    final = {name: float(err[-1]) for name, err in errors.items()}
    readout = (f"gamma={gamma:.2f} alpha={alpha:.3g}: final parameter error projection "
               f"{final[names[1]]:.3g} (RLS {final[names[0]]:.3g}, SA {final[names[2]]:.3g}, "
               f"LMS {final[names[3]]:.3g})")
    return ViewResult(readout, projection_figure(errors), ProjectionData(final, errors))


PROJECTION = Widget(
    view=projection_view,
    controls={"gamma": FloatControl("gamma", 0.05, 1.95, 0.05, readout_format=".2f"),
              "alpha": LogControl("alpha", -3, 2)},
    data_type=ProjectionData,
    title="projection algorithm gamma and alpha",
    try_this="Move gamma from 1 to 0.2: the projection estimate converges more slowly but fluctuates less (final "
             "error 0.021 against 0.072); at gamma = 1.9 it ends at 0.18.",
    moves=({"gamma": 0.5}, {"alpha": 1.0}, {"gamma": 1.9, "alpha": 0.01}),
)


GS_LEVELS = (0.2, 1.0, 5.0)
GS_STEP = 0.1


def gain_scheduling_demo(levels=GS_LEVELS, *, step: float = GS_STEP, t_end: float = 60.0,
                         kc: float = 0.15, Ti: float = 1.0, y_design: float = 1.0) -> dict:
    """Set-point steps ``y0 -> y0 + step`` at each operating level ``y0`` of the valve loop
    (:func:`helpers.adaptive.valve_loop`), with the fixed PI (tuned at ``y_design``) and with the
    gain scheduled on the measured flow.

    Returns
    -------
    dict
        ``{y0: {"fixed": ValveLoopResult, "scheduled": ValveLoopResult}}``.
    """
    levels = as_vector("levels", levels)
    step = check_scalar("step", step, low=0.0, low_open=True)
    n = int(round(t_end / 0.02)) + 1
    return {float(y0): {key: valve_loop(np.full(n, y0 + step), y0=y0, kc=kc, Ti=Ti, scheduled=sched,
                                        y_design=y_design)
                        for key, sched in (("fixed", False), ("scheduled", True))}
            for y0 in levels}


def step_metrics(res, y0: float, step: float = GS_STEP, band: float = 0.05) -> dict:
    """Overshoot (%), 10-90 % rise time and settling time into +-``band`` of the normalised step
    response ``(y - y0) / step`` (``inf`` if it has not settled by the end of the run)."""
    z = (res.y - y0) / step
    t = res.t
    out = np.flatnonzero(np.abs(z - 1.0) > band)
    settle = float("inf") if out.size and out[-1] >= z.size - 1 - int(5.0 / (t[1] - t[0])) else \
        float(t[out[-1] + 1]) if out.size else 0.0
    rise = float(t[np.argmax(z >= 0.9)] - t[np.argmax(z >= 0.1)])
    return {"overshoot": max(0.0, 100.0 * float(z.max() - 1.0)), "rise": rise, "settle": settle}


def oscillation_period(res, y0: float, t_from: float = 10.0) -> float:
    """Mean period (s) of the oscillation of ``y`` about ``y0 + step`` after ``t_from``, from the
    upward crossings of the final set point."""
    z = res.y - res.r[-1]
    k = np.flatnonzero((z[:-1] < 0) & (z[1:] >= 0) & (res.t[:-1] >= t_from))
    return float(np.mean(np.diff(res.t[k]))) if k.size > 1 else float("nan")


def gain_scheduling_table(demo: dict, *, step: float = GS_STEP) -> str:
    """The small-signal loop gain ``kc f'(u0)``, overshoot, rise and settling time (5 % band) of each
    run of :func:`gain_scheduling_demo`, fixed PI and scheduled PI side by side."""
    lines = [f"{'y0':>4} {'valve':>6} | {'fixed PI: loop gain':>19} {'overshoot':>9} {'rise':>6} {'settling':>8} |"
             f" {'scheduled: loop gain':>20} {'overshoot':>9} {'rise':>6} {'settling':>8}",
             f"{'':4} {'slope':>6} | {'':>19} {'(%)':>9} {'(s)':>6} {'(s)':>8} | {'':>20} {'(%)':>9} {'(s)':>6} {'(s)':>8}"]
    for y0, runs in demo.items():
        g = float(valve_gain(y0))
        row = f"{y0:4g} {g:6.2f}"
        for key, width in (("fixed", 19), ("scheduled", 20)):
            r = runs[key]
            m = step_metrics(r, y0, step)
            settle = "never" if not np.isfinite(m["settle"]) else f"{m['settle']:.1f}"
            row += f" | {r.kc[0] * g:{width}.3f} {m['overshoot']:9.1f} {m['rise']:6.2f} {settle:>8}"
        lines.append(row)
    return "\n".join(lines)


def gain_scheduling_figure(demo: dict, *, step: float = GS_STEP, y_design: float = 1.0, kc: float = 0.15):
    """Four panels: the valve characteristic with its slope at each level; the normalised step
    responses of the fixed PI and of the scheduled PI; the scheduled responses minus the one at the
    design level (they nearly coincide, so the difference is drawn)."""
    fig, axes = new_figure(2, 2, figsize=(11.0, 7.6))
    (ax_v, ax_f), (ax_s, ax_d) = axes
    colors = dict(zip(demo, ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple")))
    u = np.linspace(0.0, 1.65, 200)
    ax_v.plot(u, valve(u), color="black", lw=2, label=r"flow $f(u) = u^4$")
    for y0, col in colors.items():
        u0, g = y0 ** 0.25, float(valve_gain(y0))
        du = np.linspace(-0.12, 0.12, 2)
        ax_v.plot(u0 + du, y0 + g * du, color=col, lw=3)
        ax_v.plot(u0, y0, "o", color=col, ms=7, label=fr"$y_0$ = {y0:g}: slope $f'$ = {g:.2g}")
    ax_v.set_xlabel("valve opening u (-)")
    ax_v.set_ylabel("flow v (-)")
    ax_v.set_title("Nonlinear valve: the slope grows 11-fold")
    ax_v.set_ylim(0, 7.5)
    ax_v.legend(loc="upper left")
    t_max = 0.0
    for ax, key, title in ((ax_f, "fixed", fr"fixed PI, $k_c$ = {kc:g} (tuned at $y_0$ = {y_design:g})"),
                           (ax_s, "scheduled", r"PI scheduled on the measured flow y")):
        for y0, col in colors.items():
            r = demo[y0][key]
            ax.plot(r.t, (r.y - y0) / step, color=col, lw=1.6, label=fr"$y_0$ = {y0:g}")
            t_max = float(r.t[-1])
        ax.axhline(1.0, color="gray", ls=":", lw=1)
        ax.set_xlabel("time t (s)")
        ax.set_ylabel(r"$(y - y_0)\,/\,$" + f"{step:g}" + " (-)")
        ax.set_title(title)
        ax.set_xlim(0, t_max)
        ax.set_ylim(-0.6, 3.2)                       # the legend above the oscillation of y0 = 5
        ax.legend(loc="upper right", ncol=3)
    ref = demo[y_design]["scheduled"]
    for y0, col in colors.items():
        if y0 == y_design:
            continue
        r = demo[y0]["scheduled"]
        ax_d.plot(r.t, (r.y - y0) / step - (ref.y - y_design) / step, color=col, lw=1.6,
                  label=fr"$y_0$ = {y0:g} minus $y_0$ = {y_design:g}")
    ax_d.axhline(0.0, color="gray", ls=":", lw=1)
    ax_d.set_xlim(0, t_max)
    ax_d.set_ylim(-0.12, 0.12)
    ax_d.set_xlabel("time t (s)")
    ax_d.set_ylabel("difference of normalised y (-)")
    ax_d.set_title("scheduled: difference from the design level")
    ax_d.legend(loc="upper right")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    return fig


def mras_figure(res: MRASResult, gamma: float):
    """Three panels of an MRAS run: outputs ``y``, ``ym`` and ``uc``; control ``u``; ``theta`` and its ideal."""
    fig, axes = fixed_figure(3, 1, figsize=(9.0, 7.5), left=0.1, right=0.98, bottom=0.07, top=0.95, hspace=0.1,
                             sharex=True)
    axes[0].plot(res.t, res.ym, color="black", lw=2.2, alpha=0.5, label=r"model output $y_m$")
    axes[0].plot(res.t, res.y, color="tab:blue", lw=1.3, label="plant output y")
    axes[0].plot(res.t, res.uc, color="gray", ls=":", lw=1, label=r"command $u_c$")
    axes[0].set_ylabel("output")
    amp = float(np.max(np.abs(res.uc)))
    axes[0].set_ylim(-3 * amp, 3 * amp)
    axes[0].legend(loc="upper right", ncol=3)
    axes[0].set_title(fr"MRAS with the MIT rule, adaptation gain $\gamma$ = {gamma:.3g}, $u_c$ amplitude {amp:g}")
    axes[1].plot(res.t, res.u, color="tab:purple", lw=1)
    axes[1].set_ylabel("control u")
    axes[1].set_ylim(-15 * amp, 15 * amp)
    for i, (col, name) in enumerate((("tab:blue", r"\theta_1"), ("tab:orange", r"\theta_2"))):
        axes[2].plot(res.t, res.theta[:, i], color=col, lw=1.4, label=f"${name}$")
        axes[2].axhline(res.theta_ideal[i], color=col, ls="--", lw=1, label=f"ideal ${name}$ = {res.theta_ideal[i]:g}")
    axes[2].set_ylabel("controller parameter")
    top = float(np.nanmax(res.theta)) if np.isfinite(res.theta).any() else 8.0
    if top > 8.0:
        axes[2].set_yscale("symlog", linthresh=10.0)
    axes[2].set_ylim(-2, max(8.0, 1.2 * top))
    axes[2].set_xlabel("time t (s)")
    axes[2].legend(loc="upper left", ncol=4)
    for ax in axes:
        ax.grid(alpha=0.3)
    fast_axes(axes)
    return fig


def mras_view(gamma: float = 1.0, amplitude: float = 1.0) -> ViewResult:
    """Pure view of the MRAS adaptation-gain widget.

    Readout: ``gamma``, the command amplitude, the final parameter error
    ``|theta(T) - theta_ideal|`` and the RMS model-following error over the last period.
    """
    gamma = check_scalar("gamma", gamma, low=0.0)
    amplitude = check_scalar("amplitude", amplitude, low=0.0, low_open=True)
    res = mras_mit(gamma, amplitude=amplitude)
    head = f"gamma={gamma:.3g} amplitude={amplitude:.3g}"
    if res.diverged:
        stop = float(res.t[np.isnan(res.y)][0])
        what = "the loop DIVERGED (|y| > 1e6)" if res.status == "diverged" else \
            f"the adapted gains RAN AWAY (|theta| > 100 at t = {stop:.1f} s)"
        readout = f"{head}: {what}; final parameter error inf"
        final = float("inf")
        rms = float("inf")
    else:
        final = float(np.linalg.norm(res.theta[-1] - res.theta_ideal))
        last = res.t >= res.t[-1] - 20.0
        rms = float(np.sqrt(np.mean((res.y[last] - res.ym[last]) ** 2)))
        readout = (f"{head}: final parameter error {final:.3g}, "
                   f"RMS model-following error (last period) {rms:.3g}")
    return ViewResult(readout, mras_figure(res, gamma), MRASData(res, final, rms))


MRAS = Widget(
    view=mras_view,
    controls={"gamma": LogControl("adaptation gain", -2, 2), "amplitude": FloatControl("command amplitude", 0.5, 3.0, 0.25)},
    data_type=MRASData,
    title="MRAS adaptation gain",
    try_this="At the default gain 1 the parameters are still 1.06 from their ideal values after 100 s. Raise the "
             "adaptation gain to 20: they converge (error 1.3e-05); at 100 they run away. Keep 20 and set the "
             "amplitude to 2: the error is 93, as for gain 80 at amplitude 1 (only gamma times amplitude^2 matters).",
    moves=({"gamma": 100.0}, {"amplitude": 3.0}, {"gamma": 5.0, "amplitude": 0.5}),
)

WIDGETS = (FORGETTING, PROJECTION, MRAS)


def str_figure(res: STRResult):
    """Three panels of an STR run: reference, model and output; control; estimates against true parameters."""
    fig, axes = new_figure(3, 1, figsize=(9.0, 7.5), sharex=True)
    axes[0].plot(res.t, res.uc, color="gray", ls=":", lw=1, label=r"reference $u_c$")
    axes[0].plot(res.t, res.ym, color="black", lw=2.2, alpha=0.4, label=r"model $y_m$")
    axes[0].plot(res.t, res.y, color="tab:blue", lw=1.2, label="output y")
    axes[0].set_ylabel("output")
    axes[0].set_ylim(-2.5, 2.5)
    axes[0].legend(loc="upper right", ncol=3)
    jumps = np.flatnonzero(np.any(np.diff(res.theta_true, axis=0) != 0, axis=1))
    when = f"; plant jumps at k = {jumps[0] + 1}" if jumps.size else ""
    axes[0].set_title(f"Indirect self-tuning regulator (RLS + pole placement){when}")
    axes[1].step(res.t, res.u, where="post", color="tab:purple", lw=1)
    axes[1].set_ylabel("control u")
    names = (r"$a_1$", r"$a_2$", r"$b_0$", r"$b_1$")
    for i, col in enumerate(("tab:blue", "tab:orange", "tab:green", "tab:red")):
        axes[2].plot(res.t, res.theta[:, i], color=col, lw=1.3, label=f"estimate {names[i]}")
        axes[2].plot(res.t, res.theta_true[:, i], color=col, ls="--", lw=1)
    axes[2].set_ylabel("parameter (dashed: true)")
    axes[2].set_xlabel("sample k (h = 0.5 s)")
    lo, hi = axes[2].get_ylim()
    axes[2].set_ylim(lo, hi + 0.35 * (hi - lo))           # the legend above the estimates
    axes[2].legend(loc="upper right", ncol=4)
    for ax in axes:
        ax.grid(alpha=0.3)
    return fig


# --- figures and scenarios of the notebook -------------------------------------------------------

def mras_theta_figure(gammas=(1.0, 20.0, 50.0, 100.0)):
    """MRAS runs with several adaptation gains, in the coordinates that the square wave separates:
    ``theta1 - theta2`` (fixed by the steady parts, ideal ``a/b = 2``) and ``theta1 + theta2``
    (learned only from the transients, ideal 6)."""
    fig, axes = new_figure(2, 1, figsize=(10.0, 6.4), sharex=True)
    colors = ("tab:blue", "tab:green", "tab:orange", "tab:red", "tab:purple")
    for gamma, col in zip(gammas, colors):
        r = mras_mit(gamma)
        lab = fr"$\gamma$ = {gamma:g}" + (f" (runs away at t = {r.t[np.isnan(r.y)][0]:.0f} s)" if r.diverged else "")
        axes[0].plot(r.t, r.theta[:, 0] - r.theta[:, 1], color=col, lw=1.5, label=lab)
        tsum = r.theta[:, 0] + r.theta[:, 1]
        axes[1].plot(r.t, tsum, color=col, lw=1.5, label=lab)
        if np.nanmax(tsum) > 30:
            off = float(r.t[np.argmax(tsum > 30)])
            last = tsum[np.isfinite(tsum)][-1]
            axes[1].annotate(fr"$\gamma$ = {gamma:g} leaves the panel at t = {off:.0f} s; "
                             fr"$\theta_1 + \theta_2$ = {last:.0f} when the run stops",
                             (off, 30), xytext=(off + 3, 26), color=col, fontsize=10, va="top",
                             arrowprops={"arrowstyle": "->", "color": col})
    ideal = mras_mit(0.0).theta_ideal
    axes[0].axhline(ideal[0] - ideal[1], color="black", ls="--", lw=1.2, label=r"ideal $a/b$ = 2")
    axes[1].axhline(ideal[0] + ideal[1], color="black", ls="--", lw=1.2, label=r"ideal $(b_m + a_m - a)/b$ = 6")
    axes[0].set_ylim(0, 4)
    axes[1].set_ylim(0, 30)
    axes[0].set_ylabel(r"$\theta_1 - \theta_2$ (-), clipped")
    axes[1].set_ylabel(r"$\theta_1 + \theta_2$ (-)")
    axes[0].set_title(r"MIT rule, command $\pm1$ switching every 10 s: the steady parts fix only $\theta_1 - \theta_2$")
    axes[1].set_xlabel("time t (s)")
    axes[1].set_xlim(0, 100)
    for ax in axes:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=10)
    for ax in axes:
        ax.grid(alpha=0.3)
    return fig


def mras_half_periods(gamma: float, *, period: float = 20.0) -> tuple:
    """``theta1 - theta2`` and ``theta1 + theta2`` at the end of each half period of the square wave
    (the last sample before each switch), and those times; NaN after a run-away."""
    r = mras_mit(gamma, period=period)
    h = float(r.t[1] - r.t[0])
    ends = np.arange(period / 2, r.t[-1] + h / 2, period / 2) - h
    k = np.searchsorted(r.t, ends - h / 2)
    return ends, r.theta[k, 0] - r.theta[k, 1], r.theta[k, 0] + r.theta[k, 1]


@dataclass(frozen=True)
class STRRegressors:
    """The regressors of an STR run over ``k0 <= k < k1``: the eigenvalues of ``Phi^T Phi`` (ascending),
    its eigenvectors (columns), the estimation error at the last sample in their coordinates, and
    the correlation matrix of the four regressors ``[-y(k-1), -y(k-2), u(k-1), u(k-2)]``."""

    eig: np.ndarray
    vectors: np.ndarray
    error_components: np.ndarray
    corr: np.ndarray


def str_regressors(res: STRResult, k0: int = 250, k1: int = 400) -> STRRegressors:
    """Eigen-analysis of ``Phi^T Phi`` of the STR's RLS over ``k0 <= k < k1`` (see :class:`STRRegressors`)."""
    k0 = check_int("k0", k0, low=2)
    k1 = check_int("k1", k1, low=k0 + 5, high=res.y.size)
    k = np.arange(k0, k1)
    Phi = np.column_stack([-res.y[k - 1], -res.y[k - 2], res.u[k - 1], res.u[k - 2]])
    w, V = np.linalg.eigh(Phi.T @ Phi)
    V = V * np.sign(V[np.argmax(np.abs(V), axis=0), np.arange(4)])     # largest entry of each vector > 0
    err = res.theta[k1 - 1] - res.theta_true[k1 - 1]
    return STRRegressors(w, V, V.T @ err, np.corrcoef(Phi.T))


def str_closed_loop_poles(theta_hat, plant, am, ao: float = 0.0):
    """Poles of the true ``plant`` (a1, a2, b0, b1) under the pole-placement controller designed from the
    estimate ``theta_hat``, and the desired poles (roots of Am Ao)."""
    r1, s0, s1, _t0 = pole_placement(*theta_hat, *am)
    a1, a2, b0, b1 = plant
    cl = np.polyadd(np.polymul([1, a1, a2], [1, r1]), np.polymul([b0, b1], [s0, s1]))
    return np.roots(cl), np.roots(np.polymul([1, *am], [1, ao]))


def ls_monte_carlo_figure(Th, theta, eTe, sigma, dof):
    """LS estimates around the true value, and the residual sum of squares against chi^2(m - n)."""
    from scipy.stats import chi2

    fig, axes = new_figure(1, 2, figsize=(11.0, 4.0))
    axes[0].scatter(Th[:, 0], Th[:, 1], s=3, alpha=0.3, label=f"{len(Th)} estimates")
    axes[0].plot(*theta[:2], "r+", ms=16, mew=2, label=r"true $\theta$")
    axes[0].set_xlabel(r"$\hat\theta_1$")
    axes[0].set_ylabel(r"$\hat\theta_2$")
    axes[0].set_title("LS estimates scatter around the true value")
    axes[0].legend()
    x = np.linspace(0, 30, 300)
    axes[1].hist(eTe / sigma**2, bins=50, density=True, alpha=0.6, label=r"$e^Te/\sigma^2$, Monte Carlo")
    axes[1].plot(x, chi2.pdf(x, dof), "k", lw=2, label=fr"$\chi^2(m-n)$, $m - n = {dof}$")
    axes[1].axvline(dof, color="r", ls="--", label=r"(7.16): mean $m-n$")
    axes[1].set_xlabel(r"$e^Te/\sigma^2$")
    axes[1].set_ylabel("density")
    axes[1].set_title("Residual sum of squares")
    axes[1].legend()
    return fig


@dataclass(frozen=True)
class JumpScenario:
    """A regression whose parameters jump at k = 300, estimated with change detection and by plain RLS."""

    theta_true: np.ndarray
    detected: object
    plain: RLSResult
    window: int
    alpha: float


def jump_scenario(seed: int = 5, N: int = 600, window: int = 10, alpha: float = 1e-4) -> JumpScenario:
    """phi = [u, 1], theta from [1, 0.5] to [2, -0.5] at k = 300, noise 0.1; RLS with and without detection."""
    rng_j = np.random.default_rng(seed)
    Phi_j = np.column_stack([rng_j.standard_normal(N), np.ones(N)])
    th_j = np.where(np.arange(N)[:, None] < 300, [1.0, 0.5], [2.0, -0.5])
    y_j = np.einsum("ij,ij->i", Phi_j, th_j) + 0.1 * rng_j.standard_normal(N)
    det = rls_detect(Phi_j, y_j, sigma2=0.01, window=window, alpha=alpha)
    return JumpScenario(th_j, det, rls(Phi_j, y_j), window, alpha)


def jump_figure(sc: JumpScenario):
    """Estimates with and without detection, and the test statistic with its threshold and the alarms."""
    from scipy.stats import chi2

    fig, axes = new_figure(2, 1, figsize=(9.0, 5.5), sharex=True)
    k = np.arange(len(sc.theta_true))
    for i, col in enumerate(("tab:blue", "tab:orange")):
        axes[0].plot(k, sc.theta_true[:, i], color=col, lw=2.5, alpha=0.35)
        axes[0].plot(k, sc.detected.theta[:, i], color=col, lw=1.3, label=fr"$\hat\theta_{i+1}$ with detection + reset")
        axes[0].plot(k, sc.plain.theta[:, i], color=col, ls=":", lw=1.5, label=fr"$\hat\theta_{i+1}$ plain RLS")
    axes[0].set_ylabel("parameter")
    lo, hi = axes[0].get_ylim()
    axes[0].set_ylim(lo, hi + 0.6 * (hi - lo))            # the legend above the estimates
    axes[0].legend(ncol=2, fontsize=10, loc="upper center")
    axes[0].grid(alpha=0.3)
    axes[0].set_title("Abrupt parameter change at k = 300 (thick: true values)")
    axes[1].semilogy(k, sc.detected.statistic, color="tab:red", label="windowed sum of z(k)")
    axes[1].axhline(chi2.ppf(1 - sc.alpha, sc.window), color="black", ls="--",
                    label=fr"$\chi^2({sc.window})$ quantile $1-10^{{{int(np.log10(sc.alpha))}}}$")
    for a in sc.detected.alarms:
        axes[1].axvline(a, color="tab:green", lw=2, alpha=0.6, label="alarm: P reset")
    axes[1].set_xlabel("sample k")
    axes[1].set_ylabel("test statistic")
    axes[1].legend(fontsize=10)
    axes[1].grid(alpha=0.3)
    return fig


def forgetting_comparison_figure(Phi_t, y_t, th_t, lams=(1.0, 0.98, 0.9, 0.8)):
    """The estimate of theta_2 of the tracking problem for several forgetting factors."""
    fig, ax = new_figure(figsize=(9.0, 4.2))
    ax.plot(th_t[:, 1], color="black", lw=3, alpha=0.3, label=r"true $\theta_2$")
    for lam in lams:
        ax.plot(rls(Phi_t, y_t, lam=lam, p0=100.0).theta[:, 1], lw=1.2, label=fr"$\lambda$ = {lam}")
    ax.set_xlabel("sample k")
    ax.set_ylabel(r"$\hat\theta_2$")
    ax.set_ylim(-1.2, 1.2)
    ax.set_title(r"Forgetting: speed against noise")
    ax.legend(ncol=5, fontsize=10)
    ax.grid(alpha=0.3)
    return fig


def windup_runs(lam: float = 0.95, lost_at: int = 200) -> dict:
    """RLS with plain forgetting, constant trace and directional forgetting when the excitation is lost."""
    Phi_w, y_w, _ = tracking_problem(poor_excitation_from=lost_at)
    return {"plain": rls(Phi_w, y_w, lam=lam, p0=100.0),
            "constant trace": rls(Phi_w, y_w, lam=lam, p0=100.0, trace_P=1.0),
            "directional": rls(Phi_w, y_w, lam=lam, p0=100.0, forgetting="directional")}


def windup_figure(runs: dict, lam: float = 0.95, lost_at: int = 200):
    """trace P when the excitation is lost: plain forgetting winds up, constant trace and directional
    forgetting do not."""
    wound, fixed, directional = runs["plain"], runs["constant trace"], runs["directional"]
    fig, ax = new_figure(figsize=(9.0, 4.0))
    ax.semilogy(wound.trace_P, label=fr"$\lambda$ = {lam}, plain forgetting: wind-up")
    ax.semilogy(fixed.trace_P, label=fr"$\lambda$ = {lam}, constant trace $\leq$ 1")
    ax.semilogy(directional.trace_P, ls="--", label=fr"$\lambda$ = {lam}, directional forgetting")
    ax.axvline(lost_at, color="gray", ls="--", label="excitation lost (u = 1)")
    ax.set_xlabel("sample k")
    ax.set_ylabel("trace P(k)")
    ax.set_title("Covariance wind-up and two remedies")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    return fig


def projection_gamma_figure(Phi, y, gammas=(0.5, 1.0, 1.9, 2.0, 2.1)):
    """Parameter error of the noise-free projection algorithm (7.29) for several gamma."""
    fig, ax = new_figure(figsize=(9.0, 4.2))
    for g in gammas:
        err = np.linalg.norm(projection(Phi, y, gamma=g, alpha=1e-9, strict=False) - PROJ_THETA, axis=1)
        ax.semilogy(np.maximum(err, 1e-16), label=fr"$\gamma$ = {g}")
    ax.set_xlabel("sample k")
    ax.set_ylabel(r"$\|\hat\theta(k) - \theta\|$")
    ax.set_title(r"Projection algorithm (7.29), noise-free, $\alpha = 10^{-9}$")
    ax.legend()
    ax.grid(alpha=0.3)
    return fig


@dataclass(frozen=True)
class FIRExperiment:
    """A PRBS experiment on sampled 1/(s+1) (h = 0.5 s) and the 12-tap FIR fitted by LS; ``e`` is the
    white *equation error* of standard deviation ``sigma_e``."""

    h: float
    a: float
    b_true: np.ndarray
    b_hat: np.ndarray
    u: np.ndarray
    e: np.ndarray
    y: np.ndarray
    sigma_e: float


def fir_experiment(seed: int = 3, h: float = 0.5, taps: int = 12, sigma_e: float = 0.02) -> FIRExperiment:
    """``y(k) = a y(k-1) + (1 - a) u(k-1) + e(k)`` with ``a = e^-h``, a PRBS input and white equation
    error ``e`` (std ``sigma_e``), so the output noise ``e / (1 - a q^-1)`` is coloured; FIR (7.31) by LS."""
    a_true = np.exp(-h)
    b_fir = (1 - a_true) * a_true ** np.arange(taps)        # the impulse response, truncated
    u_f = prbs(7, 4)
    e_f = sigma_e * np.random.default_rng(seed).standard_normal(u_f.size)
    y_f = simulate_armax([-a_true], [1 - a_true], u_f, e_f)
    Phi_f, Y_f = fir_regression(u_f, y_f, taps)
    return FIRExperiment(h, a_true, b_fir, ls_estimate(Phi_f, Y_f), u_f, e_f, y_f, sigma_e)


def fir_pulse_response(a: float, h: float, t):
    """Continuous output of ``1/(s+1)`` (``a = e^-h``) to a unit pulse of length ``h`` (a ZOH holding
    ``u(0) = 1``): ``1 - e^-t`` while the pulse lasts, ``(e^h - 1) e^-t`` after it."""
    t = np.asarray(t, dtype=float)
    return np.where(t < 0, 0.0, np.where(t <= h, 1.0 - np.exp(-t), (np.exp(h) - 1.0) * np.exp(-t)))


def fir_output_noise(ex: FIRExperiment) -> np.ndarray:
    """The output noise of the FIR experiment, ``v = y - G u = e / (1 - a q^-1)``: filtered equation error."""
    return ex.y - simulate_armax([-ex.a], [1 - ex.a], ex.u)


def fir_standard_errors(ex: FIRExperiment) -> np.ndarray:
    """Standard errors of the FIR taps for the *coloured* output noise: the diagonal of
    ``(Phi^T Phi)^-1 Phi^T R_v Phi (Phi^T Phi)^-1`` with the AR(1) covariance
    ``R_v[i, j] = sigma_v^2 a^|i-j|``, ``sigma_v^2 = sigma_e^2 / (1 - a^2)`` (not (7.13)'s white-noise
    ``sigma^2 (Phi^T Phi)^-1``)."""
    Phi, _ = fir_regression(ex.u, ex.y, ex.b_true.size)
    m = Phi.shape[0]
    sigma_e = ex.sigma_e
    R_v = sigma_e**2 / (1 - ex.a**2) * ex.a ** np.abs(np.subtract.outer(np.arange(m), np.arange(m)))
    Pinv = np.linalg.inv(Phi.T @ Phi)
    return np.sqrt(np.diag(Pinv @ Phi.T @ R_v @ Phi @ Pinv))


def fir_figure(ex: FIRExperiment):
    """Fig. 7.6 made exact (a unit pulse through a ZOH, the continuous response and its samples)
    and the FIR taps estimated from the PRBS experiment."""
    taps = ex.b_true.size
    fig, axes = new_figure(1, 2, figsize=(11.0, 4.4))
    t_imp = np.arange(taps + 1) * ex.h
    imp = simulate_armax([-ex.a], [1 - ex.a], np.r_[1.0, np.zeros(taps)])
    tc = np.linspace(-0.5, 6.0, 400)
    axes[0].plot(tc, np.where((tc >= 0) & (tc < ex.h), 1.0, 0.0), color="gray", lw=1.5,
                 label=f"input: unit pulse u(0) = 1 held for h = {ex.h:g} s")
    axes[0].plot(tc, fir_pulse_response(ex.a, ex.h, tc), "k", lw=1.5, label="continuous output y(t)")
    axes[0].stem(t_imp, imp, basefmt=" ", label=r"samples $y(kh) = b_k$")
    axes[0].set_xlabel("time t (s)")
    axes[0].set_ylabel("u, y (-)")
    axes[0].set_ylim(-0.05, 1.1)
    axes[0].set_title("Fig. 7.6, exact: pulse response of 1/(s+1)")
    axes[0].legend(loc="upper right", fontsize=10)
    i = np.arange(1, taps + 1)
    se = fir_standard_errors(ex)
    axes[1].fill_between(i, -2 * se, 2 * se, color="tab:blue", alpha=0.2, label=r"$\pm 2$ standard errors")
    axes[1].stem(i, ex.b_hat - ex.b_true, linefmt="C3-", markerfmt="C3o", basefmt="k-",
                 label=r"error $\hat b_i - b_i$")
    axes[1].set_xlabel("tap i")
    axes[1].set_ylabel(r"$\hat b_i - b_i$ (-)")
    axes[1].set_ylim(-0.006, 0.006)
    axes[1].set_title(f"FIR (7.31) from a PRBS experiment: taps within {np.max(np.abs(ex.b_hat - ex.b_true)):.4f}")
    axes[1].legend(loc="upper right", fontsize=10)
    for ax in axes:
        ax.grid(alpha=0.3)
    return fig


def nonlinear_example(rng, N: int = 300):
    """y(k) = 0.6 y(k-1) + u(k-1) + 0.4 sin u(k-2), u uniform on [-2, 2]: linear in its parameters."""
    u_n = rng.uniform(-2, 2, N)
    y_n = np.zeros(N)
    for k in range(2, N):
        y_n[k] = 0.6 * y_n[k - 1] + 1.0 * u_n[k - 1] + 0.4 * np.sin(u_n[k - 2])
    return y_n, u_n


ARMAX_METHODS = ("plain LS (ARX)", "ELS, a-posteriori residual", "ELS, a-priori residual (7.34)", "RML")


def armax_monte_carlo(trials: int = 60, N: int = 1000) -> dict:
    """First-order ARMAX (a1 = -0.8, b1 = 1, c1 = 0.7, noise 0.5, +-1 input): the final estimates of
    plain LS, extended LS (both residuals) and RML over seeded trials, ``{method: (trials, p)}``."""
    est = {name: [] for name in ARMAX_METHODS}
    for s in range(trials):
        rr = np.random.default_rng([2026, s])
        u_m = rr.choice([-1.0, 1.0], N)
        y_m = simulate_armax([-0.8], [1.0], u_m, 0.5 * rr.standard_normal(N), [0.7])
        est[ARMAX_METHODS[0]].append(ls_estimate(*arx_regression(y_m, u_m, 1, 1)))
        est[ARMAX_METHODS[1]].append(extended_ls(y_m, u_m, 1, 1, 1).final)
        est[ARMAX_METHODS[2]].append(extended_ls(y_m, u_m, 1, 1, 1, residual="prior").final)
        est[ARMAX_METHODS[3]].append(recursive_ml(y_m, u_m, 1, 1, 1).final)
    return {k_: np.array(v) for k_, v in est.items()}


def armax_figure(est: dict):
    """Histograms of the a1 estimates: plain LS is biased (to its limit), ELS and RML are not."""
    fig, ax = new_figure(figsize=(9.0, 4.0))
    bins = np.linspace(-0.9, -0.7, 41)
    for name in (ARMAX_METHODS[0], ARMAX_METHODS[1], ARMAX_METHODS[3]):
        ax.hist(est[name][:, 0], bins=bins, alpha=0.5, label=name)
    ax.axvline(-0.8, color="black", lw=2, label="true $a_1$")
    ax.axvline(ls_limit_first_order_armax(-0.8, 1.0, 0.7, 0.5, 1.0)[0], color="tab:blue", ls="--", label="plain-LS limit")
    ax.set_xlabel(r"estimate of $a_1$")
    ax.set_ylabel("trials")
    ax.set_title("Coloured noise: LS is biased, ELS and RML are not")
    ax.legend()
    ax.grid(alpha=0.3)
    return fig


# --- exercises -----------------------------------------------------------------------------------

_EX_PHI = np.array([[1.0, 0.0], [1.0, 1.0], [1.0, 2.0], [1.0, 3.0], [1.0, 4.0]])
_EX_THETA = np.array([2.0, -1.0])
_EX_SIGMA = 0.5
_EX_R = np.array([[2.0, 0.5], [0.5, 1.0]])
_EX_PHI_K, _EX_PHI_K1 = np.array([1.0, 2.0]), np.array([0.5, -1.0])


def _ls_cov_solution():
    return _EX_SIGMA**2 * np.linalg.inv(_EX_PHI.T @ _EX_PHI)


def _info_update_solution():
    return 0.9 * _EX_R + np.outer(_EX_PHI_K1, _EX_PHI_K1)


def _forgetting_requirements():
    def lam_of(a):
        lam = float(np.asarray(as_answer_array(a)).reshape(-1)[0]) if np.size(a) == 1 else None
        if lam is None or not 0 < lam <= 1:
            raise ValueError(f"answer: expected one forgetting factor 0 < lambda <= 1, got {a!r}")
        return lam

    return [("memory >= 10 samples (lambda >= 0.9)", lambda a: (lam_of(a) >= 0.9 - 1e-12, f"lambda = {lam_of(a):.3f}")),
            ("RMS tracking error <= 0.15",
             lambda a: (forgetting_view(lam_of(a), 0.1).data.rms_error <= 0.15,
                        f"RMS tracking error {forgetting_view(lam_of(a), 0.1).data.rms_error:.3g}"))]


EXERCISES = (
    Exercise(
        id="7.1", title="covariance of the LS estimate",
        statement="y(k) = θ₁ + θ₂ k + w(k), k = 0 … 4, with white w of standard deviation σ = 0.5 and true "
                  "θ = [2, −1]. Give the covariance matrix of the LS estimate θ̂ (7.12).",
        checker=lambda a: matrix_feedback(
            a, _ls_cov_solution(), rtol=1e-4, what="cov(theta_hat)", symmetric=True,
            known=[(_ls_cov_solution() + np.outer(_EX_THETA, _EX_THETA),
                    "that is the second moment E[theta_hat theta_hat^T]; the covariance subtracts the mean "
                    "theta theta^T (see ERRATA 7-2)"),
                   (np.linalg.inv(_EX_PHI.T @ _EX_PHI), "that is (Phi^T Phi)^-1 without the noise variance sigma^2")]),
        solution=_ls_cov_solution, expects="a symmetric 2 x 2 matrix",
        wrong=((_ls_cov_solution() + np.outer(_EX_THETA, _EX_THETA), "ERRATA 7-2"),
               (np.linalg.inv(_EX_PHI.T @ _EX_PHI), "without the noise variance")),
        worked="Phi_ = np.column_stack([np.ones(5), np.arange(5.0)])\n"
               "solution = 0.5**2 * np.linalg.inv(Phi_.T @ Phi_)            # sigma^2 (Phi^T Phi)^-1\n"
               "print(np.round(solution, 4).tolist())"),
    Exercise(
        id="7.2", title="the information update with forgetting",
        statement="With forgetting factor λ = 0.9, the information matrix P(k)⁻¹ = Φᵀ(k)Λ(k)Φ(k) is "
                  "P(k)⁻¹ = [[2, 0.5], [0.5, 1]]. The old regressor was φ(k) = [1, 2], the new one is "
                  "φ(k+1) = [0.5, −1]. Give P(k+1)⁻¹.",
        checker=lambda a: matrix_feedback(
            a, _info_update_solution(), rtol=1e-6, what="P(k+1)^-1", symmetric=False,
            known=[(0.9 * _EX_R + np.outer(_EX_PHI_K1, _EX_PHI_K), "that uses phi(k+1) phi(k)^T as the seed writes; "
                                                                  "the update adds phi(k+1) phi(k+1)^T (see ERRATA 7-4)"),
                   (_EX_R + np.outer(_EX_PHI_K1, _EX_PHI_K1), "the old information is not discounted: multiply P(k)^-1 by "
                                                              "lambda")]),
        solution=_info_update_solution, expects="a 2 x 2 matrix",
        wrong=((0.9 * _EX_R + np.outer(_EX_PHI_K1, _EX_PHI_K), "ERRATA 7-4"),
               (_EX_R + np.outer(_EX_PHI_K1, _EX_PHI_K1), "lambda")),
        worked="R_ = np.array([[2.0, 0.5], [0.5, 1.0]]); phi_new = np.array([0.5, -1.0])\n"
               "solution = 0.9 * R_ + np.outer(phi_new, phi_new)\n"
               "print(np.round(solution, 4).tolist())"),
    Exercise(
        id="7.3", title="the LMS step-size bound",
        statement="The projection-widget regressors are white with standard deviations (1, 2, 0.5), so "
                  "E[φφᵀ] = diag(1, 4, 0.25). Give the largest LMS step size γ for which LMS converges in the mean "
                  "(noise-free). (Only the mean: the worked solution shows that a single run diverges below this bound.)",
        checker=lambda a: scalar_feedback(
            a, 0.5, rtol=1e-6, what="the bound",
            known=[(2.0, "2 is the bound of the normalized projection algorithm (7.29); LMS is not normalized: "
                         "its mean converges for gamma < 2 / eig_max(E[phi phi^T]) (see ERRATA 7-10)"),
                   (8.0, "that is 2 / eig_min; the fastest mode sets the bound: 2 / eig_max")]),
        solution=lambda: 0.5, expects="a number",
        wrong=((2.0, "ERRATA 7-10"), (8.0, "eig_max")),
        worked="solution = 2 / np.linalg.eigvalsh(np.diag([1.0, 4.0, 0.25])).max()\n"
               "# 2/eig_max bounds the mean; the iterate needs a smaller gamma (it diverges at 0.45 < 0.5)\n"
               "Phi_p0, y_p0 = ch.projection_problem(sigma=0.0)\n"
               "for g in (0.3, 0.45, 0.55):\n"
               "    print(g, 'final error', f\"{np.linalg.norm(idf.lms(Phi_p0, y_p0, gamma=g)[-1] - ch.PROJ_THETA):.1e}\")"),
    Exercise(
        id="7.4", title="choose a forgetting factor",
        statement="On the tracking problem of the forgetting widget (noise σ = 0.1), choose λ with a memory of at "
                  "least 10 samples (λ ≥ 0.9) and an RMS tracking error of at most 0.15 "
                  "(`ch.forgetting_view(lam, 0.1).data.rms_error`).",
        checker=lambda a: spec_feedback(a, _forgetting_requirements()),
        solution=lambda: 0.9, expects="one forgetting factor 0 < lambda <= 1",
        wrong=((0.95, "RMS tracking error <= 0.15 is not met"), (0.8, "memory"), (1.5, "expected one forgetting")),
        worked="for lam in (0.9, 0.92, 0.95):\n"
               "    print(lam, round(ch.forgetting_view(lam, 0.1).data.rms_error, 3))\n"
               "solution = 0.9"),
)
