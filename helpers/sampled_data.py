"""Chapter 4 (empty in the seed): computer-controlled systems.

The seed's chapter 4 ("Computer Controlled System") has a title and nothing else; its
chapter 3 says that digital signal processing is the basis of it.  This module is built
from the two standard references:

* [AW]  K. J. Åström and B. Wittenmark, *Computer-Controlled Systems: Theory and Design*,
  3rd ed., Prentice Hall, 1997 (Dover reprint 2011).
* [FPW] G. F. Franklin, J. D. Powell and M. L. Workman, *Digital Control of Dynamic
  Systems*, 3rd ed., Addison-Wesley, 1998.

Layers:

1. **Sampling a continuous plant** ([AW] §2.3, [FPW] §4.3 and §6.3): :func:`zoh` (the one
   zero-order-hold implementation of the project, one matrix exponential of an augmented
   matrix; ``helpers.lqr.c2d`` is this function), :func:`foh` (triangle hold),
   :func:`zoh_delay` (a delay that is a fraction of ``h``, augmented state), :func:`c2d_tf`
   (pulse transfer functions), :func:`pole_map` (``z = e^{s h}``), the sampling zeros of
   ``1/s^n`` (:func:`euler_frobenius`, :func:`sampling_zero_limits`).
2. **Emulation of a continuous controller** ([AW] §8.2, [FPW] ch. 6): forward and backward
   Euler, Tustin with and without pre-warping, matched pole-zero, ZOH and FOH equivalents,
   all through :func:`c2d_tf`; two-degree-of-freedom controllers with
   :func:`emulate_controller`.
3. **Frequency response and margins**: :func:`freqresp`, :func:`margins` (continuous or
   sampled loops), :func:`zoh_phase_lag`, :func:`alias_frequency`,
   :func:`antialias_filter`, :func:`with_prefilter`.
4. **Direct discrete design** ([AW] ch. 4-5): :func:`diophantine`,
   :func:`pole_placement` (polynomial R, S, T design, optionally cancelling the plant
   zeros), :func:`deadbeat`, :func:`ackermann` (state feedback).
5. **Simulation of the sampled-data loop**: :func:`simulate_loop` (a linear RST loop,
   outputs at the samples and between them, exact), :func:`continuous_loop` (the
   continuous-controller reference), :func:`closed_loop_ss`, :func:`noise_gain`.
6. **The discrete PID in practice** ([AW] §8.5, §9.4-9.5): :class:`PID`,
   :func:`pid_polynomials`, :func:`derivative_coefficients`, :func:`pid_rst`,
   :func:`pid_loop` (saturation, anti-windup by back-calculation or conditional
   integration, manual mode and bumpless transfer, ADC quantisation) and
   :func:`quantize`.

Conventions: polynomials are numpy coefficient arrays in *descending* powers (``np.polyval``
order) of ``s`` or ``z``; a transfer function is ``(num, den)``.  The sampling period is
``h`` (as in [AW]; [FPW] write ``T``).  The controller is ``R(z) u = T(z) r - S(z) y``
([AW] ch. 5).  The continuous plant is ``dx/dt = A x + B u, y = C x``, its sampled form
``x(k+1) = Phi x(k) + Gamma u(k)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.signal

from .validation import check_instance
from .validation import as_complex, as_matrix, as_vector, check_int, check_scalar

#: The methods of :func:`c2d_tf`.
METHODS = ("zoh", "foh", "euler", "backward", "tustin", "prewarp", "matched")
#: Anti-windup schemes of :func:`pid_loop`.
ANTI_WINDUP = ("none", "back-calculation", "conditional")

# ----------------------------------------------------------------------------------------
# 0. Argument checks
# ----------------------------------------------------------------------------------------


def _floats(name: str, value) -> np.ndarray:
    """``value`` as a float array, or a ``ValueError`` that names the argument (e.g. a string)."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be numeric (an array of real numbers), got {value!r}") from None


def _signal(name: str, value, size: int | None = None) -> np.ndarray:
    """A finite 1-D sequence of samples (a scalar is one sample)."""
    return as_vector(name, np.atleast_1d(_floats(name, value)), size=size)


def check_h(h, name: str = "h") -> float:
    """The sampling period: a finite real number ``> 0``."""
    return check_scalar(name, h, low=0.0, low_open=True)


def check_plant(A, B, C=None, *, names=("A", "B", "C")):
    """``A`` square and finite, ``B`` with as many rows, ``C`` (optional) with as many columns.

    ``names``: the caller's argument names for the messages (``("Phi", "Gamma", "C")`` for a sampled plant).
    """
    nA, nB, nC = names
    A = as_matrix(nA, _floats(nA, A), square=True)
    B = as_matrix(nB, _floats(nB, B))
    if B.shape[0] != A.shape[0]:
        raise ValueError(f"{nB}: must have {A.shape[0]} rows to match {nA} {A.shape}, got shape {B.shape}")
    if C is None:
        return A, B
    C = as_matrix(nC, _floats(nC, C), shape=(None, A.shape[0]))
    return A, B, C


_SAMPLED = ("Phi", "Gamma", "C")
#: What the object arguments must be (for check_instance's messages).
_RST, _PID = "an RST controller (helpers.sampled_data.RST)", "a PID (helpers.sampled_data.PID)"


def check_poly(name: str, p) -> np.ndarray:
    """A finite, non-zero polynomial; leading zeros are stripped."""
    p = _signal(name, p)
    nz = np.flatnonzero(p)
    if nz.size == 0:
        raise ValueError(f"{name}: must be a non-zero polynomial, got all zeros")
    return p[nz[0]:]


def check_tf(num, den, *, proper: bool = True):
    """``(num, den)`` stripped of leading zeros, ``den`` monic, ``deg num <= deg den``."""
    num, den = check_poly("num", num), check_poly("den", den)
    if proper and num.size > den.size:
        raise ValueError(f"num: degree {num.size - 1} must be <= degree {den.size - 1} of den "
                         "(a proper transfer function)")
    lead = den[0]
    return num / lead, den / lead


def _check_method(method: str) -> str:
    if method not in METHODS:
        raise ValueError(f"method: must be one of {METHODS}, got {method!r}")
    return method


# ----------------------------------------------------------------------------------------
# 1. Sampling a continuous plant
# ----------------------------------------------------------------------------------------


def zoh(A, B, h: float):
    """Zero-order-hold sampling ``Phi = e^{A h}``, ``Gamma = int_0^h e^{A s} ds B``.

    One matrix exponential of the augmented matrix ``[[A, B], [0, 0]] h``, whose upper
    blocks are ``Phi`` and ``Gamma`` ([AW] §2.3; [FPW] §4.3.3).  Exact for a piecewise
    constant input; this is the project's only ZOH implementation (``helpers.lqr.c2d``).

    Returns
    -------
    Phi, Gamma : ndarray
    """
    A, B = check_plant(A, B)
    h = check_h(h)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = scipy.linalg.expm(M * h)
    return E[:n, :n], E[:n, n:]


