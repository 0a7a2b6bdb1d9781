"""Presentation of chapter 11, *Adaptive state estimation* (``notebooks/11_adaptive_state_estimation.ipynb``).

The seed leaves the chapter empty; the algorithms (and their references) are in
:mod:`helpers.adaptive_estimation`, the Kalman filter and its consistency bands in
:mod:`helpers.kalman`. This module holds the chapter's scenarios, the Monte-Carlo studies, the
figures, the two widgets (manoeuvring target, Q/R estimation) and the exercises.

Scenarios
---------
* **Mis-set noise** (11.1, 11.3): the constant-velocity target of chapter 10 with
  ``q = 0.05`` m^2/s^4 and ``r = 2`` m^2, 1 s steps.
* **Manoeuvring target** (11.2, 11.4, 11.5): a planar track at 20 m/s, straight for 100 s, a
  coordinated 90-degree turn at ``turn_rate`` deg/s, straight again, 300 s in all; positions
  measured every second with 5 m noise per axis (``r = 25`` m^2). The filters are
  constant-velocity models with a random acceleration of variance ``q`` per axis and step,
  started at the true initial state with ``P0 = diag(25, 4, 25, 4)``.
* **Labbe's 600-s turning target** (11.5): after Crassidis & Junkins, two constant-acceleration
  models (one without process noise).
"""

from __future__ import annotations

from dataclasses import dataclass

import matplotlib.ticker
import numpy as np
import scipy.optimize
import scipy.stats

from .. import adaptive_estimation as ae
from .. import kalman as km
from ..exercises import Exercise, as_answer_array, matrix_feedback, spec_feedback, wrong
from ..plotting import FigurePool, fast_axes, fixed_figure, new_figure
from ..widgets import Choice, FloatControl, IntControl, LogControl, ViewResult, Widget, redraw

# ----------------------------------------------------------------------------------------
# Scenario constants
# ----------------------------------------------------------------------------------------

#: The 1-D constant-velocity target of 11.1 and 11.3: true process and measurement variances.
Q_TRUE, R_TRUE = 0.05, 2.0
#: Initial estimate and covariance of the 1-D filters (a vague prior).
X0_1D, P0_1D = np.zeros(2), np.diag([100.0, 10.0])
#: The manoeuvring target: speed (m/s), start of the turn (s), length (steps of 1 s), r (m^2).
SPEED, TURN_START, N_TRACK, R_POS = 20.0, 100.0, 300, 25.0
P0_TRACK = np.diag([25.0, 4.0, 25.0, 4.0])
#: The filters of the manoeuvring-target benchmark and widget.
FILTERS = ("KF (q straight)", "KF (q turn)", "adaptive Q", "IMM")
#: Defaults of the benchmark filters: q of the straight and the turn models, switch probability.
Q_STRAIGHT, Q_TURN, P_SWITCH = 1e-3, 1.0, 0.03
#: Colours of the four filters (one meaning per colour in every figure).
COLORS = {"KF (q straight)": "tab:blue", "KF (q turn)": "tab:orange", "adaptive Q": "tab:green", "IMM": "tab:red"}
#: Initial guesses of the noise estimators (the truth is unknown to them).
Q_GUESS, R_GUESS = 0.005, 0.5
MEHRA_LAGS = 20
#: Length of the runs of the Q/R-estimation widget (s).
QR_STEPS = 1000


def _cv1(q=Q_TRUE, r=R_TRUE):
    return km.constant_velocity_model(1.0, q, r)


def transition(p: float) -> np.ndarray:
    """The two-mode transition matrix ``[[1 - p, p], [p, 1 - p]]``."""
    return np.array([[1.0 - p, p], [p, 1.0 - p]])


# ----------------------------------------------------------------------------------------
# 11.1 Symptoms of a mis-set filter
# ----------------------------------------------------------------------------------------


def expected_nis(q_filter: float, r_filter: float, q: float = Q_TRUE, r: float = R_TRUE) -> float:
    """Steady-state mean NIS of the CV filter tuned with ``(q_filter, r_filter)`` on data with ``(q, r)``.

    ``E[NIS] = C_0 / S_filter``: ``C_0`` is the true innovation variance of the fixed-gain filter
    (:func:`helpers.adaptive_estimation.fixed_gain_autocovariance`), ``S_filter`` the one the filter
    believes (``C P^- C^T + r_filter``).
    """
    f = _cv1(q_filter, r_filter)
    P_prior, _, K = km.steady_state(f["A"], f["C"], f["Q"], f["R"], G=f["G"])
    C0 = ae.fixed_gain_autocovariance(f["A"], f["C"], [[q]], [[r]], K, 0, G=f["G"])[0, 0, 0]
    return float(C0 / (f["C"] @ P_prior @ f["C"].T + f["R"])[0, 0])


def nis_matched_r(q_filter: float) -> float:
    """The ``r_filter`` that makes :func:`expected_nis` exactly 1 for the given ``q_filter``."""
    return float(scipy.optimize.brentq(lambda r: expected_nis(q_filter, r) - 1.0, 1e-4, 1e3, xtol=1e-12))


@dataclass(frozen=True)
class SymptomRow:
    """One mis-set filter of 11.1 on one seeded run."""

    label: str
    q: float
    r: float
    nis: float
    nis_band: tuple
    nees: float
    nees_band: tuple
    white: ae.WhitenessTest


def symptom_rows(seed: int = 0, N: int = 1000, skip: int = 20) -> tuple[SymptomRow, ...]:
    """The correct filter and three mis-set ones on the same data (average NIS, NEES, whiteness)."""
    rng = np.random.default_rng(seed)
    t = _cv1()
    xs, ys = km.simulate(t["A"], t["C"], t["Q"], t["R"], np.array([0.0, 1.0]), N, rng, G=t["G"])
    settings = (("correct", Q_TRUE, R_TRUE), ("Q 100x too small", Q_TRUE / 100, R_TRUE),
                ("R 10x too small", Q_TRUE, R_TRUE / 10),
                ("Q 10x too large, R to match NIS", 10 * Q_TRUE, nis_matched_r(10 * Q_TRUE)))
    rows = []
    for label, q, r in settings:
        f = _cv1(q, r)
        kf = km.kalman_filter(ys, X0_1D, P0_1D, f["A"], f["C"], f["Q"], f["R"], G=f["G"])
        ni = km.nis(kf.innovation, kf.S)[skip:].mean()
        ne = km.nees(xs - kf.x, kf.P)[skip:].mean()
        rows.append(SymptomRow(label, q, r, float(ni), km.chi2_band(1, N - skip), float(ne),
                               km.nees_band(f["A"], f["C"], f["Q"], f["R"], N - skip, G=f["G"]),
                               ae.whiteness_test(kf.innovation[skip:], 20)))
    return tuple(rows)


def symptoms_text(rows) -> str:
    """The table of 11.1: average NIS and NEES against their 95 % bands, and the whiteness verdict."""
    lines = [f"{'filter':32s} {'q':>8s} {'r':>7s} | {'NIS':>6s} {'band':>13s} | {'NEES/2':>6s} {'band/2':>13s} | "
             "lags out  whiteness"]
    for w in rows:
        nb = tuple(b / 2 for b in w.nees_band)
        lines.append(f"{w.label:32s} {w.q:8.4g} {w.r:7.4g} | {w.nis:6.3f} [{w.nis_band[0]:.3f}, {w.nis_band[1]:.3f}] | "
                     f"{w.nees / 2:6.3f} [{nb[0]:.3f}, {nb[1]:.3f}] | {w.white.n_outside:2d} of 20  {w.white.verdict}")
    return "\n".join(lines)


