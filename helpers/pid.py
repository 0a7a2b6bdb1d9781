"""Chapter 1 (empty in the seed): PID control -- the ideal and the practical form, and tuning rules.

* the standard (ISA, non-interacting) form ``Kc (1 + 1/(Ti s) + Td s)`` and its practical version
  with a first-order derivative filter (Astrom & Murray, *Feedback Systems*, 2nd ed. 2021, Ch. 11;
  Ogata, *Modern Control Engineering*, 5th ed. 2010, Sec. 8-1);
* Ziegler-Nichols 1942 rules, step-response and ultimate-gain methods (Ogata Sec. 8-2, Tables 8-1
  and 8-2; Example 8-1 is reproduced in the tests);
* AMIGO rules (K. J. Astrom, T. Hagglund, "Revisiting the Ziegler-Nichols step response method
  for PID control", J. Process Control 14 (2004) 635-650; *Advanced PID Control*, ISA 2006),
  the modern rule: designed for a maximum sensitivity of about 1.4 instead of ZN's quarter-amplitude
  decay.

The plant features the rules need come from :func:`ultimate_gain` (root-locus imaginary-axis
crossing, exact) and :func:`reaction_curve` (tangent at the inflection point of the exact step
response). Notation as in the notebook: controller gain ``Kc`` (Ogata's Kp, which the notebook
keeps for the position error constant), plant ``G``, model ``k e^{-theta s}/(1 + tau s)``
(Ogata's K, L, T), derivative-filter factor ``Nf``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize

from .classic import (TransferFunction, _check_locus_loop, check_proper, closed_loop_poles, dc_gain, default_time,
                      expm_small, impulse_response, locus_rules, poles, state_space, step_response, tf, zpk_gain)
from .validation import check_scalar



INF = float("inf")


def pid(Kc: float, Ti: float = INF, Td: float = 0.0, Nf: float = INF) -> TransferFunction:
    """PID controller in the standard (ISA, non-interacting) form (AM Sec. 11.1, Ogata Sec. 8-1).

    ``Nf = inf``: ideal form ``Kc (1 + 1/(Ti s) + Td s)`` (improper when ``Td > 0``);
    finite ``Nf``: practical form ``Kc (1 + 1/(Ti s) + Td s / (1 + Td s / Nf))``: the derivative
    is filtered with time constant ``Td/Nf`` (``Nf`` = 2..20 in practice, AM Sec. 11.5), so its
    high-frequency gain is ``Kc (1 + Nf)`` instead of unbounded. ``Ti = inf`` drops the integral action.
    The parallel gains are ``kp = Kc``, ``ki = Kc/Ti``, ``kd = Kc Td``.
    """
    Kc = check_scalar("Kc", Kc)
    if Ti != INF:
        Ti = check_scalar("Ti", Ti, low=0.0, low_open=True)
    Td = check_scalar("Td", Td, low=0.0)
    if Nf != INF:
        Nf = check_scalar("Nf", Nf, low=0.0, low_open=True)
    C = tf([Kc], [1.0])
    if Ti != INF:
        C = C + tf([Kc], [Ti, 0.0])
    if Td > 0:
        C = C + (tf([Kc * Td, 0.0], [1.0]) if Nf == INF else tf([Kc * Td, 0.0], [Td / Nf, 1.0]))
    return C


@dataclass(frozen=True)
class PIDSettings:
    """Standard-form PID parameters from a tuning rule (``Ti = inf``: no integral, ``Td = 0``: no derivative)."""

    Kc: float
    Ti: float
    Td: float
    rule: str

    def tf(self, Nf: float = INF) -> TransferFunction:
        return pid(self.Kc, self.Ti, self.Td, Nf)


def ultimate_gain(G) -> tuple[float, float]:
    """Ultimate gain ``Ku`` and frequency ``wu`` of the proportional loop ``K G``: the smallest gain at
    which a pair of closed-loop poles reaches the imaginary axis (Ogata Sec. 8-2, second method;
    computed from the root-locus crossings, i.e. Routh's boundary, not by raising K in a simulation).

    Returns ``(Ku, wu)``; the ultimate period is ``Pu = 2 pi / wu``.
    """
    G = _check_locus_loop(G, "G")
    if not np.all(closed_loop_poles(G, 1e-9 * max(1.0, 1.0 / max(abs(zpk_gain(G)), 1e-300))).real < 0):
        raise ValueError("G: the loop K G is unstable for small K > 0; the ultimate-gain experiment starts "
                         "from a stable proportional loop")
    rules = locus_rules(G)
    osc = [(k, w) for k, w in zip(rules.crossing_K, rules.crossing_omega) if w > 0]
    if not osc:
        raise ValueError("G: the loop K G never reaches the imaginary axis with w > 0 for K > 0, so there is no "
                         "ultimate gain (e.g. a first- or second-order lag)")
    k, w = min(osc)
    return float(k), float(w)


@dataclass(frozen=True)
class ReactionCurve:
    """First-order-plus-dead-time features ``k e^{-theta s}/(1 + tau s)`` of a step response by the
    tangent at the inflection point (Ziegler-Nichols' process reaction curve; AM Sec. 11.3,
    Ogata Sec. 8-2 first method, where they are called K, L, T)."""

    k: float            # static gain
    theta: float        # apparent dead time: where the tangent crosses 0
    tau: float          # apparent time constant: the tangent climbs from 0 to k in tau
    a: float            # k theta / tau, the tangent's intercept below 0 at t = 0
    t_inflection: float
    slope: float


def reaction_curve(G) -> ReactionCurve:
    """Tangent construction on the exact step response of a stable ``G`` with positive DC gain.

    The steepest slope is the maximum of the impulse response ``h(t) = C e^{At} B``; it is found on a
    grid and refined by ``brentq`` on ``h'(t) = C A e^{At} B``.
    """
    G = check_proper("G", G, strict=True)
    if np.any(poles(G).real >= -1e-12):
        raise ValueError("G: the reaction-curve method needs a stable plant (all poles in Re s < 0)")
    k = dc_gain(G)
    if not k > 0:
        raise ValueError(f"G: the reaction-curve method needs a positive DC gain, got {k:.4g}")
    G0 = tf(G.num, G.den)                          # the delay-free part; a dead time shifts the curve
    t = default_time(G0, 4000)
    h = impulse_response(G0, t)
    i = int(np.argmax(h))
    if i == 0:
        raise ValueError("G: the step response is steepest at t = 0 (apparent dead time 0); the "
                         "Ziegler-Nichols step method needs an S-shaped response")
    A, B, C, _ = state_space(G0)

    def dh(s):
        return (C @ A @ expm_small(A * s) @ B).item()

    lo, hi = t[i - 1], t[min(i + 1, t.size - 1)]
    ti = scipy.optimize.brentq(dh, lo, hi, xtol=1e-13) if dh(lo) * dh(hi) < 0 else t[i]
    slope = (C @ expm_small(A * ti) @ B).item()
    y_ti = float(step_response(G0, [0.0, ti])[1])
    ti_total = ti + G.delay
    theta = ti_total - y_ti / slope
    tau = k / slope
    return ReactionCurve(k=float(k), theta=float(theta), tau=float(tau), a=float(k * theta / tau),
                         t_inflection=float(ti_total), slope=slope)


_ZN_ULT = {"P": (0.5, INF, 0.0), "PI": (0.45, 1 / 1.2, 0.0), "PID": (0.6, 0.5, 0.125)}
_ZN_STEP = {"P": (1.0, INF, 0.0), "PI": (0.9, 1 / 0.3, 0.0), "PID": (1.2, 2.0, 0.5)}


def _kind(kind):
    if kind not in ("P", "PI", "PID"):
        raise ValueError(f"kind: must be 'P', 'PI' or 'PID', got {kind!r}")
    return kind


def ziegler_nichols_ultimate(Ku: float, Pu: float, kind: str = "PID") -> PIDSettings:
    """Ziegler-Nichols ultimate-gain (frequency-response) rule, Ogata Table 8-2:
    P ``Kc = 0.5 Ku``; PI ``0.45 Ku, Ti = Pu/1.2``; PID ``0.6 Ku, Pu/2, Td = Pu/8``."""
    Ku = check_scalar("Ku", Ku, low=0.0, low_open=True)
    Pu = check_scalar("Pu", Pu, low=0.0, low_open=True)
    c, ti, td = _ZN_ULT[_kind(kind)]
    return PIDSettings(Kc=c * Ku, Ti=ti * Pu, Td=td * Pu, rule=f"Ziegler-Nichols ultimate gain ({kind})")


def ziegler_nichols_step(k: float, theta: float, tau: float, kind: str = "PID") -> PIDSettings:
    """Ziegler-Nichols step-response rule with ``a = k theta / tau`` (Ogata Table 8-1, written there
    for k = 1 with L = theta, T = tau): P ``1/a``; PI ``0.9/a, Ti = theta/0.3``; PID ``1.2/a, 2 theta,
    theta/2``."""
    k = check_scalar("k", k, low=0.0, low_open=True)
    theta = check_scalar("theta", theta, low=0.0, low_open=True)
    tau = check_scalar("tau", tau, low=0.0, low_open=True)
    c, ti, td = _ZN_STEP[_kind(kind)]
    a = k * theta / tau
    return PIDSettings(Kc=c / a, Ti=ti * theta, Td=td * theta, rule=f"Ziegler-Nichols step response ({kind})")


def amigo_step(k: float, theta: float, tau: float, kind: str = "PID") -> PIDSettings:
    """AMIGO rules for the model ``k e^{-theta s}/(1 + tau s)`` (Astrom & Hagglund 2004, and
    *Advanced PID Control*, ISA 2006, Ch. 7, where theta = L and tau = T), fitted to give a maximum
    sensitivity near 1.4 on a large test batch of processes:

    PI:  ``Kc = 0.15/k + (0.35 - theta tau/(theta + tau)^2) tau/(k theta)``,
    ``Ti = 0.35 theta + 13 theta tau^2/(tau^2 + 12 theta tau + 7 theta^2)``;
    PID: ``Kc = (0.2 + 0.45 tau/theta)/k``, ``Ti = (0.4 theta + 0.8 tau) theta/(theta + 0.1 tau)``,
    ``Td = 0.5 theta tau/(0.3 theta + tau)``.
    """
    k = check_scalar("k", k, low=0.0, low_open=True)
    th = check_scalar("theta", theta, low=0.0, low_open=True)
    ta = check_scalar("tau", tau, low=0.0)
    if kind == "PI":
        Kc = 0.15 / k + (0.35 - th * ta / (th + ta) ** 2) * ta / (k * th)
        Ti = 0.35 * th + 13 * th * ta ** 2 / (ta ** 2 + 12 * th * ta + 7 * th ** 2)
        return PIDSettings(Kc=float(Kc), Ti=float(Ti), Td=0.0, rule="AMIGO (PI)")
    if kind == "PID":
        Kc = (0.2 + 0.45 * ta / th) / k
        Ti = (0.4 * th + 0.8 * ta) * th / (th + 0.1 * ta)
        Td = 0.5 * th * ta / (0.3 * th + ta)
        return PIDSettings(Kc=float(Kc), Ti=float(Ti), Td=float(Td), rule="AMIGO (PID)")
    raise ValueError(f"kind: must be 'PI' or 'PID' (AMIGO has no P rule), got {kind!r}")
