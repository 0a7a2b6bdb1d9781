"""Presentation of chapter 3 (``notebooks/03_digital_signal_processing.ipynb``): scenarios, tables,
figures, the aliasing, DFT-leakage and filter-design widgets, and the exercises.  The algorithms are
in :mod:`helpers.signals` and :mod:`helpers.digital_filters`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from . import side_by_side  # noqa: F401  (the notebook prints its checks with ch.side_by_side)
from .. import digital_filters as dfl
from .. import signals as sg
from ..exercises import Exercise, Feedback, correct, scalar_feedback, spec_feedback, wrong
from ..plotting import fast_axes, fixed_figure
from ..validation import check_int, check_scalar
from ..widgets import Choice, FloatControl, IntControl, Refused, ViewResult, Widget

C_SIG, C_SAMP, C_REC, C_REF, C_ALT = "tab:blue", "tab:red", "tab:green", "black", "tab:orange"
WINDOW_COLORS = {"boxcar": "tab:gray", "hann": "tab:blue", "hamming": "tab:green", "blackman": "tab:red"}


def _fig(nrows=1, ncols=1, *, figsize, left=0.8, right=0.2, bottom=0.6, top=0.42, wgap=0.85, hgap=0.85, **kw):
    """A static figure with fixed margins given in **inches** (no layout engine: each figure then
    renders in one draw plus the notebook's tight-bbox pass, about 3x faster than constrained
    layout, which keeps the notebook within its time budget)."""
    w, h = figsize
    aw = (w - left - right - (ncols - 1) * wgap) / ncols
    ah = (h - bottom - top - (nrows - 1) * hgap) / nrows
    return fixed_figure(nrows, ncols, figsize=figsize, left=left / w, right=1 - right / w, bottom=bottom / h,
                        top=1 - top / h, wspace=wgap / aw if ncols > 1 else None,
                        hspace=hgap / ah if nrows > 1 else None, **kw)


def _stem(ax, n, x, color, label=None, ms=4):
    """A light stem plot: vertical lines from 0 and round markers (one LineCollection, one Line2D)."""
    ax.vlines(n, 0, x, color=color, lw=1.2)
    ax.plot(n, x, "o", color=color, ms=ms, label=label)


# ---------------------------------------------------------------------------------------------
# 3.1 the chain of Fig. 3.1
# ---------------------------------------------------------------------------------------------


def chain_scenario(bits: int = 4, fs: float = 40.0) -> sg.Chain:
    """Fig. 3.1: a 1.5 Hz + 4 Hz signal, sampled at ``fs`` and quantised to ``bits`` bits, a 5-point
    moving average as the digital processing, and the zero-order-hold DAC, over 1 s."""
    def x_of_t(t):
        return 0.6 * np.sin(2 * np.pi * 1.5 * t) + 0.25 * np.sin(2 * np.pi * 4.0 * t + 0.5)
    return sg.adc_dsp_dac(x_of_t, fs, 1.0, bits, full_scale=1.0, b=np.ones(5) / 5, a=[1.0], oversample=25)


def chain_figure(chain: sg.Chain):
    """Three panels: analog signal with samples and quantised samples; the quantisation error with
    its +-q/2 bound; the processor's output held by the DAC."""
    fig, axes = _fig(3, 1, figsize=(10, 7.4), hgap=0.45, sharex=True)
    q = chain.quantized
    ax = axes[0]
    ax.plot(chain.t, chain.x_t, color=C_SIG, lw=1.5, label="analog x(t)")
    ax.plot(chain.t_n, chain.x_n, "o", color=C_SAMP, ms=4, mfc="none", label="samples x(nT)")
    ax.plot(chain.t_n, q.xq, "s", color=C_REF, ms=3, label=f"quantised, {int(np.log2(2 / q.q))} bits (q = {q.q:.3g})")
    ax.set_ylabel("value")
    ax.set_title("ADC: sampling at fs = %g Hz, then quantisation" % chain.fs)
    ax.legend(loc="upper right", ncols=3, fontsize=10)
    ax.set_ylim(-1.25, 1.45)
    ax = axes[1]
    ax.axhspan(-q.q / 2, q.q / 2, color="0.9", label="bound +-q/2")
    _stem(ax, chain.t_n, q.error, C_SAMP, "error x - x_q")
    ax.set_ylabel("error")
    ax.set_ylim(-0.8 * q.q, 0.95 * q.q)
    ax.set_title(f"quantisation error: max |e| = {np.max(np.abs(q.error)):.3g} <= q/2 = {q.q / 2:.3g}")
    ax.legend(loc="upper right", ncols=2, fontsize=10)
    ax = axes[2]
    ax.plot(chain.t, chain.x_t, color=C_SIG, lw=1, alpha=0.5, label="analog input")
    ax.plot(chain.t, chain.y_t, color=C_REC, lw=1.8, label="DAC output (zero-order hold)")
    ax.plot(chain.t_n, chain.y_n, ".", color=C_REF, ms=4, label="processor output y(n): 5-point average")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("value")
    ax.set_title("digital processing, then DAC")
    ax.legend(loc="upper right", ncols=3, fontsize=10)
    ax.set_ylim(-1.25, 1.45)
    return fig


def sqnr_table(bits=(4, 8, 12, 16)) -> str:
    """Measured SQNR of the largest non-overloading sine against 6.02 B + 1.76 dB (full scale)."""
    n = np.arange(100_000)
    lines = [" bits   step q      measured SQNR   6.02 B + 1.76 + 20 log10(A)"]
    for B in bits:
        q = 2 / 2 ** B
        A = 1 - q
        x = A * np.sin(2 * np.pi * 0.1234567 * n)
        qz = sg.quantize(x, B)
        lines.append(f" {B:4d}   {qz.q:.3e}   {sg.sqnr_db(x, qz.xq):8.2f} dB     {6.02 * B + 1.76 + 20 * np.log10(A):8.2f} dB")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# 3.2 basic concepts: channels and dimensions, kinds of signals, random signals
# ---------------------------------------------------------------------------------------------


def color_image(height: int = 48, width: int = 64) -> np.ndarray:
    """A synthetic colour image ``I(x, y) = [I_r, I_g, I_b]``: a 3-channel 2-D signal (3.2.1),
    stored as an array of shape ``(height, width, 3)`` with values in [0, 1]."""
    y, x = np.mgrid[0:height, 0:width] / np.array([height, width])[:, None, None]
    r = x
    g = 0.5 + 0.5 * np.sin(2 * np.pi * 3 * y)
    b = np.exp(-((x - 0.5) ** 2 + (y - 0.5) ** 2) / 0.05)
    return np.stack((r, g, b), axis=-1)


def kinds_and_channels_figure(image: np.ndarray):
    """Top: the colour image and its three channels (3.2.1).  Bottom: continuous, discrete-time,
    discrete-valued and digital versions of one signal (Fig. 3.2)."""
    fig, axes = _fig(2, 4, figsize=(11, 5.8), left=0.75, wgap=0.75, hgap=0.8)
    for ax, (img, title) in zip(axes[0], ((image, "I(x, y): 3 channels"), (image[..., 0], "I_r"),
                                          (image[..., 1], "I_g"), (image[..., 2], "I_b"))):
        ax.imshow(img, cmap=None if img.ndim == 3 else "gray", vmin=0, vmax=1, origin="lower")
        ax.set_title(title)
        ax.set_xlabel("x (pixel)")
        ax.set_ylabel("y (pixel)")
    t = np.linspace(0, 1, 500)
    f = lambda t: 0.8 * np.sin(2 * np.pi * 1.3 * t) + 0.3 * np.cos(2 * np.pi * 3.1 * t)   # noqa: E731
    tn = np.arange(0, 1.0001, 1 / 16)
    q = 0.25
    panels = ((t, f(t), "continuous", "line"),
              (tn, f(tn), "discrete-time (t = nT)", "stem"),
              (t, q * np.round(f(t) / q), "discrete-valued (q = 0.25)", "line"),
              (tn, q * np.round(f(tn) / q), "digital (both)", "stem"))
    for ax, (tt, v, title, kind) in zip(axes[1], panels):
        if kind == "line":
            ax.plot(tt, v, color=C_SIG, lw=1.5)
        else:
            _stem(ax, tt, v, C_SAMP, ms=3)
        for level in np.arange(-1.0, 1.01, q) if "q =" in title or "both" in title else ():
            ax.axhline(level, color="0.85", lw=0.6, zorder=0)
        ax.set_title(title)
        ax.set_xlabel("time t (s)")
        ax.set_ylabel("x")
        ax.set_ylim(-1.2, 1.2)
    return fig


@dataclass(frozen=True)
class RandomSignals:
    """A deterministic signal and an ensemble of noisy realisations of it (3.2.3)."""

    n: np.ndarray
    deterministic: np.ndarray
    realisations: np.ndarray      # (M, len(n))
    sigma: float


def random_signals(M: int = 400, sigma: float = 0.3, seed: int = 1) -> RandomSignals:
    """``x(n) = cos(0.1 pi n) + v(n)``, ``v`` white Gaussian with standard deviation ``sigma``,
    ``M`` realisations (``np.random.default_rng(seed)``)."""
    rng = np.random.default_rng(seed)
    n = np.arange(60)
    d = np.cos(0.1 * np.pi * n)
    return RandomSignals(n=n, deterministic=d, realisations=d + sigma * rng.standard_normal((M, n.size)), sigma=sigma)


def random_signals_figure(rs: RandomSignals):
    fig, (ax1, ax2) = _fig(1, 2, figsize=(11, 3.8))
    for k in range(3):
        ax1.plot(rs.n, rs.realisations[k], ".-", lw=0.8, ms=3, label=f"realisation {k + 1}")
    ax1.plot(rs.n, rs.deterministic, color=C_REF, lw=2, label="deterministic part cos(0.1 pi n)")
    ax1.set_xlabel("n (samples)")
    ax1.set_ylabel("x(n)")
    ax1.set_title("three draws of the same random signal")
    ax1.legend(loc="lower left", ncols=2, fontsize=10)
    ax1.set_ylim(-2.2, 1.8)
    m = rs.realisations.mean(axis=0)
    s = rs.realisations.std(axis=0, ddof=1)
    ax2.plot(rs.n, m - rs.deterministic, color=C_SIG, label=f"ensemble mean - cos (M = {rs.realisations.shape[0]})")
    ax2.plot(rs.n, s, color=C_SAMP, label=f"ensemble std (true {rs.sigma:g})")
    se = rs.sigma / np.sqrt(rs.realisations.shape[0])
    ax2.axhspan(-3 * se, 3 * se, color="0.9", label="+-3 standard errors of the mean")
    ax2.set_xlabel("n (samples)")
    ax2.set_ylabel("value")
    ax2.set_title("statistics over the ensemble describe a random signal")
    ax2.legend(loc="center right", fontsize=10)
    ax2.set_ylim(-0.1, 0.45)
    return fig