def symptoms_figure(rows):
    """Normalized innovation autocorrelation of each filter with the +-1.96/sqrt(N) band of a white sequence."""
    fig, axes = new_figure(2, 2, figsize=(11.0, 6.4), sharex=True, sharey=True)
    low = min(-0.25, 1.15 * min(float(r.white.rho.min()) for r in rows))
    for ax, row in zip(axes.ravel(), rows):
        lags = np.arange(1, row.white.rho.shape[0] + 1)
        rho = row.white.rho[:, 0]
        out = np.abs(rho) > row.white.band
        ax.vlines(lags, 0, rho, color="tab:blue", lw=2)
        ax.plot(lags[~out], rho[~out], "o", color="tab:blue", ms=5, label="inside the band")
        ax.plot(lags[out], rho[out], "o", color="tab:red", ms=6, label="outside")
        ax.axhspan(-row.white.band, row.white.band, color="gray", alpha=0.25, label=r"$\pm 1.96/\sqrt{N}$")
        ax.axhline(0, color="black", lw=0.8)
        ax.set_title(f"{row.label}\nNIS {row.nis:.2f}, {row.white.n_outside} of 20 lags out: {row.white.verdict}",
                     fontsize=11)
        ax.set_ylim(low, 0.85)
    for ax in axes[1]:
        ax.set_xlabel("lag l (steps)")
    for ax in axes[:, 0]:
        ax.set_ylabel(r"autocorrelation $\hat\rho_l$")
    axes[0, 0].legend(loc="upper right", fontsize=10)
    return fig


# ----------------------------------------------------------------------------------------
# The manoeuvring target: scenario and the four filters
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Scenario:
    """A manoeuvring-target scenario: the true track and ``B`` runs of measurements."""

    truth: np.ndarray     #: (N, 4) [p_x, v_x, p_y, v_y]
    turn: tuple           #: (k0, k1): first step in the turn, first step after it
    ys: np.ndarray        #: (B, N, 2) position measurements (m)
    turn_rate: float      #: deg/s


def turn_scenario(turn_rate: float = 3.0, n_runs: int = 1, seed: int = 0) -> Scenario:
    """The chapter's track (20 m/s, 90-degree turn from t = 100 s) and ``n_runs`` noisy runs."""
    truth, turn = ae.coordinated_turn_track(N_TRACK, 1.0, speed=SPEED, turn_rate=turn_rate, turn_start=TURN_START)
    ys = ae.measure_positions(truth, R_POS * np.eye(2), n_runs, np.random.default_rng(seed))
    return Scenario(truth, turn, ys, float(turn_rate))


def _cv2(q):
    return ae.cv_model_2d(1.0, q, R_POS)


def imm_modes(q_straight=Q_STRAIGHT, q_turn=Q_TURN):
    """The two CV modes of the IMM: ``q_straight`` and ``q_turn``."""
    return [ae.mode(m["A"], m["C"], m["Q"], m["R"], G=m["G"], name=name)
            for name, m in (("straight", _cv2(q_straight)), ("turn", _cv2(q_turn)))]


@dataclass(frozen=True)
class TrackRun:
    """One filter on a scenario: estimates, covariances and its diagnostic signal."""

    name: str
    x: np.ndarray         #: (B, N, 4)
    P: np.ndarray         #: (B, N, 4, 4)
    signal: np.ndarray    #: (B, N): IMM turn-mode probability, adaptive Q factor, or KF NIS
    signal_label: str


def run_filter(name: str, sc: Scenario, q_straight: float = Q_STRAIGHT, q_turn: float = Q_TURN,
               p_switch: float = P_SWITCH) -> TrackRun:
    """Run one of :data:`FILTERS` on every run of ``sc``.

    The single KFs are :func:`helpers.kalman.kalman_filter` for one run and, for a Monte-Carlo
    batch, :func:`helpers.adaptive_estimation.fading_memory_filter` with ``alpha = 1`` (the same
    filter for all runs at once; equal to ``kalman_filter`` to rounding, tested). "adaptive Q" is
    the NIS scale rule (factor 10, threshold the 99 % point of chi2(2)) on the straight model.
    """
    x0, B = sc.truth[0], sc.ys.shape[0]
    if name in FILTERS[:2]:
        m = _cv2(q_straight if name == FILTERS[0] else q_turn)
        if B == 1:
            kf = km.kalman_filter(sc.ys[0], x0, P0_TRACK, m["A"], m["C"], m["Q"], m["R"], G=m["G"])
            return TrackRun(name, kf.x[None], kf.P[None], km.nis(kf.innovation, kf.S)[None], "NIS")
        run = ae.fading_memory_filter(sc.ys, x0, P0_TRACK, m["A"], m["C"], m["Q"], m["R"], 1.0, G=m["G"])
        return TrackRun(name, run.x, run.P, run.nis, "NIS")
    if name == "adaptive Q":
        m = _cv2(q_straight)
        run = ae.nis_adaptive_filter(sc.ys, x0, P0_TRACK, m["A"], m["C"], m["Q"], m["R"], G=m["G"], scale=10.0)
        return TrackRun(name, run.x, run.P, run.q_scale, "factor on Q")
    if name == "IMM":
        run = ae.imm_filter(sc.ys, x0, P0_TRACK, imm_modes(q_straight, q_turn), transition(p_switch), [0.9, 0.1])
        return TrackRun(name, run.x, run.P, run.mu[..., 1], "P(turn mode)")
    raise ValueError(f"name: must be one of {FILTERS}, got {name!r}")


def manoeuvre_symptom_figure(sc: Scenario):
    """11.1: the straight-tuned KF on the turn: position error and NIS against the 99 % point."""
    run = run_filter(FILTERS[0], sc)
    t = np.arange(sc.truth.shape[0])
    err = np.hypot(*(run.x[0][:, [0, 2]] - sc.truth[:, [0, 2]]).T)
    fig, (a1, a2) = new_figure(1, 2, figsize=(11.0, 3.8))
    for ax in (a1, a2):
        ax.axvspan(*sc.turn, color="gold", alpha=0.3, label="turn")
        ax.set_xlabel("time (s)")
    a1.plot(t, err, color=COLORS[FILTERS[0]])
    a1.set_ylabel("position error (m)")
    a1.set_title(f"KF tuned for the straight legs (q = {Q_STRAIGHT:g})")
    a2.semilogy(t, run.signal[0], color="black", lw=1)
    a2.axhline(scipy.stats.chi2.ppf(0.99, 2), color="tab:red", ls="--", label="99 % point of $\\chi^2_2$")
    a2.set_ylabel("NIS")
    a2.set_title("its NIS: the manoeuvre stands out")
    a2.legend(loc="upper right", fontsize=10)
    a1.legend(loc="upper right", fontsize=10)
    return fig


# ----------------------------------------------------------------------------------------
# 11.2 Compensation: NIS rules and fading memory
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BandStudy:
    """The discrete-level (band) rule on a filter whose Q is 100 x too small."""

    q_scale: np.ndarray
    ebar: np.ndarray
    band: tuple
    nis_fixed: float
    nis_adapted: float
    nis_band: tuple