def foh(A, B, C, D, h: float):
    """First-order-hold (triangle-hold) equivalent ([FPW] §6.3.2).

    The input is interpolated linearly between samples.  With
    ``expm([[A h, B h, 0], [0, 0, I], [0, 0, 0]]) = [[Phi, Gamma1, Gamma2], ...]`` the state
    obeys ``x(k+1) = Phi x(k) + Gamma1 u(k) + Gamma2 (u(k+1) - u(k))``; the causal
    realisation uses ``xi = x - Gamma2 u``.

    Returns
    -------
    Phi, Gamma, Cd, Dd : ndarray
        ``Gamma = Gamma1 + (Phi - I) Gamma2``, ``Cd = C``, ``Dd = D + C Gamma2``.
    """
    A, B, C = check_plant(A, B, C)
    D = as_matrix("D", _floats("D", D), shape=(C.shape[0], B.shape[1]))
    h = check_h(h)
    n, m = B.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n], M[:n, n:n + m], M[n:n + m, n + m:] = A * h, B * h, np.eye(m)
    E = scipy.linalg.expm(M)
    Phi, G1, G2 = E[:n, :n], E[:n, n:n + m], E[:n, n + m:]
    return Phi, G1 + (Phi - np.eye(n)) @ G2, C, D + C @ G2


def _split_delay(tau: float, h: float):
    """``tau = d h + frac`` with integer ``d >= 0`` and ``0 <= frac < h`` (snapped to the grid)."""
    q = tau / h
    d = math.floor(q + 1e-12)
    frac = tau - d * h
    if abs(frac) <= 1e-12 * max(1.0, tau):
        frac = 0.0
    return d, max(frac, 0.0)


def zoh_delay(A, B, h: float, tau: float):
    """ZOH sampling of ``dx/dt = A x + B u(t - tau)``, any delay ``tau >= 0`` ([AW] §2.3).

    Write ``tau = d h + tau'`` with ``0 <= tau' < h``.  Over one period the held input
    changes at ``tau'`` after the sample, so ([AW] §2.3, "systems with time delay";
    [FPW] §4.3.4)::

        x(k+1) = Phi x(k) + Gamma1 u(k-d-1) + Gamma0 u(k-d),
        Gamma0 = int_0^{h-tau'} e^{A s} ds B,   Gamma1 = e^{A(h-tau')} int_0^{tau'} e^{A s} ds B.

    The past inputs become states: the augmented state is
    ``[x(k); u(k-p); ...; u(k-1)]`` with ``p = d + (1 if tau' > 0 else 0)`` stored inputs.
    ``tau = 0`` gives :func:`zoh`.

    Returns
    -------
    Phi_a, Gamma_a : ndarray
        Of sizes ``(n + p m)`` square and ``(n + p m) x m``.
    """
    A, B = check_plant(A, B)
    h = check_h(h)
    tau = check_scalar("tau", tau, low=0.0)
    n, m = B.shape
    d, frac = _split_delay(tau, h)
    if frac > 0:
        E0, G0 = zoh(A, B, h - frac)
        Ef, Gf = zoh(A, B, frac)
        Phi = E0 @ Ef
        lags = {d: G0, d + 1: E0 @ Gf}
    else:
        Phi, G = zoh(A, B, h)
        lags = {d: G}
    p = max(lags)
    N = n + p * m
    Phi_a, Gamma_a = np.zeros((N, N)), np.zeros((N, m))
    Phi_a[:n, :n] = Phi

    def slot(lag):  # columns of u(k - lag) in the augmented state, oldest first
        i = n + (p - lag) * m
        return slice(i, i + m)

    for lag, G in lags.items():
        if lag == 0:
            Gamma_a[:n] = G
        else:
            Phi_a[:n, slot(lag)] = G
    for lag in range(2, p + 1):  # shift register: u(k-lag+1) moves into the slot of lag
        Phi_a[slot(lag), slot(lag - 1)] = np.eye(m)
    if p >= 1:
        Gamma_a[slot(1)] = np.eye(m)
    return Phi_a, Gamma_a


def ss_to_tf(Phi, Gamma, C, D=None):
    """Transfer function ``C (zI - Phi)^{-1} Gamma + D`` of a SISO model, ``(num, den)``."""
    Phi, Gamma, C = check_plant(Phi, Gamma, C, names=_SAMPLED)
    if Gamma.shape[1] != 1 or C.shape[0] != 1:
        raise ValueError(f"Gamma, C: a SISO model is needed, got {Gamma.shape[1]} inputs and {C.shape[0]} outputs")
    D = np.zeros((1, 1)) if D is None else as_matrix("D", _floats("D", D), shape=(1, 1))
    num, den = scipy.signal.ss2tf(Phi, Gamma, C, D)
    num = np.trim_zeros(np.where(np.abs(num[0]) <= 1e-14 * max(1.0, np.max(np.abs(num[0]))), 0.0, num[0]), "f")
    return (num if num.size else np.zeros(1)), den


def tf_to_ss(num, den):
    """A state-space realisation ``(A, B, C, D)`` of a proper SISO ``num/den``."""
    num, den = check_tf(num, den)
    return scipy.signal.tf2ss(num, den)


def pole_map(s, h: float) -> np.ndarray:
    """``z = e^{s h}``: the poles of the ZOH-sampled system ([AW] §2.8).  Zeros do *not* map so."""
    h = check_h(h)
    return np.exp(np.asarray(s, dtype=complex) * h)


def euler_frobenius(n: int) -> np.ndarray:
    """Coefficients of ``B_n(z)``, the numerator of the ZOH pulse transfer function of ``1/s^n``.

    ``H(z) = h^n / n! * B_n(z) / (z - 1)^n`` for every ``h`` ([AW] §2.8).  The coefficients
    are the Eulerian numbers ``sum_{j<=k} (-1)^j C(n+1, j) (k + 1 - j)^n``; ``B_2 = z + 1``,
    ``B_3 = z^2 + 4z + 1``, ``B_4 = z^3 + 11 z^2 + 11 z + 1``.
    """
    n = check_int("n", n, low=1)
    return np.array([sum((-1) ** j * math.comb(n + 1, j) * (k + 1 - j) ** n for j in range(k + 1))
                     for k in range(n)], dtype=float)


def sampling_zero_limits(n: int) -> np.ndarray:
    """The ``n - 1`` zeros of ``B_n(z)``, sorted: where the sampling zeros of a plant of pole
    excess ``n`` go as ``h -> 0`` ([AW] §2.8, the table of sampling zeros).  For ``n = 2`` the
    zero is at ``-1``; for ``n >= 3`` one of them is outside the unit circle, so a plant with a
    pole excess of 3 or more has a non-minimum-phase pulse transfer function when sampled fast."""
    n = check_int("n", n, low=1)
    return np.sort(np.roots(euler_frobenius(n)).real) if n > 1 else np.zeros(0)


# ----------------------------------------------------------------------------------------
# 2. Transfer functions: sampling and emulation
# ----------------------------------------------------------------------------------------


def _powers(p, k: int) -> list[np.ndarray]:
    """``[1, p, p^2, ..., p^k]`` by ``np.convolve`` (``np.polymul`` builds poly1d objects: 10x slower)."""
    out = [np.ones(1)]
    for _ in range(k):
        out.append(np.convolve(out[-1], p))
    return out


def _substitute(p, m: int, h: float, alpha: float) -> np.ndarray:
    """``p(s) * (h (alpha z + 1 - alpha))^m`` at ``s = (z - 1) / (h (alpha z + 1 - alpha))``."""
    out = np.zeros(m + 1)
    deg = p.size - 1
    up = _powers(np.array([1.0, -1.0]), m)
    down = _powers(np.array([alpha * h, (1 - alpha) * h]), m)
    for idx, c in enumerate(p):
        i = deg - idx
        term = c * np.convolve(up[i], down[m - i])
        out[m + 1 - term.size:] += term
    return out