# ---------------------------------------------------------------------------------------------
# 3.3 elementary signals, energy and power, periodicity, even/odd
# ---------------------------------------------------------------------------------------------


def elementary_figure():
    """delta(n), u(n), u_r(n), real exponentials and the complex exponential (3.3.1)."""
    n = np.arange(-5, 16)
    fig, axes = _fig(2, 3, figsize=(11, 6.2), hgap=0.85)
    panels = ((sg.unit_sample(n), "unit sample delta(n)"), (sg.unit_step(n), "unit step u(n)"),
              (sg.unit_ramp(n), "unit ramp u_r(n)"))
    for ax, (v, title) in zip(axes[0], panels):
        _stem(ax, n, v, C_SIG)
        ax.set_title(title)
    _stem(axes[1, 0], n, sg.exponential(n, 0.8), C_SIG, "a = 0.8")
    _stem(axes[1, 0], n + 0.25, sg.exponential(n, -0.8), C_SAMP, "a = -0.8")
    axes[1, 0].set_ylim(-3.5, 4)
    axes[1, 0].set_title("real exponential a^n")
    axes[1, 0].legend(loc="upper right", fontsize=10)
    a = 0.9 * np.exp(1j * np.pi / 6)
    z = sg.exponential(n, a)
    _stem(axes[1, 1], n, z.real, C_SIG, "Re")
    _stem(axes[1, 1], n + 0.25, z.imag, C_SAMP, "Im")
    env = np.abs(z)
    axes[1, 1].plot(n, env, "k--", lw=1, label="+-r^n")
    axes[1, 1].plot(n, -env, "k--", lw=1)
    axes[1, 1].set_ylim(-2.2, 3.0)
    axes[1, 1].set_title(r"$a = 0.9\,e^{j\pi/6}$: $r^n(\cos\theta n + j\sin\theta n)$")
    axes[1, 1].legend(loc="upper right", ncols=3, fontsize=10)
    ax = axes[1, 2]
    ax.plot(z.real, z.imag, "o-", color=C_SIG, ms=3, lw=0.8)
    ax.plot(0, 0, "k+")
    ax.set_aspect("equal")
    ax.set_xlabel("Re x(n)")
    ax.set_ylabel("Im x(n)")
    ax.set_title("the same, in the complex plane")
    for ax in axes[0].tolist() + axes[1, :2].tolist():
        ax.set_xlabel("n (samples)")
        ax.set_ylabel("x(n)")
    return fig


#: The signals of Fig. 3.3 / 3.3.2, as functions of the index, with the exact E and P.
ENERGY_POWER_EXAMPLES = {
    "pulse u(n) - u(n-10)": (lambda n: sg.unit_step(n) * sg.unit_step(9 - n), "10", "0"),
    "0.9^n u(n)": (lambda n: np.where(n >= 0, 0.9 ** np.maximum(n, 0), 0.0), "1/(1-0.81) = 5.263", "0"),
    "u(n)": (sg.unit_step, "inf", "1/2"),
    "cos(0.3 pi n)": (lambda n: np.cos(0.3 * np.pi * n), "inf", "1/2"),
    "u_r(n)": (sg.unit_ramp, "inf", "inf"),
}


def energy_power_table(L=(10, 100, 1000, 10000)) -> str:
    """E_L and P_L of :data:`ENERGY_POWER_EXAMPLES` at growing L, the exact limits and the class."""
    L = np.asarray(L)
    lines = [f"{'signal':22s} " + " ".join(f"{'E_L, L=' + str(l):>13s}" for l in L) + "   exact E", ""]
    rows_p = [f"{'signal':22s} " + " ".join(f"{'P_L, L=' + str(l):>13s}" for l in L) + "   exact P   class"]
    for name, (x, E, P) in ENERGY_POWER_EXAMPLES.items():
        ep = sg.energy_power(x, L)
        lines.insert(-1, f"{name:22s} " + " ".join(f"{v:13.5g}" for v in ep.E) + f"   {E}")
        cls = "energy" if E != "inf" else ("power" if P != "inf" else "neither")
        rows_p.append(f"{name:22s} " + " ".join(f"{v:13.5g}" for v in ep.P) + f"   {P:8s}  {cls}")
    return "\n".join(lines + rows_p)


def energy_power_figure(L=None):
    """Fig. 3.3: E_L and P_L against L for the examples (log-log)."""
    L = np.unique(np.round(np.logspace(0, 4, 40)).astype(int)) if L is None else np.asarray(L)
    fig, (ax1, ax2) = _fig(1, 2, figsize=(11, 4.0))
    for (name, (x, _, _)), c in zip(ENERGY_POWER_EXAMPLES.items(), ("tab:purple", C_SIG, C_SAMP, C_ALT, C_REC)):
        ep = sg.energy_power(x, L)
        # u(n) and cos(0.3 pi n) have the same partial sums: u(n) dashed and wider, so both show
        style = dict(ls="--", lw=3.5) if name == "u(n)" else dict(lw=2)
        ax1.loglog(L, np.maximum(ep.E, 1e-3), color=c, label=name, **style)
        ax2.loglog(L, np.maximum(ep.P, 1e-6), color=c, label=name, **style)
    ax1.set_title("energy E_L = sum over -L..L of |x(n)|^2")
    ax2.set_title("power P_L = E_L / (2L + 1)")
    for ax in (ax1, ax2):
        ax.set_xlabel("half-width L (samples)")
        ax.grid(alpha=0.3, which="both")
    ax1.set_ylabel("E_L")
    ax2.set_ylabel("P_L")
    ax2.axhline(0.5, color="0.5", ls=":", lw=1)
    ax1.legend(loc="upper left", fontsize=10)
    return fig


def periodicity_table() -> str:
    """Fundamental periods: the formula num/den in lowest terms against the shortest self-matching
    shift of a record, and the power over one period."""
    cases = (("cos(2 pi 3/8 n)", 3, 8), ("cos(3 pi n / 4) = cos(2 pi 3/8 n)", 3, 8),
             ("cos(2 pi n / 6.5) = cos(2 pi 2/13 n)", 2, 13), ("cos(2 pi 6/9 n)", 6, 9),
             ("constant c = 2", 0, 1))
    lines = [f"{'signal':38s} {'formula den/gcd':>15s} {'record search':>14s} {'P (one period)':>15s}"]
    for name, num, den in cases:
        N = sg.sinusoid_period(num, den)
        if num == 0:
            x = np.full(40, 2.0)
        else:
            x = np.cos(2 * np.pi * num / den * np.arange(4 * den))
        found = sg.fundamental_period(x)
        lines.append(f"{name:38s} {N:15d} {found:14d} {np.mean(x[:found] ** 2):15.4g}")
    x = np.cos(np.arange(2000))
    lines.append(f"{'cos(n)  (w/2pi = 1/(2pi) irrational)':38s} {'none':>15s} {str(sg.fundamental_period(x, rtol=1e-6)):>14s}"
                 f" {'(P = 1/2)':>15s}")
    return "\n".join(lines)


def periodicity_figure():
    n = np.arange(0, 40)
    t = np.linspace(0, 39, 800)
    fig, (ax1, ax2) = _fig(1, 2, figsize=(11, 3.8))
    ax1.plot(t, np.cos(2 * np.pi * t / 6.5), color="0.7", lw=1, label="cos(2 pi t / 6.5), period 6.5")
    _stem(ax1, n, np.cos(2 * np.pi * n / 6.5), C_SIG, "samples: period 13")
    for k in (0, 13, 26, 39):
        ax1.axvline(k, color=C_SAMP, ls="--", lw=1)
    ax1.set_title("cos(2 pi n / 6.5) repeats every 13 samples (red lines)")
    ax2.plot(t, np.cos(t), color="0.7", lw=1, label="cos(t), period 2 pi")
    _stem(ax2, n, np.cos(n), C_SIG, "samples cos(n): never repeat")
    ax2.set_title("cos(n): no integer period")
    for ax in (ax1, ax2):
        ax.set_xlabel("n (samples)")
        ax.set_ylabel("x(n)")
        ax.set_ylim(-1.3, 1.6)
        ax.legend(loc="upper right", ncols=2, fontsize=10)
    return fig


def even_odd_example() -> sg.Signal:
    """A record not centred at 0: ``x(n) = 0.8^n`` for ``n = -2 .. 8``."""
    n = np.arange(-2, 9)
    return sg.Signal(0.8 ** n, -2)


def even_odd_figure(sig: sg.Signal):
    xe, xo = sg.even_odd(sig)
    fig, axes = _fig(1, 3, figsize=(11, 3.4), wgap=0.3, sharey=True)
    for ax, (s, title, c) in zip(axes, ((sig.on(xe.n0, -xe.n0), "x(n)", C_SIG),
                                        (xe, "x_e(n) = [x(n) + x(-n)]/2 (even)", C_REC),
                                        (xo, "x_o(n) = [x(n) - x(-n)]/2 (odd)", C_SAMP))):
        _stem(ax, s.n, s.x, c)
        ax.set_title(title)
        ax.set_xlabel("n (samples)")
        ax.axvline(0, color="0.6", lw=0.8)
    axes[0].set_ylabel("value")
    return fig


# ---------------------------------------------------------------------------------------------
# 3.4 operations
# ---------------------------------------------------------------------------------------------


def operations_example() -> sg.Signal:
    return sg.Signal(np.array([1.0, 2.0, 3.0, 2.5, 1.5, 1.0, 0.5]), -1)