def band_rule_study(seed: int = 0, N: int = 1000, skip: int = 20, lam: float = 0.9) -> BandStudy:
    """Q 100 x too small on the 1-D CV target: the fixed filter vs the band rule (levels sqrt(10)^i)."""
    t = km.constant_velocity_model(1.0, 0.1, 1.0)
    xs, ys = km.simulate(t["A"], t["C"], t["Q"], t["R"], np.array([0.0, 1.0]), N, np.random.default_rng(seed),
                         G=t["G"])
    Qf = t["Q"] / 100
    kf = km.kalman_filter(ys, X0_1D, P0_1D, t["A"], t["C"], Qf, t["R"], G=t["G"])
    run = ae.nis_adaptive_filter(ys, X0_1D, P0_1D, t["A"], t["C"], Qf, t["R"], G=t["G"], rule="band",
                                 scale=10**0.5, lam=lam, n_levels=7)
    ebar = np.empty(N)                     # the fading sum the rule watches (restarted after a switch)
    lo, hi, mean = ae.nis_fading_band(lam, 1, 0.99)
    e = mean
    for k in range(N):
        e = lam * e + run.nis[k]
        ebar[k] = e
        if k + 1 < N and run.q_scale[k + 1] != run.q_scale[k]:
            e = mean
    return BandStudy(run.q_scale, ebar, (lo, hi), float(km.nis(kf.innovation, kf.S)[skip:].mean()),
                     float(run.nis[skip:].mean()), km.chi2_band(1, N - skip))


def nis_rules_figure(sc: Scenario, band: BandStudy):
    """Left: the scale rule's factor on Q during the turn. Right: the band rule's level and fading NIS sum."""
    run = run_filter("adaptive Q", sc)
    fig, (a1, a2) = new_figure(1, 2, figsize=(11.0, 3.9))
    t = np.arange(sc.truth.shape[0])
    a1.axvspan(*sc.turn, color="gold", alpha=0.3, label="turn")
    a1.semilogy(t, run.signal[0], color=COLORS["adaptive Q"], drawstyle="steps-post", label="factor on Q")
    a1.set_xlabel("time (s)")
    a1.set_ylabel(r"$\varphi_k$ (factor on Q)")
    a1.set_title("scale rule on the manoeuvring target")
    a1.legend(loc="upper right", fontsize=10)
    k = np.arange(band.ebar.size)
    a2.plot(k, band.ebar, color="black", lw=0.8, label=r"fading NIS sum $\bar\varepsilon_k$")
    a2.axhspan(*band.band, color="gray", alpha=0.3, label="99 % band (consistent)")
    a2.set_xlabel("time (s)")
    a2.set_ylabel(r"$\bar\varepsilon_k$")
    a2.set_ylim(0, 40)
    b2 = a2.twinx()
    b2.semilogy(k, band.q_scale, color="tab:purple", drawstyle="steps-post", label="Q level (right axis)")
    b2.set_ylabel("factor on Q", color="tab:purple")
    b2.set_ylim(0.5, 3e3)
    a2.set_title("band rule, Q 100x too small")
    h1, l1 = a2.get_legend_handles_labels()
    h2, l2 = b2.get_legend_handles_labels()
    a2.legend(h1 + h2, l1 + l2, loc="upper right", fontsize=10)
    return fig


# ----------------------------------------------------------------------------------------
# 11.4/11.5 Monte Carlo: the benchmark and the trade-off sweeps
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Benchmark:
    """The four filters on the same Monte-Carlo runs of the manoeuvring target."""

    scenario: Scenario
    metrics: dict          #: name -> TrackMetrics
    n_runs: int


def benchmark(n_runs: int = 50, seed: int = 0, turn_rate: float = 3.0) -> Benchmark:
    """RMSE, peak error in the turn and NEES of :data:`FILTERS` over ``n_runs`` seeded runs."""
    sc = turn_scenario(turn_rate, n_runs, seed)
    metrics = {}
    for name in FILTERS:
        run = run_filter(name, sc)
        metrics[name] = ae.track_metrics(sc.truth, run.x, run.P, turn=sc.turn)
    return Benchmark(sc, metrics, n_runs)


def benchmark_text(bm: Benchmark) -> str:
    """The benchmark table (position errors in m, NEES per state)."""
    lo, hi = km.chi2_band(4, bm.n_runs)
    lines = [f"{bm.n_runs} runs, turn {bm.scenario.turn_rate:g} deg/s; NEES/4 of a {bm.n_runs}-run average "
             f"is consistent inside [{lo / 4:.3f}, {hi / 4:.3f}]",
             f"{'filter':16s} {'RMSE':>7s} {'RMSE before turn':>17s} {'peak in turn':>13s} {'NEES/4':>8s} "
             f"{'steps in band':>14s}"]
    for name, mt in bm.metrics.items():
        lines.append(f"{name:16s} {mt.rmse:7.2f} {mt.rmse_straight:17.2f} {mt.peak_turn:13.2f} {mt.nees / 4:8.2f} "
                     f"{100 * mt.nees_in_band:13.0f}%")
    return "\n".join(lines)


def benchmark_figure(bm: Benchmark):
    """RMS position error over the runs against time, one line per filter, turn shaded."""
    fig, ax = new_figure(figsize=(10.5, 4.2))
    t = np.arange(bm.scenario.truth.shape[0])
    ax.axvspan(*bm.scenario.turn, color="gold", alpha=0.3, label="turn")
    for name, mt in bm.metrics.items():
        ax.semilogy(t, np.sqrt(np.mean(mt.err**2, axis=0)), color=COLORS[name], lw=1.5, label=name)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("RMS position error (m)")
    ax.set_title(f"Manoeuvring target, {bm.n_runs} Monte-Carlo runs")
    ax.set_ylim(0.8, 300)
    ax.legend(loc="upper right", ncol=3, fontsize=10)
    return fig


@dataclass(frozen=True)
class Tradeoff:
    """RMSE on the straight leg against peak error in the turn for families of filters."""

    families: dict         #: label -> (parameter values, rmse_straight array, peak array)


def tradeoff_study(n_runs: int = 30, seed: int = 0) -> Tradeoff:
    """Sweep q of a single KF, alpha of the fading-memory filter and the IMM's switch probability p."""
    sc = turn_scenario(3.0, n_runs, seed)
    fam = {}

    def metrics(run):
        mt = ae.track_metrics(sc.truth, run.x, run.P, turn=sc.turn)
        return mt.rmse_straight, mt.peak_turn

    qs = np.array([1e-3, 1e-2, 0.1, 0.3, 1.0, 3.0])
    out = [metrics(ae.fading_memory_filter(sc.ys, sc.truth[0], P0_TRACK, m["A"], m["C"], m["Q"], m["R"], 1.0,
                                           G=m["G"])) for m in map(_cv2, qs)]
    fam["single KF, q"] = (qs, *map(np.array, zip(*out)))
    m = _cv2(Q_STRAIGHT)
    alphas = np.array([1.02, 1.05, 1.1, 1.2, 1.4])
    out = [metrics(ae.fading_memory_filter(sc.ys, sc.truth[0], P0_TRACK, m["A"], m["C"], m["Q"], m["R"], a, G=m["G"]))
           for a in alphas]
    fam["fading memory, alpha"] = (alphas, *map(np.array, zip(*out)))
    ps = np.array([1e-3, 0.01, 0.03, 0.1, 0.3])
    out = [metrics(ae.imm_filter(sc.ys, sc.truth[0], P0_TRACK, imm_modes(), transition(p), [0.9, 0.1])) for p in ps]
    fam["IMM, p"] = (ps, *map(np.array, zip(*out)))
    return Tradeoff(fam)