def _reduced_gain(roots, lead, at: float, scale: float = 1.0):
    """``lead * prod(at - root)`` over the roots not at ``at``, times ``scale`` per root at ``at``."""
    hit = np.abs(roots - at) <= 1e-9
    return lead * np.prod(at - roots[~hit]) * scale ** int(np.sum(hit))


def matched(num, den, h: float, *, zeros_at_minus_one: int | None = None):
    """Matched pole-zero equivalent ([FPW] §6.2).

    Poles and finite zeros map as ``z = e^{s h}``; zeros at ``s = infinity`` go to ``z = -1``
    (all of them by default, [FPW]'s rule; ``zeros_at_minus_one = 0`` keeps them at infinity,
    python-control's convention; ``r - 1`` is [FPW]'s "modified" rule that leaves one sample
    of computing time).  The gain is matched at low frequency: ``lim s^k G(s)`` equals
    ``lim ((z - 1)/h)^k G_d(z)``, with ``k`` the excess of poles over zeros at the origin
    (the DC gain when ``k = 0``; python-control's ``matched`` fails when ``k != 0``).
    """
    num, den = check_tf(num, den)
    h = check_h(h)
    zs, ps = np.roots(num), np.roots(den)
    r = ps.size - zs.size
    nm1 = r if zeros_at_minus_one is None else check_int("zeros_at_minus_one", zeros_at_minus_one, low=0, high=r)
    zd = np.concatenate([np.exp(zs * h), -np.ones(nm1)])
    pd = np.exp(ps * h)
    g_c = _reduced_gain(zs, num[0], 0.0) / _reduced_gain(ps, 1.0, 0.0)
    g_d = _reduced_gain(zd, 1.0, 1.0, h) / _reduced_gain(pd, 1.0, 1.0, h)
    k = g_c.real / g_d.real
    numd = np.real(k * np.poly(zd)) if zd.size else np.array([k])
    dend = np.real(np.poly(pd))
    return np.atleast_1d(numd), dend


def c2d_tf(num, den, h: float, method: str = "zoh", *, omega_p: float | None = None, tau: float = 0.0):
    """Discrete equivalent of the SISO ``G(s) = num/den`` with sampling period ``h``.

    ``method``:

    * ``"zoh"``: step invariance, the pulse transfer function of ``G`` behind a zero-order
      hold ([AW] §2.3, [FPW] §6.3.1), optionally with an input delay ``tau`` (:func:`zoh_delay`,
      the modified z-transform of [FPW] §4.3.2);
    * ``"foh"``: triangle-hold (ramp) equivalent (:func:`foh`);
    * ``"euler"``: ``s = (z - 1)/h`` (forward difference); ``"backward"``: ``s = (z - 1)/(z h)``;
      ``"tustin"``: ``s = (2/h)(z - 1)/(z + 1)``; ``"prewarp"``: Tustin with
      ``s = (omega_p / tan(omega_p h/2)) (z - 1)/(z + 1)``, exact at ``omega_p`` ([AW] §8.2,
      [FPW] §6.1);
    * ``"matched"``: :func:`matched`.

    Returns
    -------
    numd, dend : ndarray
        ``dend`` monic, leading zeros of ``numd`` stripped.
    """
    num, den = check_tf(num, den)
    h = check_h(h)
    method = _check_method(method)
    tau = check_scalar("tau", tau, low=0.0)
    if tau > 0 and method != "zoh":
        raise ValueError(f"tau: a delay is sampled exactly only with method 'zoh', got method {method!r}")
    if method == "prewarp":
        if omega_p is None:
            raise ValueError("omega_p: the pre-warping frequency is needed for method 'prewarp'")
        omega_p = check_scalar("omega_p", omega_p, low=0.0, high=math.pi / h, low_open=True, high_open=True)
    if method in ("zoh", "foh"):
        if den.size == 1:  # a static gain
            return num / den, np.ones(1)
        A, B, C, D = scipy.signal.tf2ss(num, den)
        if method == "zoh":
            Phi, Gamma = zoh_delay(A, B, h, tau) if tau > 0 else zoh(A, B, h)
            Cd = np.hstack([C, np.zeros((1, Phi.shape[0] - A.shape[0]))])
            return ss_to_tf(Phi, Gamma, Cd, D)
        return ss_to_tf(*foh(A, B, C, D, h))
    if method == "matched":
        return matched(num, den, h)
    alpha = {"euler": 0.0, "backward": 1.0, "tustin": 0.5, "prewarp": 0.5}[method]
    hh = 2 * math.tan(omega_p * h / 2) / omega_p if method == "prewarp" else h
    m = den.size - 1
    numd, dend = _substitute(num, m, hh, alpha), _substitute(den, m, hh, alpha)
    if abs(dend[0]) <= 1e-12 * np.max(np.abs(dend)):
        raise ValueError(f"h: the {method} map sends a pole of G(s) to z = infinity "
                         f"(a pole at s = {1 / (alpha * hh):.4g}); choose another h")
    numd, dend = numd / dend[0], dend / dend[0]
    nz = np.flatnonzero(np.abs(numd) > 1e-14 * max(1.0, np.max(np.abs(numd))))
    return (numd[nz[0]:] if nz.size else np.zeros(1)), dend


@dataclass(frozen=True)
class RST:
    """A discrete two-degree-of-freedom controller ``R(z) u = T(z) r - S(z) y`` (``R`` monic)."""

    R: np.ndarray
    S: np.ndarray
    T: np.ndarray

    @property
    def feedback(self):
        """The feedback part ``S/R`` (the loop is ``L = S b / (R a)``)."""
        return self.S, self.R


def _pad_to(p, size):
    p = np.atleast_1d(np.asarray(p, float))
    return np.concatenate([np.zeros(size - p.size), p]) if p.size < size else p


def emulate_controller(R_c, S_c, T_c, h: float, method: str, *, omega_p: float | None = None) -> RST:
    """Discretise the continuous controller ``R_c(s) u = T_c(s) r - S_c(s) y`` by one ``method``.

    ``S_c/R_c`` and ``T_c/R_c`` are sampled with the same method (so with the same poles):
    [AW] §8.2 for the approximations, §8.5 for the PID.  Returns an :class:`RST` in ``z``.
    """
    _check_method(method)
    Sd, Rd = c2d_tf(S_c, R_c, h, method, omega_p=omega_p)
    Td, _ = c2d_tf(T_c, R_c, h, method, omega_p=omega_p)  # the same denominator (same poles, same map)
    return RST(R=Rd, S=_pad_to(Sd, Rd.size), T=_pad_to(Td, Rd.size))


# ----------------------------------------------------------------------------------------
# 3. Frequency response, margins, the hold as a delay, aliasing and prefilters
# ----------------------------------------------------------------------------------------


def freqresp(num, den, omega, h: float | None = None) -> np.ndarray:
    """``G(j omega)`` (``h=None``) or ``G(e^{j omega h})`` for the sampled system."""
    num, den = check_tf(num, den, proper=False)
    return _freqresp(num, den, np.asarray(omega, dtype=float), None if h is None else check_h(h))


def _freqresp(num, den, omega, h):
    """:func:`freqresp` without the argument checks (inner loops of :func:`margins`)."""
    x = 1j * omega if h is None else np.exp(1j * omega * h)
    return np.polyval(num, x) / np.polyval(den, x)


