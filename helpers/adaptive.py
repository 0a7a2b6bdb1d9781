"""Chapter 7.1, *Adaptive control schemes*, made executable: gain scheduling, MRAS with the
MIT rule and an indirect self-tuning regulator (STR).

The seed describes the three schemes only in words (Figs. 7.2-7.4).  The examples follow
Astrom & Wittenmark, *Adaptive Control* (the seed's reference [1]):

* **Gain scheduling** -- the flow loop with a nonlinear valve ``f(u) = u^4`` in front of the
  process ``1/(s + 1)^3``: a PI controller tuned at one operating point against one whose gain
  is scheduled on the measured flow so that the small-signal loop gain stays constant.
* **MRAS, MIT rule** -- the first-order example: plant ``dy/dt = -a y + b u``, model
  ``dym/dt = -am ym + bm uc``, control ``u = theta1 uc - theta2 y`` and the MIT rule
  ``dtheta1/dt = -gamma (am/(p + am) uc) e``, ``dtheta2/dt = gamma (am/(p + am) y) e``,
  ``e = y - ym``.  The ideal parameters are ``theta1 = bm/b``, ``theta2 = (am - a)/b``.
* **Indirect STR** -- RLS (:func:`helpers.identification.rls` update) on a second-order
  discrete plant plus pole placement ``A R + B S = Am Ao`` at every step (no zero
  cancellation), the plant's parameters jumping mid-run.

The simulations are deterministic fixed-step loops (RK4 for MRAS), fast enough for a
widget callback.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .identification import _rls_step, check_lambda
from .validation import as_array, as_vector, check_int, check_scalar

# ----------------------------------------------------------------------------------------
# 1. Gain scheduling
# ----------------------------------------------------------------------------------------

#: The valve opening is limited to ``0 <= u <= VALVE_U_MAX`` (flow ``f(u) = u^4 <= 16``).
VALVE_U_MAX = 2.0


def valve(u):
    """The nonlinear valve of Astrom & Wittenmark's gain-scheduling example: flow ``f(u) = u^4``,
    the opening clipped to ``[0, VALVE_U_MAX]``."""
    return np.clip(as_array("u", u), 0.0, VALVE_U_MAX) ** 4


def valve_gain(v):
    """Local slope ``f'(u0) = 4 u0^3`` of the valve at the opening ``u0 = v^(1/4)`` that gives the
    steady flow ``v`` (in steady state ``y = v``, since the process ``1/(s+1)^3`` has unit gain)."""
    return 4.0 * as_array("v", v) ** 0.75


def _lag3(h: float):
    """Exact ZOH discretisation ``(Phi, Gamma)`` of ``1/(s+1)^3`` as three first-order lags in series;
    the output is the last state."""
    A = np.array([[-1.0, 0.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, -1.0]])
    M = scipy.linalg.expm(np.block([[A, np.array([[1.0], [0.0], [0.0]])], [np.zeros((1, 4))]]) * h)
    return M[:3, :3], M[:3, 3]


@dataclass
class ValveLoopResult:
    """History of the flow loop: time, set point ``r``, output ``y``, valve opening ``u``, flow
    ``v = f(u)`` and the controller gain ``kc`` in use (constant unless scheduled)."""

    t: np.ndarray
    r: np.ndarray
    y: np.ndarray
    u: np.ndarray
    v: np.ndarray
    kc: np.ndarray


def valve_loop(setpoint, *, y0: float, kc: float = 0.15, Ti: float = 1.0, scheduled: bool = False,
               y_design: float = 1.0, y_floor: float = 0.05, h: float = 0.02) -> ValveLoopResult:
    """Flow loop PI -> valve ``f(u) = u^4`` -> ``1/(s+1)^3``, started in steady state at ``y0``.

    The PI controller has its gain inside the integral, ``u = kc e + I``, ``dI/dt = kc e / Ti``
    (forward Euler), so a gain that changes does not bump the control signal; with constant
    ``kc`` it is the ordinary PI ``kc (e + (1/Ti) int e)``.  ``scheduled=True`` schedules the gain
    on the **measured** output: ``kc(y) = kc f'(y_design) / f'(max(y, y_floor))`` with the valve
    slope :func:`valve_gain`, i.e. ``kc (y_design / y)^(3/4)``, which keeps the small-signal loop
    gain ``kc f'`` at its value at ``y_design``.  The valve output is held over each step ``h``
    and the process is discretised exactly (ZOH), so for small ``h`` this is the continuous loop.

    Parameters
    ----------
    setpoint : array_like, shape (N,)
        Set point at each step ``t = k h``.
    y0 : float
        Initial steady state (``y = v = y0``, ``u = y0^(1/4)``), ``0 < y0 < VALVE_U_MAX^4``.

    Returns
    -------
    ValveLoopResult
        ``u`` is the opening actually applied (clipped to ``[0, VALVE_U_MAX]``; the integrator
        has no anti-windup, and the examples of the notebook never saturate).
    """
    r = as_vector("setpoint", setpoint)
    y0 = check_scalar("y0", y0, low=0.0, high=VALVE_U_MAX**4, low_open=True, high_open=True)
    kc0 = check_scalar("kc", kc, low=0.0, low_open=True)
    Ti = check_scalar("Ti", Ti, low=0.0, low_open=True)
    y_design = check_scalar("y_design", y_design, low=0.0, low_open=True)
    y_floor = check_scalar("y_floor", y_floor, low=0.0, low_open=True)
    h = check_scalar("h", h, low=0.0, low_open=True)
    Phi, Gam = _lag3(h)
    n = r.size
    x = np.full(3, y0)
    integ = y0 ** 0.25
    g_design = float(valve_gain(y_design))
    Y, U, V, KC = (np.empty(n) for _ in range(4))
    for k in range(n):
        y = float(x[2])
        e = float(r[k]) - y
        kc_k = kc0 * g_design / float(valve_gain(max(y, y_floor))) if scheduled else kc0
        u = min(max(kc_k * e + integ, 0.0), VALVE_U_MAX)
        v = u**4
        Y[k], U[k], V[k], KC[k] = y, u, v, kc_k
        integ += h * kc_k * e / Ti
        x = Phi @ x + Gam * v
    return ValveLoopResult(np.arange(n) * h, r, Y, U, V, KC)


# ----------------------------------------------------------------------------------------
# 2. MRAS with the MIT rule
# ----------------------------------------------------------------------------------------

MRAS_PLANT = {"a": 1.0, "b": 0.5, "am": 2.0, "bm": 2.0}


@dataclass
class MRASResult:
    """Time history of the MIT-rule MRAS; ``theta`` has columns ``theta1, theta2``."""

    t: np.ndarray
    uc: np.ndarray
    y: np.ndarray
    ym: np.ndarray
    u: np.ndarray
    theta: np.ndarray
    theta_ideal: np.ndarray
    status: str  # "ok", "runaway" (|theta| exceeded theta_max) or "diverged" (|y| > 1e6)

    @property
    def diverged(self) -> bool:
        return self.status != "ok"


def square_wave(t, period: float = 20.0, amplitude: float = 1.0) -> np.ndarray:
    """``+amplitude`` on the first half of each period, ``-amplitude`` on the second."""
    t = as_array("t", t)
    period = check_scalar("period", period, low=0.0, low_open=True)
    amplitude = check_scalar("amplitude", amplitude)
    return np.where(np.mod(t, period) < period / 2, amplitude, -amplitude)


def mras_mit(gamma: float, *, t_end: float = 100.0, h: float = 0.02, amplitude: float = 1.0,
             period: float = 20.0, theta0=(0.0, 0.0), a: float = 1.0, b: float = 0.5,
             am: float = 2.0, bm: float = 2.0, theta_max: float = 100.0, b_sign: float = 1.0) -> MRASResult:
    """Simulate the MIT-rule MRAS of the first-order example (RK4, output every ``h``).

    States: ``y, ym, theta1, theta2`` and the two sensitivity filters
    ``f1 = am/(p + am) uc``, ``f2 = am/(p + am) y``.  The square-wave command switches on
    step boundaries when ``period / 2`` is a multiple of ``h``.  Each output step is split
    into substeps so that (local rate) x (substep) <= 0.5, which keeps RK4 accurate and
    stable when the adapted gains become large.

    Parameters
    ----------
    gamma : float
        Adaptation gain, ``>= 0``.
    t_end, h : float
        Horizon and step.

    theta_max : float
        The run stops with status ``"runaway"`` when ``|theta1|`` or ``|theta2|`` exceeds it
        (the adapted gains have run away; continuing would only need ever smaller steps).
    b_sign : {1, -1}
        The sign of ``b`` the rule assumes.  The exact sensitivities are
        ``de/dtheta1 = b/(p + a + b theta2) uc ~ (b/am) am/(p + am) uc``: the rule absorbs
        ``|b|/am`` into ``gamma`` but must know the sign of ``b`` (it uses ``b_sign gamma``).

    Returns
    -------
    MRASResult
        ``status`` is ``"ok"``, ``"runaway"`` or ``"diverged"`` (``|y| > 1e6``); after a stop the
        remaining samples are NaN.
    """
    gamma = check_scalar("gamma", gamma, low=0.0)
    h = check_scalar("h", h, low=0.0, low_open=True)
    t_end = check_scalar("t_end", t_end, low=0.0, low_open=True)
    for name, v in (("a", a), ("b", b), ("am", am), ("bm", bm), ("amplitude", amplitude), ("period", period)):
        check_scalar(name, v)
    if b == 0 or am <= 0:
        raise ValueError("b: must be nonzero and am > 0")
    if b_sign not in (1, -1):
        raise ValueError(f"b_sign: must be 1 or -1, got {b_sign!r}")
    g_rule = gamma * b_sign
    n = int(round(t_end / h)) + 1
    t = np.arange(n) * h
    uc = square_wave(t, period, amplitude)
    th1, th2 = (float(v) for v in as_vector("theta0", theta0, size=2))
    y = ym = f1 = f2 = 0.0
    Y, YM, U = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    TH = np.full((n, 2), np.nan)
    status = "ok"
    theta_max = check_scalar("theta_max", theta_max, low=0.0, low_open=True)

    def rhs(y_, ym_, t1, t2, f1_, f2_, c):
        e_ = y_ - ym_
        return (-a * y_ + b * (t1 * c - t2 * y_), -am * ym_ + bm * c, -g_rule * f1_ * e_,
                g_rule * f2_ * e_, am * (c - f1_), am * (y_ - f2_))

    s = [y, ym, th1, th2, f1, f2]
    sqrt, ceil, isfinite = math.sqrt, math.ceil, math.isfinite
    for k in range(n):
        c = float(uc[k])
        Y[k], YM[k], TH[k, 0], TH[k, 1] = s[0], s[1], s[2], s[3]
        U[k] = s[2] * c - s[3] * s[0]
        if not (isfinite(s[0]) and abs(s[0]) <= 1e6) or max(abs(s[2]), abs(s[3])) > theta_max:
            status = "diverged" if not (isfinite(s[0]) and abs(s[0]) <= 1e6) else "runaway"
            Y[k] = YM[k] = U[k] = np.nan
            TH[k] = np.nan
            break
        # Substeps keep RK4 accurate when the adapted loop becomes fast (large theta2) or the
        # adaptation oscillates quickly (large gamma): |rate| * dt <= 0.5.
        rate = abs(a + b * s[3]) + am + sqrt(gamma * abs(b) * (s[4] ** 2 + s[5] ** 2))
        n_sub = max(1, ceil(h * rate / 0.5))
        dt = h / n_sub
        hd, d6 = 0.5 * dt, dt / 6.0
        for _ in range(n_sub):   # classical RK4, written out (the widget redraws 5000 steps per call)
            s0, s1, s2, s3, s4, s5 = s
            a0, a1, a2, a3, a4, a5 = rhs(s0, s1, s2, s3, s4, s5, c)
            b0, b1, b2, b3, b4, b5 = rhs(s0 + hd * a0, s1 + hd * a1, s2 + hd * a2, s3 + hd * a3,
                                         s4 + hd * a4, s5 + hd * a5, c)
            c0, c1, c2, c3, c4, c5 = rhs(s0 + hd * b0, s1 + hd * b1, s2 + hd * b2, s3 + hd * b3,
                                         s4 + hd * b4, s5 + hd * b5, c)
            e0, e1, e2, e3, e4, e5 = rhs(s0 + dt * c0, s1 + dt * c1, s2 + dt * c2, s3 + dt * c3,
                                         s4 + dt * c4, s5 + dt * c5, c)
            s = [s0 + d6 * (a0 + 2 * b0 + 2 * c0 + e0), s1 + d6 * (a1 + 2 * b1 + 2 * c1 + e1),
                 s2 + d6 * (a2 + 2 * b2 + 2 * c2 + e2), s3 + d6 * (a3 + 2 * b3 + 2 * c3 + e3),
                 s4 + d6 * (a4 + 2 * b4 + 2 * c4 + e4), s5 + d6 * (a5 + 2 * b5 + 2 * c5 + e5)]
    return MRASResult(t, uc, Y, YM, U, TH, np.array([bm / b, (am - a) / b]), status)


# ----------------------------------------------------------------------------------------
# 3. Indirect self-tuning regulator
# ----------------------------------------------------------------------------------------

#: Sampled ``1 / (s (s + 1))`` with h = 0.5 (Astrom & Wittenmark, Example 3.1): a1, a2, b0, b1.
STR_PLANT = (-1.6065, 0.6065, 0.1065, 0.0902)
#: The plant after the jump: gain doubled and a faster pole.
STR_PLANT_AFTER = (-1.3, 0.4, 0.25, 0.18)
#: Desired closed-loop polynomial q^2 + am1 q + am2 (omega = 1, zeta = 0.7 at h = 0.5).
STR_AM = (-1.3205, 0.4966)


def pole_placement(a1, a2, b0, b1, am1, am2, ao: float = 0.0):
    """Solve ``A R + B S = Am Ao`` for ``R = q + r1``, ``S = s0 q + s1`` and ``T = t0 Ao``.

    ``A = q^2 + a1 q + a2``, ``B = b0 q + b1``, ``Am = q^2 + am1 q + am2``, ``Ao = q + ao``;
    ``t0 = Am(1) / B(1)`` gives unit static gain from the command.

    Returns
    -------
    r1, s0, s1, t0 : float

    Raises
    ------
    ValueError
        ``"B: ..."`` if ``A`` and ``B`` have (nearly) a common factor -- the Sylvester matrix
        is singular -- or ``B(1) = 0``.
    """
    for name, value in zip(("a1", "a2", "b0", "b1", "am1", "am2", "ao"), (a1, a2, b0, b1, am1, am2, ao)):
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            check_scalar(name, value)                 # raises "<name>: must be a real number"
    M = np.array([[1.0, b0, 0.0], [a1, b1, b0], [a2, 0.0, b1]])
    rhs = np.array([am1 + ao - a1, am2 + am1 * ao - a2, am2 * ao])
    if not np.all(np.isfinite(M)):
        raise ValueError("a1: plant parameters must be finite")
    if abs(np.linalg.det(M)) < 1e-10 * max(1.0, np.abs(M).max()) ** 3:
        raise ValueError("B: A and B have a common factor (Sylvester matrix singular); no unique solution")
    B1 = b0 + b1
    if abs(B1) < 1e-12:
        raise ValueError("B: B(1) = 0, the static gain t0 is undefined")
    r1, s0, s1 = np.linalg.solve(M, rhs)
    t0 = (1.0 + am1 + am2) / B1
    return float(r1), float(s0), float(s1), float(t0)


@dataclass
class STRResult:
    """History of an STR run: time, reference ``uc``, output ``y``, desired ``ym``, control ``u``,
    estimates ``theta`` (N, 4) and true parameters ``theta_true`` (N, 4), ``[a1, a2, b0, b1]``."""

    t: np.ndarray
    uc: np.ndarray
    y: np.ndarray
    ym: np.ndarray
    u: np.ndarray
    theta: np.ndarray
    theta_true: np.ndarray


def str_indirect(N: int = 400, *, jump_at: int | None = 200, lam: float = 0.98, sigma: float = 0.005,
                 seed: int = 0, theta0=(0.0, 0.0, 0.01, 0.2), p0: float = 100.0, u_max: float = 20.0,
                 period: int = 50, command=None) -> STRResult:
    """Indirect STR: RLS with forgetting ``lam`` + pole placement, plant jumping at ``jump_at``.

    At each sample: measure ``y(k)``; update ``theta_hat = [a1, a2, b0, b1]`` by RLS with the
    regressor ``[-y(k-1), -y(k-2), u(k-1), u(k-2)]``; solve :func:`pole_placement` (keeping the
    previous controller if it fails); apply ``u(k) = -r1 u(k-1) + t0 uc(k) - s0 y(k) - s1 y(k-1)``
    (``Ao = q``), clipped to ``|u| <= u_max``.  ``ym`` is the response the same design gives
    when the parameters are known, ``ym = t0 B(q) / Am(q) uc`` with the true ``B`` (the
    plant zero is not cancelled, so it stays in the desired response).  The command ``uc`` is a
    square wave of ``period`` samples unless ``command`` (``N`` samples) is given.
    """
    N = check_int("N", N, low=10)
    lam = check_lambda(lam)
    sigma = check_scalar("sigma", sigma, low=0.0)
    rng = np.random.default_rng(seed)
    am1, am2 = STR_AM
    t = np.arange(N)
    uc = np.where((t // (period // 2)) % 2 == 0, 1.0, -1.0) if command is None else as_vector("command", command, size=N)
    true = np.array([STR_PLANT if (jump_at is None or k < jump_at) else STR_PLANT_AFTER for k in range(N)])
    theta = as_vector("theta0", theta0, size=4).copy()
    P = p0 * np.eye(4)
    y, u, ym = np.zeros(N), np.zeros(N), np.zeros(N)
    est = np.zeros((N, 4))
    ctrl = (0.0, 0.0, 0.0, 0.0)
    noise = sigma * rng.standard_normal(N)
    for k in range(N):
        a1, a2, b0, b1 = true[k]
        past = lambda x, i: x[k - i] if k - i >= 0 else 0.0  # noqa: E731
        y[k] = -a1 * past(y, 1) - a2 * past(y, 2) + b0 * past(u, 1) + b1 * past(u, 2) + noise[k]
        t0_true = (1 + am1 + am2) / (b0 + b1)
        ym[k] = -am1 * past(ym, 1) - am2 * past(ym, 2) + t0_true * (b0 * past(uc, 1) + b1 * past(uc, 2))
        phi = np.array([-past(y, 1), -past(y, 2), past(u, 1), past(u, 2)])
        theta, P = _rls_step(theta, P, phi, y[k] - phi @ theta, lam)      # (7.17)-(7.20), chapter 7's RLS
        est[k] = theta
        try:
            ctrl = pole_placement(*theta, am1, am2)
        except ValueError:
            pass
        r1, s0, s1, t0 = ctrl
        u[k] = float(np.clip(-r1 * past(u, 1) + t0 * uc[k] - s0 * y[k] - s1 * past(y, 1), -u_max, u_max))
    return STRResult(t, uc, y, ym, u, est, true)