def tradeoff_figure(tr: Tradeoff):
    """Peak turn error against RMSE on the straight leg: lower left is better."""
    fig, ax = new_figure(figsize=(9.0, 5.2))
    styles = {"single KF, q": ("tab:blue", "o"), "fading memory, alpha": ("tab:brown", "s"), "IMM, p": ("tab:red", "^")}
    for label, (vals, rms, peak) in tr.families.items():
        color, marker = styles[label]
        ax.loglog(rms, peak, marker=marker, color=color, lw=1.5, ms=7, label=label)
        offset, ha = ((-6, -14), "right") if label == "single KF, q" else ((5, 5), "left")   # off the other curve
        for v, x, y in zip(vals, rms, peak):
            ax.annotate(f"{v:g}", (x, y), textcoords="offset points", xytext=offset, ha=ha, fontsize=10, color=color)
    ax.set_xlabel("RMS position error on the straight leg (m)")
    ax.set_ylabel("peak position error in the turn (m)")
    ax.set_title("Straight-leg accuracy against manoeuvre error (30 runs; lower left is better)")
    ax.legend(loc="upper right", fontsize=10)
    for axis in (ax.xaxis, ax.yaxis):            # plain numbers (2.5, 3, 4, 5 m), not 3 x 10^0
        axis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
        axis.set_minor_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
    ax.tick_params(which="minor", labelsize=10)
    return fig


def mode_probability_figure(sc: Scenario):
    """One run: the probability of the straight model in the MMAE (with and without floor) and the IMM."""
    modes = imm_modes()
    x0 = sc.truth[0]
    runs = {"MMAE": ae.mmae_filter(sc.ys[0], x0, P0_TRACK, modes, [0.9, 0.1]),
            "MMAE, floor 1e-3": ae.mmae_filter(sc.ys[0], x0, P0_TRACK, modes, [0.9, 0.1], floor=1e-3),
            f"IMM, p = {P_SWITCH:g}": ae.imm_filter(sc.ys[0], x0, P0_TRACK, modes, transition(P_SWITCH), [0.9, 0.1])}
    fig, (a1, a2) = new_figure(1, 2, figsize=(11.0, 4.3))
    t = np.arange(sc.truth.shape[0])
    for ax in (a1, a2):
        ax.axvspan(*sc.turn, color="gold", alpha=0.3)
        ax.set_xlabel("time (s)")
    for (label, run), color in zip(runs.items(), ("tab:gray", "tab:purple", "tab:red")):
        a1.plot(t, run.mu[:, 0], color=color, lw=1.5, label=label)
        a2.semilogy(t, np.hypot(*(run.x[:, [0, 2]] - sc.truth[:, [0, 2]]).T), color=color, lw=1.2, label=label)
    a1.set_ylabel("P(straight model)")
    a1.set_ylim(-0.03, 1.03)
    a1.set_title("mode probability (turn shaded)")
    fig.legend(*a1.get_legend_handles_labels(), loc="outside lower center", ncol=3, fontsize=10, frameon=False)
    a2.set_ylabel("position error (m)")
    a2.set_title("combined estimate")
    a2.set_ylim(0.1, 50)
    return fig


@dataclass(frozen=True)
class LabbeRun:
    """Labbe's 600-s target tracked by the two-CA-model IMM (one run)."""

    truth: np.ndarray
    ys: np.ndarray
    run: ae.MultipleModelResult


def labbe_imm_run(seed: int = 7) -> LabbeRun:
    """Labbe ch. 14 after Crassidis & Junkins: CA models with q_c = 1e-3 and 0, P0 = 1e-12 I, r = 1."""
    truth = ae.turning_target_track()
    ys = ae.measure_positions(truth, np.eye(2), 1, np.random.default_rng(seed), position_index=(0, 3))[0]
    ca = ae.ca_model_2d(1.0, 1e-3, 1.0)
    modes = [ae.mode(ca["A"], ca["C"], ca["Q"], ca["R"]), ae.mode(ca["A"], ca["C"], 0 * ca["Q"], ca["R"])]
    x0 = np.array([2000.0, 0, 0, 10000, -15, 0])
    run = ae.imm_filter(ys, x0, 1e-12 * np.eye(6), modes, [[0.97, 0.03], [0.03, 0.97]], [0.5, 0.5], start="predict")
    return LabbeRun(truth, ys, run)


def labbe_figure(lr: LabbeRun):
    """Mode probabilities and position error of the 600-s run; the acceleration starts at 400 s."""
    fig, (a1, a2) = new_figure(1, 2, figsize=(11.0, 3.9))
    t = np.arange(lr.truth.shape[0])
    for ax in (a1, a2):
        ax.axvspan(400, 600, color="gold", alpha=0.3)
        ax.set_xlabel("time (s)")
    a1.plot(t, lr.run.mu[:, 0], color="tab:red", label=r"CA, $q_c = 10^{-3}$")
    a1.plot(t, lr.run.mu[:, 1], color="tab:blue", label="CA, no process noise")
    a1.set_ylabel("mode probability")
    a1.set_ylim(-0.03, 1.25)
    a1.set_title("Labbe's 600-s target (acceleration from 400 s)")
    a1.legend(loc="upper left", ncol=2, fontsize=10)
    a2.plot(t, np.hypot(*(lr.run.x[:, [0, 3]] - lr.truth[:, [0, 3]]).T), color="black", lw=0.8)
    a2.set_ylabel("position error (m)")
    a2.set_title("IMM estimate (r = 1 m$^2$ per axis)")
    return fig


# ----------------------------------------------------------------------------------------
# 11.3 Noise estimation: Mehra's convergence, the estimators compared, the PD safeguard
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MehraConvergence:
    """Relative RMS errors of Mehra's q and r estimates against the data length."""

    Ns: np.ndarray
    lags: tuple
    rms_q: np.ndarray       #: (len(lags), len(Ns))
    rms_r: np.ndarray
    slope_q: np.ndarray     #: fitted log-log slopes, one per lag choice
    slope_r: np.ndarray
    trials: int


def mehra_convergence(Ns=(250, 1000, 4000, 16000), lags=(2, MEHRA_LAGS), trials: int = 40,
                      seed: int = 0) -> MehraConvergence:
    """Mehra's method from the filter tuned with the guesses ``(Q_GUESS, R_GUESS)``, ``trials`` runs per length."""
    t = _cv1()
    K0 = km.steady_state(t["A"], t["C"], [[Q_GUESS]], [[R_GUESS]], G=t["G"])[2]
    Ns = np.asarray(Ns)
    _, ys = ae.simulate_batch(t["A"], t["C"], t["Q"], t["R"], trials, int(Ns.max()) + 50,
                              np.random.default_rng(seed), G=t["G"])
    nu = ae.fixed_gain_innovations(ys, t["A"], t["C"], K0)[:, 50:]
    rq, rr = np.empty((len(lags), Ns.size)), np.empty((len(lags), Ns.size))
    for i, L in enumerate(lags):
        for j, N in enumerate(Ns):
            est = ae.mehra_estimate(ae.innovation_autocovariance(nu[:, :N], L), t["A"], t["C"], K0, G=t["G"], n_lags=L)
            rq[i, j] = np.sqrt(np.mean((est.Q[:, 0, 0] / Q_TRUE - 1) ** 2))
            rr[i, j] = np.sqrt(np.mean((est.R[:, 0, 0] / R_TRUE - 1) ** 2))
    slope = lambda e: np.array([np.polyfit(np.log(Ns), np.log(row), 1)[0] for row in e])  # noqa: E731
    return MehraConvergence(Ns, tuple(lags), rq, rr, slope(rq), slope(rr), trials)