@dataclass(frozen=True)
class Margins:
    """Stability margins of a loop ``L``; python-control's conventions (the gain margin with the
    smallest ``|log gm|``, the phase margin with the smallest ``|pm|``).

    ``gain_margin`` is a ratio (``inf`` when the phase never crosses -180 deg);
    ``phase_margin`` in degrees (``inf`` when ``|L|`` never crosses 1);
    ``stability_margin = min |1 + L|`` (``1/M_s``); frequencies in rad/s (``None`` when absent).
    """

    gain_margin: float
    phase_margin: float
    stability_margin: float
    omega_pc: float | None
    omega_gc: float | None


def _frequency_grid(num, den, h):
    if h is not None:
        wn = math.pi / h
        return np.concatenate([np.logspace(math.log10(wn) - 5, math.log10(wn), 2000, endpoint=False), [wn]])
    roots = np.concatenate([np.roots(num), np.roots(den)])
    mags = np.abs(roots[np.abs(roots) > 1e-9])
    lo, hi = (mags.min(), mags.max()) if mags.size else (1.0, 1.0)
    return np.logspace(math.log10(lo) - 3, math.log10(hi) + 3, 2000)


def margins(num, den, h: float | None = None) -> Margins:
    """Gain, phase and stability margins of the loop ``L = num/den`` (continuous, or sampled with
    period ``h``: then ``0 < omega <= pi/h``, and ``z = -1`` counts as a phase crossover when
    ``L(-1) < 0``).  Crossovers are bracketed on a grid and refined with ``brentq``.

    The margins say nothing about stability unless the Nyquist criterion applies in its simple
    form (an open loop with no poles outside the stability region); check the closed-loop poles.
    """
    num, den = check_tf(num, den, proper=False)
    if h is not None:
        h = check_h(h)
    w = _frequency_grid(num, den, h)
    L = _freqresp(num, den, w, h)

    def logmag(x):
        return math.log(abs(_freqresp(num, den, x, h)))

    def imag(x):
        v = _freqresp(num, den, x, h)
        return v.imag / abs(v)

    lm = np.log(np.abs(L))
    gc = [scipy.optimize.brentq(logmag, w[i], w[i + 1], xtol=1e-14, rtol=1e-13)
          for i in np.flatnonzero(np.sign(lm[:-1]) * np.sign(lm[1:]) < 0)]
    im = L.imag / np.abs(L)
    pc = [scipy.optimize.brentq(imag, w[i], w[i + 1], xtol=1e-14, rtol=1e-13)
          for i in np.flatnonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0)]
    pc = [x for x in pc if _freqresp(num, den, x, h).real < 0]
    if h is not None and L[-1].real < 0 and not any(abs(x - w[-1]) < 1e-9 * w[-1] for x in pc):
        pc.append(float(w[-1]))
    gm, w_pc = math.inf, None
    if pc:
        gms = np.array([1 / abs(_freqresp(num, den, x, h)) for x in pc])
        i = int(np.argmin(np.abs(np.log(gms))))
        gm, w_pc = float(gms[i]), float(pc[i])
    pm, w_gc = math.inf, None
    if gc:
        pms = np.array([np.remainder(np.degrees(np.angle(_freqresp(num, den, x, h))), 360.0) - 180.0 for x in gc])
        i = int(np.argmin(np.abs(pms)))
        pm, w_gc = float(pms[i]), float(gc[i])
    dist = np.abs(1 + L)
    i = int(np.argmin(dist))
    sm = float(dist[i])
    if 0 < i < w.size - 1:  # refine the grid minimum of |1 + L|
        res = scipy.optimize.minimize_scalar(lambda x: abs(1 + _freqresp(num, den, x, h)),
                                             bounds=(w[i - 1], w[i + 1]), method="bounded",
                                             options={"xatol": 1e-12 * w[i]})
        sm = min(sm, float(res.fun))
    return Margins(gm, pm, sm, w_pc, w_gc)


def zoh_phase_lag(omega, h: float):
    """Phase lag in degrees of the hold seen as a delay ``h/2``: ``omega h / 2`` rad.

    ``(1 - e^{-s h})/(s h) = e^{-s h/2} sinc(omega h / 2 pi)``: the lag is exact, the gain
    ``sin(omega h/2)/(omega h/2)`` is near 1 below ``omega h ~ 1`` ([AW] §7.7).  A loop with
    crossover ``omega_c`` loses ``omega_c h / 2`` rad of phase margin.
    """
    h_arr = _floats("h", h)
    if not (np.all(np.isfinite(h_arr)) and np.all(h_arr > 0)):
        raise ValueError(f"h: must be > 0 and finite, got {h!r}")
    return np.degrees(np.asarray(omega, dtype=float) * h_arr / 2)


def h_for_phase_loss(omega_c: float, loss_deg) -> np.ndarray:
    """The ``h`` at which the hold costs ``loss_deg`` degrees at crossover: ``h = 2 loss / omega_c``."""
    omega_c = check_scalar("omega_c", omega_c, low=0.0, low_open=True)
    return 2 * np.radians(np.asarray(loss_deg, dtype=float)) / omega_c


def alias_frequency(omega, h: float) -> np.ndarray:
    """The frequency in ``[0, pi/h]`` at which a sinusoid of frequency ``omega`` appears after
    sampling with period ``h``: ``|omega - k omega_s|`` for the nearest ``k`` ([AW] §7.4)."""
    ws = 2 * math.pi / check_h(h)
    omega = np.abs(np.asarray(omega, dtype=float))
    return np.abs(np.remainder(omega + ws / 2, ws) - ws / 2)


def antialias_filter(omega_f: float, order: int = 2, kind: str = "butterworth"):
    """Analog low-pass prefilter ``(num, den)`` with -3 dB frequency ``omega_f`` ([AW] §9.3).

    ``kind`` is ``"butterworth"`` or ``"bessel"`` (phase nearly linear: the lag is nearly a
    delay).  Its phase lag at crossover is what it costs the loop.
    """
    omega_f = check_scalar("omega_f", omega_f, low=0.0, low_open=True)
    order = check_int("order", order, low=1, high=8)
    if kind == "butterworth":
        b, a = scipy.signal.butter(order, omega_f, analog=True)
    elif kind == "bessel":
        b, a = scipy.signal.bessel(order, omega_f, analog=True, norm="mag")
    else:
        raise ValueError(f"kind: must be 'butterworth' or 'bessel', got {kind!r}")
    return check_tf(b, a)


def with_prefilter(A, B, C, num_f, den_f):
    """The plant followed by the analog prefilter ``num_f/den_f`` on its output.

    Returns ``(A_a, B_a, C_meas, C_true)``: the series connection, the filtered (measured)
    output and the plant's own output.  State ``[x_plant; x_filter]``.
    """
    A, B, C = check_plant(A, B, C)
    Af, Bf, Cf, Df = tf_to_ss(num_f, den_f)
    n, nf = A.shape[0], Af.shape[0]
    A_a = np.block([[A, np.zeros((n, nf))], [Bf @ C, Af]])
    B_a = np.vstack([B, np.zeros((nf, B.shape[1]))])
    C_meas = np.hstack([Df @ C, Cf])
    C_true = np.hstack([C, np.zeros((C.shape[0], nf))])
    return A_a, B_a, C_meas, C_true


# ----------------------------------------------------------------------------------------
# 4. Direct discrete design
# ----------------------------------------------------------------------------------------


