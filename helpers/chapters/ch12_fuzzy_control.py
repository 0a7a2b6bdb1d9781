"""Presentation of chapter 12 (``notebooks/12_fuzzy_control.ipynb``): the figures of 12.1 and 12.5.1,
the membership-function widget, the fuzzy-PD and Takagi-Sugeno figures and the exercises. The
algorithms are in :mod:`helpers.fuzzy_sets`, :mod:`helpers.fuzzy_inference` and
:mod:`helpers.fuzzy_control`."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from . import side_by_side  # noqa: F401  (the notebook prints its checks with ch.side_by_side)
from ..exercises import Exercise, matrix_feedback, scalar_feedback
from ..fuzzy_control import (AMP_MFS, AMP_RANGE, FREQ_MFS, FREQ_RANGE, SEED_CASES, VIBRATION_RULES, detect_vibration_scratch,
                             measured_torque, scratch_surface, simulate_loop,
                             target_function, ts_fit, ts_predict, ts_weights,
                             vibration_fis)
from ..fuzzy_inference import DEFUZZ_METHODS, MamdaniFIS, gensurf, rule_to_text
from ..fuzzy_sets import MF_FUNCTIONS, complement, compose
from ..plotting import fast_axes, fixed_figure, new_figure
from ..widgets import Choice, FloatControl, Refused, ViewResult, Widget


_MF_EXAMPLES = (("trimf", (2, 4, 6)), ("trapmf", (1, 3, 5, 8)), ("gaussmf", (1.0, 5.0)),
                ("gbellmf", (2, 4, 6)), ("sigmf", (2, 4)), ("smf", (1, 8)), ("zmf", (1, 8)),
                ("pimf", (1, 4, 5, 9)), ("gauss2mf", (1, 3, 2, 6)), ("dsigmf", (5, 2, 5, 7)))


def mf_gallery_figure():
    """Fig. 12.2: every MATLAB membership function of :mod:`helpers.fuzzy_sets` on ``[0, 10]``."""
    x = np.linspace(0, 10, 501)
    fig, axes = new_figure(2, 5, figsize=(11.0, 5.6), sharey=True)
    for ax, (name, p) in zip(axes.ravel(), _MF_EXAMPLES):
        ax.plot(x, MF_FUNCTIONS[name][0](x, p), lw=2)
        ax.set_title(f"{name} {list(p)}", fontsize=10)
        ax.set_ylim(-0.05, 1.08)
        ax.grid(alpha=0.3)
        ax.set_xlabel("x")
    for ax in axes[:, 0]:
        ax.set_ylabel("membership $\\mu(x)$")
    fig.suptitle("Fig. 12.2 - commonly used membership functions (MATLAB parameter order)")
    return fig


def _plot_terms(ax, x, var, title, xlabel, *, grid=True, legend=True):
    for mf in var.mfs:
        y = mf(x)
        line, = ax.plot(x, y, lw=2, label=mf.name)
        if not legend:   # direct label above the curve's peak (cheaper to draw than a legend)
            k = int(np.argmax(y))
            ax.text(float(np.clip(x[k], x[0] + 0.06 * (x[-1] - x[0]), x[-1] - 0.06 * (x[-1] - x[0]))),
                    1.06, mf.name, color=line.get_color(), ha="center", va="bottom", fontsize=10)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("membership")
    ax.set_title(title)
    ax.set_ylim(-0.05, 1.08 if legend else 1.22)
    if grid:
        ax.grid(alpha=0.3)
    if legend:
        ax.legend(loc="center right")


def vibration_mf_figure(fis: MamdaniFIS | None = None):
    """Figs. 12.4-12.6: membership functions of frequency, amplitude and likelihood."""
    fis = vibration_fis() if fis is None else fis
    fig, axes = new_figure(1, 3, figsize=(11.0, 3.8))
    specs = (("Fig. 12.4 frequency", "oscillation frequency (Hz)"),
             ("Fig. 12.5 amplitude", "oscillation amplitude (torque units)"),
             ("Fig. 12.6 vibration likelihood", "likelihood (-)"))
    for ax, var, (title, xlabel) in zip(axes, fis.inputs + fis.outputs, specs):
        _plot_terms(ax, np.linspace(*var.range, 1001), var, title, xlabel)
    # four overlapping output sets: legend above the curves
    axes[2].set_ylim(-0.05, 1.45)
    axes[2].set_yticks([0, 0.25, 0.5, 0.75, 1.0])
    axes[2].legend(loc="upper center", ncol=2)
    return fig


def signal_figure(t, x, f, P1, peak):
    """Figs. 12.7 and 12.8: the measured torque and its single-sided amplitude spectrum."""
    fig, (a1, a2) = new_figure(1, 2, figsize=(11.0, 3.8))
    a1.plot(t, x, "b-", lw=0.8)
    a1.set_xlabel("time (s)")
    a1.set_ylabel("torque")
    a1.set_title("Fig. 12.7 measured torque")
    a1.grid(alpha=0.3)
    a2.plot(f, P1, lw=1.2)
    a2.plot([peak[0]], [peak[1]], "ro", label=f"peak: {peak[0]:.3f} Hz, |P1| = {peak[1]:.2f}")
    a2.set_xlabel("frequency $f$ (Hz)")
    a2.set_ylabel("$|P_1(f)|$")
    a2.set_title("Fig. 12.8 single-sided amplitude spectrum")
    a2.legend(loc="upper right")
    a2.grid(alpha=0.3)
    return fig


def surface_figure(surfaces: dict, *, point=None):
    """Figs. 12.9 / 12.10: likelihood surfaces as filled contour maps (one panel per entry)."""
    n = len(surfaces)
    ncols = min(n, 2)                        # at most two panels a row: <= 10 in wide, text >= 10 pt on a projector
    nrows = -(-n // ncols)
    fig, axes = new_figure(nrows, ncols, figsize=(5.0 * ncols, 4.0 * nrows), squeeze=False)
    axes = axes.ravel()
    for ax in axes[n:]:
        ax.set_visible(False)
    axes = axes[:n]
    levels = np.linspace(0, 1, 21)
    cs = None
    for ax, (title, (F, A, Z)) in zip(axes, surfaces.items()):
        cs = ax.contourf(F, A, Z, levels=levels, cmap="viridis")
        ax.set_xlabel("oscillation frequency (Hz)")
        ax.set_ylabel("oscillation amplitude")
        ax.set_title(title.replace(": ", ":\n", 1) if len(title) > 40 else title)
        if point is not None:
            ax.plot([point[0]], [point[1]], "r*", ms=14, mec="w")
    fig.colorbar(cs, ax=list(axes), label="vibration likelihood")
    return fig


def output_set_figure(y, agg, value, method, ax=None, fig=None, *, decorate=True):
    """The aggregated output set with the defuzzified value marked (red line); draws into ``ax`` when
    given, and returns the figure either way."""
    if ax is None:
        fig, ax = new_figure(figsize=(6.0, 3.6))
    ax.fill_between(y, agg, alpha=0.4, label="aggregated set")
    ax.plot(y, agg, lw=1.5)
    ax.axvline(value, color="r", lw=2, label=f"{method} = {value:.3f}")
    ax.set_xlabel("vibration likelihood (-)")
    ax.set_ylabel("membership")
    ax.set_ylim(0, 1.05)
    ax.set_title(f"aggregated output set; red line: {method} = {value:.3f}")
    if decorate:
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left")
    return ax.figure


#: Slider name -> (term, index in the parameter vector); the fixed corners are kept.
_FREQ_SLIDERS = {"low_c": ("low", 2), "low_d": ("low", 3),
                 "fine_a": ("fine", 0), "fine_b": ("fine", 1), "fine_c": ("fine", 2),
                 "fine_d": ("fine", 3), "high_a": ("high", 0), "high_b": ("high", 1)}


_AMP_SLIDERS = {"amp_low_a": ("low", 0), "amp_low_b": ("low", 1), "amp_low_c": ("low", 2),
                "amp_fine_a": ("fine", 0), "amp_fine_b": ("fine", 1), "amp_fine_c": ("fine", 2)}


WIDGET_GRID = 31


def _widget_params(kw):
    freq = {k: list(v[1]) for k, v in FREQ_MFS.items()}
    amp = {k: list(v[1]) for k, v in AMP_MFS.items()}
    for name, (term, i) in _FREQ_SLIDERS.items():
        freq[term][i] = float(kw[name])
    for name, (term, i) in _AMP_SLIDERS.items():
        amp[term][i] = float(kw[name])
    return freq, amp


@dataclass(frozen=True)
class VibrationData:
    """The vibration FIS at one operating point: likelihood, fuzzified grades, the rules' firing
    strengths and implied (clipped) output sets, the aggregated output set, the likelihood surface
    and its cut along the frequency at this amplitude."""

    fis: MamdaniFIS
    method: str
    point: tuple
    likelihood: float
    grades: tuple
    y: np.ndarray
    aggregate: np.ndarray
    surface: tuple
    fired: bool
    strengths: np.ndarray      #: (n_rules,) firing strengths
    sets: np.ndarray           #: (n_rules, P) each rule's clipped output set
    cut: tuple                 #: (frequencies, likelihoods) at this amplitude


_SHORT = {"torque_frequency": "f", "torque_amplitude": "amp", "vibration_likelihood": ""}   # "A" names a fuzzy set in 12.1


def rule_label(fis: MamdaniFIS, k: int) -> str:
    """A short label of rule ``k`` for a chart: ``"r1: f fine & amp fine -> very likely"``."""
    text = rule_to_text(fis.rules[k], fis.inputs, fis.outputs)
    head, _, tail = text.partition(" then ")
    for long, short in _SHORT.items():
        head = head.replace(f"{long} is ", f"{short} " if short else "")
        tail = tail.replace(f"{long} is ", "")
    head = head.removeprefix("if ").replace(" and ", " & ").replace(" or ", " | ")
    return f"r{k + 1}: {head} -> {tail.replace('_', ' ')}"


_TERM_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def vibration_figure(d: VibrationData):
    """Six panels. Top: frequency and amplitude sets with the operating point, the rules' firing
    strengths. Bottom: each rule's clipped output set under the aggregate (filled) with the
    defuzzified value, the likelihood surface, and its cut along the frequency at this amplitude."""
    fig, axes = fixed_figure(2, 3, figsize=(11.0, 7.6), left=0.065, right=0.975, bottom=0.075, top=0.955,
                             hspace=0.42, wspace=0.45)
    # no grids and direct labels instead of legends on the input sets: each legend costs ~20-40 ms per redraw
    _plot_terms(axes[0, 0], np.linspace(*FREQ_RANGE, 501), d.fis.inputs[0], "frequency sets (trapmf)",
                "oscillation frequency (Hz)", grid=False, legend=False)
    axes[0, 0].axvline(d.point[0], color="k", ls="--", lw=1)
    _plot_terms(axes[0, 1], np.linspace(*AMP_RANGE, 501), d.fis.inputs[1], "amplitude sets (gbellmf)",
                "oscillation amplitude (torque units)", grid=False, legend=False)
    axes[0, 1].axvline(d.point[1], color="k", ls="--", lw=1)
    # firing strengths, coloured by the consequent's output set
    ax = axes[0, 2]
    n = len(d.strengths)
    term = [d.fis.rules[r].consequents[0][1] for r in range(n)]
    rows = np.arange(n)[::-1]
    ax.barh(rows - 0.2, d.strengths, color=[_TERM_COLORS[t % len(_TERM_COLORS)] for t in term], height=0.32)
    for yk, r in zip(rows, range(n)):       # the label above its bar, the value at its right
        ax.text(0.01, yk + 0.2, rule_label(d.fis, r), va="center", ha="left", fontsize=10)
        ax.text(1.03, yk - 0.2, f"{d.strengths[r]:.2f}", va="center", ha="left", fontsize=10)
    ax.set_yticks([])
    ax.set_ylim(-0.6, n - 0.4)
    ax.set_xlim(0, 1.22)
    ax.set_xticks([0, 0.5, 1])
    ax.set_xlabel("firing strength (-)")
    ax.set_title("rule firing strengths")
    # clipped sets under the aggregate
    ax = axes[1, 0]
    ax.fill_between(d.y, d.aggregate, color="0.82", label="aggregate (max)")
    for r in range(n):
        if d.strengths[r] > 1e-3:
            ax.plot(d.y, d.sets[r], color=_TERM_COLORS[term[r] % len(_TERM_COLORS)], lw=1.6,
                    ls=("-", "--", ":", "-.")[r % 4])
    ax.axvline(d.likelihood, color="k", lw=2)
    ax.set_xlabel("vibration likelihood (-)")
    ax.set_ylabel("membership (-)")
    ax.set_ylim(0, 1.05)
    ax.set_title(f"clipped rule outputs; {d.method} = {d.likelihood:.3f}")
    # surface
    ax = axes[1, 1]
    F, A, Z = d.surface
    cs = ax.contourf(F, A, Z, levels=np.linspace(0, 1, 11), cmap="viridis")
    ax.plot([d.point[0]], [d.point[1]], "r*", ms=14, mec="w")
    ax.axhline(d.point[1], color="w", ls="--", lw=1)
    ax.set_xlabel("oscillation frequency (Hz)")
    ax.set_ylabel("oscillation amplitude")
    ax.set_title(f"likelihood (colour), {WIDGET_GRID}x{WIDGET_GRID}")
    fig.colorbar(cs, ax=ax, fraction=0.06, pad=0.02, ticks=[0, 0.5, 1])   # the title names the colour
    # cut at this amplitude
    ax = axes[1, 2]
    ax.plot(d.cut[0], d.cut[1], color="tab:purple", lw=2)
    ax.plot([d.point[0]], [d.likelihood], "r*", ms=14)
    ax.set_xlabel("oscillation frequency (Hz)")
    ax.set_ylabel("likelihood (-)")
    ax.set_ylim(0, 1.05)
    ax.set_title(f"cut at amplitude {d.point[1]:.2f} (white line)")
    for ax in (axes[0, 0], axes[0, 1], axes[1, 0], axes[1, 2]):
        ax.set_yticks([0, 0.5, 1])
    fast_axes(axes)
    return fig


_D = {name: FREQ_MFS[term][1][i] for name, (term, i) in _FREQ_SLIDERS.items()}
_D.update({name: AMP_MFS[term][1][i] for name, (term, i) in _AMP_SLIDERS.items()})


def vibration_view(method: str = "centroid", frequency: float = 0.2, amplitude: float = 5.0,
                   low_c: float = _D["low_c"], low_d: float = _D["low_d"], fine_a: float = _D["fine_a"],
                   fine_b: float = _D["fine_b"], fine_c: float = _D["fine_c"], fine_d: float = _D["fine_d"],
                   high_a: float = _D["high_a"], high_b: float = _D["high_b"], amp_low_a: float = _D["amp_low_a"],
                   amp_low_b: float = _D["amp_low_b"], amp_low_c: float = _D["amp_low_c"],
                   amp_fine_a: float = _D["amp_fine_a"], amp_fine_b: float = _D["amp_fine_b"],
                   amp_fine_c: float = _D["amp_fine_c"]) -> ViewResult:
    """The vibration FIS with the given membership-function corners (defaults: the seed's), at the
    operating point (frequency, amplitude): membership functions, aggregated output, likelihood
    surface. An invalid ordering of corners is refused (:class:`~helpers.widgets.Refused`)."""
    kw = dict(locals())
    if method not in DEFUZZ_METHODS:
        raise ValueError(f"method: must be one of {DEFUZZ_METHODS}, got {method!r}")
    freq, amp = _widget_params(kw)
    try:
        fis = vibration_fis(freq, amp, defuzz_method=method)
    except ValueError as exc:
        raise Refused(str(exc)) from None
    point = (float(frequency), float(amplitude))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        value = fis.evalfis(point)
        y, W, sets = fis.implied_sets(point)
        F, A, Z = gensurf(fis, WIDGET_GRID)
        freqs = np.linspace(*FREQ_RANGE, 101)
        cut = fis.evalfis(np.column_stack([freqs, np.full(freqs.size, point[1])]))
    fired = not any("No rules fired" in str(w.message) and "points" not in str(w.message) for w in caught)
    grades = tuple(float(v) for v in fis.inputs[0].fuzzify(np.array(point[0]))) + \
        tuple(float(v) for v in fis.inputs[1].fuzzify(np.array(point[1])))
    data = VibrationData(fis, method, point, float(value), grades, y, fis.aggregate(point)[1], (F, A, Z), fired,
                         W, sets, (freqs, cut))
    g = [f"{v:.2f}" for v in grades]
    readout = (f"f={point[0]:.3f} Hz, amp={point[1]:.2f}, {method}: likelihood = {value:.3f} "
               f"(freq [low fine high] = [{' '.join(g[:3])}], amp [low fine] = "
               f"[{' '.join(g[3:])}]){'' if fired else '; no rule fired -> mid-range'}")
    return ViewResult(readout, vibration_figure(data), data)


def _vibration_controls():
    controls = {"method": Choice("defuzz method", DEFUZZ_METHODS),
                "frequency": FloatControl("frequency (Hz)", 0.0, 0.5, 0.005),
                "amplitude": FloatControl("amplitude", 0.0, 10.0, 0.05)}
    for name in _FREQ_SLIDERS:
        controls[name] = FloatControl(f"freq {name}", 0.0, 0.5, 0.005)
    for name, (term, i) in _AMP_SLIDERS.items():
        if i == 2:
            controls[name] = FloatControl(f"amp {term} c", -5.0, 15.0, 0.1)
        else:
            controls[name] = FloatControl(f"amp {term} {'ab'[i]}", 0.1, 20.0, 0.1)
    return controls


VIBRATION = Widget(
    view=vibration_view,
    controls=_vibration_controls(),
    data_type=VibrationData,
    title="membership functions of the vibration detector",
    try_this="At 0.2 Hz, amplitude 5, rules 1 and 7 fire at 0.99: the aggregate is the union of the 'very likely' and "
             "'likely' sets (centroid 0.721); move the frequency to 0.12 Hz: rule 1 drops to 0.70, so its 'very likely' set is "
             "clipped at 0.70, rule 5 fires at 0.30, and the likelihood falls to 0.697.",
    moves=({"frequency": 0.12}, {"method": "mom", "frequency": 0.05}, {"fine_b": 0.3, "fine_a": 0.35},
           {"amplitude": 9.0, "amp_fine_b": 5.0, "method": "bisector"}),
)

WIDGETS = (VIBRATION,)


def pd_comparison_figure(results: dict):
    """Step responses and control signals of the compared controllers."""
    fig, (a1, a2) = new_figure(1, 2, figsize=(11.0, 4.2))
    styles = ("-", "--", "-.", ":")
    for k, (name, (t, y, u)) in enumerate(results.items()):
        a1.plot(t, y, lw=2, ls=styles[k % 4], label=name)
        a2.plot(t, u, lw=2, ls=styles[k % 4], label=name)
    a1.axhline(1.0, color="k", ls=":", lw=1)
    a1.set_xlabel("time (s)")
    a1.set_ylabel("position y (rad)")
    a1.set_title("step response, plant 1/(s(s+1))")
    a1.set_ylim(0, 1.6)
    a2.set_xlabel("time (s)")
    a2.set_ylabel("control u (V)")
    a2.set_title("control signal")
    a2.set_ylim(-0.45, 1.95)
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=10)
    return fig


# --- figures of the notebook ---------------------------------------------------------------------

def age_figure(A, B, age: float = 27.0):
    """Fig. 12.1 reconstructed: the fuzzy sets 'young adult' and 'middle-aged adult' and one age."""
    fig, ax = new_figure(figsize=(8.0, 3.8))
    ax.plot(A.x, A.mu, lw=2, label="A: young adult")
    ax.plot(B.x, B.mu, lw=2, label="B: middle-aged adult")
    ax.axhline(0.5, color="k", ls=":", lw=1)
    ax.axvline(age, color="gray", ls="--", lw=1)
    mu_a, mu_b = float(np.interp(age, A.x, A.mu)), float(np.interp(age, B.x, B.mu))
    ax.plot([age, age], [mu_a, mu_b], "ko")
    ax.set_xlabel("age (years)")
    ax.set_ylabel("membership $\\mu$")
    ax.set_xlim(0, 80)
    ax.set_title(f"Fig. 12.1 (reconstructed): {age:g} years -> mu_A = {mu_a:.1f}, mu_B = {mu_b:.1f}")
    ax.legend()
    ax.grid(alpha=0.3)
    return fig


def complement_figure(lams=(-0.8, -0.5, 0.0, 2.0, 10.0), ws=(0.5, 1.0, 2.0, 5.0)):
    """The Sugeno and Yager complements for several parameters, against N(a) = a."""
    a = np.linspace(0, 1, 201)
    fig, axes = new_figure(1, 2, figsize=(11.0, 4.8))
    for lam in lams:
        axes[0].plot(a, complement(a, "sugeno", lam), lw=2, label=f"lambda = {lam:g}")
    for w in ws:
        axes[1].plot(a, complement(a, "yager", w), lw=2, label=f"w = {w:g}")
    for ax, t in zip(axes, ("Sugeno complement $N_s$", "Yager complement $N_w$")):
        ax.plot(a, a, "k:", lw=1, label="N(a) = a")
        ax.set_xlabel("grade a")
        ax.set_ylabel("N(a)")
        ax.set_title(t)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=3, fontsize=10)   # below the axes, off the curves
        ax.grid(alpha=0.3)
    return fig


def defuzzification_figure(fis, point, methods=("bisector", "mom")):
    """The aggregated output set at ``point`` with the centroid and other defuzzified values."""
    y, agg = fis.aggregate(point)
    fig, ax = new_figure(figsize=(8.0, 3.6))
    output_set_figure(y, agg, fis.evalfis(point), "centroid", ax=ax)
    for m, c in zip(methods, ("tab:green", "tab:purple")):
        ax.axvline(fis.evalfis(point, method=m), color=c, ls="--", lw=2, label=f"{m} = {fis.evalfis(point, method=m):.3f}")
    ax.legend(loc="upper left")
    return fig


def pd_cut(pd, Ke: float, Ku: float, e_max: float = 1.0, num: int = 201):
    """The fuzzy PD along ``de = 0``: error ``e`` (rad) in ``[-e_max, e_max]``, the control
    ``u = Ku FIS(clip(Ke e), 0)`` (V) and its local slope ``du/de`` (V/rad, central differences)."""
    e = np.linspace(-e_max, e_max, num)
    z = np.clip(Ke * e, -1.0, 1.0)
    u = Ku * pd.evalfis(np.column_stack([z, np.zeros(num)]))
    return e, u, np.gradient(u, e)


def pd_surface_figure(pd, Kp_lin, Ke, Ku, n_grid: int = 41):
    """The fuzzy PD control surface; the control along de = 0 against the error (with the clipping
    of the scaled input), and its local gain du/de against the linear PD's."""
    E, DE, U = gensurf(pd, n_grid)
    e, u, slope = pd_cut(pd, Ke, Ku)
    fig, axes = new_figure(1, 3, figsize=(11.0, 4.3))
    cs = axes[0].contourf(E, DE, U, levels=21, cmap="coolwarm")
    fig.colorbar(cs, ax=axes[0], label="u / Ku (-)")
    axes[0].set_xlabel("scaled error Ke e (-)")
    axes[0].set_ylabel("scaled rate Kd de (-)")
    axes[0].set_title("fuzzy PD surface (gensurf)")
    clip = 1.0 / Ke
    for ax in axes[1:]:
        ax.axvspan(-e[-1], -clip, color="0.9")
        ax.axvspan(clip, e[-1], color="0.9")
        ax.set_xlabel("error e (rad), de = 0")
        ax.grid(alpha=0.3)
    axes[1].plot(e, u, lw=2, label="fuzzy PD")
    axes[1].plot(e, np.clip(Kp_lin * e, -1, 1), "--", lw=2, label="linear PD, |u| <= 1")
    axes[1].set_ylabel("control u (V)")
    axes[1].set_title(f"grey: |Ke e| > 1 is clipped,\nu = {Ku * 0.5:.2g} V")
    axes[1].set_ylim(-1.5, 1.5)
    axes[1].legend(loc="upper left", fontsize=10)
    axes[2].plot(e, slope, lw=2, label="fuzzy PD: du/de")
    axes[2].axhline(Kp_lin, color="tab:orange", ls="--", lw=2, label=f"linear PD: $k_p$ = {Kp_lin:.2f}")
    axes[2].set_ylabel("local gain du/de (V/rad)")
    axes[2].set_title("the gain dips,\nthen clipping sets it to 0")
    axes[2].set_ylim(0, 1.45 * Kp_lin)
    axes[2].legend(loc="upper center", fontsize=10, ncol=1)
    return fig


def ts_figure(x_tr, y_tr, x_te, centers, sigmas, p, q):
    """The Takagi-Sugeno fit (local lines blended) and its normalized rule weights."""
    fig, axes = new_figure(1, 2, figsize=(11.0, 3.8))
    axes[0].plot(x_tr, y_tr, ".", ms=4, alpha=0.5, label="noisy data")
    axes[0].plot(x_te, target_function(x_te), "k", lw=2, label="sin x + 0.3 x")
    axes[0].plot(x_te, ts_predict(x_te, centers, sigmas, p, q), "r--", lw=2, label=f"TS model ({len(centers)} rules)")
    for c_, p_, q_ in zip(centers, p, q):
        xs = np.linspace(c_ - 0.6, c_ + 0.6, 5)
        axes[0].plot(xs, p_ * xs + q_, color="tab:green", lw=1.5)
    axes[0].set_xlabel("x")
    axes[0].set_ylabel("y")
    axes[0].set_title("TS model: local lines (green) blended")
    axes[0].legend()
    axes[0].grid(alpha=0.3)
    axes[1].plot(x_te, ts_weights(x_te, centers, sigmas), lw=2)
    axes[1].set_xlabel("x")
    axes[1].set_ylabel("normalized weight")
    axes[1].set_title("rule weights (premises)")
    axes[1].grid(alpha=0.3)
    return fig


def autotune_figure(tuned, x_tr, y_tr, x_te, c0, s0):
    """Training RMSE per iteration, and the TS model before and after tuning its premises."""
    fig, axes = new_figure(1, 2, figsize=(11.0, 3.8))
    axes[0].semilogy(tuned.history, "o-", lw=2)
    axes[0].axhline(0.05, color="k", ls=":", label="noise std")
    axes[0].set_xlabel("iteration")
    axes[0].set_ylabel("training RMSE")
    axes[0].set_title("auto-tuning: error goes down")
    axes[0].legend()
    axes[0].grid(alpha=0.3, which="both")
    p0, q0 = ts_fit(x_tr, y_tr, c0, s0)
    axes[1].plot(x_te, target_function(x_te), "k", lw=2, label="target")
    axes[1].plot(x_te, ts_predict(x_te, c0, s0, p0, q0), "--", lw=2, label="initial premises")
    axes[1].plot(x_te, ts_predict(x_te, tuned.centers, tuned.sigmas, tuned.p, tuned.q), lw=2, label="tuned premises")
    axes[1].set_xlabel("x")
    axes[1].set_ylabel("y")
    axes[1].set_title(f"{len(c0)}-rule TS model before and after tuning")
    axes[1].legend()
    axes[1].grid(alpha=0.3)
    return fig


# --- exercises -----------------------------------------------------------------------------------

_EX_P = np.array([[0.3, 0.8], [1.0, 0.4]])
_EX_Q = np.array([[0.6, 0.2, 0.9], [0.5, 1.0, 0.1]])


def _scratch_centroid_solution():
    x = measured_torque(5.0, 0.2, 2.0, seed=0)[1]
    return detect_vibration_scratch(x, method="centroid").likelihood


def _scratch_mom():
    x = measured_torque(5.0, 0.2, 2.0, seed=0)[1]
    return detect_vibration_scratch(x).likelihood


EXERCISES = (
    Exercise(
        id="12.1", title="grades in two fuzzy sets",
        statement="With 'young adult' A = trapmf(x, [15, 20, 25, 35]) and 'middle-aged adult' "
                  "B = trapmf(x, [24, 34, 50, 65]) (the sets of Fig. 12.1), give [μ_A(30), μ_B(30)].",
        checker=lambda a: matrix_feedback(
            a, [0.5, 0.6], rtol=1e-6, what="[mu_A(30), mu_B(30)]",
            known=[([0.5, 0.5], "mu_B(30) is not mu_A(30): each set has its own grade; the seed's age example "
                                "mixes them up (see ERRATA 12-1)"),
                   ([0.6, 0.5], "the two grades are swapped: A is 'young adult', B 'middle-aged adult'")]),
        solution=lambda: [0.5, 0.6], expects="two grades [mu_A, mu_B]",
        wrong=(([0.5, 0.5], "ERRATA 12-1"), ([0.6, 0.5], "swapped"), ([1.2, 0.6], "not right")),
        worked="solution = [float(fs.trapmf(30.0, [15, 20, 25, 35])), float(fs.trapmf(30.0, [24, 34, 50, 65]))]\n"
               "print(solution)"),
    Exercise(
        id="12.2", title="the seed's first quoted likelihood",
        statement="Run the seed's from-scratch program on the first test signal (amplitude 5 at 0.2 Hz, offset 2; "
                  "`fz.measured_torque(5.0, 0.2, 2.0, seed=0)`), with the defuzzification method that reproduces "
                  "the seed's quoted 0.84. Give the likelihood.",
        checker=lambda a: scalar_feedback(
            a, _scratch_centroid_solution(), rtol=2e-3, what="the likelihood",
            known=[(_scratch_mom(), "that is the 'mom' the program prints; the quoted 0.84 comes from centroid "
                                    "defuzzification (see ERRATA 12-7)")]),
        solution=_scratch_centroid_solution, expects="a likelihood in [0, 1]",
        wrong=((0.91, "ERRATA 12-7"), (0.5, "not right")),
        worked="x_ = fz.measured_torque(5.0, 0.2, 2.0, seed=0)[1]\n"
               "for m in ('mom', 'centroid'):\n"
               "    print(m, round(fz.detect_vibration_scratch(x_, method=m).likelihood, 3))\n"
               "solution = fz.detect_vibration_scratch(x_, method='centroid').likelihood"),
    Exercise(
        id="12.3", title="sup-min composition",
        statement="P = [[0.3, 0.8], [1.0, 0.4]] on X × Y and Q = [[0.6, 0.2, 0.9], [0.5, 1.0, 0.1]] on Y × Z. "
                  "Give the sup-min composition P ∘ Q on X × Z.",
        checker=lambda a: matrix_feedback(
            a, compose(_EX_P, _EX_Q), rtol=1e-9, what="P o Q",
            known=[(compose(_EX_P, _EX_Q, "max-prod"), "that is the max-product composition; sup-min takes "
                                                       "max_y min(P(x, y), Q(y, z))"),
                   (np.minimum(_EX_P[:, :, None], _EX_Q[None]).min(axis=1), "that is min-min: the composition "
                                                                            "maximises over the middle set Y")]),
        solution=lambda: compose(_EX_P, _EX_Q), expects="a 2 x 3 matrix of grades",
        wrong=((compose(_EX_P, _EX_Q, "max-prod"), "max-product"), (_EX_P @ _EX_Q, "not right"),
               (compose(_EX_P, _EX_Q).T, "transposed")),
        worked="P_ = np.array([[0.3, 0.8], [1.0, 0.4]]); Q_ = np.array([[0.6, 0.2, 0.9], [0.5, 1.0, 0.1]])\n"
               "solution = np.max(np.minimum(P_[:, :, None], Q_[None, :, :]), axis=1)    # max over y of min\n"
               "print(solution.tolist(), bool(np.array_equal(solution, fs.compose(P_, Q_))))"),
    Exercise(
        id="12.4", title="the Sugeno complement",
        statement="Give the Sugeno complement $N_s(a) = (1 - a)/(1 + \\lambda a)$ of the grades a = [0.2, 0.5, 0.9] "
                  "with λ = 2.",
        checker=lambda a: matrix_feedback(
            a, complement(np.array([0.2, 0.5, 0.9]), "sugeno", 2.0), rtol=1e-6, what="N_s(a)",
            known=[([0.8, 0.5, 0.1], "that is the standard complement 1 - a (lambda = 0)")]),
        solution=lambda: complement(np.array([0.2, 0.5, 0.9]), "sugeno", 2.0), expects="three grades",
        wrong=(([0.8, 0.5, 0.1], "standard complement"), ([0.2, 0.5], "shape")),
        worked="a_ = np.array([0.2, 0.5, 0.9])\n"
               "solution = (1 - a_) / (1 + 2.0 * a_)\n"
               "print(np.round(solution, 4).tolist())"),
)


# --- the numbers behind the text of 12.2.4 and 12.5.1 (issue 23) ---------------------------------

def pd_split_runs(pd, Ke: float, Ku: float, kp: float, kd: float, *, num: int = 2001) -> dict:
    """Two loops between the 0.6 V-limited linear PD and the fuzzy PD, which split its extra damping.

    * ``linear PD, P term clipped at 0.6 V``: ``u = clip(kp e, +-u_edge) + kd de`` -- the clipping acts
      on the error term only (as the fuzzy PD's input clipping does), the rate term is free;
    * ``fuzzy error channel + linear D``: ``u = Ku FIS(clip(Ke e), 0) + kd de`` -- the FIS's error
      channel (its clipping and the dip in its gain) with the linear rate term.

    ``u_edge = Ku FIS(1, 0)`` is the fuzzy PD's output at the edge of the error universe (0.6 V for the
    notebook's scalings).  The error channel is tabulated on ``num`` points of ``[-1, 1]`` in one batch
    and interpolated linearly (the step response moves by < 1e-6 against evaluating the FIS at every
    step, 30x slower).  Returns ``{name: (t, y, u)}`` of :func:`helpers.fuzzy_control.simulate_loop`.
    """
    z = np.linspace(-1.0, 1.0, num)
    table = Ku * pd.evalfis(np.column_stack([z, np.zeros(num)]))
    u_edge = float(table[-1])

    def p_clipped(e, de):
        return float(np.clip(kp * e, -u_edge, u_edge) + kd * de)

    def fuzzy_error(e, de):
        return float(np.interp(np.clip(Ke * e, -1.0, 1.0), z, table) + kd * de)

    return {f"linear PD, P term clipped at {u_edge:.1f} V": simulate_loop(p_clipped),
            "fuzzy error channel + linear D": simulate_loop(fuzzy_error)}


def time_below(t, u, level: float, *, tol: float = 1e-9) -> float:
    """The first time after ``u`` has reached ``level`` at which it is below it again (``nan`` if never)."""
    t, u = np.asarray(t, dtype=float), np.asarray(u, dtype=float)
    reached = np.flatnonzero(u >= level - tol)
    if reached.size == 0:
        return float("nan")
    after = np.flatnonzero(u[reached[0]:] < level - tol)
    return float(t[reached[0] + after[0]]) if after.size else float("nan")


def pd_output_bounds(pd, Ku: float, n_grid: int = 81) -> dict:
    """The largest ``|u| = Ku |FIS(z_e, z_d)|`` over the scaled-input square ``[-1, 1]^2``.

    Returns ``opposite`` (where ``z_e z_d <= 0``: error and its rate of opposite signs), ``all`` (the
    whole square) and ``corner`` (``Ku FIS(1, 1)``).
    """
    g = np.linspace(-1.0, 1.0, n_grid)
    E, D = np.meshgrid(g, g)
    U = np.abs(Ku * pd.evalfis(np.column_stack([E.ravel(), D.ravel()]))).reshape(E.shape)
    return {"opposite": float(U[E * D <= 0].max()), "all": float(U.max()),
            "corner": float(Ku * pd.evalfis([1.0, 1.0]))}


def centroid_sum_and_trapezoid(y, mu) -> tuple[float, float]:
    """MATLAB's sample-sum centroid ``sum mu y / sum mu`` and the centroid of the piecewise-linear
    interpolant (scikit-fuzzy's integration) on an evenly spaced ``y``; equal when ``mu`` is 0 at both ends."""
    y, mu = np.asarray(y, dtype=float), np.asarray(mu, dtype=float)
    h = np.diff(y)
    if y.shape != mu.shape or y.ndim != 1 or y.size < 3 or not np.allclose(h, h[0]):
        raise ValueError("y, mu: need evenly spaced samples y and grades mu of the same length (>= 3)")
    trap = lambda f: float(np.sum((f[1:] + f[:-1]) * h) / 2)
    # integral of (y mu) for piecewise-linear mu: trapezoid of y mu plus the correction -h^2/6 sum(dmu)... exact form:
    num = float(np.sum(h * (y[:-1] * (2 * mu[:-1] + mu[1:]) + y[1:] * (mu[:-1] + 2 * mu[1:])) / 6))
    return float(np.sum(mu * y) / np.sum(mu)), num / trap(mu)


THIRD_CASE = "0.4 Hz, amplitude 2"


def scratch_seed_spread(n_seeds: int = 40, case: str = THIRD_CASE, method: str = "centroid") -> dict:
    """The from-scratch program's likelihood for ``case`` over noise seeds ``0 .. n_seeds-1``, with the
    slip of erratum 12-6 (as printed) and with it fixed: ``{label: array of n_seeds values}``."""
    A1, f1, A2 = SEED_CASES[case]
    xs = [measured_torque(A1, f1, A2, seed=s)[1] for s in range(n_seeds)]
    return {label: np.array([detect_vibration_scratch(x, method=method, fix_slip=fix).likelihood for x in xs])
            for label, fix in (("slip (as printed)", False), ("slip fixed", True))}


def scratch_noise_free() -> dict:
    """The program's likelihood for each seed signal without noise (the seed's third listing has no
    ``normrnd``): ``{case: {(method, slip label): value}}`` for mom / centroid, slip / slip fixed."""
    out = {}
    for case, (A1, f1, A2) in SEED_CASES.items():
        x = measured_torque(A1, f1, A2, noise_std=0.0)[1]
        out[case] = {(m, s): detect_vibration_scratch(x, method=m, fix_slip=(s == "slip fixed")).likelihood
                     for m in ("mom", "centroid") for s in ("slip", "slip fixed")}
    return out


#: The slip ``y(1) = max(y(2), min(low, low))`` of erratum 12-6 as a rule: "very unlikely" also takes
#: the grade of rule 4 (frequency high and amplitude low).
SLIP_RULE = "if torque_frequency is high and torque_amplitude is low then vibration_likelihood is very_unlikely"


def program_fis(*, rule7: bool = False, slip: bool = True, defuzz_method: str = "centroid") -> MamdaniFIS:
    """A FIS whose surface on the program's 0.01 grids is the from-scratch program's (Fig. 12.9).

    Rules 1-6 of the seed, plus :data:`SLIP_RULE` if ``slip`` and rule 7 if ``rule7``.  With max
    aggregation the slip is exactly one more rule; ``rule7=True, slip=False`` is ``vd_fis`` itself.
    One batched ``gensurf`` of this FIS replaces the program's point-by-point loop
    (:func:`program_fis_gap` compares the two).
    """
    rules = list(VIBRATION_RULES[:6]) + ([SLIP_RULE] if slip else []) + ([VIBRATION_RULES[6]] if rule7 else [])
    return vibration_fis(rules=rules, defuzz_method=defuzz_method)


def surface_gap_causes(n_grid: int = 51) -> dict:
    """The largest ``|program - vd_fis|`` on an ``n_grid`` square grid as each difference is removed:
    the program as printed (6 rules, slip), with rule 7 added, and with the slip fixed as well."""
    Z = gensurf(vibration_fis(), n_grid)[2]
    cases = {"6 rules, slip (the program)": dict(rule7=False, slip=True),
             "rule 7 added, slip kept": dict(rule7=True, slip=True),
             "rule 7 added, slip fixed": dict(rule7=True, slip=False)}
    return {name: float(np.max(np.abs(gensurf(program_fis(**kw), n_grid)[2] - Z))) for name, kw in cases.items()}


def program_fis_gap(n_grid: int = 11, methods=("centroid", "mom"), **kw) -> dict:
    """The largest ``|program - program_fis|`` on an ``n_grid`` square grid, per defuzzification method.

    The FIS is evaluated at the grid points rounded to the program's 0.01 lookup grids, as the program
    sees them (``linspace`` can put a point 4e-17 off the grid, e.g. 0.30000000000000004, which is
    enough to flip a tie between two maximizers under ``mom``).  ``kw``: ``rule7``, ``slip``.
    """
    rule7, slip = kw.pop("rule7", False), kw.pop("slip", True)
    if kw:
        raise ValueError(f"kw: unknown options {sorted(kw)}")
    out = {}
    for m in methods:
        F, A, Z = scratch_surface(n_grid, n_grid, method=m, rule7=rule7, fix_slip=not slip)
        X = np.column_stack([np.round(F.ravel(), 2), np.round(A.ravel(), 2)])
        out[m] = float(np.max(np.abs(program_fis(rule7=rule7, slip=slip, defuzz_method=m).evalfis(X).reshape(Z.shape) - Z)))
    return out