def mehra_gain_effect(N: int = 1000, trials: int = 40, seed: int = 1, guesses=((Q_GUESS, R_GUESS), (0.5, 0.2))):
    """Relative RMS error of Mehra's q and r for fixed gains tuned with different guesses ``(q0, r0)``.

    The gain depends on ``q0 / r0`` only; a filter that follows the measurements closely
    (``q0 / r0 = 2.5``) leaves little of the process noise in the lagged autocovariances.
    Returns ``{(q0, r0): (rms_q, rms_r)}``.
    """
    t = _cv1()
    _, ys = ae.simulate_batch(t["A"], t["C"], t["Q"], t["R"], trials, N + 50, np.random.default_rng(seed), G=t["G"])
    out = {}
    for q0, r0 in guesses:
        K0 = km.steady_state(t["A"], t["C"], [[q0]], [[r0]], G=t["G"])[2]
        nu = ae.fixed_gain_innovations(ys, t["A"], t["C"], K0)[:, 50:]
        est = ae.mehra_estimate(ae.innovation_autocovariance(nu, MEHRA_LAGS), t["A"], t["C"], K0, G=t["G"],
                                n_lags=MEHRA_LAGS)
        out[(q0, r0)] = (float(np.sqrt(np.mean((est.Q[:, 0, 0] / Q_TRUE - 1) ** 2))),
                         float(np.sqrt(np.mean((est.R[:, 0, 0] / R_TRUE - 1) ** 2))))
    return out


def mehra_convergence_figure(mc: MehraConvergence):
    """Log-log RMS relative errors with the 1/sqrt(N) reference."""
    fig, axes = new_figure(1, 2, figsize=(11.0, 4.0), sharey=True)
    for ax, rms, slope, what in ((axes[0], mc.rms_q, mc.slope_q, "q"), (axes[1], mc.rms_r, mc.slope_r, "r")):
        for row, s, L, c in zip(rms, slope, mc.lags, ("tab:gray", "tab:red")):
            ax.loglog(mc.Ns, row, "o-", color=c, lw=1.5, label=f"{L} lags (slope {s:.2f})")
        ax.loglog(mc.Ns, rms[-1, 0] * np.sqrt(mc.Ns[0] / mc.Ns), "k:", label=r"$\propto 1/\sqrt{N}$")
        ax.set_xlabel("data length N (steps)")
        ax.set_title(f"Mehra's estimate of {what}: {mc.trials} runs per N")
        ax.legend(loc="lower left" if what == "q" else "upper right", fontsize=10)   # where the curves are not
    axes[0].set_ylabel("relative RMS error")
    return fig


ESTIMATES = ("Q and R", "R (Q known)", "Q (R known)")
METHODS = ("Mehra", "covariance matching", "Sage-Husa")


@dataclass(frozen=True)
class QRData:
    """What the Q/R-estimation widget shows: estimates of q and r against time."""

    method: str
    estimate: str
    W: int
    t: np.ndarray          #: times of the estimates (s)
    q_hat: np.ndarray
    r_hat: np.ndarray
    q_true: float
    r_true: float
    clipped: int           #: steps at which the safeguard changed an estimate


def qr_estimates(q_true=Q_TRUE, r_true=R_TRUE, method="Mehra", estimate="Q and R", W=200, seed=0, N=QR_STEPS,
                 safeguard=True) -> QRData:
    """Run one estimator on a seeded 1-D CV run with true ``(q_true, r_true)``.

    Unknown covariances start at ``(Q_GUESS, R_GUESS)``, known ones are the truth. Mehra uses the
    innovations of the fixed-gain filter tuned with the guesses, all of them up to ``t``
    (``MEHRA_LAGS`` lags; a batch method whose error falls like ``1/sqrt(t)``); covariance
    matching a window of ``W``; Sage-Husa the forgetting factor ``lam = 1 - 1/W`` (memory about
    ``W`` steps).
    """
    if method not in METHODS:
        raise ValueError(f"method: must be one of {METHODS}, got {method!r}")
    if estimate not in ESTIMATES:
        raise ValueError(f"estimate: must be one of {ESTIMATES}, got {estimate!r}")
    t = _cv1(q_true, r_true)
    xs, ys = km.simulate(t["A"], t["C"], t["Q"], t["R"], np.array([0.0, 1.0]), N, np.random.default_rng(seed), G=t["G"])
    est_q, est_r = estimate in ("Q and R", "Q (R known)"), estimate in ("Q and R", "R (Q known)")
    q0 = Q_GUESS if est_q else q_true
    r0 = R_GUESS if est_r else r_true
    clipped = 0
    if method == "Mehra":
        K0 = km.steady_state(t["A"], t["C"], [[Q_GUESS]], [[R_GUESS]], G=t["G"])[2]
        nu = ae.fixed_gain_innovations(ys, t["A"], t["C"], K0)
        times = np.arange(max(MEHRA_LAGS + 1, 30), N + 1, 10)
        Qt, Rt = ae.mehra_track(nu, t["A"], t["C"], K0, times, G=t["G"], n_lags=MEHRA_LAGS)
        q_hat, r_hat = Qt[:, 0, 0], Rt[:, 0, 0]
        if not est_q:
            q_hat = np.full(times.size, q_true)
        if not est_r:
            r_hat = np.full(times.size, r_true)
        tt = times.astype(float)
    else:
        which = {"Q and R": "both", "R (Q known)": "R", "Q (R known)": "Q"}[estimate]
        if method == "covariance matching":
            run = ae.covariance_matching_filter(ys, X0_1D, P0_1D, t["A"], t["C"], [[q0]], [[r0]], G=t["G"], W=W,
                                                estimate=which, safeguard=safeguard)
        else:
            run = ae.sage_husa_filter(ys, X0_1D, P0_1D, t["A"], t["C"], [[q0]], [[r0]], G=t["G"], lam=1 - 1 / W,
                                      estimate=which, safeguard=safeguard)
        q_hat, r_hat, tt = run.Q[:, 0, 0], run.R[:, 0, 0], np.arange(N, dtype=float)
        clipped = int(run.clipped.sum())
    return QRData(method, estimate, int(W), tt, q_hat, r_hat, float(q_true), float(r_true), clipped)


def qr_estimation_figure(data: QRData):
    """Estimated q and r against time, truth dashed; log scale (estimates can be far off)."""
    fig, axes = fixed_figure(1, 2, figsize=(11.0, 3.9), left=0.08, right=0.98, bottom=0.15, top=0.86, wspace=0.28)
    for ax, est, true, what, unit in ((axes[0], data.q_hat, data.q_true, "q", "m$^2$/s$^4$"),
                                      (axes[1], data.r_hat, data.r_true, "r", "m$^2$")):
        shown = np.where(est > 0, est, np.nan)
        ax.semilogy(data.t, shown, color="tab:red", lw=1.5, label="estimate")
        ax.axhline(true, color="black", ls="--", lw=1.2, label="truth")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{what} ({unit})")
        ax.set_ylim(true / 1e3, true * 1e3)
        ax.set_title(f"{what}: final {est[-1]:.3g} (true {true:.3g})")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="upper left", ncol=2, fontsize=10, frameon=False)
    memory = "all data up to t" if data.method == "Mehra" else f"W = {data.W}"
    fig.suptitle(f"{data.method}, {data.estimate}, {memory}", fontsize=12)
    fast_axes(axes)
    return fig