def diophantine(a, b, a_cl):
    """``R, S`` with ``a R + b S = a_cl``, ``deg S = deg a - 1``, ``deg R = deg a_cl - deg a``.

    The minimal-degree solution in ``S`` ([AW] §5.3), from the Sylvester matrix: unique when
    ``a`` and ``b`` have no common factor.  Needs ``deg b < deg a`` and ``deg a_cl >= deg a``.
    """
    a, b, a_cl = check_poly("a", a), check_poly("b", b), check_poly("a_cl", a_cl)
    na, ncl = a.size - 1, a_cl.size - 1
    if b.size - 1 >= na:
        raise ValueError(f"b: degree {b.size - 1} must be < degree {na} of a (a strictly proper plant)")
    if ncl < na:
        raise ValueError(f"a_cl: degree {ncl} must be >= degree {na} of a")
    nr = ncl - na
    M = np.zeros((ncl + 1, ncl + 1))
    for j in range(nr + 1):  # column of r_j (coefficient of z^(nr - j))
        M[j:j + na + 1, j] = a
    bb = _pad_to(b, na)  # deg b padded to na - 1
    for j in range(na):  # column of s_j (coefficient of z^(na - 1 - j)); b S has degree <= 2 na - 2 <= ncl + ... aligned right
        start = ncl + 1 - na - (na - 1 - j)
        M[start:start + na, nr + 1 + j] = bb
    sv = np.linalg.svd(M, compute_uv=False)
    if sv[-1] <= 1e-10 * sv[0]:
        raise ValueError("a, b: have a common factor (the Sylvester matrix is singular), so the "
                         "closed-loop poles cannot all be placed")
    x = np.linalg.solve(M, a_cl)
    return x[:nr + 1], x[nr + 1:]


def pole_placement(b, a, a_c, a_o=(1.0,), *, integral: bool = False, cancel_zeros: bool = False) -> RST:
    """Polynomial pole placement ``R u = T r - S y`` for the pulse transfer function ``b/a``
    ([AW] §5.2-5.4).

    The closed-loop characteristic polynomial is ``a R + b S = a_c a_o`` (times the cancelled
    zeros), ``T = t0 a_o`` with ``t0 = a_c(1)/b(1)``, so that ``y = t0 b a_o/(a_c a_o) r`` has
    unit static gain and the observer polynomial ``a_o`` does not show in the response to ``r``.

    ``integral=True`` puts ``(z - 1)`` in ``R`` (zero steady-state error to load steps).
    ``cancel_zeros=True`` cancels all plant zeros (``R = b^+ R'``): the inverse-based design
    of [AW] §5.4, refused when a zero is outside the unit circle; its control signal rings
    with the cancelled sampling zero near ``z = -1``.
    """
    b, a = check_poly("b", b), check_poly("a", a)
    a_c, a_o = check_poly("a_c", a_c), check_poly("a_o", a_o)
    a_cl = np.polymul(a_c, a_o)
    a_work, R_extra = (np.polymul(a, [1.0, -1.0]), np.array([1.0, -1.0])) if integral else (a, np.ones(1))
    if cancel_zeros:
        zeros = np.roots(b)
        if np.any(np.abs(zeros) >= 1):
            bad = ", ".join(f"{complex(z):.4g}" for z in zeros[np.abs(zeros) >= 1])
            raise ValueError(f"b: cancelling the zero(s) {bad} on or outside the unit circle leaves an "
                             "unstable hidden mode; use cancel_zeros=False")
        b_plus, b_minus = b / b[0], np.array([b[0]])
    else:
        b_plus, b_minus = np.ones(1), b
    Rbar, S = diophantine(a_work, b_minus, a_cl)
    R = np.polymul(np.polymul(b_plus, Rbar), R_extra)
    t0 = np.polyval(a_c, 1.0) / np.polyval(b_minus, 1.0)
    T = t0 * a_o
    if R.size < S.size or R.size < T.size:
        need = 2 * (a_work.size - 1) - 1 - (b_plus.size - 1)
        raise ValueError(f"a_o: deg(a_c a_o) = {a_cl.size - 1} gives a non-causal controller "
                         f"(deg R = {R.size - 1} < deg S = {S.size - 1} or deg T = {T.size - 1}); "
                         f"deg(a_c a_o) must be >= {need}")
    lead = R[0]
    return RST(R=R / lead, S=_pad_to(S / lead, R.size), T=_pad_to(T / lead, R.size))


def deadbeat(b, a, *, cancel_zeros: bool = False) -> RST:
    """Deadbeat control: every closed-loop pole at ``z = 0`` ([AW] §4.3, §5.2).

    ``a_o = z^{n-1}`` (``n = deg a``) and

    * ``cancel_zeros=False``: ``a_c = z^n``; ``y = b(z)/b(1) z^{-n} r`` reaches the reference in
      ``n`` samples and stays there, with a control signal that settles as well (no ripple);
    * ``cancel_zeros=True``: ``a_c = z^{d}`` with ``d = deg a - deg b`` the pole excess;
      ``y(k) = r(k - d)`` at the samples, but the cancelled sampling zero near ``z = -1``
      stays in the control signal, which rings, and the output ripples between the samples.
    """
    b, a = check_poly("b", b), check_poly("a", a)
    n = a.size - 1
    deg_c = n - (b.size - 1) if cancel_zeros else n
    a_c, a_o = np.zeros(deg_c + 1), np.zeros(n)
    a_c[0] = a_o[0] = 1.0
    return pole_placement(b, a, a_c, a_o, cancel_zeros=cancel_zeros)


def ackermann(Phi, Gamma, poles) -> np.ndarray:
    """State-feedback gain ``L`` (``u = -L x``) with ``eig(Phi - Gamma L) = poles`` (single input).

    Ackermann's formula ``L = [0 ... 0 1] W_c^{-1} p(Phi)`` ([AW] §4.3), which also places
    repeated poles (``scipy.signal.place_poles`` refuses a multiplicity above ``rank Gamma``),
    e.g. deadbeat: all poles at 0, ``(Phi - Gamma L)^n = 0``.
    """
    Phi, Gamma = check_plant(Phi, Gamma, names=_SAMPLED)
    n = Phi.shape[0]
    if Gamma.shape[1] != 1:
        raise ValueError(f"Gamma: Ackermann's formula is for one input, got {Gamma.shape[1]}")
    poles = np.atleast_1d(as_complex("poles", poles))
    if poles.size != n:
        raise ValueError(f"poles: must have {n} entries (one per state), got {poles.size}")
    Wc = np.hstack([np.linalg.matrix_power(Phi, k) @ Gamma for k in range(n)])
    sv = np.linalg.svd(Wc, compute_uv=False)
    if sv[-1] <= 1e-10 * sv[0]:
        raise ValueError("Phi, Gamma: not reachable (the reachability matrix is singular), so the poles "
                         "cannot all be placed")
    p = np.real(np.poly(poles))
    pPhi = sum(c * np.linalg.matrix_power(Phi, n - i) for i, c in enumerate(p))
    e = np.zeros((1, n))
    e[0, -1] = 1.0
    return e @ np.linalg.solve(Wc, pPhi)


# ----------------------------------------------------------------------------------------
# 5. Simulation of the sampled-data loop
# ----------------------------------------------------------------------------------------


def _lfilter(num, den, x):
    num = np.atleast_1d(num)
    return scipy.signal.lfilter(_pad_to(num, den.size), den, x)