def operations_figure(sig: sg.Signal, k: int = 3):
    """Fig. 3.4 and 3.4's other operations: fold at 0 and at k, shifts, down-sampling by 2."""
    fig, axes = _fig(2, 3, figsize=(11, 5.8), wgap=0.3, hgap=0.5, sharex=True, sharey=True)
    panels = ((sig, "x(n)"), (sg.fold(sig), "fold x(-n): mirror at n = 0"),
              (sg.fold(sig, k), f"x(-n + 2k), k = {k}: mirror at n = {k}"),
              (sg.shift(sig, 2), "x(n - 2): right (delay)"), (sg.shift(sig, 2, "left"), "x(n + 2): left (advance)"),
              (sg.downsample(sig, 2), "x(2n): down-sampling, mu = 2"))
    rng_n = np.arange(-8, 11)
    for ax, (s, title) in zip(axes.flat, panels):
        _stem(ax, rng_n, s.at(rng_n), C_SIG)
        ax.set_title(title, fontsize=11)
        ax.axvline(0, color="0.6", lw=0.8)
    axes[0, 2].axvline(k, color=C_SAMP, ls="--", lw=1)
    ax = axes[1, 2]
    kept = sig.n[sig.n % 2 == 0]
    ax.plot(kept // 2, sig.at(kept), "o", ms=11, mfc="none", mec=C_SAMP, mew=1.5, label="kept: x(2n)")
    ax.legend(loc="upper right", fontsize=10)
    for ax in axes[1]:
        ax.set_xlabel("n (samples)")
    for ax in axes[:, 0]:
        ax.set_ylabel("value")
    return fig


# ---------------------------------------------------------------------------------------------
# 3.5 systems
# ---------------------------------------------------------------------------------------------


def response_figure(x, b, a, y_past, title):
    """Zero-input, zero-state and total response of a difference equation (3.5.1)."""
    r = sg.lti_response(b, a, x, y_past)
    n = np.arange(len(x))
    fig, ax = _fig(figsize=(10, 3.8))
    ax.plot(n, r.zir, "o-", color=C_SIG, ms=3, label="zero-input response (state only)")
    ax.plot(n, r.zsr, "s-", color=C_SAMP, ms=3, label="zero-state response (input only)")
    ax.plot(n, r.total, color=C_REF, lw=2.2, alpha=0.6, label="total = sum of the two")
    ax.set_xlabel("n (samples)")
    ax.set_ylabel("y(n)")
    ax.set_title(title)
    ax.legend(loc="best", fontsize=10)
    return fig


def markov_table(N: int = 100_000, seed: int = 2) -> str:
    """Least-squares predictor of y(n) from y(n-1), y(n-2) for white and coloured noise (ERRATA 3-6)."""
    from ..identification import ls_estimate
    rng = np.random.default_rng(seed)
    e = rng.standard_normal(N)
    lines = ["noise v(n)                     y(n-1) coeff   y(n-2) coeff   (theory)"]
    for colour, theory in ((0.0, "(0.5, 0)"), (0.9, "(1.4, -0.45)")):
        v = scipy.signal.lfilter([1.0], [1.0, -colour], e)
        y = scipy.signal.lfilter([1.0], [1.0, -0.5], v)
        th = ls_estimate(np.column_stack((y[1:-1], y[:-2])), y[2:])
        name = "white" if colour == 0 else f"coloured, v(n) = {colour} v(n-1) + e(n)"
        lines.append(f"{name:30s} {th[0]:12.3f}   {th[1]:12.3f}   {theory}")
    return "\n".join(lines)


def classification_table(seed: int = 0) -> tuple[str, dict]:
    """The example systems of 3.5.2 against the five numeric property tests."""
    rng = np.random.default_rng(seed)
    head = f"{'system':32s} " + " ".join(f"{p:>15s}" for p in sg.PROPERTIES)
    lines, verdicts = [head], {}
    for name, (T, expected) in sg.EXAMPLE_SYSTEMS.items():
        v = sg.classify_system(T, rng)
        verdicts[name] = v
        cells = []
        for p, e in zip(sg.PROPERTIES, expected):
            mark = "yes" if v[p].holds else "NO"
            cells.append(f"{mark + ('' if v[p].holds == e else ' (!)'):>15s}")
        lines.append(f"{name:32s} " + " ".join(cells))
    return "\n".join(lines), verdicts


def roc_example():
    """X(z) = 1 / ((1 - 0.5 z^-1)(1 + 2 z^-1)) = 1 / (1 + 1.5 z^-1 - z^-2): poles 0.5 and -2."""
    return np.array([1.0]), np.convolve([1.0, -0.5], [1.0, 2.0])


def roc_figure(b, a):
    """The three ROCs of X(z) with their sequences, and the pole-zero plot with the annuli."""
    rocs = sg.roc_options(a)
    n = np.arange(-10, 11)
    fig, _ = _fig(figsize=(11, 6.2))
    fig.clear()
    grid = fig.add_gridspec(2, 3, width_ratios=(1.1, 1, 1), left=0.07, right=0.98, bottom=0.09, top=0.94,
                            wspace=0.45, hspace=0.45)
    axp = fig.add_subplot(grid[:, 0])
    th = np.linspace(0, 2 * np.pi, 400)
    z, p, _ = sg.poles_zeros(b, a)
    colors = (C_SIG, C_REC, C_SAMP)
    for roc, c in zip(rocs, colors):
        r_out = roc.r_out if np.isfinite(roc.r_out) else 3.0
        ring = np.concatenate((r_out * np.exp(1j * th), roc.r_in * np.exp(-1j * th)))
        axp.fill(ring.real, ring.imag, color=c, alpha=0.15, lw=0)
    axp.plot(np.cos(th), np.sin(th), "k--", lw=1, label="unit circle")
    axp.plot(p.real, p.imag, "x", color=C_REF, ms=11, mew=2, label="poles")
    if z.size:
        axp.plot(z.real, z.imag, "o", mfc="none", color=C_REF, ms=9, label="zeros")
    axp.set_aspect("equal")
    axp.set_xlim(-3, 3)
    axp.set_ylim(-3, 3)
    axp.set_xlabel("Re z")
    axp.set_ylabel("Im z")
    axp.set_title("poles 0.5 and -2: three possible ROCs")
    axp.legend(loc="upper right", fontsize=10)
    for i, (roc, c) in enumerate(zip(rocs, colors)):
        ax = fig.add_subplot(grid[i // 2, 1 + i % 2])
        x = sg.inverse_z(b, a, n, roc)
        _stem(ax, n, x, c)
        ax.set_yscale("symlog", linthresh=0.1)
        lab = f"{roc.r_in:g} < |z| < {roc.r_out:g}"
        ax.set_title(f"{lab}: {roc.kind}" + (", stable" if roc.contains_unit_circle() else ""), fontsize=10)
        ax.set_xlabel("n (samples)")
        ax.set_ylabel("x(n) (symlog scale)")
        ax.set_ylim(-3000, 3000)
    ax = fig.add_subplot(grid[1, 2])
    ax.axis("off")
    ax.text(0.02, 0.5, "Shaded rings (left) and panels:\nblue: |z| < 0.5, left-sided,\n   grows like 2^|n| for n -> -inf\n"
            "green: 0.5 < |z| < 2, two-sided:\n   the only ROC with |z| = 1, so\n   the only stable sequence\n"
            "red: |z| > 2, right-sided (causal),\n   grows like (-2)^n",
            fontsize=11, va="center", transform=ax.transAxes)
    return fig


# ---------------------------------------------------------------------------------------------
# 3.6 frequency response
# ---------------------------------------------------------------------------------------------


def resonator(r: float = 0.95, f0: float = 100.0, fs: float = 1000.0):
    """A two-pole resonator ``1 / (1 - 2 r cos(w0) z^-1 + r^2 z^-2)`` with ``w0 = 2 pi f0 / fs``,
    normalised to unit gain at ``f0`` (approximately)."""
    w0 = 2 * np.pi * f0 / fs
    a = np.array([1.0, -2 * r * np.cos(w0), r * r])
    H0 = np.abs(np.polyval(a[::-1], np.exp(-1j * w0)))
    return np.array([H0]), a


def frequency_response_figure(b, a, fs: float, title: str):
    """Magnitude (dB), unwrapped phase and group delay of B(z)/A(z), with its pole-zero plot."""
    fr = sg.frequency_response(b, a, fs=fs, n_points=1024)
    fig, grid = _fig(2, 2, figsize=(11, 6.4), top=0.75, hgap=0.8)
    axes = grid.ravel()
    axes[0].plot(fr.f, fr.mag_db, color=C_SIG)
    axes[0].set_ylabel("|H| (dB)")
    axes[0].set_title("magnitude")
    axes[1].plot(fr.f, fr.phase, color=C_SIG)
    axes[1].set_ylabel("phase (rad)")
    axes[1].set_title("phase (unwrapped)")
    axes[2].plot(fr.f, fr.group_delay, color=C_SIG)
    axes[2].set_ylabel("group delay (samples)")
    axes[2].set_title("group delay -d(phase)/dw")
    for ax in axes[:3]:
        ax.set_xlabel("frequency f (Hz)")
        ax.grid(alpha=0.3)
    z, p, _ = sg.poles_zeros(b, a)
    th = np.linspace(0, 2 * np.pi, 200)
    axes[3].plot(np.cos(th), np.sin(th), "k--", lw=1)
    axes[3].plot(p.real, p.imag, "x", color=C_SAMP, ms=10, mew=2, label="poles")
    if z.size:
        axes[3].plot(z.real, z.imag, "o", mfc="none", color=C_SIG, ms=8, label="zeros")
    axes[3].set_aspect("equal", adjustable="datalim")
    axes[3].set_xlabel("Re z")
    axes[3].set_ylabel("Im z")
    axes[3].set_title("poles and zeros")
    axes[3].legend(loc="lower left", fontsize=10)
    fig.suptitle(title)
    return fig


# ---------------------------------------------------------------------------------------------
# 3.7 sampling and reconstruction
# ---------------------------------------------------------------------------------------------


def alias_table(fs: float = 100.0, freqs=(10, 40, 50, 60, 90, 110, 130, 240, 1010)) -> str:
    lines = [f"fs = {fs:g} Hz, Nyquist frequency fs/2 = {fs / 2:g} Hz",
             f"{'f (Hz)':>8s} {'f/fs':>6s} {'m = round(f/fs)':>16s} {'f - m fs':>9s} {'appears at f_a':>15s}"]
    for f in freqs:
        k = np.round(f / fs)
        lines.append(f"{f:8g} {f / fs:6.2f} {int(k):16d} {f - k * fs:9g} {sg.alias_frequency(f, fs):12g} Hz")
    return "\n".join(lines)


@dataclass(frozen=True)
class AntiAlias:
    """Two tones before and after an analog anti-alias filter, and where they land when sampled."""

    fs: float
    freqs: tuple[float, float]
    amplitudes: tuple[float, float]
    fc: float
    order: int
    gains: np.ndarray            # |H_a(j 2 pi f)| at the two tones


def anti_alias_scenario(fs: float = 200.0, f_in: float = 30.0, f_out: float = 170.0, fc: float = 60.0,
                        order: int = 6) -> AntiAlias:
    """A wanted 30 Hz tone and an unwanted 170 Hz one (aliases to 30 Hz at fs = 200 Hz!), with an
    analog Butterworth anti-alias filter of ``order`` at ``fc`` Hz (``scipy.signal.butter(analog=True)``)."""
    b, a = scipy.signal.butter(order, 2 * np.pi * fc, analog=True)
    _, H = scipy.signal.freqs(b, a, worN=2 * np.pi * np.array([f_in, f_out]))
    return AntiAlias(fs=fs, freqs=(f_in, f_out), amplitudes=(1.0, 1.0), fc=fc, order=order, gains=np.abs(H))


def anti_alias_figure(s: AntiAlias):
    fig, (ax1, ax2) = _fig(1, 2, figsize=(11, 3.8))
    f = np.linspace(0, 2.2 * s.fs, 800)
    b, a = scipy.signal.butter(s.order, 2 * np.pi * s.fc, analog=True)
    _, H = scipy.signal.freqs(b, a, worN=2 * np.pi * f)
    ax1.plot(f, 20 * np.log10(np.abs(H)), color=C_REC, label=f"anti-alias filter: Butterworth {s.order}, {s.fc:g} Hz")
    for fk, g, c in zip(s.freqs, s.gains, (C_SIG, C_SAMP)):
        ax1.plot([fk], [20 * np.log10(g)], "o", color=c, ms=8, label=f"{fk:g} Hz: {20 * np.log10(g):.1f} dB")
    ax1.axvline(s.fs / 2, color="0.4", ls="--", lw=1, label=f"fs/2 = {s.fs / 2:g} Hz")
    ax1.set_ylim(-100, 10)
    ax1.set_xlabel("frequency f (Hz)")
    ax1.set_ylabel("|H_a| (dB)")
    ax1.set_title("the filter acts before sampling")
    ax1.legend(loc="upper right", fontsize=10)
    n = np.arange(40)
    t = n / s.fs
    wanted = np.cos(2 * np.pi * s.freqs[0] * t)
    raw = wanted + np.cos(2 * np.pi * s.freqs[1] * t + 0.7)
    filt = s.gains[0] * wanted + s.gains[1] * np.cos(2 * np.pi * s.freqs[1] * t + 0.7)
    ax2.plot(t, raw, "o-", color=C_SAMP, ms=3, lw=1, label="samples without the filter")
    ax2.plot(t, filt / s.gains[0], "s-", color=C_REC, ms=3, lw=1, label="with the filter (rescaled)")
    ax2.plot(t, wanted, color=C_REF, lw=1.5, alpha=0.6, label=f"wanted {s.freqs[0]:g} Hz tone")
    ax2.set_xlabel("time t (s)")
    ax2.set_ylabel("sample value")
    ax2.set_title(f"{s.freqs[1]:g} Hz aliases onto {sg.alias_frequency(s.freqs[1], s.fs):g} Hz")
    ax2.set_ylim(-2.5, 3.2)
    ax2.legend(loc="upper right", ncols=2, fontsize=10)
    return fig


def reconstruction_figure(f: float = 3.0, fs: float = 10.0):
    """Sinc and zero-order-hold reconstruction of a sampled cosine, and the hold's response."""
    n = np.arange(int(-5 * fs), int(6 * fs) + 1)
    x = np.cos(2 * np.pi * f * n / fs)
    t = np.linspace(0, 1, 600)
    fig, (ax1, ax2, ax3) = _fig(1, 3, figsize=(11, 3.9), wgap=0.75)
    ax1.plot(t, np.cos(2 * np.pi * f * t), color="0.6", lw=3, label="x(t)")
    ax1.plot(t, sg.sinc_reconstruct(x, fs, t, n0=int(n[0])), color=C_REC, lw=1.5, label="sinc interpolation")
    ax1.plot(t, sg.zoh_reconstruct(x, fs, t, n0=int(n[0])), color=C_ALT, lw=1.5, label="zero-order hold")
    inside = (n >= 0) & (n <= fs)
    ax1.plot(n[inside] / fs, x[inside], "o", color=C_SAMP, ms=5, label="samples")
    ax1.set_xlabel("time t (s)")
    ax1.set_ylabel("value")
    ax1.set_title(f"{f:g} Hz cosine sampled at {fs:g} Hz")
    ax1.legend(loc="lower left", ncols=2, fontsize=10)
    ax1.set_ylim(-1.6, 1.3)
    ff = np.linspace(0, 3 * fs, 600)
    H = sg.zoh_response(ff, fs)
    ax2.plot(ff, np.abs(H), color=C_ALT, lw=2, label="|H_zoh(f)| / T = |sinc(f / fs)|")
    ax2.plot([0, fs / 2, fs / 2], [1, 1, 0], color=C_REC, lw=2, label="ideal reconstruction filter")
    ax2.set_ylim(0, 1.35)
    ax2.axvline(fs / 2, color="0.5", ls="--", lw=1)
    ax2.set_xlabel("frequency f (Hz)")
    ax2.set_ylabel("gain")
    ax2.set_title("hold: -3.92 dB at fs/2")
    ax2.legend(loc="upper right", fontsize=10)
    fine = np.linspace(0, 1, 4000, endpoint=False) + 0.5 / 4000
    y = sg.zoh_reconstruct(x, fs, fine, n0=int(n[0]))
    gain, delay = sg.measure_tone(fine, y, f)
    ax3.plot(fine, y, color=C_ALT, lw=1.5, label="zero-order hold")
    ax3.plot(fine, gain * np.cos(2 * np.pi * f * (fine - delay)), color=C_REF, lw=1.2, ls="--",
             label=f"its {f:g} Hz part: {gain:.3f} cos(2 pi {f:g} (t - {delay * 1000:.0f} ms))")
    ax3.plot(fine, np.cos(2 * np.pi * f * fine), color="0.6", lw=1, label="x(t)")
    ax3.set_xlim(0, 0.5)
    ax3.set_ylim(-1.3, 2.5)
    ax3.set_xlabel("time t (s)")
    ax3.set_ylabel("value")
    ax3.set_title(f"hold: delay T/2 = {500 / fs:g} ms")
    ax3.legend(loc="upper right", fontsize=10)
    return fig


# ---------------------------------------------------------------------------------------------
# 3.8 DFT
# ---------------------------------------------------------------------------------------------


def dft_dtft_figure():
    """DFT bins are samples of the DTFT; a tone off the bin grid leaks into every bin."""
    N, fs = 16, 16.0
    n = np.arange(N)
    fig, (ax1, ax2) = _fig(1, 2, figsize=(11, 3.8))
    f_fine = np.linspace(0, fs, 1600, endpoint=False)
    for ax, f0, title in ((ax1, 3.0, "tone on a bin (3 cycles in N = 16)"),
                          (ax2, 3.5, "tone between bins (3.5 cycles): leakage")):
        x = np.cos(2 * np.pi * f0 * n / fs)
        D = sg.dtft(sg.Signal(x), 2 * np.pi * f_fine / fs)
        X = np.fft.fft(x)
        ax.plot(f_fine, np.abs(D), color="0.6", lw=1.5, label="|DTFT|")
        _stem(ax, np.arange(N) * fs / N, np.abs(X), C_SAMP, "|DFT| (numpy.fft.fft)")
        ax.set_xlabel("frequency f (Hz), fs = 16 Hz")
        ax.set_ylabel("magnitude")
        ax.set_title(title)
        ax.legend(loc="upper center", fontsize=10)
        ax.set_ylim(0, 10)
    return fig


def window_table(N: int = 1024) -> str:
    lines = [f"{'window':12s} {'peak side lobe':>15s} {'Harris 1978':>12s} {'null-null':>10s} {'-3 dB':>7s}"
             f" {'-6 dB':>7s} {'ENBW':>6s} {'coh. gain':>10s}",
             f"{'':12s} {'(dB)':>15s} {'(dB)':>12s} {'(bins)':>10s} {'(bins)':>7s} {'(bins)':>7s} {'(bins)':>6s}"]
    for name in sg.WINDOWS:
        p = sg.window_properties(name, N)
        lines.append(f"{sg.WINDOW_LABELS[name]:12s} {p.peak_sidelobe_db:15.2f} {sg.HARRIS_PSLL_DB[name]:12.1f}"
                     f" {p.null_width_bins:10.2f} {p.width_3db_bins:7.2f} {p.width_6db_bins:7.2f}"
                     f" {p.enbw_bins:6.3f} {p.coherent_gain:10.3f}")
    return "\n".join(lines)


def windows_figure(N: int = 64):
    fig, (ax1, ax2) = _fig(1, 2, figsize=(11, 4.0), width_ratios=(0.8, 1.2))
    over = 64
    for name in sg.WINDOWS:
        w = sg.window(name, N)
        c = WINDOW_COLORS[name]
        ax1.plot(np.arange(N), w, color=c, lw=2, label=sg.WINDOW_LABELS[name])
        W = np.abs(np.fft.fft(w, N * over))
        W = np.fft.fftshift(W / W[0])
        bins = (np.arange(N * over) - N * over // 2) / over
        ax2.plot(bins, 20 * np.log10(np.maximum(W, 1e-8)), color=c, lw=1.4, label=sg.WINDOW_LABELS[name])
        ax2.axhline(sg.window_properties(name, N).peak_sidelobe_db, color=c, ls=":", lw=1)
    ax1.set_xlabel("n (samples)")
    ax1.set_ylabel("w(n)")
    ax1.set_title(f"the four windows, N = {N}")
    ax1.legend(loc="lower center", fontsize=10)
    ax2.set_xlim(-12, 12)
    ax2.set_ylim(-110, 5)
    ax2.set_xlabel("frequency offset (bins of fs/N)")
    ax2.set_ylabel("|W| (dB re peak)")
    ax2.set_title("spectra (colours as left); dotted: peak side lobe")
    return fig


def zero_padding_figure():
    """Two equal tones 0.5 bin apart: zero padding smooths but does not resolve; 4x longer records do."""
    fs = 64.0
    f1, f2 = 10.0, 10.5
    fig, (ax1, ax2) = _fig(1, 2, figsize=(11, 3.8), wgap=0.3, sharey=True)
    for ax, N, title in ((ax1, 64, "N = 64 samples (bin 1 Hz): tones 0.5 bin apart"),
                         (ax2, 256, "N = 256 samples (bin 0.25 Hz): 2 bins apart")):
        x = np.cos(2 * np.pi * f1 * np.arange(N) / fs) + np.cos(2 * np.pi * f2 * np.arange(N) / fs)
        for nfft, c, lw in ((N, C_SAMP, 0), (16 * N, C_SIG, 1.5)):
            spec = sg.amplitude_spectrum(x, fs, "boxcar", nfft)
            if lw:
                ax.plot(spec.f, spec.db, color=c, lw=lw, label=f"zero-padded to {nfft}")
            else:
                ax.plot(spec.f, spec.db, "o", color=c, ms=5, label=f"DFT, {nfft} points")
        for fk in (f1, f2):
            ax.axvline(fk, color="0.5", ls="--", lw=1)
        ax.set_xlim(6, 14.5)
        ax.set_ylim(-45, 8)
        ax.set_xlabel("frequency f (Hz)")
        ax.set_title(title, fontsize=11)
        ax.legend(loc="upper right", fontsize=10)
    ax1.set_ylabel("amplitude (dB)")
    return fig


def fft_cost_table(sizes=(64, 256, 1024, 4096)) -> str:
    """Complex multiplications: N^2 for the DFT sum, (N/2) log2 N for a radix-2 FFT."""
    lines = [f"{'N':>6s} {'DFT: N^2':>12s} {'FFT: (N/2) log2 N':>18s} {'ratio':>8s}"]
    for N in sizes:
        fft = N // 2 * int(np.log2(N))
        lines.append(f"{N:6d} {N * N:12d} {fft:18d} {N * N / fft:8.1f}")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# 3.9 digital filtering
# ---------------------------------------------------------------------------------------------


def fir_comparison(fs: float = 1000.0):
    """Four 41-tap low-pass FIRs with edge 150 Hz (transition 125-175 Hz): windows, LS, PM."""
    bands = [0, 125, 175, fs / 2]
    return {
        "window (rectangular)": dfl.fir_window_design(41, 150.0, fs, "boxcar"),
        "window (Hamming)": dfl.fir_window_design(41, 150.0, fs, "hamming"),
        "least squares": dfl.fir_ls_design(41, bands, [1, 0], fs),
        "Parks-McClellan": dfl.fir_pm_design(41, bands, [1, 0], fs),
    }


def fir_table(designs: dict) -> str:
    lines = [f"{'design (41 taps)':22s} {'pass 0-125 Hz: max dev':>24s} {'stop 175-500 Hz: atten.':>24s} "
             f"{'stop-band energy':>17s} {'max |h(n) - h(40-n)| / max |h|':>32s}"]
    fs = next(iter(designs.values())).fs
    f_s = np.linspace(175, fs / 2, 4000)
    for name, d in designs.items():
        m = dfl.measure(d, [(0, 125)], [(175, fs / 2)])
        energy = np.mean(np.abs(dfl.response(d, f=f_s).H) ** 2)
        asym = float(np.max(np.abs(d.b - d.b[::-1])) / np.max(np.abs(d.b)))   # symmetric taps: linear phase
        shown = "< 1e-10 (linear phase)" if dfl.is_linear_phase(d.b) and asym <= 1e-10 else f"{asym:.2g}"
        lines.append(f"{name:22s} {m.passband_deviation:24.4f} {m.stopband_attenuation_db:21.1f} dB "
                     f"{energy:17.3e} {shown:>32s}")
    return "\n".join(lines)


def fir_figure(designs: dict):
    fig, ax = _fig(figsize=(10, 4.0))
    for (name, d), c in zip(designs.items(), ("tab:gray", C_SIG, C_REC, C_SAMP)):
        fr = dfl.response(d)
        ax.plot(fr.f, fr.mag_db, color=c, lw=1.5, label=name)
    ax.axvspan(125, 175, color="0.92", label="transition band")
    ax.set_ylim(-90, 5)
    ax.set_xlabel("frequency f (Hz)")
    ax.set_ylabel("|H| (dB)")
    ax.set_title("41-tap low-pass FIR filters, fs = 1000 Hz")
    ax.legend(loc="upper right", fontsize=10)
    return fig


def iir_figure(fs: float = 1000.0, fc: float = 300.0, order: int = 4):
    """Butterworth, Chebyshev I and II of the same order, and Butterworth without pre-warping."""
    fig, (ax1, ax2) = _fig(1, 2, figsize=(11, 4.0))
    designs = {"Butterworth": dfl.iir_design("butter", order, fc, fs),
               "Chebyshev I (1 dB)": dfl.iir_design("cheby1", order, fc, fs, rp=1.0),
               "Chebyshev II (40 dB, stop edge)": dfl.iir_design("cheby2", order, fc * 1.3, fs, rs=40.0)}
    for (name, d), c in zip(designs.items(), (C_SIG, C_SAMP, C_REC)):
        fr = dfl.response(d)
        ax1.plot(fr.f, fr.mag_db, color=c, lw=1.6, label=name)
        ax2.plot(fr.f, fr.group_delay, color=c, lw=1.6, label=name)
    raw = dfl.response(dfl.iir_design("butter", order, fc, fs, prewarp_edges=False))
    ax1.plot(raw.f, raw.mag_db, color=C_SIG, ls="--", lw=1.2, label="Butterworth, no pre-warping")
    ax1.axhline(-3.01, color="0.5", lw=0.8)
    ax1.axvline(fc, color="0.5", lw=0.8)
    ax1.set_ylim(-60, 5)
    ax1.set_xlabel("frequency f (Hz)")
    ax1.set_ylabel("|H| (dB)")
    ax1.set_title(f"order {order}, cutoff {fc:g} Hz, fs = {fs:g} Hz")
    ax1.legend(loc="lower left", fontsize=10)
    ax2.set_ylim(0, 12)
    ax2.set_xlabel("frequency f (Hz)")
    ax2.set_ylabel("group delay (samples)")
    ax2.set_title("IIR: the delay is not constant")
    ax2.legend(loc="upper left", fontsize=10)
    return fig


@dataclass(frozen=True)
class ZeroPhase:
    t: np.ndarray
    x: np.ndarray
    clean: np.ndarray
    causal: np.ndarray
    zero_phase: np.ndarray
    delay_samples: float


def zero_phase_scenario(seed: int = 4) -> ZeroPhase:
    fs = 1000.0
    t = np.arange(600) / fs
    rng = np.random.default_rng(seed)
    clean = np.sin(2 * np.pi * 8 * t) + 0.5 * np.sin(2 * np.pi * 21 * t)
    x = clean + 0.4 * rng.standard_normal(t.size)
    d = dfl.iir_design("butter", 4, 40.0, fs)
    gd = dfl.response(d, f=[8.0]).group_delay[0]
    return ZeroPhase(t=t, x=x, clean=clean, causal=dfl.apply(d, x), zero_phase=dfl.zero_phase(d, x), delay_samples=gd)


def zero_phase_figure(s: ZeroPhase):
    fig, ax = _fig(figsize=(11, 3.9))
    ax.plot(s.t, s.x, color="0.75", lw=0.8, label="noisy input")
    ax.plot(s.t, s.clean, color=C_REF, lw=2.5, alpha=0.5, label="clean signal")
    ax.plot(s.t, s.causal, color=C_SAMP, lw=1.5, label=f"lfilter (causal): delayed ~{s.delay_samples:.1f} samples")
    ax.plot(s.t, s.zero_phase, color=C_REC, lw=1.5, label="filtfilt (forward + backward): no delay")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("value")
    ax.set_title("Butterworth low-pass, order 4, 40 Hz, fs = 1000 Hz")
    ax.set_ylim(-3.2, 3.2)
    ax.legend(loc="upper right", ncols=2, fontsize=10)
    return fig


def rounding_figure(r: dfl.RoundedCoefficients, design: dfl.FilterDesign):
    fig, (ax1, ax2) = _fig(1, 2, figsize=(11, 4.6))
    p_direct = np.roots(r.a)
    p_sos = np.concatenate([np.roots(s[3:]) for s in r.sos])
    th = np.linspace(0, 2 * np.pi, 400)
    for ax, lim in ((ax1, 1.35), (ax2, None)):
        ax.plot(np.cos(th), np.sin(th), "k--", lw=1, label="unit circle")
        ax.plot(design.p.real, design.p.imag, "x", color=C_REF, ms=9, mew=1.5, label="exact poles")
        ax.plot(p_direct.real, p_direct.imag, "o", mfc="none", color=C_SAMP, ms=8, label="direct form, rounded")
        ax.plot(p_sos.real, p_sos.imag, "+", color=C_REC, ms=12, mew=1.5, label="sections, rounded")
        ax.set_aspect("equal")
        ax.set_xlabel("Re z")
        ax.set_ylabel("Im z")
    ax1.set_xlim(-1.35, 1.35)
    ax1.set_ylim(-1.35, 1.35)
    ax1.set_title(f"coefficients rounded to {r.frac_bits} fractional bits")
    ax1.legend(loc="center", fontsize=10, framealpha=1.0)
    ax2.set_xlim(0.75, 1.2)
    ax2.set_ylim(-0.2, 0.2)
    ax2.set_title("zoom near z = 1")
    return fig


# ---------------------------------------------------------------------------------------------
# Widget 1: aliasing
# ---------------------------------------------------------------------------------------------

#: The display window of the aliasing widget (s) and its fine time grid.
_T_SHOW = 1.0
_T_GRID = np.linspace(0.0, _T_SHOW, 500)


@dataclass(frozen=True)
class AliasingData:
    """What the aliasing widget shows."""

    f: float
    fs: float
    reconstruction: str
    f_alias: float
    aliased: bool
    t: np.ndarray
    x_t: np.ndarray
    t_n: np.ndarray
    x_n: np.ndarray
    x_rec: np.ndarray
    rec_error: float          # max |x_rec - cos(2 pi f_a t)| on the window (ideal: small; zoh: the staircase)
    zoh_gain: float           # |sinc(f_a / fs)|


def aliasing_view(f: float = 7.0, fs: float = 10.0, reconstruction: str = "sinc") -> ViewResult:
    """A cosine at ``f`` Hz sampled at ``fs`` Hz and reconstructed by ``reconstruction`` ('sinc'
    or 'zoh'): time signals over 1 s and the spectra of the analog signal, of the samples (all
    images at ``|f + m fs|``) and of the reconstruction, with the folded frequency marked."""
    f = check_scalar("f", f, low=0.0, low_open=True)
    fs = sg.check_fs(fs)
    if reconstruction not in ("sinc", "zoh"):
        raise ValueError(f"reconstruction: must be 'sinc' or 'zoh', got {reconstruction!r}")
    fa = sg.alias_frequency(f, fs)
    n = np.arange(int(np.floor(-4 * fs)), int(np.ceil((_T_SHOW + 4) * fs)) + 1)      # 4 s beyond each side
    x_n = np.cos(2 * np.pi * f * n / fs)
    t = _T_GRID
    if reconstruction == "sinc":
        x_rec = sg.sinc_reconstruct(x_n, fs, t, n0=int(n[0]))
    else:
        x_rec = sg.zoh_reconstruct(x_n, fs, t, n0=int(n[0]))
    inside = (n >= 0) & (n / fs <= _T_SHOW)
    data = AliasingData(f=f, fs=fs, reconstruction=reconstruction, f_alias=fa, aliased=bool(f > fs / 2 + 1e-12),
                        t=t, x_t=np.cos(2 * np.pi * f * t), t_n=n[inside] / fs, x_n=x_n[inside], x_rec=x_rec,
                        rec_error=float(np.max(np.abs(x_rec - np.cos(2 * np.pi * fa * t)))),
                        zoh_gain=float(abs(sg.zoh_response(fa, fs))))
    if data.aliased:
        verdict = f"above fs/2 = {fs / 2:g} Hz: aliased, the samples are those of {fa:.4g} Hz"
    else:
        verdict = f"below fs/2 = {fs / 2:g} Hz: no aliasing"
    if reconstruction == "sinc":
        rec = f"sinc reconstruction is cos(2 pi {fa:.4g} t) within {data.rec_error:.2g}"
    else:
        rec = f"zero-order hold: {fa:.4g} Hz with gain {data.zoh_gain:.3f} and delay T/2 = {0.5 / fs:.3g} s"
    readout = f"f = {f:g} Hz, fs = {fs:g} Hz: {verdict}; {rec}"
    return ViewResult(readout=readout, figure=aliasing_figure(data), data=data)


def aliasing_figure(d: AliasingData):
    fig, (ax1, ax2) = fixed_figure(2, 1, figsize=(10.5, 6.6), left=0.08, right=0.98, bottom=0.09, top=0.94,
                                   hspace=0.42)
    ax1.plot(d.t, d.x_t, color="0.6", lw=1.2, label=f"x(t) = cos(2 pi {d.f:g} t)")
    ax1.plot(d.t, d.x_rec, color=C_REC, lw=2, label=f"reconstruction ({d.reconstruction})")
    ax1.plot(d.t_n, d.x_n, "o", color=C_SAMP, ms=5, label=f"samples, fs = {d.fs:g} Hz")
    ax1.set_xlim(0, _T_SHOW)
    ax1.set_ylim(-1.35, 1.75)
    ax1.set_xlabel("time t (s)")
    ax1.set_ylabel("value")
    ax1.set_title("time domain")
    ax1.legend(loc="upper right", ncols=3, fontsize=10)
    f_max = max(2.0 * d.fs, 1.25 * d.f)
    ax2.axvspan(0, d.fs / 2, color="0.92")
    m = np.arange(-int(np.ceil(f_max / d.fs)) - 1, int(np.ceil(f_max / d.fs)) + 2)
    images = np.unique(np.round(np.abs(np.concatenate((d.f + m * d.fs, -d.f + m * d.fs))), 9))
    images = images[images <= f_max]
    ax2.vlines(images, 0, 0.5, color=C_SAMP, lw=2, label="spectrum of the samples: |f + m fs|")
    ax2.plot([d.f], [1.0], "v", color="0.4", ms=9, label=f"analog tone {d.f:g} Hz")
    ax2.vlines([d.f], 0, 1.0, color="0.4", lw=1.5, ls=":")
    ff = np.linspace(0, f_max, 400)
    if d.reconstruction == "sinc":
        gain = (ff <= d.fs / 2).astype(float)
        kept = images[images <= d.fs / 2 + 1e-9]
        out = np.ones_like(kept)
    else:
        gain = np.abs(np.sinc(ff / d.fs))
        kept = images
        out = np.abs(np.sinc(images / d.fs))
    ax2.plot(ff, gain, color=C_REC, lw=1.2, label=f"reconstruction filter ({d.reconstruction})")
    ax2.vlines(kept, 0, 0.5 * out, color=C_REC, lw=5, alpha=0.6, label="after reconstruction")
    ax2.plot([d.f_alias], [0.55], "*", color=C_REF, ms=13, label=f"folded frequency {d.f_alias:.4g} Hz")
    ax2.set_xlim(0, f_max)
    ax2.set_ylim(0, 1.45)
    ax2.set_xlabel("frequency f (Hz); shaded: 0 .. fs/2")
    ax2.set_ylabel("amplitude")
    ax2.set_title("spectra (positive frequencies)")
    ax2.legend(loc="upper right", ncols=3, fontsize=10)
    fast_axes((ax1, ax2))
    return fig


ALIASING = Widget(
    view=aliasing_view,
    controls={"f": FloatControl("signal f (Hz)", 0.5, 30.0, 0.5), "fs": FloatControl("sampling fs (Hz)", 2.0, 40.0, 0.5),
              "reconstruction": Choice("reconstruction", ("sinc", "zoh"))},
    data_type=AliasingData,
    title="aliasing",
    try_this="Start at f = 7 Hz, fs = 10 Hz: the samples and the sinc reconstruction trace a 3 Hz cosine (|7 - 10|); "
             "raise fs above 14 Hz and the 7 Hz tone comes back; pick zoh to see the staircase and its sinc-shaped gain.",
    moves=({"f": 3.0}, {"fs": 20.0}, {"reconstruction": "zoh"}, {"f": 23.5, "fs": 7.0}),
)


# ---------------------------------------------------------------------------------------------
# Widget 2: DFT leakage
# ---------------------------------------------------------------------------------------------

#: Sampling rate of the leakage widget (Hz).
LEAKAGE_FS = 1000.0


@dataclass(frozen=True)
class LeakageData:
    """What the leakage widget shows."""

    f1: float
    f2: float
    a2_db: float
    N: int
    window: str
    pad: int
    n: np.ndarray
    x: np.ndarray
    w: np.ndarray
    spectrum: sg.Spectrum
    peak1: tuple[float, float] | None      # measured (Hz, dB re highest peak) near f1
    peak2: tuple[float, float] | None      # measured near f2, when tone 2 is visible
    leakage_at_f2_db: float                # tone 1 alone: highest level within one bin of f2
    tone2_visible: bool
    sidelobe_db: float                     # highest level outside both main lobes, re the highest peak
    window_psll_db: float                  # the window's own peak side-lobe level


#: Tone 2 counts as visible when it stands this many dB above tone 1's leakage around f2.
VISIBLE_MARGIN_DB = 6.0


def leakage_signal(f1: float, f2: float, a2_db: float, N: int, fs: float = LEAKAGE_FS) -> np.ndarray:
    """``cos(2 pi f1 t) + 10^(a2_db/20) cos(2 pi f2 t + 1)`` sampled at ``fs`` for ``N`` samples."""
    t = np.arange(N) / fs
    return np.cos(2 * np.pi * f1 * t) + 10 ** (a2_db / 20) * np.cos(2 * np.pi * f2 * t + 1.0)


def leakage_analysis(f1: float, f2: float, a2_db: float, N: int, window: str, pad: int) -> LeakageData:
    """Spectrum of the two-tone record; the measured peaks near the tones; tone 1's leakage within
    one bin of ``f2`` (from the spectrum of tone 1 alone); tone 2 is *visible* when ``a2_db`` is at
    least :data:`VISIBLE_MARGIN_DB` above that leakage and a spectral peak lies within half a bin of
    ``f2``; and the highest level outside both tones' main lobes."""
    fs = LEAKAGE_FS
    bin_hz = fs / N
    x = leakage_signal(f1, f2, a2_db, N)
    spec = sg.amplitude_spectrum(x, fs, window, N * pad)
    top = float(spec.db.max())
    alone = sg.amplitude_spectrum(leakage_signal(f1, f2, -400.0, N), fs, window, N * pad)
    near = np.abs(alone.f - f2) <= bin_hz
    leak = float(alone.db[near].max() - alone.db.max()) if np.any(near) else -200.0
    props = sg.window_properties(window, max(N, 8), oversample=16)

    def rel(peak):
        return None if peak is None else (peak[0], peak[1] - top)

    p1 = rel(sg.spectral_peak_near(spec, f1, bin_hz / 2))
    p2 = rel(sg.spectral_peak_near(spec, f2, bin_hz / 2))
    visible = bool(abs(f2 - f1) > bin_hz and a2_db >= leak + VISIBLE_MARGIN_DB and p2 is not None)
    half = props.null_width_bins / 2 * bin_hz
    outside = (np.abs(spec.f - f1) > half) & (np.abs(spec.f - f2) > half)
    side = float(spec.db[outside].max() - top) if np.any(outside) else -200.0
    return LeakageData(f1=f1, f2=f2, a2_db=a2_db, N=N, window=window, pad=pad, n=np.arange(N), x=x,
                       w=sg.window(window, N), spectrum=spec, peak1=p1, peak2=p2 if visible else None,
                       leakage_at_f2_db=max(leak, -200.0), tone2_visible=visible, sidelobe_db=max(side, -200.0),
                       window_psll_db=props.peak_sidelobe_db)


def leakage_view(f1: float = 103.0, f2: float = 180.0, a2_db: float = -50.0, N: int = 64, window: str = "boxcar",
                 pad: int = 8) -> ViewResult:
    """Two tones (amplitude 1 at ``f1``, ``a2_db`` dB at ``f2``) sampled at 1 kHz, ``N`` samples,
    ``window``, zero-padded ``pad`` times: the amplitude spectrum in dB with the true frequencies."""
    f1 = check_scalar("f1", f1, low=0.0, high=LEAKAGE_FS / 2)
    f2 = check_scalar("f2", f2, low=0.0, high=LEAKAGE_FS / 2)
    a2_db = check_scalar("a2_db", a2_db, high=0.0)
    N = check_int("N", N, low=8)
    pad = check_int("pad", pad, low=1)
    if window not in sg.WINDOWS:
        raise ValueError(f"window: must be one of {sg.WINDOWS}, got {window!r}")
    d = leakage_analysis(f1, f2, a2_db, N, window, pad)
    bin_hz = LEAKAGE_FS / N
    tone1 = f"tone 1 measured at {d.peak1[0]:.1f} Hz" if d.peak1 else "no peak within half a bin of tone 1"
    if abs(f2 - f1) <= bin_hz:
        tone2 = f"tone 2 within one bin ({bin_hz:.3g} Hz) of tone 1: not resolvable with N = {N}"
    elif d.tone2_visible:
        tone2 = (f"tone 2 visible at {d.peak2[0]:.1f} Hz, {d.peak2[1]:.1f} dB "
                 f"(leakage of tone 1 there {d.leakage_at_f2_db:.1f} dB)")
    else:
        tone2 = f"tone 2 ({a2_db:g} dB) hidden under the leakage of tone 1 ({d.leakage_at_f2_db:.1f} dB near {f2:g} Hz)"
    readout = (f"{sg.WINDOW_LABELS[window]}, N={N} (bin {bin_hz:.3g} Hz), pad x{pad}: {tone1}; {tone2}; "
               f"highest side lobe {d.sidelobe_db:.1f} dB (window PSL {d.window_psll_db:.1f} dB)")
    return ViewResult(readout=readout, figure=leakage_figure(d), data=d)


def leakage_figure(d: LeakageData):
    fig, (ax1, ax2) = fixed_figure(1, 2, figsize=(11, 4.6), left=0.075, right=0.985, bottom=0.13, top=0.91,
                                   wspace=0.25, width_ratios=(0.55, 1.45))
    ax1.plot(d.n, d.x, color="0.6", lw=1, label="x(n)")
    ax1.plot(d.n, d.x * d.w, color=C_SIG, lw=1.4, label="x(n) w(n)")
    ax1.set_xlabel("n (samples)")
    ax1.set_ylabel("value")
    ax1.set_title(f"record, {sg.WINDOW_LABELS[d.window]} window")
    ax1.set_ylim(-1.6, 2.0)
    ax1.legend(loc="upper right", ncols=2, fontsize=10)
    s = d.spectrum
    top = s.db.max()
    ax2.plot(s.f, s.db - top, color=C_SIG, lw=1.3, label=f"|X| (N = {d.N}, {s.nfft}-point FFT)")
    if d.pad > 1:
        ax2.plot(s.f[::d.pad], s.db[::d.pad] - top, "o", color=C_SIG, ms=3, label="the N DFT bins")
    ax2.vlines([d.f1, d.f2], -160, [0, d.a2_db], color=C_SAMP, lw=1.2, ls="--", label="true tones (level)")
    ax2.plot([d.f1, d.f2], [0, d.a2_db], "v", color=C_SAMP, ms=7)
    found = [p for p in (d.peak1, d.peak2) if p is not None]
    if found:
        ax2.plot([p[0] for p in found], [p[1] for p in found], "*", color=C_REF, ms=11, label="measured peaks")
    ax2.plot([d.f2], [d.leakage_at_f2_db], "_", color=C_ALT, ms=22, mew=3, label="leakage of tone 1 near f2")
    ax2.axhline(d.window_psll_db, color="0.5", ls=":", lw=1, label="window peak side lobe")
    ax2.set_xlim(0, LEAKAGE_FS / 2)
    ax2.set_ylim(-135, 45)
    ax2.set_xlabel("frequency f (Hz), fs = 1000 Hz")
    ax2.set_ylabel("amplitude (dB re highest peak)")
    ax2.set_title("amplitude spectrum")
    ax2.legend(loc="upper right", ncols=2, fontsize=10)            # three columns ran past the axes
    fast_axes((ax1, ax2))
    return fig


LEAKAGE = Widget(
    view=leakage_view,
    controls={"f1": FloatControl("tone 1 f1 (Hz)", 0.0, 500.0, 0.5), "f2": FloatControl("tone 2 f2 (Hz)", 0.0, 500.0, 0.5),
              "a2_db": FloatControl("tone 2 level (dB)", -100.0, 0.0, 1.0),
              "N": Choice("N (samples)", (16, 32, 64, 128, 256, 512, 1024)),
              "window": Choice("window", sg.WINDOWS), "pad": Choice("zero padding x", (1, 2, 4, 8, 16))},
    data_type=LeakageData,
    title="DFT leakage",
    try_this="With the rectangular window the -50 dB tone at 180 Hz is buried under the leakage of the 103 Hz tone; "
             "switch the window to blackman and it appears; zero padding only smooths the curve, a larger N separates.",
    moves=({"window": "blackman"}, {"window": "hann"}, {"pad": 1}, {"N": 256}, {"f2": 110.0, "a2_db": 0.0}),
)


# ---------------------------------------------------------------------------------------------
# Widget 3: filter design
# ---------------------------------------------------------------------------------------------

#: Sampling rate of the filter widget (Hz), its test signal's tones and noise.
FILTER_FS = 1000.0
_TONES = (40.0, 160.0, 350.0)
_T_FILTER = np.arange(400) / FILTER_FS
_NOISE = 0.3 * np.random.default_rng(7).standard_normal(_T_FILTER.size)
_F_GRID = np.linspace(0, FILTER_FS / 2, 600, endpoint=False)
#: Filter kinds offered by the widget.
FILTER_KINDS = ("fir_window", "butter", "cheby1")
#: Largest IIR order the widget designs.
IIR_MAX_ORDER = 20


@dataclass(frozen=True)
class FilterData:
    """What the filter-design widget shows."""

    design: dfl.FilterDesign
    response: sg.FrequencyResponse
    x: np.ndarray                 # noisy test signal
    ideal: np.ndarray             # the tones inside the pass band (|H| >= 1/sqrt(2)), noise-free
    y: np.ndarray                 # causal output
    gain_db_at_tones: np.ndarray
    passband_gd: tuple[float, float]
    pole_radius: float


def _tones(t):
    return np.stack([np.sin(2 * np.pi * f * t) for f in _TONES])


def filter_view(kind: str = "butter", btype: str = "lowpass", order: int = 4, cutoff: float = 100.0,
                cutoff2: float = 250.0) -> ViewResult:
    """Design ``kind`` (FIR by Hamming window, Butterworth, Chebyshev I with 1 dB ripple) of
    ``order`` and cutoff(s) in Hz at fs = 1000 Hz; show magnitude, phase, group delay, poles and
    zeros, and a noisy three-tone test signal (40, 160, 350 Hz) before and after the filter."""
    if kind not in FILTER_KINDS:
        raise ValueError(f"kind: must be one of {FILTER_KINDS}, got {kind!r}")
    if btype not in dfl.BTYPES:
        raise ValueError(f"btype: must be one of {dfl.BTYPES}, got {btype!r}")
    order = check_int("order", order)
    cutoff = check_scalar("cutoff", cutoff)
    cutoff2 = check_scalar("cutoff2", cutoff2)
    nyq = FILTER_FS / 2
    if order < 1:
        raise Refused(f"order: must be >= 1, got {order}")
    band = btype in ("bandpass", "bandstop")
    for name, c in (("cutoff", cutoff),) + ((("cutoff2", cutoff2),) if band else ()):
        if not 0 < c < nyq:
            raise Refused(f"{name}: must be inside (0, fs/2): below the Nyquist frequency {nyq:g} Hz, got {c:g} Hz")
    if band and not cutoff < cutoff2:
        raise Refused(f"cutoff2: the upper band edge must be above cutoff = {cutoff:g} Hz, got {cutoff2:g} Hz")
    if kind != "fir_window" and order > IIR_MAX_ORDER:
        raise Refused(f"order: IIR designs here go up to order {IIR_MAX_ORDER} (poles pile up at |z| = 1), got {order}")
    if kind == "fir_window" and btype in ("highpass", "bandstop") and order % 2:
        raise Refused(f"order: a linear-phase FIR {btype} needs an even order (odd length), got {order}")
    edges = (cutoff, cutoff2) if band else cutoff
    if kind == "fir_window":
        design = dfl.fir_window_design(order + 1, edges, FILTER_FS, "hamming", btype)
    else:
        design = dfl.iir_design(kind, order, edges, FILTER_FS, btype, rp=1.0)
    fr = dfl.response(design, f=_F_GRID)
    tones = _tones(_T_FILTER)
    g = np.abs(dfl.response(design, f=np.array(_TONES)).H)
    x = tones.sum(axis=0) + _NOISE
    ideal = (tones * (g >= 2 ** -0.5)[:, None]).sum(axis=0)
    y = dfl.apply(design, x)
    pb = np.abs(fr.H) >= 2 ** -0.5
    gd = fr.group_delay[pb & np.isfinite(fr.group_delay)]
    pgd = (float(gd.min()), float(gd.max())) if gd.size else (0.0, 0.0)
    radius = float(np.max(np.abs(design.p))) if design.p.size else 0.0
    data = FilterData(design=design, response=fr, x=x, ideal=ideal, y=y, gain_db_at_tones=20 * np.log10(np.maximum(g, 1e-12)),
                      passband_gd=pgd, pole_radius=radius)
    edge = f"{cutoff:g}-{cutoff2:g} Hz" if band else f"{cutoff:g} Hz"
    unused = "" if band else f"; upper edge {cutoff2:g} Hz unused (only band-pass/band-stop have two edges)"
    gains = ", ".join(f"{f:g} Hz {v:.1f} dB" for f, v in zip(_TONES, data.gain_db_at_tones))
    delay = (f"group delay {pgd[0]:.1f} samples (constant: linear phase)" if design.is_fir
             else f"group delay {pgd[0]:.1f}-{pgd[1]:.1f} samples in the pass band")
    readout = (f"{dfl.KIND_LABELS[kind]} {btype}, order {order}, {edge}: gain {gains}; {delay}; "
               f"max pole radius {radius:.3f} ({'stable' if radius < 1 else 'UNSTABLE'}){unused}")
    return ViewResult(readout=readout, figure=filter_figure(data), data=data)


def filter_figure(d: FilterData):
    fig = fixed_figure(2, 3, figsize=(11, 7.0), left=0.075, right=0.985, bottom=0.08, top=0.94, wspace=0.38,
                       hspace=0.42)[0]
    axes = fig.axes
    fr = d.response
    des = d.design
    ax = axes[0]
    ax.plot(fr.f, fr.mag_db, color=C_SIG, lw=1.5)
    for c in des.cutoff:
        ax.axvline(c, color="0.5", ls="--", lw=1)
    ax.plot(_TONES, d.gain_db_at_tones, "o", color=C_SAMP, ms=6)
    ax.set_ylim(-90, 8)
    ax.set_xlabel("frequency f (Hz)")
    ax.set_ylabel("|H| (dB)")
    ax.set_title("magnitude (dots: test tones)")
    ax = axes[1]
    ax.plot(fr.f, fr.phase, color=C_SIG, lw=1.5)
    ax.set_xlabel("frequency f (Hz)")
    ax.set_ylabel("phase (rad)")
    ax.set_title("phase (unwrapped)")
    ax = axes[2]
    ok = np.abs(fr.H) >= 1e-3
    ax.plot(fr.f[ok], fr.group_delay[ok], ".", color=C_SIG, ms=2)
    hi = max(10.0, 1.3 * d.passband_gd[1]) if not des.is_fir else max(10.0, 2 * des.order / 2 + 2)
    ax.set_ylim(0, hi)
    ax.set_xlim(-25, FILTER_FS / 2 + 25)
    ax.set_xlabel("frequency f (Hz)")
    ax.set_ylabel("group delay (samples)")
    ax.set_title("group delay (where |H| > -60 dB)")
    ax = axes[3]
    th = np.linspace(0, 2 * np.pi, 200)
    ax.plot(np.cos(th), np.sin(th), "k--", lw=1)
    z = des.z[np.abs(des.z) < 5] if des.z.size else des.z
    ax.plot(z.real, z.imag, "o", mfc="none", color=C_SIG, ms=6, label="zeros")
    ax.plot(des.p.real, des.p.imag, "x", color=C_SAMP, ms=8, mew=1.5,
            label="poles" + (f" ({des.p.size} at z = 0)" if des.is_fir else ""))
    ax.set_xlim(-1.6, 1.6)
    ax.set_ylim(-1.6, 1.6)
    ax.set_aspect("equal")
    ax.set_xlabel("Re z")
    ax.set_ylabel("Im z")
    ax.set_title("poles and zeros")
    ax.legend(loc="upper right", fontsize=10)
    # the test signal spans the last two panels of the bottom row
    p4, p5 = axes[4].get_position(), axes[5].get_position()
    axes[4].set_position([p4.x0, p4.y0, p5.x1 - p4.x0, p4.height])
    axes[5].set_axis_off()
    ax = axes[4]
    t = _T_FILTER * 1000
    ax.plot(t, d.x, color="0.75", lw=0.8, label="noisy input: 40 + 160 + 350 Hz + noise")
    ax.plot(t, d.ideal, color=C_REF, lw=2.2, alpha=0.45, label="tones in the pass band")
    ax.plot(t, d.y, color=C_REC, lw=1.3, label="filter output")
    ax.set_xlim(0, t[-1])
    ax.set_ylim(-4.2, 5.5)
    ax.set_xlabel("time t (ms)")
    ax.set_ylabel("value")
    ax.set_title("test signal")
    ax.legend(loc="upper right", ncols=2, fontsize=10)             # three columns ran past the axes
    fast_axes(axes[:5])
    return fig


FILTER = Widget(
    view=filter_view,
    controls={"kind": Choice("kind", FILTER_KINDS), "btype": Choice("type", dfl.BTYPES),
              "order": IntControl("order", 0, 80), "cutoff": FloatControl("cutoff (Hz)", 10.0, 500.0, 5.0),
              "cutoff2": FloatControl("upper edge (Hz)", 10.0, 500.0, 5.0)},
    data_type=FilterData,
    title="filter design",
    try_this="Switch kind to fir_window and set order 40: the group delay becomes flat at 20 samples (linear phase) "
             "where the Butterworth's varies; cheby1 gives a steeper edge with 1 dB ripple; cutoff 500 Hz is refused.",
    moves=({"kind": "fir_window", "order": 40}, {"kind": "cheby1"}, {"btype": "bandpass", "cutoff": 120.0},
           {"btype": "highpass", "cutoff": 250.0}, {"cutoff": 500.0}, {"order": 0}),
)

WIDGETS = (ALIASING, LEAKAGE, FILTER)


# ---------------------------------------------------------------------------------------------
# Exercises
# ---------------------------------------------------------------------------------------------


def _alias_check(answer) -> Feedback:
    return scalar_feedback(answer, 70.0, rtol=1e-3, what="the apparent frequency", known=(
        (130.0, "130 Hz is above the Nyquist frequency fs/2 = 100 Hz; a sampled sinusoid can only appear in [0, fs/2]: fold it"),
        (330.0, "330 Hz = f + fs is one of the images; the apparent frequency is the one in [0, fs/2]"),
        (-70.0, "f - fs round(f/fs) = -70 Hz: the minus sign only flips the phase; give the frequency in [0, fs/2]"),
        (30.0, "30 Hz would be 230 - 200; here f = 130 Hz: |130 - 200| = ?")))


def _period_check(answer) -> Feedback:
    return scalar_feedback(answer, 24.0, rtol=1e-9, what="the fundamental period", known=(
        (48.0, "48 = 8 x 6 is a period, but not the smallest: take the least common multiple of the two periods"),
        (8.0 / 3.0, "2 pi / w = 8/3 is the period of cos(3 pi t / 4) in continuous time; a discrete-time period is "
                    "an integer number of samples (ERRATA 3-3)"),
        (8.0, "8 is the period of the first term only; the second, sin(pi n / 3), has period 6"),
        (6.0, "6 is the period of the second term only; the first, cos(3 pi n / 4), has period 8")))


def _roc_check(answer) -> Feedback:
    try:
        a = np.asarray(answer, dtype=float)
    except (TypeError, ValueError):
        return wrong("give the ROC as two numbers (r_in, r_out)")
    if a.shape != (2,):
        return wrong(f"give the ROC as two numbers (r_in, r_out), got shape {a.shape}")
    if np.isnan(a).any():
        return wrong("the ROC contains NaN")
    if a[0] == 2 and np.isinf(a[1]):
        return wrong("|z| > 2 is the causal ROC: it does not contain the unit circle, so the causal sequence grows "
                     "like (-2)^n and is not absolutely summable")
    if a[0] == 0 and a[1] == 0.5:
        return wrong("|z| < 0.5 is the anti-causal ROC: it does not contain the unit circle either")
    if not a[0] < a[1]:
        return wrong("an ROC r_in < |z| < r_out needs r_in < r_out")
    if abs(a[0] - 0.5) < 1e-9 and abs(a[1] - 2.0) < 1e-9:
        return correct()
    return wrong("an ROC of a rational X(z) is bounded by pole radii (here 0.5 and 2) and contains no pole; "
                 "which one contains |z| = 1?")


EX_FS = 1000.0
EX_PASS, EX_STOP = 100.0, 150.0


def _as_filter(answer):
    """A FilterDesign, a (b, a) pair or an (n, 6) sos array -> (kind, data)."""
    if isinstance(answer, dfl.FilterDesign):
        return answer
    if isinstance(answer, tuple) and len(answer) == 2:
        b, a = (np.atleast_1d(np.asarray(v, dtype=float)) for v in answer)
        return dfl.FilterDesign("answer", "lowpass", len(a) - 1, (), EX_FS, b, a, None, np.roots(b), np.roots(a), b[0])
    sos = np.asarray(answer, dtype=float)
    if sos.ndim == 2 and sos.shape[1] == 6:
        z, p, k = scipy.signal.sos2zpk(sos)
        b, a = scipy.signal.sos2tf(sos)
        return dfl.FilterDesign("answer", "lowpass", 2 * len(sos), (), EX_FS, b, a, sos, z, p, float(k))
    raise ValueError("expected a FilterDesign, a (b, a) pair or an (n, 6) sos array")


def _filter_spec(answer) -> Feedback:
    design = _as_filter(answer)
    if design.fs != EX_FS:
        return wrong(f"the design is for fs = {design.fs:g} Hz; the task is fs = {EX_FS:g} Hz")

    def stable(d):
        r = float(np.max(np.abs(d.p))) if d.p.size else 0.0
        return r < 1, f"max pole radius {r:.4f}"

    def passband(d):
        m = np.abs(dfl._H(d, np.linspace(0, EX_PASS, 2000)))
        lo, hi = 20 * np.log10(m.min()), 20 * np.log10(m.max())
        return lo >= -1 - 1e-9 and hi <= 1 + 1e-9, f"pass-band gain {lo:.2f} .. {hi:.2f} dB (0-{EX_PASS:g} Hz)"

    def stopband(d):
        m = np.abs(dfl._H(d, np.linspace(EX_STOP, EX_FS / 2, 4000)))
        att = -20 * np.log10(m.max())
        return att >= 40 - 1e-9, f"stop-band attenuation {att:.1f} dB ({EX_STOP:g}-{EX_FS / 2:g} Hz)"

    return spec_feedback(design, (("stability", stable), ("the pass band", passband), ("the stop band", stopband)))


def _filter_solution():
    N, wn = dfl.iir_order_for_spec("butter", EX_PASS, EX_STOP, 1.0, 40.0, EX_FS)
    return dfl.iir_design("butter", N, wn, EX_FS)


def _zoh_check(answer) -> Feedback:
    expected = float(20 * np.log10(abs(sg.zoh_response(3000.0, 8000.0))))
    return scalar_feedback(answer, expected, rtol=5e-3, what="the gain of the hold at 3 kHz", known=(
        (0.0, "0 dB would be the ideal reconstruction filter; the hold's gain is |sinc(f/fs)| relative to DC"),
        (-expected, "the hold attenuates: its gain |sinc(f/fs)| < 1 is a negative number of dB"),
        (float(20 * np.log10(abs(sg.zoh_response(4000.0, 8000.0)))), "-3.92 dB is the gain at fs/2 = 4 kHz; "
                                                                        "evaluate |sinc(f/fs)| at f = 3 kHz"),
        (float(np.sinc(3 / 8)), "0.784 is the gain as a ratio |sinc(3/8)|; give it in dB: 20 log10(...)")))


def _exercise_statement_filter():
    return (f"Design a **stable** digital low-pass filter for fs = {EX_FS:g} Hz whose gain stays within ±1 dB of 0 dB "
            f"for 0–{EX_PASS:g} Hz and is at least 40 dB down from {EX_STOP:g} Hz to {EX_FS / 2:g} Hz. "
            "Answer with a `FilterDesign` from `helpers.digital_filters` (e.g. `iir_design`, `fir_pm_design`), "
            "a pair `(b, a)`, or an array of second-order sections.")


EXERCISES = (
    Exercise(id="3.1", title="where does the tone appear?",
             statement="A 130 Hz cosine is sampled at fs = 200 Hz. At what frequency (Hz, in [0, fs/2]) does it "
                       "appear in the samples? Answer with a number.",
             checker=_alias_check, solution=lambda: sg.alias_frequency(130.0, 200.0),
             expects="a frequency in Hz (a number)",
             wrong=((130.0, "above the Nyquist"), (330.0, "images"), (-70.0, "flips the phase")),
             worked="solution = sg.alias_frequency(130.0, 200.0)   # |f - fs round(f/fs)| = |130 - 200|"),
    Exercise(id="3.2", title="fundamental period of a sum",
             statement="What is the fundamental period (in samples) of x(n) = cos(3πn/4) + 2 sin(πn/3)? "
                       "Answer with an integer.",
             checker=_period_check,
             solution=lambda: int(np.lcm(sg.sinusoid_period(3, 8), sg.sinusoid_period(1, 6))),
             expects="an integer number of samples",
             wrong=((8.0 / 3.0, "ERRATA 3-3"), (48, "least common multiple"), (8, "first term only")),
             worked="# 3 pi / 4 = 2 pi (3/8): period 8;  pi / 3 = 2 pi (1/6): period 6;  the sum: lcm(8, 6)\n"
                    "solution = int(np.lcm(sg.sinusoid_period(3, 8), sg.sinusoid_period(1, 6)))"),
    Exercise(id="3.3", title="the stable ROC",
             statement="X(z) = 1 / ((1 − 0.5 z⁻¹)(1 + 2 z⁻¹)). Which region of convergence r_in < |z| < r_out gives "
                       "an absolutely summable (stable) sequence? Answer with the pair (r_in, r_out); use np.inf "
                       "for an unbounded ROC.",
             checker=_roc_check, solution=lambda: (0.5, 2.0), expects="a pair (r_in, r_out)",
             wrong=(((2.0, np.inf), "causal ROC"), ((0.0, 0.5), "anti-causal")),
             worked="a = np.convolve([1.0, -0.5], [1.0, 2.0])            # poles 0.5 and -2\n"
                    "solution = next((r.r_in, r.r_out) for r in sg.roc_options(a) if r.contains_unit_circle())"),
    Exercise(id="3.4", title="design a low-pass filter to a specification",
             statement=_exercise_statement_filter(), checker=_filter_spec, solution=lambda: _filter_solution().sos,
             expects="a FilterDesign, a (b, a) pair or an (n, 6) sos array",
             wrong=((dfl.iir_design("butter", 12, EX_PASS, EX_FS), "the pass band is not met: pass-band gain -3.01"),
                    (dfl.iir_design("butter", 12, 105.38763656811085, EX_FS, prewarp_edges=False),
                     "the pass band is not met: pass-band gain -2.14"),
                    (dfl.iir_design("cheby1", 5, EX_PASS, EX_FS, rp=1.0), "the stop band is not met")),
             worked="order, wn = dfl.iir_order_for_spec('butter', 100.0, 150.0, 1.0, 40.0, 1000.0)   # pre-warped\n"
                    "solution = dfl.iir_design('butter', order, wn, 1000.0).sos"),
    Exercise(id="3.5", title="the droop of a zero-order hold",
             statement="A DAC holds each sample for one period T = 1/fs, fs = 8 kHz (a zero-order hold). By how "
                       "many dB does the hold attenuate a 3 kHz tone relative to DC? Answer with a number in dB "
                       "(negative for an attenuation).",
             checker=_zoh_check, solution=lambda: float(20 * np.log10(abs(sg.zoh_response(3000.0, 8000.0)))),
             expects="a gain in dB (a number)",
             wrong=((0.0, "ideal reconstruction filter"), (-3.92, "gain at fs/2"), (2.11, "negative number of dB")),
             worked="solution = 20 * np.log10(abs(sg.zoh_response(3000.0, 8000.0)))   # |sinc(f/fs)| in dB"),
)