def qr_estimation_view(q_true: float = Q_TRUE, r_true: float = R_TRUE, method: str = "Mehra",
                       estimate: str = "Q and R", W: int = 200, seed: int = 0) -> ViewResult:
    """The Q/R-estimation widget: one estimator on a 1000-s run of the 1-D CV target."""
    data = qr_estimates(q_true, r_true, method, estimate, W, seed)
    memory = {"Mehra": f"all data up to t; W = {W} is the other methods' memory", "covariance matching": f"window {W}",
              "Sage-Husa": f"lam = {1 - 1 / W:.4f}"}[method]
    readout = (f"{method} ({memory}), {estimate}: q_hat {data.q_hat[-1]:.3g} (true {q_true:.3g}), "
               f"r_hat {data.r_hat[-1]:.3g} (true {r_true:.3g}) at t = {QR_STEPS} s; safeguard used at {data.clipped} steps")
    return ViewResult(readout=readout, figure=qr_estimation_figure(data), data=data)


QR_ESTIMATION = Widget(
    view=qr_estimation_view,
    controls={"q_true": LogControl("true q", -3, 0), "r_true": LogControl("true r", -1, 1),
              "method": Choice("method", METHODS), "estimate": Choice("estimate", ESTIMATES),
              "W": IntControl("memory W (steps)", 20, 1000, 10), "seed": IntControl("seed", 0, 99)},
    data_type=QRData,
    title="Q/R estimation",
    try_this="Switch the method with 'Q and R': Mehra homes in on both, covariance matching's q settles far "
             "too high, Sage-Husa drifts off; then choose 'R (Q known)': all three find r.",
    moves=({"method": "Sage-Husa"}, {"method": "covariance matching", "estimate": "R (Q known)"},
           {"W": 50, "q_true": 0.5}),
)


def estimator_comparison(seed: int = 1, N: int = 2000, W: int = 200):
    """The three estimators in the three settings on one run (for the static comparison figure)."""
    return {(est, meth): qr_estimates(Q_TRUE, R_TRUE, meth, est, W, seed, N) for est in ESTIMATES for meth in METHODS}


def estimator_comparison_figure(results):
    """Rows: q and r; columns: what is estimated; one line per method; truth dashed."""
    fig, axes = new_figure(2, 3, figsize=(11.0, 6.4), sharex=True)
    colors = {"Mehra": "tab:red", "covariance matching": "tab:blue", "Sage-Husa": "tab:green"}
    for j, est in enumerate(ESTIMATES):
        for i, (what, true) in enumerate((("q", Q_TRUE), ("r", R_TRUE))):
            ax = axes[i, j]
            known = (what == "q" and est == "R (Q known)") or (what == "r" and est == "Q (R known)")
            ax.axhline(true, color="black", ls="--", lw=1.2, label="truth")
            if known:
                ax.text(0.5, 0.75, f"{what} known (the truth is used)", transform=ax.transAxes, ha="center",
                        fontsize=12, color="gray")
            else:
                for meth in METHODS:
                    d = results[(est, meth)]
                    v = d.q_hat if what == "q" else d.r_hat
                    ax.semilogy(d.t, np.where(v > 0, v, np.nan), color=colors[meth], lw=1.3, label=meth)
            ax.set_yscale("log")
            ax.set_ylim(true / 1e4, true * 1e4)
            if i == 0:
                ax.set_title(f"estimate {est}")
            if i == 1:
                ax.set_xlabel("time (s)")
            if j == 0:
                ax.set_ylabel(f"{what} ({'m$^2$/s$^4$' if what == 'q' else 'm$^2$'})")
    # the legend goes into the panel whose q is known (nearly empty): in the first it covered Sage-Husa's q
    axes[0, 1].legend(*axes[0, 0].get_legend_handles_labels(), loc="lower center", fontsize=10)
    return fig


@dataclass(frozen=True)
class PDDemo:
    """Sage-Husa estimating Q and R together, with and without the safeguard."""

    raw_first_R_negative: int
    raw_first_P_indefinite: int
    raw_steps_P_indefinite: int
    safe_min_eig: float
    safe_max_asym: float
    safe_clipped: int
    steps: int


def sage_husa_pd_demo(seed: int = 0, N: int = 5000, n_runs: int = 4, lam: float = 0.98) -> PDDemo:
    """The loss of positive definiteness and the safeguard, on ``n_runs`` runs of ``N`` steps."""
    t = _cv1()
    _, ys = ae.simulate_batch(t["A"], t["C"], t["Q"], t["R"], n_runs, N, np.random.default_rng(seed), G=t["G"])
    args = (X0_1D, P0_1D, t["A"], t["C"], [[Q_GUESS]], [[R_GUESS]])
    raw = ae.sage_husa_filter(ys[0], *args, G=t["G"], lam=lam, estimate="both", safeguard=False)
    safe = ae.sage_husa_filter(ys, *args, G=t["G"], lam=lam, estimate="both", safeguard=True)
    neg_R = np.flatnonzero(raw.R[:, 0, 0] <= 0)
    bad_P = np.flatnonzero(raw.min_eig_P <= 0)
    asym = np.abs(safe.P - np.swapaxes(safe.P, -1, -2)).max() / np.abs(safe.P).max()
    return PDDemo(int(neg_R[0]) if neg_R.size else -1, int(bad_P[0]) if bad_P.size else -1, int(bad_P.size),
                  float(safe.min_eig_P.min()), float(asym), int(safe.clipped.sum()), N * n_runs)


# ----------------------------------------------------------------------------------------
# Widget: the manoeuvring target
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ManoeuvreData:
    """What the manoeuvring-target widget shows."""

    filter: str
    turn_rate: float
    truth: np.ndarray
    ys: np.ndarray
    x: np.ndarray
    sigma: np.ndarray          #: (N,) sqrt of the position variance (trace of the 2 x 2 block)
    err: np.ndarray            #: (N,) position error (m)
    signal: np.ndarray
    signal_label: str
    turn: tuple
    metrics: ae.TrackMetrics