def closed_loop_poles(b, a, rst: RST) -> np.ndarray:
    """Roots of the closed-loop characteristic polynomial ``a R + b S``."""
    b, a, rst = _signal("b", b), _signal("a", a), check_instance("rst", rst, RST, _RST)
    return np.roots(np.polyadd(np.polymul(a, rst.R), np.polymul(b, rst.S)))


@dataclass(frozen=True)
class LoopResponse:
    """A run of a sampled-data loop: samples ``t = k h`` and a fine grid between them.

    ``u`` is held constant over each period (a staircase).  When the loop is unstable the run
    stops where ``|y|`` would pass ``1e6`` (``truncated`` is then True).
    """

    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    t_fine: np.ndarray
    y_fine: np.ndarray
    poles: np.ndarray
    truncated: bool

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.poles))) if self.poles.size else 0.0

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0


def _lti_states(Phi, Gamma, W):
    """States of ``x(k+1) = Phi x(k) + Gamma w(k)``, ``x(0) = 0``, for the input rows ``W`` (N x m),
    by ``scipy.signal.lfilter`` on each state's transfer function (no per-sample Python loop)."""
    n = Phi.shape[0]
    X = np.zeros((W.shape[0], n))
    for j in range(Gamma.shape[1]):
        nums, den = scipy.signal.ss2tf(Phi, Gamma[:, j:j + 1], np.eye(n), np.zeros((n, 1)))
        for i in range(n):
            X[:, i] += scipy.signal.lfilter(nums[i], den, W[:, j])
    return X


def _intersample(A, B, C, h, frac, M):
    """Rows giving ``y(kh + t_j)``, ``t_j = j h/M`` (SISO), from ``x(kh)``, the control ``u_old``
    held until ``frac`` after the sample, ``u_new`` from then on, and ``d`` over the whole period.

    ``e^{A t}`` and ``Gamma(t) = int_0^t e^{A s} ds B`` on the grid come from one ZOH step ``delta``
    and the recursion ``e^{A(t+delta)} = e^{A delta} e^{A t}``,
    ``Gamma(t + delta) = e^{A delta} Gamma(t) + Gamma(delta)`` (three matrix exponentials in all).

    Returns ``(Px (M x n), Po, Pn, Pd (M,))``.
    """
    n = A.shape[0]
    delta = h / M
    Ed, Gd = zoh(A, B, delta)
    Px, Po, Pn, Pd = np.zeros((M, n)), np.zeros(M), np.zeros(M), np.zeros(M)
    E, G = np.eye(n), np.zeros((n, 1))
    for j in range(M):  # t_j = j delta
        Px[j], Pd[j] = C[0] @ E, (C @ G)[0, 0]
        E, G = Ed @ E, Ed @ G + Gd
    first = int(math.floor(frac / delta + 1e-12)) + 1  # the first t_j > frac
    Po[:min(first, M)] = Pd[:min(first, M)]
    if first < M:
        Ef, Gf = zoh(A, B, frac) if frac > 0 else (np.eye(n), np.zeros((n, 1)))
        t0 = first * delta - frac
        E, G = zoh(A, B, t0) if t0 > 1e-15 * h else (np.eye(n), np.zeros((n, 1)))
        for j in range(first, M):  # t_j - frac = t0 + (j - first) delta
            Po[j], Pn[j] = (C @ E @ Gf)[0, 0], (C @ G)[0, 0]
            E, G = Ed @ E, Ed @ G + Gd
    if frac == 0:
        Po[:] = 0.0
        Pn[:] = Pd
    return Px, Po, Pn, Pd


def simulate_loop(A, B, C, rst: RST, h: float, r, *, d=None, n=None, tau: float = 0.0,
                  fine: int = 10, C_out=None) -> LoopResponse:
    """The loop ``plant - ADC - R u = T r - S y - DAC (hold)`` run for ``len(r)`` samples.

    The continuous plant ``(A, B, C)`` is sampled exactly (:func:`zoh_delay` with the input
    delay ``tau``, e.g. the computing time); ``r`` are the reference samples, ``d`` a load
    disturbance at the plant input held over each period, ``n`` a disturbance added to the
    measured samples.  With the pulse transfer functions ``b/a`` (from ``u``, delay included)
    and ``b0/a0`` (from ``d``; ``a = z^p a0``) the loop is linear::

        (a R + b S) y = b T r + z^p b0 R d - b S n
        (a R + b S) u = a T r - z^p b0 S d - a S n

    and is run by ``scipy.signal.lfilter``.  The output between the samples (``fine`` points
    per period, through ``C_out``, default ``C``) is exact too: ``x(kh)`` comes from the
    sampled plant driven by the held inputs, and ``y(kh + t)`` from ``e^{A t}`` and the inputs
    held over ``[kh, kh + t]``.
    """
    A, B, C = check_plant(A, B, C)
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise ValueError(f"B, C: the loop is single-input single-output, got B {B.shape}, C {C.shape}")
    C_out = C if C_out is None else as_matrix("C_out", _floats("C_out", C_out), shape=(1, A.shape[0]))
    h = check_h(h)
    tau = check_scalar("tau", tau, low=0.0)
    fine = check_int("fine", fine, low=1, high=1000)
    r = _signal("r", r)
    N = r.size
    d = np.zeros(N) if d is None else _signal("d", d, size=N)
    n_meas = np.zeros(N) if n is None else _signal("n", n, size=N)
    nx = A.shape[0]
    Phi_a, Gamma_a = zoh_delay(A, B, h, tau)
    p = Phi_a.shape[0] - nx
    b, a = ss_to_tf(Phi_a, Gamma_a, np.hstack([C, np.zeros((1, p))]))
    Phi, Gamma = zoh(A, B, h)
    b0, _ = ss_to_tf(Phi, Gamma, C)
    b0 = np.concatenate([b0, np.zeros(p)])  # z^p b0
    a_cl = np.polyadd(np.polymul(a, rst.R), np.polymul(b, rst.S))
    poles = np.roots(a_cl)
    rho = float(np.max(np.abs(poles))) if poles.size else 0.0
    truncated = False
    if rho > 1.0:  # stop before the numbers overflow; the divergence stays visible
        k_max = int(max(10, math.log(1e6) / math.log(rho)))
        if k_max < N:
            N, truncated = k_max, True
            r, d, n_meas = r[:N], d[:N], n_meas[:N]
    lead = a_cl[0]
    a_cl = a_cl / lead

    def run(top, x):
        return _lfilter(top / lead, a_cl, x)

    y = run(np.polymul(b, rst.T), r) + run(np.polymul(b0, rst.R), d) - run(np.polymul(b, rst.S), n_meas)
    u = run(np.polymul(a, rst.T), r) - run(np.polymul(b0, rst.S), d) - run(np.polymul(a, rst.S), n_meas)
    # the held inputs over each period, the plant states at the samples, the output between them
    lag, frac = _split_delay(tau, h)

    def lagged(k):
        return np.concatenate([np.zeros(min(k, N)), u[:max(N - k, 0)]])

    u_new = lagged(lag)
    u_old = lagged(lag + 1) if frac > 0 else np.zeros(N)
    if frac > 0:
        E1, G1 = zoh(A, B, h - frac)
        _, Gf = zoh(A, B, frac)
        X = _lti_states(Phi, np.hstack([E1 @ Gf, G1, Gamma]), np.column_stack([u_old, u_new, d]))
    else:
        X = _lti_states(Phi, np.hstack([Gamma, Gamma]), np.column_stack([u_new, d]))
    Px, Po, Pn, Pd = _intersample(A, B, C_out, h, frac, fine)
    Yf = X @ Px.T + np.outer(u_old, Po) + np.outer(u_new, Pn) + np.outer(d, Pd)
    t = np.arange(N) * h
    t_fine = (t[:, None] + np.arange(fine)[None, :] * (h / fine)).ravel()
    return LoopResponse(t=t, y=y, u=u, t_fine=t_fine, y_fine=Yf.ravel(), poles=poles, truncated=truncated)


