"""Presentation of chapter 4, computer-controlled systems (``notebooks/04_computer_controlled_systems.ipynb``).

The seed leaves the chapter empty; it is built from Åström & Wittenmark, *Computer-Controlled
Systems* (3rd ed.) [AW] and Franklin, Powell & Workman, *Digital Control of Dynamic Systems*
(3rd ed.) [FPW].  The algorithms are in :mod:`helpers.sampled_data`; this module holds the
chapter's scenario (a DC motor ``G(s) = 1/(s(s+1))`` under a PID), its tables and figures, the two
widgets (sampling period, windup) and the exercises.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

from . import side_by_side  # noqa: F401  (the notebook prints its checks with ch.side_by_side)
from .. import sampled_data as sd
from ..exercises import Exercise, as_answer_array, matrix_feedback, scalar_feedback, spec_feedback, wrong
from ..plotting import fast_axes, fixed_figure, new_figure
from ..widgets import Choice, FloatControl, LogControl, Refused, ViewResult, Widget

# ----------------------------------------------------------------------------------------------
# The scenario: the DC motor of [AW] (position servo) and a continuous PID designed for it
# ----------------------------------------------------------------------------------------------

#: The motor ``G(s) = 1/(s(s+1))`` (input voltage, output angle) in state space, ``x = (angle, speed)``.
A_MOTOR = np.array([[0.0, 1.0], [0.0, -1.0]])
B_MOTOR = np.array([[0.0], [1.0]])
C_MOTOR = np.array([[1.0, 0.0]])
#: Its transfer function ``(num, den)``.
G_MOTOR = (np.array([1.0]), np.array([1.0, 1.0, 0.0]))
#: The continuous design: ideal-PID closed-loop poles at ``(s^2 + 1.4 s + 1)(s + 1)`` (``K = 2.4``,
#: ``T_i = 2.4 s``, ``T_d = 1.4/2.4 s``), derivative filter ``N = 10``, set-point weight ``b = 0.5``.
PID_MOTOR = sd.PID(K=2.4, Ti=2.4, Td=0.583, N=10.0, b=0.5)
#: Seconds shown in the sampling-period widget.
T_END = 20.0
#: Names of the designs of the sampling-period widget.
CONTROLLERS = ("PID, emulated", "pole placement", "deadbeat")
METHOD_COLORS = {"zoh": "tab:brown", "foh": "tab:pink", "euler": "tab:red", "backward": "tab:orange",
                 "tustin": "tab:blue", "prewarp": "tab:cyan", "matched": "tab:green"}
#: The methods drawn in the comparison figures (FOH and pre-warped Tustin stay in the widget).
SHOWN_METHODS = ("euler", "backward", "tustin", "matched", "zoh")


@dataclass(frozen=True)
class ContinuousDesign:
    """The continuous PID loop: controller polynomials, margins, poles and step response."""

    R: np.ndarray
    S: np.ndarray
    T: np.ndarray
    margins: sd.Margins
    poles: np.ndarray
    t: np.ndarray
    y: np.ndarray
    u: np.ndarray

    @property
    def omega_c(self) -> float:
        return float(self.margins.omega_gc)


@lru_cache(maxsize=1)
def continuous_design() -> ContinuousDesign:
    """The reference design (cached): ``PID_MOTOR`` on ``G_MOTOR`` in continuous time."""
    R, S, T = sd.pid_polynomials(PID_MOTOR)
    m = sd.margins(S, np.polymul(R, G_MOTOR[1]))
    t, y, u, poles = sd.continuous_loop(*G_MOTOR, R, S, T, T_END, 0.01)
    return ContinuousDesign(R, S, T, m, poles, t, y, u)


def motor_pulse_tf(h: float, tau: float = 0.0):
    """``(b, a)``: the motor behind a ZOH with period ``h`` (and an input delay ``tau``); cached,
    copies returned."""
    b, a = _motor_pulse_tf(float(h), float(tau))
    return b.copy(), a.copy()


@lru_cache(maxsize=1024)
def _motor_pulse_tf(h: float, tau: float):
    return sd.c2d_tf(*G_MOTOR, h, tau=tau)


def design(h: float, controller: str = "PID, emulated", method: str = "tustin", tau: float = 0.0) -> sd.RST:
    """The discrete controller of the scenario for period ``h``.

    * ``"PID, emulated"``: the continuous PID discretised by ``method`` (pre-warped at the
      continuous crossover ``omega_c``);
    * ``"pole placement"``: direct design on the ZOH model with integral action, the
      closed-loop poles of the continuous PID loop mapped by ``z = e^{s h}`` (the complex pair
      in ``a_c``, the two real poles in the observer polynomial ``a_o``);
    * ``"deadbeat"``: all closed-loop poles at ``z = 0``, the plant zero kept (no ripple).
    """
    if controller not in CONTROLLERS:
        raise ValueError(f"controller: must be one of {CONTROLLERS}, got {controller!r}")
    cd = continuous_design()
    b, a = motor_pulse_tf(h, tau)
    if controller == "PID, emulated":
        if method == "prewarp" and cd.omega_c >= math.pi / h:
            raise Refused(f"h: pre-warping at omega_c = {cd.omega_c:.3g} rad/s needs h < pi/omega_c = "
                          f"{math.pi / cd.omega_c:.3g} s, got {h:g} s")
        return sd.emulate_controller(cd.R, cd.S, cd.T, h, method, omega_p=cd.omega_c if method == "prewarp" else None)
    if controller == "deadbeat":
        return sd.deadbeat(b, a)
    z = sd.pole_map(cd.poles, h)
    pair, real = z[np.abs(z.imag) > 1e-9], z[np.abs(z.imag) <= 1e-9].real
    n_extra = (a.size - 1) - (motor_pulse_tf(h)[1].size - 1)   # poles at 0 for a delay
    a_o = np.polymul(np.real(np.poly(real)), np.r_[1.0, np.zeros(n_extra)])
    return sd.pole_placement(b, a, np.real(np.poly(pair)), a_o, integral=True)


def loop_margins(h: float, rst: sd.RST, tau: float = 0.0) -> sd.Margins:
    """Margins of the sampled loop ``L = S b/(R a)`` of the motor."""
    b, a = motor_pulse_tf(h, tau)
    return sd.margins(np.polymul(rst.S, b), np.polymul(rst.R, a), h)


def _fine(h: float) -> int:
    """Points per period for the output between samples: about every 0.02 s, at most 25."""
    return int(min(25, max(1, math.ceil(h / 0.02))))


def run(h: float, rst: sd.RST, t_end: float = T_END, *, tau: float = 0.0, d=None, n=None, r: float = 1.0):
    """The motor loop with controller ``rst``: a step of ``r`` at ``t = 0`` for ``t_end`` seconds."""
    N = int(round(t_end / h)) + 1
    return sd.simulate_loop(A_MOTOR, B_MOTOR, C_MOTOR, rst, h, np.full(N, float(r)), tau=tau, d=d, n=n,
                            fine=_fine(h))


def step_metrics(t, y, *, target: float = 1.0, band: float = 0.02):
    """``(overshoot %, 2 % settling time)`` of a step response (settling ``None`` if never settled)."""
    t, y = np.asarray(t), np.asarray(y)
    overshoot = 100 * max(0.0, float(np.max(y)) - target) / target
    outside = np.flatnonzero(np.abs(y - target) > band * abs(target))
    if outside.size == 0:
        return overshoot, 0.0
    if outside[-1] + 1 >= y.size:
        return overshoot, None
    return overshoot, float(t[outside[-1] + 1])


def _fmt_pm(m: sd.Margins) -> str:
    return "no gain crossover" if math.isinf(m.phase_margin) else f"PM {m.phase_margin:.1f} deg"


def _fmt_gm(m: sd.Margins) -> str:
    return "no phase crossover" if math.isinf(m.gain_margin) else f"GM {m.gain_margin:.2f}"


# ----------------------------------------------------------------------------------------------
# Widget 1: the sampling period
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SamplingData:
    """One setting of the sampling-period widget: the design, its margins and the run."""

    h: float
    method: str
    controller: str
    margins: sd.Margins
    spectral_radius: float
    overshoot: float | None
    max_u: float
    response: sd.LoopResponse

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0


def sampling_figure(data: SamplingData):
    """Output (continuous PID loop, sampled loop between and at the samples), the control staircase,
    and the closed-loop poles in the z-plane with the unit circle.  Few texts: it is redrawn on
    every slider release."""
    cd = continuous_design()
    res = data.response
    fig, (ax_y, ax_u, ax_z) = fixed_figure(1, 3, figsize=(11.0, 4.4), left=0.065, right=0.985, bottom=0.14,
                                           top=0.9, wspace=0.28)
    ax_y.plot(cd.t, cd.y, color="0.55", lw=2.0, ls="--", label="continuous PID (spec.)")
    ax_y.plot(res.t_fine, res.y_fine, color="tab:blue", lw=1.5, label="sampled loop")
    if res.t.size <= 400:
        ax_y.plot(res.t, res.y, "o", color="tab:blue", ms=3.5)
    ax_y.set_xlim(0, T_END)
    ax_y.set_ylim(-0.3, 2.2)
    ax_y.set_xlabel("time t (s)")
    ax_y.set_ylabel("motor angle y (rad)")
    ax_y.legend(loc="upper right", fontsize=10)
    ax_y.set_title(f"output, h = {data.h:.3g} s (dots: y(kh))")
    ax_u.plot(cd.t, cd.u, color="0.55", lw=2.0, ls="--")
    ax_u.step(res.t, res.u, where="post", color="tab:red", lw=1.5)
    ax_u.set_xlim(0, T_END)
    lim = max(1.5, 1.1 * float(np.max(np.abs(res.u)))) if data.stable else 6 * float(np.max(np.abs(cd.u)))
    ax_u.set_ylim(-lim, lim)
    ax_u.set_xlabel("time t (s)")
    ax_u.set_ylabel("control u (V)")
    ax_u.set_title("u(kh) held by the DAC (grey: continuous)")
    th = np.linspace(0, 2 * np.pi, 200)
    ax_z.plot(np.cos(th), np.sin(th), color="black", lw=1)
    poles = res.poles
    inside = np.abs(poles) < 1
    ax_z.plot(poles.real[inside], poles.imag[inside], "x", color="tab:blue", ms=9, mew=2)
    ax_z.plot(poles.real[~inside], poles.imag[~inside], "x", color="tab:red", ms=10, mew=2.5)
    zc = sd.pole_map(cd.poles, data.h)
    ax_z.plot(zc.real, zc.imag, "o", mfc="none", color="0.4", ms=8)
    r = max(1.15, 1.05 * float(np.max(np.abs(poles)))) if poles.size else 1.15
    r = min(r, 3.0)
    ax_z.set_xlim(-r, r)
    ax_z.set_ylim(-r, r)
    ax_z.set_aspect("equal", adjustable="box")
    ax_z.set_xlabel("Re z")
    ax_z.set_ylabel("Im z")
    verdict = "stable" if data.stable else "UNSTABLE"
    ax_z.set_title(f"poles x ({verdict}); o: e^(s h)", color="black" if data.stable else "tab:red")
    fast_axes((ax_y, ax_u, ax_z))
    return fig


def sampling_view(h: float = 0.3, method: str = "tustin", controller: str = "PID, emulated") -> ViewResult:
    """The motor loop sampled with period ``h``: the controller emulated by ``method`` or designed
    directly, against the continuous PID loop (the specification).

    Parameters
    ----------
    h : float
        Sampling period in seconds (> 0).
    method : str
        Discretisation of the PID (:data:`helpers.sampled_data.METHODS`); not used by the direct designs.
    controller : str
        One of :data:`CONTROLLERS`.

    Returns
    -------
    ViewResult
        ``data`` is a :class:`SamplingData`; the readout gives the phase and gain margins of the
        sampled loop, the largest closed-loop pole modulus and the overshoot.
    """
    h = sd.check_h(h)
    if method not in sd.METHODS:
        raise ValueError(f"method: must be one of {sd.METHODS}, got {method!r}")
    rst = design(h, controller, method)
    m = loop_margins(h, rst)
    res = run(h, rst)
    rho = res.spectral_radius
    os_ = step_metrics(res.t_fine, res.y_fine)[0] if rho < 1 else None
    data = SamplingData(h, method, controller, m, rho, os_, float(np.max(np.abs(res.u))), res)
    how = f"PID by {method}" if controller == CONTROLLERS[0] else controller
    cd = continuous_design()
    lag = float(sd.zoh_phase_lag(cd.omega_c, h))
    tail = f"stable, overshoot {os_:.0f} %, max |u| {data.max_u:.3g}" if rho < 1 else "UNSTABLE"
    readout = (f"h={h:.3g} s, {how}: {_fmt_pm(m)}, {_fmt_gm(m)} (continuous PM {cd.margins.phase_margin:.1f} deg, "
               f"hold lag w_c h/2 = {lag:.1f} deg); max |z| {rho:.4f}: {tail}")
    return ViewResult(readout=readout, figure=sampling_figure(data), data=data)


SAMPLING = Widget(
    view=sampling_view,
    controls={"h": LogControl("h (s)", -2.0, 0.2, 0.05),
              "method": Choice("PID method", sd.METHODS),
              "controller": Choice("controller", CONTROLLERS)},
    data_type=SamplingData,
    title="the sampling period",
    try_this="Drag h from 0.3 s towards 1 s: the phase margin falls from 51 deg to 0 and at h = 1.0 s the "
             "Tustin PID loop goes unstable (a pole leaves the circle); pick euler: unstable already at "
             "h = 0.3 s; pick pole placement: stable at every h.",
    moves=({"h": 1.0}, {"method": "euler"}, {"controller": "deadbeat", "h": 0.1}, {"method": "zoh", "h": 0.5},
           {"controller": "pole placement", "h": 1.5}),
)


# ----------------------------------------------------------------------------------------------
# Widget 2: windup
# ----------------------------------------------------------------------------------------------

#: The windup scenario: period, length, load step time and size.
H_WINDUP, T_WINDUP, T_LOAD, D_LOAD = 0.1, 40.0, 25.0, -0.2
TT_DEFAULT = round(math.sqrt(PID_MOTOR.Ti * PID_MOTOR.Td), 2)


@dataclass(frozen=True)
class WindupData:
    """One setting of the windup widget: the run with the limit and the run without it."""

    u_max: float
    anti_windup: str
    Tt: float
    limited: sd.PIDRun
    linear: sd.PIDRun
    unprotected: sd.PIDRun        # the same limit without anti-windup (the windup to compare with)
    overshoot: float
    settling: float | None
    overshoot_linear: float
    settling_linear: float | None
    overshoot_unprotected: float


@lru_cache(maxsize=1)
def _windup_plant():
    return sd.zoh(A_MOTOR, B_MOTOR, H_WINDUP)


def windup_run(u_max: float, anti_windup: str, Tt: float) -> sd.PIDRun:
    """The windup scenario: ``r = 1`` from ``t = 0``, a load ``D_LOAD`` from ``T_LOAD``, ``|u| <= u_max``."""
    Phi, Gamma = _windup_plant()
    N = int(round(T_WINDUP / H_WINDUP)) + 1
    t = np.arange(N) * H_WINDUP
    d = np.where(t >= T_LOAD, D_LOAD, 0.0)
    return sd.pid_loop(Phi, Gamma, C_MOTOR, PID_MOTOR, H_WINDUP, np.ones(N), u_max=u_max,
                       anti_windup=anti_windup, Tt=Tt, d=d)


@lru_cache(maxsize=1)
def _linear_windup_run() -> sd.PIDRun:
    return windup_run(math.inf, "none", TT_DEFAULT)


def windup_figure(data: WindupData):
    """Output, controller output and actuator signal, and the integral state, with and without the
    limit (few texts: redrawn on every slider release)."""
    lim, lin = data.limited, data.linear
    fig, (ax_y, ax_u, ax_i) = fixed_figure(1, 3, figsize=(11.0, 4.4), left=0.065, right=0.985, bottom=0.14,
                                           top=0.9, wspace=0.28)
    ax_y.plot(lin.t, lin.y, color="0.55", ls="--", lw=2, label="no limit")
    if data.anti_windup != "none":
        ax_y.plot(data.unprotected.t, data.unprotected.y, color="tab:orange", ls=":", lw=2,
                  label="limit, no anti-windup")
    ax_y.plot(lim.t, lim.y, color="tab:blue", lw=1.6, label=f"|u| <= {data.u_max:g} V, {data.anti_windup}")
    ax_y.axhline(1.0, color="black", lw=0.8)
    ax_y.axvline(T_LOAD, color="0.7", lw=0.8)
    ax_y.set_ylim(-0.1, 2.0)
    ax_y.set_xlabel("time t (s)")
    ax_y.set_ylabel("motor angle y (rad)")
    ax_y.legend(loc="upper right", fontsize=10)
    ax_y.set_title("output; load step at 25 s")
    ax_u.plot(lim.t, lim.v, color="tab:purple", lw=1.2, ls=":", label="v (controller)")
    ax_u.plot(lim.t, lim.u, color="tab:red", lw=1.6, label="u = sat(v)")
    ax_u.axhline(data.u_max, color="black", lw=0.8, ls="--")
    ax_u.axhline(-data.u_max, color="black", lw=0.8, ls="--")
    ax_u.set_ylim(-1.5, 2.5)
    ax_u.set_xlabel("time t (s)")
    ax_u.set_ylabel("u, v (V)")
    ax_u.legend(loc="upper right", fontsize=10)
    ax_u.set_title("control and its limit (dashed)")
    ax_i.plot(lin.t, lin.I, color="0.55", ls="--", lw=2)
    if data.anti_windup != "none":
        ax_i.plot(data.unprotected.t, data.unprotected.I, color="tab:orange", ls=":", lw=2)
    ax_i.plot(lim.t, lim.I, color="tab:blue", lw=1.6)
    ax_i.set_ylim(-0.5, 4.0)
    for ax in (ax_y, ax_u, ax_i):
        ax.set_xlim(0, T_WINDUP)
    ax_i.set_xlabel("time t (s)")
    ax_i.set_ylabel("integral state I (V)")
    ax_i.set_title("integral state (lines as left)")
    fast_axes((ax_y, ax_u, ax_i))
    return fig


def windup_view(u_max: float = 0.4, anti_windup: str = "back-calculation", Tt: float = TT_DEFAULT) -> ViewResult:
    """The PID of the motor with an actuator limit, with or without anti-windup.

    Parameters
    ----------
    u_max : float
        Actuator limit ``|u| <= u_max`` (V, > 0).
    anti_windup : str
        One of :data:`helpers.sampled_data.ANTI_WINDUP`.
    Tt : float
        Tracking time of back-calculation (s); ``sqrt(T_i T_d)`` by default ([AW] §8.5's rule).

    Returns
    -------
    ViewResult
        ``data`` is a :class:`WindupData`; the readout gives overshoot and 2 % settling time with the
        limit, the peak of the integral state, the overshoot with the limit and no anti-windup, and
        overshoot and settling without the limit.  ``Tt`` is always shown; only back-calculation uses it.
    """
    u_max = sd.check_scalar("u_max", u_max, low=0.0, low_open=True)
    Tt = sd.check_scalar("Tt", Tt, low=0.0, low_open=True)
    if anti_windup not in sd.ANTI_WINDUP:
        raise ValueError(f"anti_windup: must be one of {sd.ANTI_WINDUP}, got {anti_windup!r}")
    lim, lin = windup_run(u_max, anti_windup, Tt), _linear_windup_run()
    bare = lim if anti_windup == "none" else windup_run(u_max, "none", Tt)
    before = lim.t < T_LOAD
    os_, ts = step_metrics(lim.t[before], lim.y[before])
    os_l, ts_l = step_metrics(lin.t[before], lin.y[before])
    os_b = step_metrics(bare.t[before], bare.y[before])[0]
    data = WindupData(u_max, anti_windup, Tt, lim, lin, bare, os_, ts, os_l, ts_l, os_b)
    settle = f"settles (2 %) at {ts:.1f} s" if ts is not None else "not settled by 25 s"
    used = (f"Tt = {Tt:.3g} s" if anti_windup == "back-calculation"
            else f"Tt = {Tt:.3g} s unused (only back-calculation tracks)")
    compare = "" if anti_windup == "none" else f"; no anti-windup {os_b:.1f} %"
    readout = (f"|u| <= {u_max:g}, anti-windup {anti_windup}, {used}: overshoot {os_:.1f} %, {settle}, "
               f"integral peaks at {np.max(lim.I):.2f}{compare}; no limit {os_l:.1f} %, {ts_l:.1f} s")
    return ViewResult(readout=readout, figure=windup_figure(data), data=data)


WINDUP = Widget(
    view=windup_view,
    controls={"u_max": FloatControl("actuator limit (V)", 0.25, 2.0, 0.05),
              "anti_windup": Choice("anti-windup", sd.ANTI_WINDUP),
              "Tt": LogControl("tracking time Tt (s)", -1.0, 1.0, 0.1)},
    data_type=WindupData,
    title="integrator windup",
    try_this="At the defaults back-calculation (Tt = 1.18 s) holds the overshoot to 5 % where the same limit "
             "without anti-windup (dotted) gives 33 %; drag Tt up to 10 s and the windup comes back (25 %), "
             "down to 0.3 s and it falls to 2 %; switch to none and the integral runs away to 2.1.",
    moves=({"anti_windup": "none"}, {"anti_windup": "conditional", "u_max": 0.3}, {"Tt": 10.0}, {"Tt": 0.3},
           {"u_max": 2.0}),
)

WIDGETS = (SAMPLING, WINDUP)


# ----------------------------------------------------------------------------------------------
# Static figures and tables
# ----------------------------------------------------------------------------------------------


def loop_diagram_figure():
    """Block diagram of the computer-controlled loop: clock, ADC, algorithm, DAC with hold, plant."""
    fig, ax = new_figure(figsize=(11.0, 3.6))
    ax.set_xlim(0, 11.6)
    ax.set_ylim(0, 3.6)
    ax.set_axis_off()
    boxes = (("ADC\n(sampler)", 0.6, 1.6, "tab:orange"), ("algorithm\nR u = T r - S y", 3.0, 2.2, "black"),
             ("DAC +\nzero-order hold", 6.0, 1.8, "tab:orange"), ("plant G(s)\n(continuous)", 8.6, 1.8, "tab:red"))
    for text, x, w, color in boxes:
        ax.add_patch(FancyBboxPatch((x, 1.0), w, 1.2, boxstyle="round,pad=0.05", fc="white", ec=color, lw=2))
        ax.text(x + w / 2, 1.6, text, ha="center", va="center", fontsize=11)
    arrow = dict(arrowstyle="-|>", mutation_scale=16, lw=1.5, color="black")
    for (x0, x1), label in zip(((2.25, 2.95), (5.25, 5.95), (7.85, 8.55), (10.45, 11.0)),
                               ("y(kh)", "u(kh)", "u(t)", "")):
        ax.add_patch(FancyArrowPatch((x0, 1.6), (x1, 1.6), **arrow))
        ax.text((x0 + x1) / 2, 1.75, label, ha="center", fontsize=10)
    ax.text(11.05, 1.6, "y(t)", va="center", fontsize=11)
    ax.plot([10.7, 10.7, 0.25, 0.25], [1.6, 0.35, 0.35, 1.6], color="black", lw=1.5)
    ax.add_patch(FancyArrowPatch((0.25, 1.6), (0.55, 1.6), **arrow))
    ax.text(4.1, 2.62, "r(kh)", ha="center", fontsize=10)
    ax.add_patch(FancyArrowPatch((4.1, 2.58), (4.1, 2.27), **arrow))
    ax.add_patch(FancyBboxPatch((3.0, 2.95), 2.2, 0.5, boxstyle="round,pad=0.05", fc="0.93", ec="0.4"))
    ax.text(4.1, 3.2, "clock, period h", ha="center", va="center", fontsize=10)
    ax.plot([3.0, 1.4, 1.4], [3.2, 3.2, 2.27], color="0.4", ls="--", lw=1)
    ax.plot([5.2, 6.9, 6.9], [3.2, 3.2, 2.27], color="0.4", ls="--", lw=1)
    ax.text(5.8, 0.08, "orange: the converters between the two worlds; black: the computer; red: the continuous "
            "plant (the colours of the seed's Fig. 3.1)", ha="center", fontsize=10, color="0.3")
    ax.set_title("A computer-controlled system: sampled measurement, discrete algorithm, held control")
    return fig


def timing_figure(h: float = 0.5, tau: float = 0.25):
    """The loop at period ``h`` without and with a computing delay ``tau``: output between and at the
    samples, and the control staircase as applied to the plant."""
    rst = design(h, "PID, emulated", "tustin")
    fig, (ax_y, ax_u) = new_figure(1, 2, figsize=(11.0, 4.0))
    for delay, color in ((0.0, "tab:blue"), (tau, "tab:red")):
        res = run(h, rst, 12.0, tau=delay)
        ax_y.plot(res.t_fine, res.y_fine, color=color, lw=1.5, label=f"y(t), delay {delay:g} s")
        ax_y.plot(res.t, res.y, "o", color=color, ms=4)
        ax_u.step(res.t + delay, res.u, where="post", color=color, lw=1.5, label=f"u applied at kh + {delay:g} s")
    cd = continuous_design()
    ax_y.plot(cd.t, cd.y, color="0.55", ls="--", lw=2, label="continuous PID")
    ax_y.set_xlim(0, 12)
    ax_u.set_xlim(0, 12)
    ax_y.set_xlabel("time t (s)")
    ax_y.set_ylabel("motor angle y (rad)")
    ax_u.set_xlabel("time t (s)")
    ax_u.set_ylabel("control u (V)")
    ax_y.set_title(f"output, h = {h:g} s (dots: samples)")
    ax_u.set_title("control as applied (held between updates)")
    ax_y.legend(loc="lower right", fontsize=10)
    ax_u.legend(loc="upper right", fontsize=10)
    return fig


@dataclass(frozen=True)
class DelayRow:
    tau: float
    phase_margin: float
    gain_margin: float
    spectral_radius: float


def computing_delay_table(h: float = 0.5, taus=(0.0, 0.1, 0.25, 0.5)) -> list[DelayRow]:
    """Margins of the Tustin PID loop with a computing delay ``tau`` (controller not retuned)."""
    rst = design(h, "PID, emulated", "tustin")
    rows = []
    for tau in taus:
        b, a = motor_pulse_tf(h, tau)
        m = sd.margins(np.polymul(rst.S, b), np.polymul(rst.R, a), h)
        rho = float(np.max(np.abs(sd.closed_loop_poles(b, a, rst))))
        rows.append(DelayRow(tau, m.phase_margin, m.gain_margin, rho))
    return rows


def pole_map_figure(h: float = 0.3):
    """Lines of constant damping and natural frequency in the s-plane and their images ``z = e^{s h}``."""
    fig, (ax_s, ax_z) = new_figure(1, 2, figsize=(11.0, 4.8))
    wn_max = math.pi / h
    zetas = (0.2, 0.5, 0.7, 0.9)
    wns = (0.25 * wn_max, 0.5 * wn_max, 0.75 * wn_max, wn_max)
    colors = ("tab:blue", "tab:orange", "tab:green", "tab:purple")
    for zeta, col in zip(zetas, colors):
        wn = np.linspace(0, wn_max / math.sqrt(1 - zeta ** 2), 200)
        s = wn * (-zeta + 1j * math.sqrt(1 - zeta ** 2))
        ax_s.plot(s.real, s.imag, color=col, lw=1.5, label=f"zeta = {zeta}")
        z = np.exp(s * h)
        ax_z.plot(z.real, z.imag, color=col, lw=1.5)
        ax_z.plot(z.real, -z.imag, color=col, lw=1.5)
    for wn in wns:
        phi = np.linspace(math.pi / 2, math.pi, 100)
        s = wn * np.exp(1j * phi)
        s = s[np.abs(s.imag) <= wn_max + 1e-9]
        ax_s.plot(s.real, s.imag, color="0.5", lw=1, ls=":")
        z = np.exp(s * h)
        ax_z.plot(z.real, z.imag, color="0.5", lw=1, ls=":")
        ax_z.plot(z.real, -z.imag, color="0.5", lw=1, ls=":")
    ax_s.axhspan(-wn_max, wn_max, color="tab:blue", alpha=0.06)
    ax_s.axhline(wn_max, color="black", lw=0.8, ls="--")
    ax_s.axhline(-wn_max, color="black", lw=0.8, ls="--")
    cd = continuous_design()
    ax_s.plot(cd.poles.real, cd.poles.imag, "x", color="tab:red", ms=9, mew=2, label="PID loop poles")
    zc = sd.pole_map(cd.poles, h)
    ax_z.plot(zc.real, zc.imag, "x", color="tab:red", ms=9, mew=2)
    th = np.linspace(0, 2 * np.pi, 300)
    ax_z.plot(np.cos(th), np.sin(th), color="black", lw=1)
    ax_s.set_xlim(-1.3 * wn_max, 0.2 * wn_max)
    ax_s.set_ylim(-1.15 * wn_max, 1.15 * wn_max)
    ax_s.set_xlabel("Re s (1/s)")
    ax_s.set_ylabel("Im s (rad/s)")
    ax_s.set_title(f"s-plane; dashed: |Im s| = pi/h, h = {h:g} s")
    ax_s.legend(loc="lower left", fontsize=10)
    ax_z.set_aspect("equal")
    ax_z.set_xlabel("Re z")
    ax_z.set_ylabel("Im z")
    ax_z.set_title("z-plane: z = exp(s h); dotted: constant wn")
    return fig


def sampling_zeros_figure(h_min: float = 0.01, h_max: float = 5.0):
    """The zeros of the pulse transfer functions of ``1/(s+1)^2`` and ``1/(s+1)^3`` against ``h``,
    with their limits (the zeros of ``B_2`` and ``B_3``) and the stability boundary ``z = -1``."""
    hs = np.logspace(math.log10(h_min), math.log10(h_max), 28)
    fig, ax = new_figure(figsize=(9.0, 4.4))
    for n, col in ((2, "tab:blue"), (3, "tab:red")):
        zs = np.array([np.sort(np.roots(sd.c2d_tf([1.0], np.poly(-np.ones(n)), h)[0]).real) for h in hs])
        for j in range(zs.shape[1]):
            ax.semilogx(hs, zs[:, j], color=col, lw=2, label=f"1/(s+1)^{n}" if j == 0 else None)
        for lim in sd.sampling_zero_limits(n):
            ax.axhline(lim, color=col, ls=":", lw=1)
    ax.axhline(-1.0, color="black", lw=1.2, ls="--", label="z = -1 (unit circle)")
    ax.set_ylim(-4.5, 0.3)
    ax.set_xlabel("sampling period h (s)")
    ax.set_ylabel("sampling zero (real)")
    ax.set_title("Zeros created by sampling; dotted: the h -> 0 limits of the 1/s^n table")
    ax.legend(loc="lower right", fontsize=10)
    return fig


def ringing_figure(h: float = 0.5, t_end: float = 8.0):
    """Deadbeat control of the motor keeping the plant zero (ripple-free) against cancelling it
    (inverse-based): output at and between the samples, and the control staircase."""
    b, a = motor_pulse_tf(h)
    fig, (ax_y, ax_u) = new_figure(1, 2, figsize=(11.0, 4.0))
    for cancel, col, name in ((False, "tab:blue", "keeps the zero"), (True, "tab:red", "cancels the zero")):
        res = run(h, sd.deadbeat(b, a, cancel_zeros=cancel), t_end)
        ax_y.plot(res.t_fine, res.y_fine, color=col, lw=1.5, label=f"deadbeat that {name}")
        ax_y.plot(res.t, res.y, "o", color=col, ms=4)
        ax_u.step(res.t, res.u, where="post", color=col, lw=1.5, label=name)
    ax_y.set_xlabel("time t (s)")
    ax_y.set_ylabel("motor angle y (rad)")
    ax_y.set_title(f"output, h = {h:g} s (dots: samples)")
    ax_u.set_xlabel("time t (s)")
    ax_u.set_ylabel("control u (V)")
    ax_u.set_title(f"control; cancelled zero z = {np.roots(b)[0].real:.3f}")
    ax_y.legend(loc="lower right", fontsize=10)
    ax_u.legend(loc="upper right", fontsize=10)
    return fig


def delay_figure(h: float = 1.0, fractions=(0.0, 0.4, 0.8), a: float = 1.0):
    """``1/(s + a)`` with an input delay ``tau = f h``: exact continuous step responses and the
    samples of the pulse transfer function (left); the zero of ``b0 z + b1`` against ``tau/h`` (right)."""
    fig, (ax_t, ax_zero) = new_figure(1, 2, figsize=(11.0, 4.2))
    cols = ("tab:blue", "tab:orange", "tab:red")
    t = np.linspace(0, 6 * h, 400)
    for f, col in zip(fractions, cols):
        tau = f * h
        y = np.where(t >= tau, (1 - np.exp(-a * (t - tau))) / a, 0.0)
        ax_t.plot(t, y, color=col, lw=1.5, label=f"tau = {f:g} h")
        num, den = sd.c2d_tf([1.0], [1.0, a], h, tau=tau)
        k = np.arange(7)
        yk = sd._lfilter(num, den, np.ones(k.size))
        ax_t.plot(k * h, yk, "o", color=col, ms=6, mfc="none", mew=1.5)
    ax_t.set_xlabel("time t (s)")
    ax_t.set_ylabel("y (unit step at the input)")
    ax_t.set_title(f"step response of 1/(s+{a:g}), h = {h:g} s; circles: pulse TF")
    ax_t.legend(loc="lower right", fontsize=10)
    fr = np.linspace(0.02, 0.98, 25)
    for ah, col in ((0.1, "tab:blue"), (1.0, "tab:green"), (2.0, "tab:purple")):
        hh = ah / a
        zeros = [np.roots(sd.c2d_tf([1.0], [1.0, a], hh, tau=f * hh)[0])[0].real for f in fr]
        ax_zero.plot(fr, zeros, color=col, lw=2, label=f"a h = {ah:g}")
    ax_zero.axhline(-1, color="black", ls="--", lw=1.2, label="z = -1")
    ax_zero.axvline(0.5, color="0.5", ls=":", lw=1)
    ax_zero.set_ylim(-6, 0.2)
    ax_zero.set_xlabel("fractional delay tau/h")
    ax_zero.set_ylabel("zero of b0 z + b1")
    ax_zero.set_title("the delay zero leaves the unit circle")
    ax_zero.legend(loc="lower left", fontsize=10)
    return fig


def delay_zero_crossing(a_h: float) -> float:
    """The ``tau/h`` at which the zero of ``1/(s+a)`` with delay ``tau`` passes ``z = -1`` (``b0 = b1``)."""
    # b0 = b1  <=>  1 - e^{-a(h - tau)} = e^{-a(h - tau)} - e^{-a h}  <=>  e^{-a(h - tau)} = (1 + e^{-a h})/2
    return 1.0 + math.log((1 + math.exp(-a_h)) / 2) / a_h


# --- aliasing ------------------------------------------------------------------------------------

#: The aliasing scenario: period, disturbance frequency offset below omega_s, amplitude.
H_ALIAS, ALIAS_OFFSET, N_AMPL = 0.1, 0.5, 0.1


@dataclass(frozen=True)
class AliasRun:
    label: str
    t: np.ndarray
    y: np.ndarray
    stable: bool


def alias_runs(filters=((None, "no prefilter"), (10.0, "Butterworth 2, wf = 10 rad/s")), t_end: float = 40.0):
    """The Tustin PID loop at ``H_ALIAS`` with a measurement disturbance ``N_AMPL sin(w_d t)``,
    ``w_d = w_s - ALIAS_OFFSET``, with and without an analog prefilter (controller not retuned)."""
    h = H_ALIAS
    w_d = 2 * math.pi / h - ALIAS_OFFSET
    rst = design(h, "PID, emulated", "tustin")
    out = []
    N = int(round(t_end / h)) + 1
    k = np.arange(N)
    for wf, label in filters:
        if wf is None:
            A, B, Cm, Ct = A_MOTOR, B_MOTOR, C_MOTOR, C_MOTOR
            n = N_AMPL * np.sin(w_d * k * h)
        else:
            nf, df = sd.antialias_filter(wf, 2)
            A, B, Cm, Ct = sd.with_prefilter(A_MOTOR, B_MOTOR, C_MOTOR, nf, df)
            F = sd.freqresp(nf, df, w_d)
            n = N_AMPL * abs(F) * np.sin(w_d * k * h + np.angle(F))   # the filter in steady state
        res = sd.simulate_loop(A, B, Cm, rst, h, np.ones(N), n=n, fine=5, C_out=Ct)
        out.append(AliasRun(label, res.t_fine, res.y_fine, res.stable))
    return out


def aliasing_figure(t_end: float = 40.0):
    """Left: a sinusoid above the Nyquist frequency and the low-frequency sinusoid through the same
    samples. Right: the same disturbance on the measurement of the motor loop, with and without a
    prefilter."""
    h = H_ALIAS
    w_d = 2 * math.pi / h - ALIAS_OFFSET
    w_a = float(sd.alias_frequency(w_d, h))
    fig, (ax_s, ax_l) = new_figure(1, 2, figsize=(11.0, 4.2))
    t = np.linspace(0, 14, 6000)
    k = np.arange(0, int(14 / h) + 1)
    sign = float(np.sign(np.sin(w_d * h) / np.sin(w_a * h)))
    ax_s.plot(t, np.sin(w_d * t), color="0.75", lw=0.6, label=f"sin({w_d:.2f} t)")
    ax_s.plot(t, sign * np.sin(w_a * t), color="tab:red", lw=3, label=f"alias {'-' if sign < 0 else ''}sin({w_a:g} t)")
    ax_s.plot(k * h, np.sin(w_d * k * h), "o", color="black", ms=2.5, label=f"samples, h = {h:g} s")
    ax_s.set_xlim(0, 14)
    ax_s.set_xlabel("time t (s)")
    ax_s.set_ylabel("signal")
    ax_s.set_title(f"w = w_s - {ALIAS_OFFSET:g} = {w_d:.2f} rad/s looks like {w_a:g} rad/s")
    ax_s.legend(loc="upper right", fontsize=10, framealpha=0.95)
    ax_s.set_ylim(-1.3, 1.9)
    for runr, col in zip(alias_runs(t_end=t_end), ("tab:red", "tab:blue")):
        ax_l.plot(runr.t, runr.y, color=col, lw=1.4, label=runr.label)
    cd = continuous_design()
    ax_l.plot(cd.t, cd.y, color="0.55", ls="--", lw=2, label="no disturbance")
    ax_l.set_xlim(0, t_end)
    ax_l.set_ylim(0, 1.6)
    ax_l.set_xlabel("time t (s)")
    ax_l.set_ylabel("motor angle y (rad)")
    ax_l.set_title(f"measurement disturbance {N_AMPL:g} sin({w_d:.2f} t) in the loop")
    ax_l.legend(loc="lower right", fontsize=10)
    return fig


@dataclass(frozen=True)
class PrefilterRow:
    omega_f: float | None
    attenuation: float
    phase_lag_c: float
    phase_margin: float
    alias_amplitude: float


def prefilter_table(omegas=(None, 30.0, 10.0, 5.0), h: float = H_ALIAS) -> list[PrefilterRow]:
    """For each 2nd-order Butterworth prefilter: its gain at ``w_d``, its phase lag at the
    crossover, the phase margin of the sampled loop with the filter, and the amplitude of the
    alias in the motor angle (steady state, from the closed-loop pulse transfer function)."""
    cd = continuous_design()
    w_d = 2 * math.pi / h - ALIAS_OFFSET
    w_a = float(sd.alias_frequency(w_d, h))
    rst = design(h, "PID, emulated", "tustin")
    rows = []
    for wf in omegas:
        if wf is None:
            num, den, att, lag = G_MOTOR[0], G_MOTOR[1], 1.0, 0.0
            A, B, Cm, Ct = A_MOTOR, B_MOTOR, C_MOTOR, C_MOTOR
        else:
            nf, df = sd.antialias_filter(wf, 2)
            num, den = np.polymul(G_MOTOR[0], nf), np.polymul(G_MOTOR[1], df)
            att = float(abs(sd.freqresp(nf, df, w_d)))
            lag = float(-np.degrees(np.angle(sd.freqresp(nf, df, cd.omega_c))))
            A, B, Cm, Ct = sd.with_prefilter(A_MOTOR, B_MOTOR, C_MOTOR, nf, df)
        b, a = sd.c2d_tf(num, den, h)
        m = sd.margins(np.polymul(rst.S, b), np.polymul(rst.R, a), h)
        # alias in y: from the measured-disturbance samples to the true output, at w_a
        Phi, Gamma = sd.zoh(A, B, h)
        bt, _ = sd.ss_to_tf(Phi, Gamma, Ct)
        a_cl = np.polyadd(np.polymul(a, rst.R), np.polymul(b, rst.S))
        g = sd.freqresp(np.polymul(bt, rst.S), a_cl, w_a, h)
        rows.append(PrefilterRow(wf, att, lag, m.phase_margin, float(N_AMPL * att * abs(g))))
    return rows


# --- choosing h: the phase margin against h ------------------------------------------------------


@lru_cache(maxsize=4)
def margin_curves(h_min: float = 0.01, h_max: float = 1.5, num: int = 15):
    """``(hs, {design: (pm, stable)})``: phase margin and stability of the sampled loop against
    ``h`` for the emulation methods and the direct pole placement."""
    hs = np.logspace(math.log10(h_min), math.log10(h_max), num)
    out = {}
    keys = [("PID, emulated", m) for m in SHOWN_METHODS] + [("pole placement", "-")]
    for controller, method in keys:
        pm, ok = [], []
        for h in hs:
            rst = design(h, controller, method)
            b, a = motor_pulse_tf(h)
            pm.append(loop_margins(h, rst).phase_margin)
            ok.append(bool(np.max(np.abs(sd.closed_loop_poles(b, a, rst))) < 1))
        out[method if controller == "PID, emulated" else controller] = (np.array(pm), np.array(ok))
    return hs, out


def phase_margin_figure():
    """The phase margin of the sampled loop against ``h`` per design, the half-sample-delay estimate
    ``PM_c - w_c h/2`` and the rule-of-thumb band ``w_c h`` in ``[0.15, 0.5]``; a cross marks an
    unstable closed loop (its margin meaningless)."""
    cd = continuous_design()
    hs, curves = margin_curves()
    fig, ax = new_figure(figsize=(10.0, 4.8))
    ax.axvspan(0.15 / cd.omega_c, 0.5 / cd.omega_c, color="tab:green", alpha=0.12, label="w_c h in [0.15, 0.5]")
    ax.semilogx(hs, cd.margins.phase_margin - sd.zoh_phase_lag(cd.omega_c, hs), color="black", ls="--", lw=1.5,
                label="PM_c - w_c h/2")
    for name, (pm, ok) in curves.items():
        col = METHOD_COLORS.get(name, "black")
        pm = np.where(np.isfinite(pm), pm, np.nan)
        ax.semilogx(hs, np.where(ok, pm, np.nan), color=col, lw=2, label=name,
                    ls="-" if name != "pole placement" else "-.")
        bad = ~ok
        ax.semilogx(hs[bad], np.clip(np.nan_to_num(pm[bad], nan=-5.0), -8, 88), "x", color=col, ms=6)
    ax.axhline(cd.margins.phase_margin, color="0.5", lw=1, ls=":")
    ax.set_ylim(-10, 90)
    ax.set_xlabel("sampling period h (s)")
    ax.set_ylabel("phase margin (deg)")
    ax.set_title(f"Sampled loop: phase margin against h (continuous {cd.margins.phase_margin:.1f} deg at "
                 f"w_c = {cd.omega_c:.2f} rad/s; x: unstable)")
    ax.legend(loc="lower left", fontsize=10, ncol=2)
    return fig


@dataclass(frozen=True)
class BoundaryRow:
    method: str
    h_unstable: float | None


def stability_boundaries(h_max: float = 1.5, num: int = 16, steps: int = 15) -> list[BoundaryRow]:
    """The first ``h`` (on a grid of ``num`` points up to ``h_max``) at which each emulated PID loop
    is unstable, refined by ``steps`` bisections (to ``h_max / num / 2^steps``)."""
    rows = []
    for method in sd.METHODS:
        def rho(h):
            b, a = motor_pulse_tf(h)
            return float(np.max(np.abs(sd.closed_loop_poles(b, a, design(h, "PID, emulated", method)))))

        hs = np.linspace(0.01, h_max, num)
        bad = next((h for h in hs if rho(h) >= 1.0), None)
        if bad is None:
            rows.append(BoundaryRow(method, None))
            continue
        lo, hi = bad - (hs[1] - hs[0]), bad
        for _ in range(steps):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if rho(mid) < 1 else (lo, mid)
        rows.append(BoundaryRow(method, hi))
    return rows


def emulation_bode_figure(h: float = 0.3):
    """The feedback part ``S/R`` of the PID and of its emulations, up to the Nyquist frequency."""
    cd = continuous_design()
    w = np.logspace(-2, math.log10(math.pi / h), 300)
    fig, (ax_m, ax_p) = new_figure(1, 2, figsize=(11.0, 4.3))
    C = sd.freqresp(cd.S, cd.R, w)
    ax_m.loglog(w, np.abs(C), color="black", lw=2.5, label="continuous")
    ax_p.semilogx(w, np.degrees(np.angle(C)), color="black", lw=2.5, label="continuous")
    for method in SHOWN_METHODS:
        rst = design(h, "PID, emulated", method)
        Cd = sd.freqresp(rst.S, rst.R, w, h)
        ax_m.loglog(w, np.abs(Cd), color=METHOD_COLORS[method], lw=1.5, label=method)
        ax_p.semilogx(w, np.degrees(np.angle(Cd)), color=METHOD_COLORS[method], lw=1.5, label=method)
    for ax in (ax_m, ax_p):
        ax.axvline(cd.omega_c, color="0.5", ls=":", lw=1)
        ax.set_xlabel("frequency w (rad/s)")
    ax_m.set_ylabel("|C| (V/rad)")
    ax_p.set_ylabel("phase of C (deg)")
    ax_m.set_title(f"PID feedback part, h = {h:g} s (to pi/h = {math.pi / h:.1f} rad/s)")
    ax_p.set_title("phase (dotted: continuous crossover)")
    ax_m.legend(loc="lower left", fontsize=10)
    ax_p.set_ylim(-120, 100)
    return fig


@dataclass(frozen=True)
class DesignRow:
    h: float
    design: str
    overshoot: float | None
    settling: float | None
    max_u: float
    phase_margin: float
    gain_margin: float
    stable: bool


def design_table(hs=(0.1, 0.3, 0.6), designs=(("PID, emulated", "tustin"), ("PID, emulated", "zoh"),
                                              ("pole placement", "-"), ("deadbeat", "-"))) -> list[DesignRow]:
    """The same specification met two ways: emulated PIDs and direct designs at several ``h``."""
    rows = []
    for h in hs:
        for controller, method in designs:
            rst = design(h, controller, method)
            res = run(h, rst)
            m = loop_margins(h, rst)
            os_, ts = step_metrics(res.t_fine, res.y_fine) if res.stable else (None, None)
            name = f"PID {method}" if controller == "PID, emulated" else controller
            rows.append(DesignRow(h, name, os_, ts, float(np.max(np.abs(res.u))), m.phase_margin, m.gain_margin,
                                  res.stable))
    return rows


def format_design_table(rows) -> str:
    """The design comparison as fixed-width text (4 significant digits)."""
    lines = [f"{'h (s)':>6} {'design':>15} {'overshoot %':>12} {'settle 2% (s)':>14} {'max|u|':>8} "
             f"{'PM (deg)':>9} {'GM':>6}"]
    for r in rows:
        os_ = f"{r.overshoot:.1f}" if r.overshoot is not None else "unstable"
        ts = f"{r.settling:.2f}" if r.settling is not None else "-"
        pm = f"{r.phase_margin:.1f}" if math.isfinite(r.phase_margin) else "-"
        gm = f"{r.gain_margin:.2f}" if math.isfinite(r.gain_margin) else "-"
        mu = f"{r.max_u:.3g}" if r.stable else "-"
        lines.append(f"{r.h:>6g} {r.design:>15} {os_:>12} {ts:>14} {mu:>8} {pm:>9} {gm:>6}")
    return "\n".join(lines)


# --- PID practice ----------------------------------------------------------------------------------


def derivative_pole_table(hs=(0.05, 0.1, 0.2, 0.5)) -> list[tuple[float, float, float, float]]:
    """``(h, a_d backward, a_d euler, a_d tustin)``: the pole of the discretised derivative filter."""
    p = PID_MOTOR
    return [(h,) + tuple(sd.derivative_coefficients(p.K, p.Td, p.N, h, m)[0] for m in ("backward", "euler", "tustin"))
            for h in hs]


@dataclass(frozen=True)
class BumplessRuns:
    t: np.ndarray
    switch: float
    naive: sd.PIDRun
    tracking: sd.PIDRun


def bumpless_runs(h: float = 0.1, t_end: float = 30.0, t_switch: float = 10.0) -> BumplessRuns:
    """Manual control for ``t < t_switch`` (the operator pushes with 0.25 V for 4 s, then 0), then
    automatic with ``r = 1``: the PID without and with tracking of the applied signal."""
    Phi, Gamma = sd.zoh(A_MOTOR, B_MOTOR, h)
    N = int(round(t_end / h)) + 1
    t = np.arange(N) * h
    manual = t < t_switch
    u_man = np.where(t < 4.0, 0.25, 0.0)
    kw = dict(manual=manual, u_manual=u_man)
    naive = sd.pid_loop(Phi, Gamma, C_MOTOR, PID_MOTOR, h, np.ones(N), anti_windup="none", **kw)
    tracking = sd.pid_loop(Phi, Gamma, C_MOTOR, PID_MOTOR, h, np.ones(N), anti_windup="back-calculation", **kw)
    return BumplessRuns(t, t_switch, naive, tracking)


def bumpless_figure(runs: BumplessRuns | None = None):
    """Output and control around the switch from manual to automatic, without and with tracking."""
    runs = runs or bumpless_runs()
    fig, (ax_y, ax_u) = new_figure(1, 2, figsize=(11.0, 4.0))
    for r_, col, name in ((runs.naive, "tab:red", "no tracking"), (runs.tracking, "tab:blue", "tracking (back-calc.)")):
        ax_y.plot(runs.t, r_.y, color=col, lw=1.6, label=name)
        ax_u.step(runs.t, r_.u, where="post", color=col, lw=1.6, label=name)
    for ax in (ax_y, ax_u):
        ax.axvspan(0, runs.switch, color="0.9", label="manual")
        ax.set_xlabel("time t (s)")
    ax_y.set_ylabel("motor angle y (rad)")
    ax_u.set_ylabel("control u (V)")
    ax_y.set_title("switch to automatic at t = 10 s (r = 1)")
    ax_u.set_title("control: the bump")
    ax_y.legend(loc="upper right", fontsize=10)
    ax_u.legend(loc="upper right", fontsize=10)
    return fig


# --- quantisation --------------------------------------------------------------------------------

Q_ADC, H_Q = 0.05, 0.1


@dataclass(frozen=True)
class QuantRun:
    r: float
    run: sd.PIDRun
    period: int | None

    @property
    def tail(self):
        return slice(self.run.t.size // 2, None)


def _period(x, tol=1e-9, longest=400):
    for P in range(1, longest):
        if np.allclose(x[P:], x[:-P], atol=tol):
            return P
    return None


def quantization_runs(refs=(0.52, 0.50), q: float = Q_ADC, t_end: float = 150.0) -> list[QuantRun]:
    """The PID loop with an ADC of step ``q``, for a reference between two levels and on a level."""
    Phi, Gamma = sd.zoh(A_MOTOR, B_MOTOR, H_Q)
    N = int(round(t_end / H_Q)) + 1
    out = []
    for r in refs:
        run_ = sd.pid_loop(Phi, Gamma, C_MOTOR, PID_MOTOR, H_Q, np.full(N, r), q=q)
        out.append(QuantRun(r, run_, _period(run_.y[N // 2:])))
    return out


def quantization_figure(runs=None, window=(100.0, 104.0)):
    """The last seconds of the quantised loop: true output, ADC reading, control."""
    runs = runs or quantization_runs()
    fig, (ax_y, ax_u) = new_figure(1, 2, figsize=(11.0, 4.0))
    cols = ("tab:red", "tab:blue")
    for qr, col in zip(runs, cols):
        sel = (qr.run.t >= window[0]) & (qr.run.t <= window[1])
        t = qr.run.t[sel]
        ax_y.plot(t, qr.run.y[sel], color=col, lw=1.8, label=f"y, r = {qr.r:g}")
        ax_y.step(t, qr.run.y_meas[sel], where="post", color=col, lw=1, ls="--", label=f"ADC reading, r = {qr.r:g}")
        ax_u.step(t, qr.run.u[sel], where="post", color=col, lw=1.5, label=f"u, r = {qr.r:g}")
    for lev in np.arange(0.45, 0.61, Q_ADC):
        ax_y.axhline(lev, color="0.85", lw=0.8, zorder=0)
    ax_y.set_ylim(0.44, 0.64)
    ax_u.set_ylim(-0.6, 0.9)
    ax_y.set_xlabel("time t (s)")
    ax_y.set_ylabel("motor angle (rad)")
    ax_y.set_title(f"ADC step q = {Q_ADC:g} rad (grey: the levels)")
    ax_u.set_xlabel("time t (s)")
    ax_u.set_ylabel("control u (V)")
    ax_u.set_title("control: a limit cycle or rest")
    ax_y.legend(loc="upper center", fontsize=10, ncol=2)
    ax_u.legend(loc="upper center", fontsize=10, ncol=2)
    return fig


def noise_floor(q: float = 0.01, N: int = 4000, seed: int = 1) -> tuple[float, float]:
    """``(measured, predicted)`` standard deviation of the output change caused by an ADC of step
    ``q`` in a busy loop (a white random load ``0.5 e(k)``): simulation against
    ``sqrt(q^2/12 * noise_gain)``."""
    rng = np.random.default_rng(seed)
    Phi, Gamma = sd.zoh(A_MOTOR, B_MOTOR, H_Q)
    d = 0.5 * rng.standard_normal(N)
    y0 = sd.pid_loop(Phi, Gamma, C_MOTOR, PID_MOTOR, H_Q, np.zeros(N), d=d).y
    yq = sd.pid_loop(Phi, Gamma, C_MOTOR, PID_MOTOR, H_Q, np.zeros(N), d=d, q=q).y
    gain = sd.noise_gain(Phi, Gamma, C_MOTOR, sd.pid_rst(PID_MOTOR, H_Q))
    return float(np.std(yq - y0)), float(math.sqrt(q * q / 12 * gain))


# ----------------------------------------------------------------------------------------------
# Exercises
# ----------------------------------------------------------------------------------------------

_EX1_K, _EX1_A, _EX1_H = 3.0, 2.0, 0.25


def _ex1_solution():
    a = math.exp(-_EX1_A * _EX1_H)
    return np.array([_EX1_K / _EX1_A * (1 - a), a])


def _ex2_solution():
    num, _ = sd.c2d_tf([6.0], np.poly([-1.0, -2.0, -3.0, -4.0]), 0.01)
    return np.sort(np.roots(num).real)


def _ex2_check(answer):
    arr = np.sort(as_answer_array(answer).ravel())
    if arr.size == 3 and np.allclose(arr, sd.sampling_zero_limits(4), rtol=1e-3):
        return wrong("those are the h -> 0 limits of the table (the zeros of B_4); at h = 0.01 s the zeros are "
                     "near them but not at them: compute the pulse transfer function")
    if arr.size == 2 and np.allclose(arr, sd.sampling_zero_limits(3), rtol=1e-3):
        return wrong("those are the zeros for a pole excess of 3 (1/s^3); G has a pole excess of 4")
    if arr.size == 0 or (arr.size == 1 and abs(arr[0]) < 1e-9):
        return wrong("sampling creates zeros: poles map as z = e^{sh}, but a plant with pole excess d has "
                     "d - 1 sampling zeros")
    return matrix_feedback(arr, _ex2_solution(), rtol=1e-3, what="the set of zeros",
                           known=[(np.sort(np.exp(-np.array([1.0, 2.0, 3.0]) * 0.01)), "the zeros do not map as "
                                   "z = e^{s h}; only the poles do")])


def _ex3_pm(h):
    return loop_margins(h, design(h, "PID, emulated", "tustin")).phase_margin


@lru_cache(maxsize=1)
def _ex3_solution():
    lo, hi = 0.05, 0.9
    for _ in range(25):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _ex3_pm(mid) >= 45 else (lo, mid)
    return lo


def _ex3_check(answer):
    h = float(as_answer_array(answer).reshape(-1)[0]) if np.size(as_answer_array(answer)) == 1 else None
    if h is None:
        return wrong("expected one number: the sampling period h in seconds")
    if not 0 < h < 1.5:
        return wrong(f"h = {h:g} s is outside (0, 1.5) s")
    pm = _ex3_pm(h)
    best = _ex3_solution()
    return spec_feedback(h, [
        ("the phase margin >= 45 deg", lambda x: (pm >= 45, f"PM {pm:.1f} deg at h = {x:.4g} s")),
        ("h within 10 % of the largest such h", lambda x: (x >= 0.9 * best,
                                                           f"h = {x:.4g} s is within 10 % of the largest admissible "
                                                           "period" if x >= 0.9 * best else
                                                           f"h = {x:.4g} s is below 90 % of the largest admissible "
                                                           "period; a larger h still keeps 45 deg")),
    ])


def _ex4_solution():
    h = 0.5
    return np.array([[1 / h ** 2, 3 / (2 * h)]])


def _ex5_spec(answer):
    arr = as_answer_array(answer).ravel()
    if arr.size != 1:
        return wrong("expected one number: the tracking time Tt in seconds")
    Tt = float(arr[0])
    if not (math.isfinite(Tt) and Tt > 0):
        return wrong(f"Tt must be a positive number of seconds, got {Tt:g}")
    run_ = windup_run(0.3, "back-calculation", Tt)
    before = run_.t < T_LOAD
    os_, ts = step_metrics(run_.t[before], run_.y[before])
    hint = (" (the rule of thumb Tt = sqrt(Ti Td) is a starting point, not the answer)"
            if abs(Tt - TT_DEFAULT) < 0.02 else "")
    return spec_feedback(Tt, [
        ("overshoot <= 2 %", lambda a: (os_ <= 2.0, f"overshoot {os_:.1f} %{hint}")),
        ("2 % settling time <= 6 s", lambda a: (ts is not None and ts <= 6.0,
                                                f"settling time {ts:.2f} s" if ts is not None else "not settled")),
    ])


EXERCISES = (
    Exercise(
        id="4.1", title="a pulse transfer function by hand",
        statement=f"Sample $G(s) = {_EX1_K:g}/(s + {_EX1_A:g})$ behind a zero-order hold with $h = {_EX1_H:g}$ s. "
                  "The result is $H(z) = b/(z - a)$: give `[b, a]`.",
        checker=lambda ans: matrix_feedback(
            np.asarray(as_answer_array(ans), float).ravel(), _ex1_solution(), rtol=1e-4, what="[b, a]",
            known=[([_EX1_K * _EX1_H, 1 - _EX1_A * _EX1_H], "that is the forward-Euler approximation "
                    "s = (z - 1)/h, not the exact ZOH sampling: a = e^{-a h}, b = int_0^h e^{-a s} ds K"),
                   ([_EX1_K * (1 - math.exp(-_EX1_A * _EX1_H)), math.exp(-_EX1_A * _EX1_H)],
                    "the pole is right, the gain is not: int_0^h e^{-2 s} ds = (1 - e^{-2h})/2, so "
                    "b = (K/a)(1 - e^{-ah})")]),
        solution=_ex1_solution, expects="a list [b, a] of two numbers",
        worked="Phi_, Gamma_ = sd.zoh([[-2.0]], [[3.0]], 0.25)     # one state: dx/dt = -2 x + 3 u\n"
               "solution = [Gamma_[0, 0], Phi_[0, 0]]             # H(z) = Gamma/(z - Phi)\n"
               "print('b = 1.5 (1 - e^-0.5) =', round(solution[0], 6), ' a = e^-0.5 =', round(solution[1], 6))",
        wrong=(([0.75, 0.5], "forward-Euler"), ([3 * (1 - math.exp(-0.5)), math.exp(-0.5)], "the gain is not"),
               ("0.59", "expected numbers"))),
    Exercise(
        id="4.2", title="sampling zeros of a fast-sampled plant",
        statement="$G(s) = 6/((s+1)(s+2)(s+3)(s+4))$ is sampled with a zero-order hold and $h = 0.01$ s. Its pulse "
                  "transfer function has zeros although $G$ has none. Give them (three numbers, to 3 digits; "
                  "compute them, then compare with the $h \\to 0$ table).",
        checker=_ex2_check, solution=_ex2_solution, expects="an array of 3 zeros",
        worked="num_, den_ = sd.c2d_tf([6.0], np.poly([-1, -2, -3, -4]), 0.01)\n"
               "solution = np.sort(np.roots(num_).real)\n"
               "print('zeros at h = 0.01:', np.round(solution, 3), ' limits (B_4):', np.round(sd.sampling_zero_limits(4), 3))",
        wrong=((sd.sampling_zero_limits(3), "pole excess of 3"), ([], "sampling creates zeros"),
               (sd.sampling_zero_limits(4), "h -> 0 limits"),
               (np.exp(-np.array([1.0, 2.0, 3.0]) * 0.01), "do not map"))),
    Exercise(
        id="4.3", title="the largest sampling period for 45 degrees",
        statement="The continuous PID loop of this chapter has a phase margin of 63.6 deg at $\\omega_c$ = 1.62 rad/s. "
                  "Emulate the PID by Tustin's method. What is the largest $h$ (s) for which the sampled loop keeps a "
                  "phase margin of at least 45 deg? (Estimate it with the half-sample delay, then check it with "
                  "`ch.loop_margins(h, ch.design(h))`.)",
        checker=_ex3_check, solution=_ex3_solution, expects="a number: h in seconds",
        worked="est = 2 * np.radians(63.6 - 45) / 1.617             # hold as a delay h/2: w_c h/2 = 18.6 deg\n"
               "lo, hi = 0.05, 0.9                                  # then bisect on the exact margin\n"
               "for _ in range(25):\n"
               "    mid = 0.5 * (lo + hi)\n"
               "    lo, hi = (mid, hi) if ch.loop_margins(mid, ch.design(mid)).phase_margin >= 45 else (lo, mid)\n"
               "solution = lo\n"
               "print(f'estimate {est:.3f} s, exact {solution:.3f} s')",
        wrong=((0.8, "phase margin >= 45 deg is not met"), (0.1, "below 90 %"), ("a", "expected numbers"))),
    Exercise(
        id="4.4", title="deadbeat state feedback for the double integrator",
        statement="Sample the double integrator $\\ddot y = u$ with $h = 0.5$ s (state $x = (y, \\dot y)$). Find the "
                  "gain $L$ ($1\\times2$) of $u = -Lx$ that puts both eigenvalues of $\\Phi - \\Gamma L$ at 0 "
                  "(deadbeat: any initial state is at rest after two samples).",
        checker=lambda ans: matrix_feedback(
            ans, _ex4_solution(), rtol=1e-6, what="L",
            known=[([[1 / 0.25, 1 / 0.5]], "[1/h^2, 1/h] is the guess from the continuous double integrator; "
                                            "the sampled Gamma = [h^2/2, h] gives [1/h^2, 3/(2h)] (Ackermann)"),
                   ([[1.0, 1.5]], "that is the deadbeat gain for h = 1 s; the gain depends on h (here h = 0.5 s)")],
            sign_message="the sign: with u = -L x the gain is positive"),
        solution=_ex4_solution, expects="a 1 x 2 gain matrix",
        worked="Phi_, Gamma_ = sd.zoh([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], 0.5)\n"
               "solution = sd.ackermann(Phi_, Gamma_, [0.0, 0.0])\n"
               "M_ = Phi_ - Gamma_ @ solution\n"
               "print('L =', np.round(solution, 6).tolist(), ' largest |entry of (Phi - Gamma L)^2|:',\n"
               "      '< 1e-08' if np.abs(M_ @ M_).max() < 1e-8 else f'{np.abs(M_ @ M_).max():.2g}')",
        wrong=(([[4.0, 2.0]], "continuous double integrator"), ([[-4.0, -3.0]], "sign"),
               ([[1.0, 1.5]], "h = 1 s"), ([[4.0, 3.0, 0.0]], "shape"))),
    Exercise(
        id="4.5", title="tune the tracking time",
        statement="The motor of this chapter with the PID (`ch.PID_MOTOR`, $h$ = 0.1 s), a step $r = 1$, an actuator "
                  "limit $|u| \\le 0.3$ V and anti-windup by back-calculation. Choose the tracking time $T_t$ (s) so "
                  "that the overshoot is at most 2 % and the 2 % settling time at most 6 s (try "
                  "`ch.windup_run(0.3, 'back-calculation', Tt)` and `ch.step_metrics`).",
        checker=_ex5_spec, solution=lambda: 0.5, expects="a number: Tt in seconds",
        worked="for Tt_ in (2.0, ch.TT_DEFAULT, 0.8, 0.5):             # from slow tracking to fast\n"
               "    r_ = ch.windup_run(0.3, 'back-calculation', Tt_)\n"
               "    print(f'Tt = {Tt_:4.2f} s: overshoot %.1f %%, settling %.2f s' % ch.step_metrics(r_.t[r_.t < 25], r_.y[r_.t < 25]))\n"
               "solution = 0.5",
        wrong=((TT_DEFAULT, "rule of thumb"), (10.0, "overshoot <= 2 % is not met"), (-1.0, "positive"),
               ([1.0, 2.0], "one number"))),
)