def manoeuvre_figure(d: ManoeuvreData):
    """Track, position error with the filter's 2-sigma, and its diagnostic signal."""
    fig, (a1, a2, a3) = fixed_figure(1, 3, figsize=(11.0, 4.3), left=0.06, right=0.99, bottom=0.14, top=0.85,
                                     wspace=0.3)
    k0, k1 = d.turn
    a1.plot(d.ys[::3, 0] / 1e3, d.ys[::3, 1] / 1e3, ".", color="gray", ms=3, label="measurements")
    a1.plot(d.truth[:, 0] / 1e3, d.truth[:, 2] / 1e3, color="black", lw=1.5, label="truth")
    a1.plot(d.x[:, 0] / 1e3, d.x[:, 2] / 1e3, color=COLORS[d.filter], lw=1.3, label="estimate")
    a1.set_aspect("equal", adjustable="datalim")
    a1.set_xlabel("x (km)")
    a1.set_ylabel("y (km)")
    a1.set_title("track")
    a1.legend(loc="upper left", fontsize=10)
    t = np.arange(d.truth.shape[0])
    for ax in (a2, a3):
        ax.axvspan(k0, k1, color="gold", alpha=0.3)
        ax.set_xlabel("time (s)")
    a2.fill_between(t, 0, 2 * d.sigma, color=COLORS[d.filter], alpha=0.25, label=r"2$\sigma$ of the filter")
    a2.plot(t, d.err, color="black", lw=1.0, label="position error")
    a2.set_ylim(0, max(30.0, 1.1 * float(d.err.max())))
    a2.set_ylabel("position error (m)")
    a2.set_title(f"peak {d.metrics.peak_turn:.1f} m in the turn")
    a2.legend(loc="upper right", fontsize=10)
    if d.filter == "IMM":
        a3.plot(t, d.signal, color=COLORS["IMM"])
        a3.set_ylim(-0.03, 1.03)
    elif d.filter == "adaptive Q":
        a3.semilogy(t, d.signal, color=COLORS["adaptive Q"], drawstyle="steps-post")
        a3.set_ylim(0.5, 2e4)
    else:
        a3.semilogy(t, d.signal, color="black", lw=0.8)
        a3.axhline(scipy.stats.chi2.ppf(0.99, 2), color="tab:red", ls="--")
        a3.set_ylim(1e-3, 1e4)
    a3.set_ylabel(d.signal_label)
    a3.set_title(d.signal_label + " (turn shaded)")
    fig.suptitle(f"{d.filter} on a {d.turn_rate:g} deg/s turn: RMSE {d.metrics.rmse:.1f} m", fontsize=12)
    fast_axes((a2, a3))
    return fig


def manoeuvre_view(turn_rate: float = 3.0, filter: str = "IMM", q_straight: float = Q_STRAIGHT,
                   q_turn: float = Q_TURN, p_switch: float = P_SWITCH, seed: int = 0) -> ViewResult:
    """The manoeuvring-target widget: one filter of :data:`FILTERS` on one seeded run."""
    if filter not in FILTERS:
        raise ValueError(f"filter: must be one of {FILTERS}, got {filter!r}")
    sc = turn_scenario(turn_rate, 1, seed)
    run = run_filter(filter, sc, q_straight, q_turn, p_switch)
    mt = ae.track_metrics(sc.truth, run.x, run.P, turn=sc.turn)
    sigma = np.sqrt(run.P[0, :, 0, 0] + run.P[0, :, 2, 2])
    d = ManoeuvreData(filter, float(turn_rate), sc.truth, sc.ys[0], run.x[0], sigma, mt.err[0], run.signal[0],
                      run.signal_label, sc.turn, mt)
    readout = (f"{filter}, turn {turn_rate:g} deg/s: RMSE {mt.rmse:.2f} m (before the turn {mt.rmse_straight:.2f} m), "
               f"peak {mt.peak_turn:.1f} m in the turn, NEES/4 {mt.nees / 4:.2f}")
    return ViewResult(readout=readout, figure=manoeuvre_figure(d), data=d)


MANOEUVRE = Widget(
    view=manoeuvre_view,
    controls={"turn_rate": FloatControl("turn rate (deg/s)", 0.5, 10.0, 0.5),
              "filter": Choice("filter", FILTERS),
              "q_straight": LogControl("q straight", -5, -1), "q_turn": LogControl("q turn", -2, 1),
              "p_switch": LogControl("switch prob. p", -4, -0.5), "seed": IntControl("seed", 0, 99)},
    data_type=ManoeuvreData,
    title="manoeuvring target",
    try_this="Switch the filter: the straight-tuned KF lags by over 100 m in the turn (peak 123 m), the turn-tuned KF "
             "is noisier on the straight legs (4.6 m against 2.3 m before the turn), the IMM keeps both small (3.2 m, "
             "peak 11 m) and its turn probability is above 0.5 only from 4 s into the turn to about 20 s after it.",
    moves=({"filter": "KF (q straight)"}, {"filter": "adaptive Q", "turn_rate": 8.0},
           {"p_switch": 0.3, "q_turn": 0.1}),
)

WIDGETS = (MANOEUVRE, QR_ESTIMATION)


def callback_seconds(widget: Widget, repeat: int = 5) -> float:
    """Median time of the widget's callback (view + PNG, pooled figure) at its defaults (appendix)."""
    import time

    pool = FigurePool()
    redraw(widget, pool)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        redraw(widget, pool)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


# ----------------------------------------------------------------------------------------
# Exercises
# ----------------------------------------------------------------------------------------

_EX1_MU, _EX1_PI, _EX1_L = np.array([0.9, 0.1]), np.array([[0.95, 0.05], [0.1, 0.9]]), np.array([2e-3, 8e-3])


_EX1_TRANSPOSED = (_EX1_MU @ _EX1_PI.T) * _EX1_L / ((_EX1_MU @ _EX1_PI.T) @ _EX1_L)


def _ex1_solution():
    return ae.mode_probability_update(_EX1_MU @ _EX1_PI, _EX1_L)


def _ex1_check(answer):
    return matrix_feedback(
        answer, _ex1_solution(), rtol=1e-4, what="mu",
        known=[(_EX1_MU * _EX1_L / (_EX1_MU @ _EX1_L), "that is the static (MMAE) update mu_j L_j: the IMM first "
                                                       "predicts the mode probabilities, cbar = mu Pi"),
               (_EX1_TRANSPOSED,
                "you used Pi transposed: Pi[i, j] = P(mode j now | mode i before), so cbar_j = sum_i mu_i Pi[i, j] "
                "(filterpy's docstring states the transpose of what its code does)"),
               (_EX1_MU @ _EX1_PI, "that is cbar, the prediction; the measurement (the likelihoods) is not used yet")])


def _ex2_solution():
    return np.array(km.chi2_band(2, 200))


def _ex2_check(answer):
    a = as_answer_array(answer)
    if a.shape != (2,):
        return wrong(f"expected the two ends [low, high] of the band, got shape {a.shape}")
    return matrix_feedback(
        a, _ex2_solution(), rtol=2e-3, what="the band",
        known=[(scipy.stats.chi2.ppf([0.025, 0.975], 2), "that is the band of one NIS value; the average of 200 "
                                                         "independent chi2(2) values is chi2(400)/200"),
               (np.array(km.chi2_band(1, 200)), "the NIS of a 2-dimensional measurement has 2 degrees of freedom"),
               (np.array(km.chi2_band(2, 200)) / 2, "that is the band of NIS/m; the question asks for the NIS itself")])


EXERCISE_GAIN = km.steady_state(_cv1()["A"], _cv1()["C"], [[Q_GUESS]], [[R_GUESS]], G=_cv1()["G"])[2]
EXERCISE_AUTOCOV = ae.fixed_gain_autocovariance(_cv1()["A"], _cv1()["C"], [[0.08]], [[1.5]], EXERCISE_GAIN, 2, G=_cv1()["G"])


def _ex3_solution():
    t = _cv1()
    return float(ae.mehra_estimate(EXERCISE_AUTOCOV, t["A"], t["C"], EXERCISE_GAIN, G=t["G"]).R[0, 0])