def continuous_loop(num, den, R_c, S_c, T_c, t_end: float, dt: float, *, r: float = 1.0):
    """Step response of the continuous loop ``G = num/den`` with ``R_c u = T_c r - S_c y``.

    Exact at the points ``k dt``: the closed-loop transfer functions ``b T_c/(a R_c + b S_c)``
    and ``a T_c/(...)`` are ZOH-sampled with period ``dt`` (exact for a step input) and run
    by ``lfilter``.  Returns ``(t, y, u, poles)``.
    """
    num, den = check_tf(num, den)
    R_c, S_c, T_c = check_poly("R_c", R_c), check_poly("S_c", S_c), check_poly("T_c", T_c)
    a_cl = np.polyadd(np.polymul(den, R_c), np.polymul(num, S_c))
    t_end = check_scalar("t_end", t_end, low=0.0, low_open=True)
    dt = check_h(dt, "dt")
    N = int(round(t_end / dt)) + 1
    steps = np.full(N, float(r))
    out = []
    for top in (np.polymul(num, T_c), np.polymul(den, T_c)):
        nd, dd = c2d_tf(top, a_cl, dt, "zoh")
        out.append(_lfilter(nd, dd, steps))
    # u has a direct term (a T_c / a_cl is bi-proper for a PID): ZOH of the step is exact at samples
    return np.arange(N) * dt, out[0], out[1], np.roots(a_cl)


def closed_loop_ss(Phi, Gamma, C, rst: RST):
    """State-space form of the sampled loop (states ``[x; x_c]``), inputs ``[r, d, n]``, outputs
    ``[y, u]``: ``(A_cl, B_cl, C_cl, D_cl)``.  Its eigenvalues are the roots of ``a R + b S``."""
    Phi, Gamma, C = check_plant(Phi, Gamma, C, names=_SAMPLED)
    R = check_instance("rst", rst, RST, _RST).R
    num = np.vstack([_pad_to(rst.T, R.size), -_pad_to(rst.S, R.size)])
    if R.size == 1:
        Ac, Bc, Cc, Dc = np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), (num[:, 0] / R[0])[None, :]
    else:
        As, Bs, Cs, Ds = scipy.signal.tf2ss(num, R)  # one input, two outputs; transpose -> two inputs
        Ac, Bc, Cc, Dc = As.T, Cs.T, Bs.T, Ds.T
    nx, nc = Phi.shape[0], Ac.shape[0]
    Dr, Dy = Dc[0, 0], Dc[0, 1]
    A_cl = np.block([[Phi + Gamma * Dy @ C, Gamma @ Cc], [Bc[:, 1:2] @ C, Ac]])
    B_cl = np.block([[Gamma * Dr, Gamma, Gamma * Dy], [Bc[:, 0:1], np.zeros((nc, 1)), Bc[:, 1:2]]])
    C_cl = np.block([[C, np.zeros((1, nc))], [Dy * C, Cc]])
    D_cl = np.array([[0.0, 0.0, 0.0], [Dr, 0.0, Dy]])
    return A_cl, B_cl, C_cl, D_cl


def noise_gain(Phi, Gamma, C, rst: RST, *, to: str = "y") -> float:
    """``sum_k g(k)^2`` of the closed-loop impulse response from the measurement disturbance ``n``
    to ``y`` (or ``u``): the variance gain of white measurement noise, by a discrete Lyapunov
    equation.  With the quantisation error as white noise of variance ``q^2/12`` ([FPW] ch. 10)
    the predicted output variance is ``q^2/12 * noise_gain``."""
    A_cl, B_cl, C_cl, D_cl = closed_loop_ss(Phi, Gamma, C, rst)
    if np.max(np.abs(np.linalg.eigvals(A_cl))) >= 1:
        raise ValueError("rst: the closed loop is not stable, so the noise variance is unbounded")
    row = {"y": 0, "u": 1}[to]
    P = scipy.linalg.solve_discrete_lyapunov(A_cl, B_cl[:, 2:3] @ B_cl[:, 2:3].T)
    c, dd = C_cl[row:row + 1], D_cl[row, 2]
    return float((c @ P @ c.T)[0, 0] + dd ** 2)


# ----------------------------------------------------------------------------------------
# 6. The discrete PID in practice
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PID:
    """PID parameters in the form of [AW] §8.5 (and Åström-Hägglund)::

        u = K (b r - y) + K/(T_i s) (r - y) - K T_d s/(1 + T_d s/N) y

    set-point weight ``b``, derivative on the measurement only, filter ``N`` (``T_i = inf``:
    no integral action; ``T_d = 0``: none of derivative action).
    """

    K: float
    Ti: float = math.inf
    Td: float = 0.0
    N: float = 10.0
    b: float = 1.0

    def __post_init__(self):
        check_scalar("K", self.K)
        if not (isinstance(self.Ti, (int, float)) and self.Ti > 0 and not math.isnan(self.Ti)):
            raise ValueError(f"Ti: must be > 0 (inf for no integral action), got {self.Ti!r}")
        check_scalar("Td", self.Td, low=0.0)
        check_scalar("N", self.N, low=0.0, low_open=True)
        check_scalar("b", self.b)


def pid_polynomials(pid: PID):
    """The continuous PID as ``R_c(s) u = T_c(s) r - S_c(s) y`` (``R_c`` monic)."""
    K, Ti, Td, N, bw = check_instance("pid", pid, PID, _PID).K, pid.Ti, pid.Td, pid.N, pid.b
    filt = np.array([Td / N, 1.0]) if Td > 0 else np.ones(1)
    integ = np.array([1.0, 0.0]) if math.isfinite(Ti) else np.ones(1)
    R = np.polymul(integ, filt)
    S = K * R
    T = K * bw * R
    if math.isfinite(Ti):
        S = np.polyadd(S, (K / Ti) * filt)
        T = np.polyadd(T, (K / Ti) * filt)
    if Td > 0:
        S = np.polyadd(S, K * Td * np.polymul(integ, [1.0, 0.0]))
    lead = R[0]
    return R / lead, S / lead, T / lead


def derivative_coefficients(K: float, Td: float, N: float, h: float, method: str = "backward"):
    """``D(k) = a_d D(k-1) - b_d (y(k) - y(k-1))``: the filtered derivative ``-K T_d s/(1 + T_d s/N) y``
    discretised by ``method`` ([AW] §8.5).

    * ``"backward"``: ``a_d = T_d/(T_d + N h)``, ``b_d = K T_d N/(T_d + N h)``; ``0 <= a_d < 1``
      for every ``h`` (the [AW] recommendation);
    * ``"euler"``: ``a_d = 1 - N h/T_d``, ``b_d = K N``; unstable for ``h > 2 T_d/N``;
    * ``"tustin"``: ``a_d = (2 T_d - N h)/(2 T_d + N h)``, ``b_d = 2 K N T_d/(2 T_d + N h)``;
      ``a_d < 0`` (a ringing pole) for ``h > 2 T_d/N``.
    """
    K = check_scalar("K", K)
    Td = check_scalar("Td", Td, low=0.0, low_open=True)
    N = check_scalar("N", N, low=0.0, low_open=True)
    h = check_h(h)
    if method == "backward":
        return Td / (Td + N * h), K * Td * N / (Td + N * h)
    if method == "euler":
        return 1 - N * h / Td, K * N
    if method == "tustin":
        return (2 * Td - N * h) / (2 * Td + N * h), 2 * K * N * Td / (2 * Td + N * h)
    raise ValueError(f"method: must be 'backward', 'euler' or 'tustin', got {method!r}")


def pid_rst(pid: PID, h: float, derivative: str = "backward") -> RST:
    """The linear part of :func:`pid_loop` as an :class:`RST`: integral by forward difference
    (``I(k+1) = I(k) + b_i e(k)``, ``b_i = K h/T_i``), derivative by ``derivative``."""
    h = check_h(h)
    R, S, T = np.ones(1), np.array([pid.K]), np.array([pid.K * pid.b])
    if math.isfinite(pid.Ti):
        bi = pid.K * h / pid.Ti
        R = np.array([1.0, -1.0])
        S = np.polyadd(np.polymul(S, R), [bi])
        T = np.polyadd(np.polymul(T, R), [bi])
    if pid.Td > 0:
        ad, bd = derivative_coefficients(pid.K, pid.Td, pid.N, h, derivative)
        F = np.array([1.0, -ad])
        S = np.polyadd(np.polymul(S, F), bd * np.polymul(R, [1.0, -1.0]))
        T = np.polymul(T, F)
        R = np.polymul(R, F)
    return RST(R=R, S=_pad_to(S, R.size), T=_pad_to(T, R.size))


def quantize(x, q: float):
    """Rounding quantiser with step ``q`` (an ADC of resolution ``q``): ``q floor(x/q + 1/2)``;
    ``q = 0`` passes ``x`` unchanged."""
    q = check_scalar("q", q, low=0.0)
    x = np.asarray(x, dtype=float)
    return x if q == 0 else q * np.floor(x / q + 0.5)


@dataclass(frozen=True)
class PIDRun:
    """A run of :func:`pid_loop` at the samples ``t = k h``: output ``y``, measured (quantised)
    ``y_meas``, controller output ``v`` before and ``u`` after the actuator limit, integral state
    ``I`` (the value used at ``k``), plant states ``x`` (N x n)."""

    t: np.ndarray
    y: np.ndarray
    y_meas: np.ndarray
    u: np.ndarray
    v: np.ndarray
    I: np.ndarray
    x: np.ndarray


def pid_loop(Phi, Gamma, C, pid: PID, h: float, r, *, u_max: float = math.inf,
             anti_windup: str = "none", Tt: float | None = None, d=None, q: float = 0.0,
             manual=None, u_manual=None, derivative: str = "backward", x0=None, I0: float = 0.0) -> PIDRun:
    """The discrete PID of [AW] §8.5 on the sampled plant ``(Phi, Gamma, C)`` with an actuator limit.

    Each sample ``k``::

        y_m = quantize(C x, q)                      ADC
        P = K (b r - y_m);  D = a_d D - b_d (y_m - y_m,prev)
        v = P + I + D;      u = clip(v, -u_max, u_max)   (or u_manual in manual mode)
        I += b_i (r - y_m) + (h/T_t)(u - v)         back-calculation ([AW] §9.4), or
        I += b_i (r - y_m) only when not saturated or the error drives out of saturation
                                                    (conditional integration), or
        I += b_i (r - y_m)                          none
        x  = Phi x + Gamma (u + d)                  ZOH, exact at the samples

    In manual mode (``manual[k]`` True) ``u = u_manual[k]``; with back-calculation the integral
    then tracks so that ``v -> u`` and switching to automatic is bumpless ([AW] §9.5).  The
    saturation makes this loop inherently sequential: one lean Python loop over the samples.
    """
    Phi, Gamma, C = check_plant(Phi, Gamma, C, names=_SAMPLED)
    pid = check_instance("pid", pid, PID, _PID)
    h = check_h(h)
    r = _signal("r", r)
    N = r.size
    d = np.zeros(N) if d is None else _signal("d", d, size=N)
    u_max = check_scalar("u_max", u_max, low=0.0, low_open=True) if math.isfinite(u_max) else math.inf
    if anti_windup not in ANTI_WINDUP:
        raise ValueError(f"anti_windup: must be one of {ANTI_WINDUP}, got {anti_windup!r}")
    q = check_scalar("q", q, low=0.0)
    if Tt is None:
        Tt = math.sqrt(pid.Ti * pid.Td) if (math.isfinite(pid.Ti) and pid.Td > 0) else (pid.Ti if math.isfinite(pid.Ti) else 1.0)
    Tt = check_scalar("Tt", Tt, low=0.0, low_open=True)
    man = np.zeros(N, dtype=bool) if manual is None else np.asarray(manual, dtype=bool)
    if man.shape != (N,):
        raise ValueError(f"manual: must have {N} entries, got shape {man.shape}")
    um = np.zeros(N) if u_manual is None else _signal("u_manual", u_manual, size=N)
    n = Phi.shape[0]
    x = [0.0] * n if x0 is None else [float(v) for v in _signal("x0", x0, size=n)]
    K, bw = float(pid.K), float(pid.b)
    bi = K * h / pid.Ti if math.isfinite(pid.Ti) else 0.0
    ad, bd = derivative_coefficients(K, pid.Td, pid.N, h, derivative) if pid.Td > 0 else (0.0, 0.0)
    ar = h / Tt
    # plain floats and lists: for a handful of states this is ~20x faster than numpy per step
    P = Phi.tolist()
    g = Gamma[:, 0].tolist()
    c = C[0].tolist()
    rl, dl, ml, uml = r.tolist(), d.tolist(), man.tolist(), um.tolist()
    rows = range(n)
    ys, yms, us, vs, Is = [0.0] * N, [0.0] * N, [0.0] * N, [0.0] * N, [0.0] * N
    X = [None] * N
    I, D = float(I0), 0.0
    y_prev = None
    back, cond = anti_windup == "back-calculation", anti_windup == "conditional"
    for k in range(N):
        X[k] = x
        y = sum(ci * xi for ci, xi in zip(c, x))
        ym = q * math.floor(y / q + 0.5) if q > 0 else y
        if y_prev is None:
            y_prev = ym
        e = rl[k] - ym
        D = ad * D - bd * (ym - y_prev)
        v = K * (bw * rl[k] - ym) + I + D
        u = uml[k] if ml[k] else min(max(v, -u_max), u_max)
        ys[k], yms[k], us[k], vs[k], Is[k] = y, ym, u, v, I
        if back:
            I += bi * e + ar * (u - v)
        elif not cond or u == v or (v > u and e < 0) or (v < u and e > 0):
            I += bi * e
        y_prev = ym
        w = u + dl[k]
        x = [sum(pij * xj for pij, xj in zip(P[i], x)) + g[i] * w for i in rows]
    ys, yms, us, vs, Is, X = (np.array(a, dtype=float) for a in (ys, yms, us, vs, Is, X))
    return PIDRun(t=np.arange(N) * h, y=ys, y_meas=yms, u=us, v=vs, I=Is, x=X)