def _ex3_check(answer):
    a = as_answer_array(answer)
    if a.size != 1:
        return wrong(f"expected one number r, got shape {a.shape}")
    return matrix_feedback(
        a.reshape(()), _ex3_solution(), rtol=1e-4, what="r",
        known=[(EXERCISE_AUTOCOV[0, 0, 0], "that is Gamma_0 = C M C^T + r: subtract C (M C^T), estimated from "
                                           "Gamma_1 and Gamma_2 first"),
               (EXERCISE_AUTOCOV[0, 0, 0] - float((_cv1()["C"] @ EXERCISE_GAIN)[0, 0]) * EXERCISE_AUTOCOV[0, 0, 0],
                "C (K Gamma_0) is only part of C (M C^T): M C^T = K Gamma_0 + O^+ [Gamma_1; Gamma_2]")])


def _ex4_metrics(answer):
    q_s, q_t, p = (float(v) for v in as_answer_array(answer).reshape(3))
    if not (0 < q_s < q_t and 0 < p < 0.5):
        raise ValueError("need 0 < q_straight < q_turn and 0 < p < 0.5")
    sc = turn_scenario(6.0, 20, seed=11)
    run = ae.imm_filter(sc.ys, sc.truth[0], P0_TRACK, imm_modes(q_s, q_t), transition(p), [0.9, 0.1])
    return ae.track_metrics(sc.truth, run.x, run.P, turn=sc.turn)


def _ex4_check(answer):
    a = as_answer_array(answer)
    if a.shape != (3,):
        return wrong(f"expected three numbers [q_straight, q_turn, p], got shape {a.shape}")
    if not (0 < a[0] < a[1] and 0 < a[2] < 0.5):
        return wrong("need 0 < q_straight < q_turn (the turn mode has more process noise) and 0 < p < 0.5")
    mt = _ex4_metrics(answer)
    return spec_feedback(answer, [
        ("RMSE on the straight leg <= 3.0 m", lambda a: (mt.rmse_straight <= 3.0, f"RMSE before the turn {mt.rmse_straight:.2f} m")),
        ("peak error in the turn <= 15 m", lambda a: (mt.peak_turn <= 15.0, f"peak in the turn {mt.peak_turn:.1f} m")),
    ])


EXERCISES = (
    Exercise(
        id="11.1", title="one IMM mode-probability update",
        statement="Two modes with $\\mu = [0.9, 0.1]$ after step $k-1$, transition matrix "
                  "$\\Pi = [[0.95, 0.05], [0.1, 0.9]]$ ($\\Pi_{ij} = P(j \\mid i)$) and mode likelihoods "
                  "$\\Lambda = [2\\cdot10^{-3}, 8\\cdot10^{-3}]$ at step $k$. Compute the mode probabilities after step $k$.",
        checker=_ex1_check, solution=_ex1_solution, expects="a vector of two probabilities",
        worked="mu_, Pi_, L_ = np.array([0.9, 0.1]), np.array([[0.95, 0.05], [0.1, 0.9]]), np.array([2e-3, 8e-3])\n"
               "cbar_, omega_ = ae.imm_mixing(mu_, Pi_)           # prediction through the Markov chain\n"
               "solution = ae.mode_probability_update(cbar_, L_)  # Bayes with the likelihoods\n"
               "print('cbar =', np.round(cbar_, 4), ' mu =', np.round(solution, 4))",
        wrong=((_EX1_MU * _EX1_L / (_EX1_MU @ _EX1_L), "static (MMAE)"),
               (_EX1_TRANSPOSED, "transposed"),
               (_EX1_MU @ _EX1_PI, "prediction"))),
    Exercise(
        id="11.2", title="the band of an average NIS",
        statement="A filter measures $m = 2$ quantities. Over $N = 200$ steps its NIS values are averaged. "
                  "Give the two-sided 95 % band [low, high] of that average for a consistent filter.",
        checker=_ex2_check, solution=_ex2_solution, expects="two numbers [low, high]",
        worked="solution = np.array(km.chi2_band(2, 200))     # chi2(m N) / N\n"
               "print('band of the average NIS:', np.round(solution, 4))",
        wrong=((scipy.stats.chi2.ppf([0.025, 0.975], 2), "one NIS value"), (np.array(km.chi2_band(1, 200)), "2 degrees"),
               ([1.0, 2.0, 3.0], "two ends"))),
    Exercise(
        id="11.3", title="Mehra's R from three autocovariances",
        statement="The constant-velocity filter of the chapter runs with the fixed gain `K = ch.EXERCISE_GAIN` (tuned with "
                  "$q = 0.005$, $r = 0.5$). Its innovations have the autocovariances `C_hat = ch.EXERCISE_AUTOCOV` "
                  "($\\Gamma_0, \\Gamma_1, \\Gamma_2$, exact). Estimate $r$ by Mehra's method (steps 1 and 2).",
        checker=_ex3_check, solution=_ex3_solution, expects="a number (m^2)",
        worked="t_ = km.constant_velocity_model(1.0, 0.05, 2.0)\n"
               "O_ = np.vstack([t_['C'] @ t_['A'], t_['C'] @ t_['A'] @ (np.eye(2) - ch.EXERCISE_GAIN @ t_['C']) @ t_['A']])\n"
               "MCt_ = ch.EXERCISE_GAIN * ch.EXERCISE_AUTOCOV[0, 0, 0] + np.linalg.pinv(O_) @ ch.EXERCISE_AUTOCOV[1:, 0, :]   # step 1\n"
               "solution = float(ch.EXERCISE_AUTOCOV[0, 0, 0] - (t_['C'] @ MCt_)[0, 0])                     # step 2\n"
               "print(f'r = {solution:.6g}; mehra_estimate gives '\n"
               "      f\"{ae.mehra_estimate(ch.EXERCISE_AUTOCOV, t_['A'], t_['C'], ch.EXERCISE_GAIN, G=t_['G']).R[0, 0]:.6g}\")",
        wrong=((float(EXERCISE_AUTOCOV[0, 0, 0]), "Gamma_0 = C M C^T + r"), ("two", "expected numbers"))),
    Exercise(
        id="11.4", title="design an IMM for a hard turn",
        statement="Choose the IMM's `q_straight`, `q_turn` and switch probability `p` (two CV modes, "
                  "$\\Pi = [[1-p, p], [p, 1-p]]$) so that on the chapter's track with a **6 deg/s** turn "
                  "(20 seeded runs, `ch.turn_scenario(6.0, 20, seed=11)`) the RMS position error on the straight leg "
                  "before the turn is at most 3.0 m and the mean peak error in the turn at most 15 m. Answer with "
                  "`[q_straight, q_turn, p]`.",
        checker=_ex4_check, solution=lambda: [1e-3, 3.0, 0.01],
        expects="three numbers [q_straight, q_turn, p]",
        worked="solution = [1e-3, 3.0, 0.01]     # a 6 deg/s turn at 20 m/s: acceleration v w = 2.1 m/s^2, q_turn ~ a^2\n"
               "mt_ = ch._ex4_metrics(solution)\n"
               "print(f'before the turn {mt_.rmse_straight:.2f} m, peak in the turn {mt_.peak_turn:.1f} m')",
        wrong=(([1e-3, 0.01, 0.03], "peak error in the turn"), ([0.3, 3.0, 0.03], "RMSE on the straight leg"),
               ([3.0, 1e-3, 0.03], "q_straight < q_turn"), ([1.0], "three numbers"))),
)
