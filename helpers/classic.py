"""Chapter 1 (empty in the seed): classic control with transfer functions.

Built from the standard references, cited per function:

* K. Ogata, *Modern Control Engineering*, 5th ed., Prentice Hall 2010 (Ogata): Ch. 5
  (transient response, Routh's criterion, steady-state errors), Ch. 6 (root locus), Ch. 8 (PID,
  Ziegler-Nichols);
* G. F. Franklin, J. D. Powell, A. Emami-Naeini, *Feedback Control of Dynamic Systems*,
  7th ed., Pearson 2015 (FPE): Ch. 3 (effects of zeros and extra poles, Routh), Ch. 4 (system
  type), Ch. 5 (root locus rules);
* K. J. Astrom, R. M. Murray, *Feedback Systems*, 2nd ed., Princeton 2021 (AM): Ch. 11 (PID);
  K. J. Astrom, T. Hagglund, "Revisiting the Ziegler-Nichols step response method for PID
  control", J. Process Control 14 (2004) 635-650 (AMIGO rules).

Layers:

1. **Transfer functions** ``G(s) = N(s)/D(s) e^{-s tau}``: :class:`TransferFunction` (:func:`tf`),
   :func:`poles`, :func:`zeros`, :func:`zpk_gain`, :func:`dc_gain`, :func:`evaluate`, block algebra
   :func:`series`, :func:`parallel`, :func:`feedback`, :func:`minreal`, and the state-space check of
   the algebra :func:`state_space`/:func:`interconnect`.
2. **Time response**: exact sampled :func:`step_response`/:func:`impulse_response` (zero-order-hold
   transition matrices, no per-sample Python loop), :func:`delayed_loop_step` (a loop with dead
   time), :func:`step_metrics`, :func:`second_order`/:func:`second_order_formulas`.
3. **Steady-state error**: :func:`system_type`, :func:`error_constants`, :func:`steady_state_error`.
4. **Stability**: :func:`routh` (Routh array with the zero-pivot and zero-row special cases),
   :func:`routh_gain_range` (the Routh array with entries rational in ``K``).
5. **Root locus**: :func:`closed_loop_poles`, :func:`root_locus` (continuous branches),
   :func:`locus_rules` (asymptotes, centroid, break-away points, departure/arrival angles,
   imaginary-axis crossings), :func:`stable_gain_intervals`.

Frequency response (Bode, Nyquist, margins, sensitivity, lead/lag design) is in
:mod:`helpers.frequency_response`; PID forms and tuning rules in :mod:`helpers.pid`.

Conventions: polynomials highest power first (numpy/scipy); unity negative feedback
``T = L / (1 + L)`` unless ``sign=+1``; the root-locus gain ``K`` multiplies the loop ``L`` as
given, ``1 + K L(s) = 0``; percentages are percent of the final value.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.signal

from .validation import as_array, as_complex, as_vector, check_int, check_scalar

# ----------------------------------------------------------------------------------------
# 1. Transfer functions
# ----------------------------------------------------------------------------------------

_TRIM = 1e-12  # relative size below which a leading coefficient of a computed polynomial is zero


def _poly(name: str, value) -> np.ndarray:
    """A polynomial (highest power first) as a finite 1-D float array without leading zeros."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        value = [value]
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a sequence of real coefficients, got {value!r}") from None
    arr = as_vector(name, value)
    nz = np.flatnonzero(arr)
    return arr[nz[0]:] if nz.size else np.zeros(1)


def _trim(p: np.ndarray, rtol: float = _TRIM) -> np.ndarray:
    """Drop leading coefficients that are rounding noise of polynomial arithmetic."""
    p = np.atleast_1d(np.asarray(p, dtype=float))
    scale = np.max(np.abs(p)) if p.size else 0.0
    if scale == 0.0:
        return np.zeros(1)
    big = np.flatnonzero(np.abs(p) > rtol * scale)
    return p[big[0]:]


@dataclass(frozen=True, eq=False)
class TransferFunction:
    """``G(s) = num(s) / den(s) * exp(-s * delay)``, ``den`` monic (leading coefficient 1).

    Build with :func:`tf`. ``G1 * G2`` is :func:`series`, ``G1 + G2`` :func:`parallel`,
    ``-G`` and ``G1 - G2`` too; a real number acts as a static gain.
    """

    num: np.ndarray
    den: np.ndarray
    delay: float = 0.0

    def __post_init__(self):
        for a in (self.num, self.den):
            a.setflags(write=False)

    # block algebra as operators (the functions below validate)
    def __mul__(self, other):
        return series(self, other)

    def __rmul__(self, other):
        return series(other, self)

    def __add__(self, other):
        return parallel(self, other)

    def __radd__(self, other):
        return parallel(other, self)

    def __neg__(self):
        return TransferFunction(-self.num, self.den, self.delay)

    def __sub__(self, other):
        return parallel(self, -_as_tf("G2", other))

    def __rsub__(self, other):
        return parallel(other, -self)

    def __call__(self, s):
        return evaluate(self, s)

    @property
    def order(self) -> int:
        """Degree of the denominator."""
        return self.den.size - 1

    @property
    def relative_degree(self) -> int:
        """``deg den - deg num`` (``>= 0`` for a proper G); a zero G counts as degree ``-inf``."""
        if not np.any(self.num):
            return self.order + 1
        return self.den.size - self.num.size

    def is_proper(self, strict: bool = False) -> bool:
        return self.relative_degree >= (1 if strict else 0)

    def __repr__(self):
        tail = f", delay={self.delay:g}" if self.delay else ""
        return f"tf({np.array2string(self.num, precision=5)}, {np.array2string(self.den, precision=5)}{tail})"

    def __str__(self):
        body = f"({poly_str(self.num)}) / ({poly_str(self.den)})"
        return body + (f" * exp(-{self.delay:g} s)" if self.delay else "")


def poly_str(p, var: str = "s", digits: int = 4) -> str:
    """``[1, 3, 2] -> 's^2 + 3 s + 2'`` (for readouts and notebook prints)."""
    p = np.atleast_1d(as_array("p", p))
    n = p.size - 1
    terms = []
    for k, c in enumerate(p):
        if c == 0 and p.size > 1:
            continue
        power = n - k
        mag = f"{abs(c):.{digits}g}"
        if power > 0 and mag == "1":
            mag = ""
        mono = "" if power == 0 else (var if power == 1 else f"{var}^{power}")
        term = (mag + (" " if mag and mono else "") + mono) or "1"
        sign = "-" if c < 0 else "+"
        terms.append((sign, term))
    if not terms:
        return "0"
    first = ("-" if terms[0][0] == "-" else "") + terms[0][1]
    return " ".join([first] + [f"{s} {t}" for s, t in terms[1:]])


def tf(num, den, delay: float = 0.0) -> TransferFunction:
    """Transfer function ``num(s)/den(s) * exp(-s delay)`` from coefficient lists (highest power first).

    Raises ``ValueError`` for non-finite coefficients, a zero denominator polynomial or a
    negative delay. Improper transfer functions are allowed here (an ideal PID is one);
    functions that need a proper one say so.
    """
    num = _poly("num", num)
    den = _poly("den", den)
    if not np.any(den):
        raise ValueError("den: must not be the zero polynomial (G = num/0 is undefined)")
    delay = check_scalar("delay", delay, low=0.0)
    lead = den[0]
    return TransferFunction(num / lead, den / lead, delay)


def zpk(zeros, poles, gain: float, delay: float = 0.0) -> TransferFunction:
    """``gain * prod(s - z) / prod(s - p)``; complex roots must come in conjugate pairs."""
    z = np.atleast_1d(as_complex("zeros", zeros))
    p = np.atleast_1d(as_complex("poles", poles))
    for name, r in (("zeros", z), ("poles", p)):
        if not np.all(np.isfinite(r)):
            raise ValueError(f"{name}: must be finite (contains NaN or inf)")
        c = np.poly(r) if r.size else np.ones(1)
        if np.max(np.abs(c.imag)) > 1e-9 * max(1.0, np.max(np.abs(c.real))):
            raise ValueError(f"{name}: complex values must come in conjugate pairs, got {r}")
    gain = check_scalar("gain", gain)
    num = gain * (np.poly(z).real if z.size else np.ones(1))
    den = np.poly(p).real if p.size else np.ones(1)
    return tf(num, den, delay)


def _as_tf(name: str, G) -> TransferFunction:
    if isinstance(G, TransferFunction):
        return G
    if isinstance(G, numbers.Real) and not isinstance(G, bool):
        return tf([check_scalar(name, G)], [1.0])
    raise ValueError(f"{name}: must be a TransferFunction (helpers.classic.tf) or a real number, "
                     f"got {type(G).__name__}")


def check_proper(name: str, G, *, strict: bool = False) -> TransferFunction:
    """Return ``G`` after checking ``deg num <= deg den`` (``<`` with ``strict``)."""
    G = _as_tf(name, G)
    if not G.is_proper(strict):
        rel = "<" if strict else "<="
        raise ValueError(f"{name}: must be {'strictly ' if strict else ''}proper (deg num {rel} deg den), "
                         f"got numerator degree {G.num.size - 1} and denominator degree {G.order}")
    return G


def _sorted_roots(p) -> np.ndarray:
    p = np.asarray(p, dtype=float)
    if p.size <= 1:
        return np.zeros(0, dtype=complex)
    r = np.roots(p).astype(complex)
    # snap rounding-level imaginary parts of real roots
    r.imag[np.abs(r.imag) < 1e-12 * np.maximum(1.0, np.abs(r))] = 0.0
    return r[np.lexsort((r.imag, r.real))]


def poles(G) -> np.ndarray:
    """Poles (roots of the denominator), sorted by real then imaginary part."""
    return _sorted_roots(_as_tf("G", G).den)


def zeros(G) -> np.ndarray:
    """Finite zeros (roots of the numerator), sorted; raises for ``G = 0``."""
    G = _as_tf("G", G)
    if not np.any(G.num):
        raise ValueError("G: the zero transfer function has no defined zeros")
    return _sorted_roots(G.num)


def zpk_gain(G) -> float:
    """The gain ``k`` of ``G = k prod(s - z)/prod(s - p)`` (the root-locus gain, Ogata 6-2)."""
    return float(_as_tf("G", G).num[0])


def dc_gain(G) -> float:
    """``G(0)``; ``inf`` (signed) for a pole at the origin, ``0`` for a zero there."""
    G = _as_tf("G", G)
    if not np.any(G.num):
        return 0.0
    nz, dz = _trailing_zeros(G.num), _trailing_zeros(G.den)
    lead = G.num[G.num.size - 1 - nz] / G.den[G.den.size - 1 - dz]   # lim s^(dz - nz) G(s) as s -> 0
    if nz > dz:
        return 0.0
    return float(lead) if nz == dz else float(np.sign(lead) * np.inf)


def evaluate(G, s) -> np.ndarray:
    """``G(s)`` at complex points ``s`` (any shape); ``inf`` at a pole."""
    G = _as_tf("G", G)
    s = np.asarray(s, dtype=complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        val = np.polyval(G.num, s) / np.polyval(G.den, s)
    val = np.where(np.isnan(val), np.inf, val)
    if G.delay:
        val = val * np.exp(-s * G.delay)
    return val


def series(G1, G2) -> TransferFunction:
    """``G2 G1`` (signals pass G1 then G2); delays add."""
    G1, G2 = _as_tf("G1", G1), _as_tf("G2", G2)
    return tf(_trim(np.polymul(G1.num, G2.num)), _trim(np.polymul(G1.den, G2.den)), G1.delay + G2.delay)


def parallel(G1, G2) -> TransferFunction:
    """``G1 + G2`` (a sum junction); both must have the same delay."""
    G1, G2 = _as_tf("G1", G1), _as_tf("G2", G2)
    if G1.delay != G2.delay:
        raise ValueError(f"G2: a parallel connection needs equal delays to stay of the form N/D e^(-s tau), "
                         f"got {G1.delay:g} and {G2.delay:g}")
    num = np.polyadd(np.polymul(G1.num, G2.den), np.polymul(G2.num, G1.den))
    return tf(_trim(num), _trim(np.polymul(G1.den, G2.den)), G1.delay)


def feedback(G, H=1.0, sign: int = -1) -> TransferFunction:
    """Closed loop ``G / (1 - sign G H)``: ``sign=-1`` negative feedback (default), ``+1`` positive.

    ``G`` in the forward path, ``H`` in the return path. Neither may carry a delay (a loop with dead
    time has no rational closed loop; use :func:`delayed_loop_step` for its response).
    """
    G, H = _as_tf("G", G), _as_tf("H", H)
    if sign not in (-1, 1):
        raise ValueError(f"sign: must be -1 (negative feedback) or +1 (positive), got {sign!r}")
    for name, X in (("G", G), ("H", H)):
        if X.delay:
            raise ValueError(f"{name}: a delay inside the loop makes 1 + L transcendental; "
                             "use delayed_loop_step for the closed-loop response")
    num = np.polymul(G.num, H.den)
    den = np.polysub(np.polymul(G.den, H.den), sign * np.polymul(G.num, H.num))
    den = _trim(den)
    if not np.any(den):
        raise ValueError("G: 1 - sign G H is identically zero, the closed loop is undefined")
    return tf(_trim(num), den)


def minreal(G, tol: float = 1e-7) -> TransferFunction:
    """Cancel pole-zero pairs closer than ``tol * max(1, |p|)`` (the rest unchanged)."""
    G = _as_tf("G", G)
    if not np.any(G.num):
        return tf([0.0], [1.0])
    z = list(_sorted_roots(G.num))
    p = list(_sorted_roots(G.den))
    keep_p = []
    for pk in p:
        if z:
            d = np.abs(np.array(z) - pk)
            j = int(np.argmin(d))
            if d[j] <= tol * max(1.0, abs(pk)):
                z.pop(j)
                continue
        keep_p.append(pk)
    k = zpk_gain(G)
    num = k * (np.poly(z).real if z else np.ones(1))
    den = np.poly(keep_p).real if keep_p else np.ones(1)
    return tf(num, den, G.delay)


def _trailing_zeros(p) -> int:
    nz = np.flatnonzero(np.asarray(p)[::-1])
    return int(nz[0]) if nz.size else int(np.asarray(p).size)


# --- state-space check of the block algebra ------------------------------------------------


def state_space(G):
    """A state-space realization ``(A, B, C, D)`` of a proper, delay-free ``G`` (``scipy.signal.tf2ss``,
    controller canonical form; chapter 2 derives the canonical forms)."""
    G = check_proper("G", G)
    if G.delay:
        raise ValueError("G: a delay has no finite-dimensional state-space realization")
    if G.order == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[G.num[-1] / G.den[-1]]])
    A, B, C, D = scipy.signal.tf2ss(G.num, G.den)
    return A, B, C, D


def interconnect(G1, G2, kind: str, sign: int = -1):
    """``(A, B, C, D)`` of the series / parallel / feedback connection built from the two
    realizations by block matrices (not from the polynomial product), to check
    :func:`series`, :func:`parallel` and :func:`feedback` against.

    ``kind="series"``: ``G2 G1``; ``"parallel"``: ``G1 + G2``; ``"feedback"``: ``G1/(1 - sign G1 G2)``
    with ``G1`` forward (strictly proper or ``G2`` strictly proper, so no algebraic loop).
    """
    A1, B1, C1, D1 = state_space(check_proper("G1", G1))
    A2, B2, C2, D2 = state_space(check_proper("G2", G2))
    n1, n2 = A1.shape[0], A2.shape[0]
    Z12, Z21 = np.zeros((n1, n2)), np.zeros((n2, n1))
    if kind == "series":
        A = np.block([[A1, Z12], [B2 @ C1, A2]])
        B = np.vstack([B1, B2 @ D1])
        C = np.hstack([D2 @ C1, C2])
        D = D2 @ D1
    elif kind == "parallel":
        A = np.block([[A1, Z12], [Z21, A2]])
        B = np.vstack([B1, B2])
        C = np.hstack([C1, C2])
        D = D1 + D2
    elif kind == "feedback":
        if sign not in (-1, 1):
            raise ValueError(f"sign: must be -1 or +1, got {sign!r}")
        if D1.item() * D2.item() != 0:
            raise ValueError("G2: G1 and G2 both have a direct feedthrough; the loop is algebraic")
        s = float(sign)
        # u1 = r + s y2, y1 = C1 x1 + D1 u1, u2 = y1, y2 = C2 x2 + D2 y1 ; D1 D2 = 0
        A = np.block([[A1 + s * B1 @ D2 @ C1, s * B1 @ C2],
                      [B2 @ C1 + s * B2 @ D1 @ D2 @ C1, A2 + s * B2 @ D1 @ C2]])
        B = np.vstack([B1, B2 @ D1])
        C = np.hstack([C1 + s * D1 @ D2 @ C1, s * D1 @ C2])
        D = D1
    else:
        raise ValueError(f"kind: must be 'series', 'parallel' or 'feedback', got {kind!r}")
    return A, B, C, D


def ss_evaluate(A, B, C, D, s) -> np.ndarray:
    """``C (sI - A)^{-1} B + D`` of a SISO realization at points ``s`` (vectorized)."""
    s = np.atleast_1d(as_complex("s", s))
    A, B, C, D = as_array("A", A), as_array("B", B), as_array("C", C), as_array("D", D)
    n = A.shape[0]
    if n == 0:
        return np.full(s.shape, D.item(), dtype=complex)
    M = s[:, None, None] * np.eye(n) - A
    x = np.linalg.solve(M, np.broadcast_to(B.astype(complex), (s.size,) + B.shape))
    return (C @ x)[:, 0, 0] + D.item()


# ----------------------------------------------------------------------------------------
# 2. Time response
# ----------------------------------------------------------------------------------------


def _check_time(t) -> tuple[np.ndarray, float]:
    t = as_vector("t", t)
    if t.size < 2:
        raise ValueError(f"t: needs at least 2 samples, got {t.size}")
    h = (t[-1] - t[0]) / (t.size - 1)
    if t[0] < 0 or h <= 0 or np.max(np.abs(np.diff(t) - h)) > 1e-9 * max(1.0, abs(t[-1])):
        raise ValueError("t: must be uniformly spaced, increasing and start at t >= 0")
    return t, float(h)


def _powers(Phi: np.ndarray, N: int) -> np.ndarray:
    """``Phi^k`` for ``k = 0..N-1`` by doubling: log2(N) batched matrix products, no per-sample loop."""
    n = Phi.shape[0]
    P = np.empty((N, n, n))
    P[0] = np.eye(n)
    m = 1
    while m < N:
        k = min(m, N - m)
        P[m:m + k] = P[:k] @ (P[m - 1] @ Phi)
        m += k
    return P


_PADE6 = (1.0, 1 / 2, 5 / 44, 1 / 66, 1 / 792, 1 / 15840, 1 / 665280)


def expm_small(M) -> np.ndarray:
    """``e^M`` of a small matrix by the (6, 6) Pade approximant with scaling and squaring
    (Moler & Van Loan, "Nineteen dubious ways...", SIAM Review 45 (2003), method 3), in NumPy only.

    Why not ``scipy.linalg.expm``: it runs through SciPy's own OpenBLAS, whose thread pool costs
    about 30 ms per call on this shared 2-core machine under load (0.4 ms idle) while NumPy's
    solve and matmul stay at microseconds; a widget callback calls this several times. The scaling
    makes ``||M / 2^j||_1 <= 1/2``, where the (6, 6) approximant's relative error is below 1e-15;
    the tests compare it with ``scipy.linalg.expm`` on random and defective matrices.
    """
    M = as_array("M", M)
    if M.ndim != 2 or M.shape[0] != M.shape[1]:
        raise ValueError(f"M: must be a square matrix, got shape {M.shape}")
    norm = np.max(np.sum(np.abs(M), axis=0)) if M.size else 0.0
    j = max(0, int(np.ceil(np.log2(norm / 0.5)))) if norm > 0.5 else 0
    X = M / 2.0 ** j
    I = np.eye(M.shape[0])
    U = np.zeros_like(M)       # odd part
    V = np.zeros_like(M)       # even part
    P = I
    for k, c in enumerate(_PADE6):
        if k % 2 == 0:
            V = V + c * P
        else:
            U = U + c * P
        P = P @ X
    E = np.linalg.solve(V - U, V + U)
    for _ in range(j):
        E = E @ E
    return E


def _zoh_step(A: np.ndarray, B: np.ndarray, h: float):
    """``Phi = e^{Ah}`` and ``Gamma = int_0^h e^{As} ds B`` from one exponential of ``[[A, B], [0, 0]] h``."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A * h
    M[:n, n:] = B * h
    E = expm_small(M)
    return E[:n, :n], E[:n, n:]


def _delay_free_start(G, t):
    """Realization of the delay-free part of ``G``, the sample spacing, and where the (delayed)
    response starts: ``(A, B, C, D, h, k0, t0)`` with ``t0 = t[k0] - delay``; ``k0 = None`` if it
    starts after ``t``."""
    t, h = _check_time(t)
    A, B, C, D = state_space(tf(G.num, G.den))
    ts = t - G.delay
    started = ts >= -1e-12 * max(1.0, t[-1])
    if not np.any(started):
        return A, B, C, D, h, None, 0.0
    k0 = int(np.argmax(started))
    return A, B, C, D, h, k0, max(ts[k0], 0.0)


def step_response(G, t) -> np.ndarray:
    """Unit-step response of a proper ``G`` at the uniform times ``t`` (exact up to rounding).

    A step is constant between samples, so the zero-order-hold transition ``x_{k+1} = Phi x_k + Gamma``
    is exact; the states are ``x_k = Phi^k x(t_0) + sum_{i<k} Phi^i Gamma`` with the powers from
    :func:`_powers`. A delay shifts the response: ``y(t) = y_0(t - tau)``, 0 before ``tau``.
    """
    G = check_proper("G", G)
    A, B, C, D, h, k0, t0 = _delay_free_start(G, t)
    y = np.zeros(np.size(t))
    if k0 is None:
        return y
    n = A.shape[0]
    if n == 0:
        y[k0:] = D.item()
        return y
    x0 = _zoh_step(A, B, t0)[1][:, 0] if t0 > 0 else np.zeros(n)
    Phi, Gam = _zoh_step(A, B, h)
    with np.errstate(over="ignore", invalid="ignore"):
        P = _powers(Phi, y.size - k0)
        x = P @ x0
        x[1:] += np.cumsum((P[:-1] @ Gam)[:, :, 0], axis=0)
        y[k0:] = x @ C[0] + D.item()
    _check_finite_response(G, y)
    return y


def _check_finite_response(G, y):
    if not np.all(np.isfinite(y)):
        p = poles(G)
        raise ValueError(f"t: the response of the unstable G (pole {complex(p[np.argmax(p.real)]):.4g}) overflows "
                         "within t; simulate a shorter time")


def impulse_response(G, t) -> np.ndarray:
    """Impulse response ``C e^{A t} B`` of a strictly proper ``G`` at uniform times ``t`` (exact samples)."""
    G = check_proper("G", G, strict=True)
    A, B, C, _, h, k0, t0 = _delay_free_start(G, t)
    y = np.zeros(np.size(t))
    if k0 is None:
        return y
    x0 = expm_small(A * t0) @ B[:, 0]
    with np.errstate(over="ignore", invalid="ignore"):
        y[k0:] = (_powers(expm_small(A * h), y.size - k0) @ x0) @ C[0]
    _check_finite_response(G, y)
    return y


def default_time(G, n: int = 1000, *, t_final: float | None = None) -> np.ndarray:
    """A uniform time grid long enough to see the response settle (about 8 slowest time constants),
    or up to ``t_final``."""
    G = _as_tf("G", G)
    n = check_int("n", n, low=10)
    if t_final is None:
        p = poles(G)
        stable = p[p.real < -1e-9]
        if stable.size and stable.size == p.size:
            t_final = 8.0 / float(np.min(-stable.real))
        elif np.any(p.real > 1e-9):
            t_final = 4.0 / float(np.max(p.real[p.real > 1e-9]))
        else:
            t_final = 10.0 if not p.size else 10.0 / max(1.0, float(np.max(np.abs(p))) if np.any(p) else 1.0)
        t_final += 2.0 * G.delay
    t_final = check_scalar("t_final", t_final, low=0.0, low_open=True)
    return np.linspace(0.0, t_final, n)


def delayed_loop_step(L, t_final: float, *, delay: float | None = None, n: int = 2000):
    """Unit-step response of the unity negative-feedback loop around ``L(s) e^{-s delay}``.

    ``delay`` defaults to ``L.delay``; ``h`` is chosen so that the delay is ``d`` whole samples.
    ``y = L e^{-s tau} (r - y)`` is split by superposition: the reference step is constant between
    samples, so its path is sampled exactly with a zero-order hold, ``B_0(z)/A(z)``; the fed-back
    output is continuous, so its path is sampled with a first-order (triangle) hold, ``B_1(z)/A(z)``,
    second-order accurate, O(h^2). The closed loop ``z^{-d} B_0 / (A + z^{-d} B_1)`` runs through
    ``scipy.signal.lfilter`` (compiled recursion, no per-sample Python loop).

    Returns ``(t, y)``.
    """
    L = check_proper("L", L, strict=True)
    tau = L.delay if delay is None else check_scalar("delay", delay, low=0.0)
    t_final = check_scalar("t_final", t_final, low=0.0, low_open=True)
    n = check_int("n", n, low=20)
    h = t_final / (n - 1)
    d = 0
    if tau > 0:
        d = max(1, int(np.ceil(tau / h)))
        h = tau / d
        n = int(np.floor(t_final / h)) + 1
    b0, a0, _ = scipy.signal.cont2discrete((L.num, L.den), h, method="zoh")
    b1, a1, _ = scipy.signal.cont2discrete((L.num, L.den), h, method="foh")
    b0, b1 = np.atleast_1d(np.squeeze(b0)), np.atleast_1d(np.squeeze(b1))
    m = a0.size                      # same poles e^{p h}: a0 == a1 up to rounding
    pad = lambda p: np.concatenate([np.zeros(d), np.pad(p, (m - p.size, 0))])  # noqa: E731  z^-d p(z^-1)
    a = np.concatenate([0.5 * (a0 + a1), np.zeros(d)]) + pad(b1)
    t = np.arange(n) * h
    y = scipy.signal.lfilter(pad(b0), a, np.ones(n))
    return t, y


@dataclass(frozen=True)
class StepInfo:
    """Step-response metrics measured on samples (times in the units of ``t``, percentages of ``|y_final|``)."""

    rise_time: float        # between the two rise levels (default 10 % and 90 %)
    peak_time: float
    peak: float
    overshoot: float        # percent
    undershoot: float       # percent (initial swing the wrong way)
    settling_time: float    # inf if the record ends outside the band
    y_final: float
    settled: bool


def _first_crossing(t, y, level) -> float:
    above = np.flatnonzero(y >= level)
    if above.size == 0:
        return float("inf")
    k = int(above[0])
    if k == 0:
        return float(t[0])
    y0, y1 = y[k - 1], y[k]
    return float(t[k - 1] + (level - y0) / (y1 - y0) * (t[k] - t[k - 1]))


def step_metrics(t, y, *, y_final: float | None = None, rise=(0.1, 0.9), settling: float = 0.02) -> StepInfo:
    """Rise, peak and settling time, overshoot and undershoot of a sampled step response.

    Crossings of the rise levels and of the settling band are interpolated linearly between
    samples (error O(h^2)); the peak by a parabola through the three samples around the largest
    one. ``y_final`` defaults to ``y[-1]``; pass the DC gain when you know it. ``rise=(0, 1)`` gives
    Ogata's 0-100 % rise time for underdamped responses, ``(0.1, 0.9)`` the 10-90 % one
    (python-control's default). ``settling`` is the half-width of the band (2 % default; Ogata also
    uses 5 %).

    python-control's ``step_info`` reports the first *sample* past each level (no interpolation),
    so the two agree to one sample interval.
    """
    t = as_vector("t", t)
    y = as_vector("y", y, size=t.size)
    yf = float(y[-1]) if y_final is None else check_scalar("y_final", y_final)
    if yf == 0.0:
        raise ValueError("y_final: must be nonzero (metrics are percentages of the final value), got 0")
    lo, hi = (check_scalar("rise[0]", rise[0], low=0.0, high=1.0), check_scalar("rise[1]", rise[1], low=0.0, high=1.0))
    if not lo < hi:
        raise ValueError(f"rise: must be two levels lo < hi in [0, 1], got {tuple(rise)}")
    settling = check_scalar("settling", settling, low=0.0, low_open=True, high=1.0, high_open=True)
    sgn = np.sign(yf)
    ys = sgn * y             # flip a negative final value so the response rises
    yf_abs = abs(yf)
    t_lo = float(t[0]) if lo == 0.0 else _first_crossing(t, ys, lo * yf_abs)
    t_hi = _first_crossing(t, ys, hi * yf_abs)
    rise_time = t_hi - t_lo if np.isfinite(t_hi) else float("inf")
    k = int(np.argmax(ys))
    peak, peak_time = float(ys[k]), float(t[k])
    if 0 < k < t.size - 1:
        y0, y1, y2 = ys[k - 1:k + 2]
        denom = y0 - 2 * y1 + y2
        if denom < 0:
            off = 0.5 * (y0 - y2) / denom
            peak = float(y1 - 0.25 * (y0 - y2) * off)
            peak_time = float(t[k] + off * (t[k + 1] - t[k]))
    overshoot = max(0.0, 100.0 * (peak - yf_abs) / yf_abs)
    undershoot = max(0.0, -100.0 * float(np.min(ys)) / yf_abs)
    dev = ys - yf_abs
    band = settling * yf_abs
    outside = np.flatnonzero(np.abs(dev) > band)
    if outside.size == 0:
        ts, settled = float(t[0]), True
    elif outside[-1] == t.size - 1:
        ts, settled = float("inf"), False
    else:
        j = int(outside[-1])
        d0, d1 = dev[j], dev[j + 1]
        edge = np.sign(d0) * band
        ts = float(t[j] + (d0 - edge) / (d0 - d1) * (t[j + 1] - t[j]))
        settled = True
    return StepInfo(rise_time=float(rise_time), peak_time=peak_time, peak=float(sgn * peak), overshoot=float(overshoot),
                    undershoot=float(undershoot), settling_time=ts, y_final=yf, settled=settled)


def second_order(zeta: float, wn: float) -> TransferFunction:
    """Standard second-order system ``wn^2 / (s^2 + 2 zeta wn s + wn^2)`` (Ogata eq. 5-10)."""
    zeta = check_scalar("zeta", zeta, low=0.0)
    wn = check_scalar("wn", wn, low=0.0, low_open=True)
    return tf([wn ** 2], [1.0, 2 * zeta * wn, wn ** 2])


@dataclass(frozen=True)
class SecondOrderFormulas:
    """Closed-form step-response figures of ``wn^2/(s^2 + 2 zeta wn s + wn^2)``, ``0 < zeta < 1`` (Ogata 5-3)."""

    wd: float                 # damped natural frequency wn sqrt(1 - zeta^2)
    sigma: float              # zeta wn, decay rate of the envelope
    rise_time_0_100: float    # (pi - arccos zeta) / wd, Ogata eq. (5-19): exact
    rise_time_approx: float   # 1.8 / wn, FPE eq. (3.68): 10-90 % rule of thumb near zeta = 0.5
    peak_time: float          # pi / wd, Ogata (5-20): exact
    overshoot: float          # 100 exp(-zeta pi / sqrt(1 - zeta^2)), Ogata (5-21): exact, percent
    settling_2pct: float      # 4 / sigma, Ogata (5-22): envelope bound, approximate
    settling_5pct: float      # 3 / sigma: envelope bound, approximate


def second_order_formulas(zeta: float, wn: float) -> SecondOrderFormulas:
    """The textbook formulas in ``zeta`` and ``wn``; they hold for the pure second-order system only
    (an extra zero or pole changes them, see :func:`second_order` plus :func:`series`)."""
    zeta = check_scalar("zeta", zeta, low=0.0, low_open=True, high=1.0, high_open=True)
    wn = check_scalar("wn", wn, low=0.0, low_open=True)
    wd = wn * np.sqrt(1 - zeta ** 2)
    sigma = zeta * wn
    return SecondOrderFormulas(
        wd=float(wd), sigma=float(sigma),
        rise_time_0_100=float((np.pi - np.arccos(zeta)) / wd), rise_time_approx=float(1.8 / wn),
        peak_time=float(np.pi / wd), overshoot=float(100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta ** 2))),
        settling_2pct=float(4 / sigma), settling_5pct=float(3 / sigma))


def zeta_from_overshoot(overshoot: float) -> float:
    """Damping ratio that gives ``overshoot`` percent: ``-ln(Mp)/sqrt(pi^2 + ln(Mp)^2)``."""
    overshoot = check_scalar("overshoot", overshoot, low=0.0, low_open=True, high=100.0, high_open=True)
    lm = np.log(overshoot / 100.0)
    return float(-lm / np.sqrt(np.pi ** 2 + lm ** 2))


# ----------------------------------------------------------------------------------------
# 3. Steady-state error
# ----------------------------------------------------------------------------------------


def system_type(L) -> int:
    """Number of poles of ``L`` at the origin net of zeros there (FPE 4.2.1); negative for a net zero."""
    L = _as_tf("L", L)
    if not np.any(L.num):
        raise ValueError("L: the zero loop has no system type")
    return _trailing_zeros(L.den) - _trailing_zeros(L.num)


@dataclass(frozen=True)
class ErrorConstants:
    """Static error constants of a unity-feedback loop (Ogata 5-8): ``Kp = lim L``, ``Kv = lim s L``,
    ``Ka = lim s^2 L`` as ``s -> 0``."""

    system_type: int
    Kp: float
    Kv: float
    Ka: float


def error_constants(L) -> ErrorConstants:
    """System type and the static error constants ``Kp, Kv, Ka`` of the loop ``L`` (``inf`` when the
    type exceeds the constant's order, 0 when it is below). They say nothing without a stable closed
    loop: :func:`steady_state_error` checks that."""
    L = _as_tf("L", L)
    typ = system_type(L)
    nz, dz = _trailing_zeros(L.num), _trailing_zeros(L.den)
    lead = L.num[L.num.size - 1 - nz] / L.den[L.den.size - 1 - dz]   # lim s^type L(s)

    def const(k):  # lim s^k L
        if typ > k:
            return float(np.sign(lead) * np.inf)
        if typ == k:
            return float(lead)
        return 0.0

    return ErrorConstants(system_type=typ, Kp=const(0), Kv=const(1), Ka=const(2))


def steady_state_error(L, kind: str) -> float:
    """Final error ``r - y`` of the unity-feedback loop for a unit step, ramp or parabola ``t^2/2``.

    ``1/(1 + Kp)``, ``1/Kv``, ``1/Ka`` (0 when the constant is infinite, inf when it is 0). The
    final-value theorem needs a stable closed loop; otherwise a ``ValueError`` names the unstable pole.
    """
    L = check_proper("L", L)
    if L.delay:
        raise ValueError("L: delay loops are not handled here (their closed-loop poles are not finite)")
    cl = poles(feedback(L))
    bad = cl[cl.real >= -1e-9]
    if bad.size:
        raise ValueError(f"L: the closed loop is not asymptotically stable (pole {complex(bad[-1]):.4g}), so the "
                         "final-value theorem does not apply and the error has no limit")
    ec = error_constants(L)
    if kind == "step":
        return 0.0 if np.isinf(ec.Kp) else float(1.0 / (1.0 + ec.Kp))
    if kind in ("ramp", "parabola"):
        c = ec.Kv if kind == "ramp" else ec.Ka
        return float("inf") if c == 0 else (0.0 if np.isinf(c) else float(1.0 / c))
    raise ValueError(f"kind: must be 'step', 'ramp' or 'parabola', got {kind!r}")


# ----------------------------------------------------------------------------------------
# 4. Routh-Hurwitz
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RouthArray:
    """The Routh array of a polynomial and what it says about the root locations.

    ``rows[i]`` is the row of ``s^(n-i)`` as finally used (an epsilon pivot or the derivative of the
    auxiliary polynomial substituted). ``n_rhp`` = sign changes in the first column; ``n_imag`` =
    roots on the imaginary axis (from the auxiliary polynomial of a zero row, plus roots at the
    origin); ``events`` say which special case happened where.
    """

    coefficients: np.ndarray
    rows: tuple
    first_column: np.ndarray
    n_rhp: int
    n_imag: int
    n_lhp: int
    events: tuple
    auxiliary: np.ndarray | None = field(default=None)

    @property
    def stable(self) -> bool:
        """All roots in the open left half-plane (asymptotic stability)."""
        return self.n_rhp == 0 and self.n_imag == 0


def _sign_changes(col) -> int:
    s = np.sign(col[col != 0])
    return int(np.count_nonzero(s[1:] != s[:-1]))


def _routh_rows(p, eps, tol):
    """Rows, first column, events, auxiliary polynomial and its row of the Routh array of ``p``
    (no roots at the origin, degree >= 1)."""
    n = p.size - 1
    width = n // 2 + 1
    rows = [np.zeros(width), np.zeros(width)]
    rows[0][:p[0::2].size] = p[0::2]
    rows[1][:p[1::2].size] = p[1::2]
    events = []
    aux, aux_row = None, None

    def fix(i):
        nonlocal aux, aux_row
        r, up = rows[i], rows[i - 1]
        scale = max(np.max(np.abs(up)), np.max(np.abs(rows[i - 2])) if i >= 2 else 0.0)
        r[np.abs(r) <= tol * scale] = 0.0
        if not np.any(r):
            deg = n - (i - 1)                             # degree of the auxiliary polynomial (row above)
            powers = deg - 2 * np.arange(width)
            r[:] = np.where(powers > 0, up * powers, 0.0)  # d/ds of sum up[k] s^(deg - 2k)
            coeffs = np.zeros(deg + 1)
            coeffs[0::2] = up[:deg // 2 + 1]
            if aux is None:
                aux, aux_row = coeffs, i - 1
            events.append(f"s^{n - i}: zero row; auxiliary polynomial {poly_str(coeffs)} from row s^{deg}, "
                          "replaced by its derivative")
        if r[0] == 0.0:
            r[0] = eps * max(scale, 1e-300)
            events.append(f"s^{n - i}: zero pivot replaced by epsilon = {r[0]:.1e}")

    fix(1)
    for i in range(2, n + 1):
        up2, up1 = rows[i - 2], rows[i - 1]
        new = np.zeros(width)
        new[:width - 1] = (up1[0] * up2[1:] - up2[0] * up1[1:]) / up1[0]
        rows.append(new)
        fix(i)
    first = np.array([r[0] for r in rows])
    n_rhp = _sign_changes(first)
    n_imag = 0 if aux is None else (aux.size - 1) - 2 * _sign_changes(first[aux_row:])
    return rows, first, events, aux, n_rhp, int(n_imag)


def routh(coefficients, *, eps: float = 1e-8, tol: float = 1e-10) -> RouthArray:
    """Routh array of ``a_0 s^n + ... + a_n`` with both special cases (Ogata 5-6).

    * **zero row**: the row above gives the auxiliary polynomial ``A(s)`` (even or odd; its roots
      are symmetric about the origin and are roots of the polynomial too); the zero row is replaced
      by the coefficients of ``dA/ds``. Below that row, the sign changes count the right-half-plane
      roots of ``A``; the other ``deg A - 2 * (those)`` roots of ``A`` lie on the imaginary axis.
    * **zero pivot** (first entry of a row zero, the rest not): replaced by ``eps * scale``, a
      small positive number standing for the limit epsilon -> 0+ (Ogata). The epsilon array counts
      the right-half-plane roots correctly when no root lies on the imaginary axis; with such roots
      it can hide the zero row they cause (they are counted as left-half-plane). So the array of
      ``p(s)(s + a)`` (one more root, at ``-a``; ``a = 1``, else 2.7 or 0.37 if that also has a zero
      pivot) is computed as a check, and its counts are used when the two disagree (said in ``events``).

    Roots at the origin (trailing zero coefficients) are removed first and counted as imaginary-axis
    roots. An entry is zero when ``|entry| <= tol * max|parent rows|``.
    """
    a = _poly("coefficients", coefficients)
    if not np.any(a):
        raise ValueError("coefficients: must not be the zero polynomial")
    if a.size < 2:
        raise ValueError(f"coefficients: need degree >= 1, got the constant {a[0]:g}")
    n_total = a.size - 1
    n0 = _trailing_zeros(a)
    p = a[:a.size - n0]
    head = [f"{n0} root(s) at s = 0 removed first"] if n0 else []
    if p.size == 1:
        return RouthArray(a, (p.copy(),), p.copy(), 0, n0, 0, tuple(head), None)
    rows, first, events, aux, n_rhp, n_imag = _routh_rows(p, eps, tol)
    if any("zero pivot" in e for e in events):
        for shift in (1.0, 2.7, 0.37):
            rows2, first2, events2, aux2, n_rhp2, n_imag2 = _routh_rows(np.polymul(p, [1.0, shift]), eps, tol)
            if any("zero pivot" in e for e in events2):
                continue
            if (n_rhp2, n_imag2) == (n_rhp, n_imag):
                events.append(f"epsilon counts confirmed by the array of p(s)(s + {shift:g}) (no zero pivot)")
            else:
                events.append(f"the epsilon array gave {n_rhp} right-half-plane / {n_imag} imaginary-axis roots; "
                              f"the array of p(s)(s + {shift:g}) (no zero pivot) gives {n_rhp2} / {n_imag2}, used "
                              "(epsilon hides the zero row of imaginary-axis roots)")
                rows, first, aux, n_rhp, n_imag = rows2, first2, aux2, n_rhp2, n_imag2
                events.extend(f"p(s)(s + {shift:g}): {e}" for e in events2)
            break
    n_imag += n0
    return RouthArray(coefficients=a, rows=tuple(r.copy() for r in rows), first_column=first, n_rhp=int(n_rhp),
                      n_imag=int(n_imag), n_lhp=int(n_total - n_rhp - n_imag), events=tuple(head + events),
                      auxiliary=aux)


def _char_poly(L, K: float) -> np.ndarray:
    return np.polyadd(L.den, K * L.num)


@dataclass(frozen=True)
class RouthGainRange:
    """Result of :func:`routh_gain_range`.

    ``hurwitz[i-1]`` is the Hurwitz determinant ``Delta_i(K)`` (a polynomial in ``K``, highest power
    first), the first-column entry of the fraction-free Routh array; the ordinary Routh first column
    is ``a_0(K), Delta_1, Delta_2/Delta_1, ..., Delta_n/Delta_(n-1)``. ``intervals`` are the open
    intervals of ``K > 0`` where all of them are positive.
    """

    intervals: tuple
    leading: np.ndarray
    hurwitz: tuple


def routh_gain_range(L, *, K_max: float = 1e6) -> RouthGainRange:
    """Gains ``K > 0`` for which ``1 + K L(s) = 0`` has all roots in the open left half-plane, from the
    Routh array with entries polynomial in ``K`` (Ogata 5-6, "application of Routh's criterion to
    control-system analysis").

    The array is built fraction-free: with ``F_0``, ``F_1`` the coefficient rows of ``D + K N``,
    ``F_i[j] = (F_(i-1)[0] F_(i-2)[j+1] - F_(i-2)[0] F_(i-1)[j+1]) / F_(i-3)[0]`` (divisor 1 for i <= 3),
    an exact polynomial division; then ``F_i = Delta_(i-1) R_i`` where ``R_i`` is the ordinary Routh
    row, and ``F_i[0] = Delta_i``, the Hurwitz determinant. Stability (``a_0 > 0``) holds iff every
    ``Delta_i(K) > 0``, so the boundaries are among their positive real roots; between consecutive
    candidates the numeric :func:`routh` at the midpoint decides.
    """
    L = check_proper("L", L)
    if L.delay:
        raise ValueError("L: the Routh array needs a polynomial characteristic equation (no delay)")
    K_max = check_scalar("K_max", K_max, low=0.0, low_open=True)
    n = L.den.size - 1
    if n < 1:
        raise ValueError("L: needs at least one pole")
    coef = [np.array([0.0, d]) for d in L.den]          # coefficient j as the polynomial (n_j K + d_j)
    for j, v in enumerate(L.num[::-1]):
        coef[n - j][0] = v
    coef = [_trim(c) for c in coef]
    width = n // 2 + 2
    zero = np.zeros(1)

    def row(start):
        r = [coef[j] if j <= n else zero for j in range(start, start + 2 * width, 2)]
        return r[:width]

    F = [row(0), row(1)]
    for i in range(2, n + 1):
        a, b = F[i - 1], F[i - 2]
        div = F[i - 3][0] if i >= 4 else np.ones(1)
        if not np.any(_trim(div)):
            raise ValueError(f"L: the Routh array in K is degenerate (Delta_{i - 3} is identically zero); "
                             "use routh() at specific gains")
        new = []
        for j in range(width):
            nxt_b = b[j + 1] if j + 1 < width else zero
            nxt_a = a[j + 1] if j + 1 < width else zero
            num = np.polysub(np.polymul(a[0], nxt_b), np.polymul(b[0], nxt_a))
            q = np.polydiv(num, div)[0] if np.any(num) else zero   # exact: remainder is rounding
            new.append(_trim(np.atleast_1d(q)))
        F.append(new)
    hurwitz = tuple(F[i][0] for i in range(1, n + 1))
    leading = F[0][0]
    cands = list(_real_roots(leading))
    for h in hurwitz:
        cands.extend(_real_roots(h))
    cands = np.unique([x for x in cands if 0 < x < K_max])
    edges = np.concatenate([[0.0], cands, [K_max]])
    intervals = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        mid = 0.5 * (lo + hi) if hi < K_max else max(2 * lo, lo + 1.0)
        cp = _char_poly(L, mid)
        if cp[0] != 0 and routh(cp).stable:
            if intervals and intervals[-1][1] == lo:
                intervals[-1] = (intervals[-1][0], hi)
            else:
                intervals.append((float(lo), float(hi)))
    intervals = tuple((lo, float("inf") if hi >= K_max else float(hi)) for lo, hi in intervals)
    return RouthGainRange(intervals=intervals, leading=leading, hurwitz=hurwitz)


def _real_roots(p, tol: float = 1e-9) -> list:
    p = _trim(np.atleast_1d(p))
    if p.size < 2:
        return []
    r = np.roots(p)
    return [float(x.real) for x in r if abs(x.imag) <= tol * max(1.0, abs(x))]


# ----------------------------------------------------------------------------------------
# 5. Root locus
# ----------------------------------------------------------------------------------------


def _check_locus_loop(L, name: str = "L") -> TransferFunction:
    L = check_proper(name, L)
    if L.delay:
        raise ValueError(f"{name}: the root locus is drawn for rational loops (no delay)")
    if not np.any(L.num):
        raise ValueError(f"{name}: the zero loop has no root locus")
    if L.num.size == L.den.size and L.num[0] < 0:
        raise ValueError(f"{name}: 1 + K n0 of the leading coefficient vanishes at K = -1/n0 > 0 (biproper loop "
                         "with negative high-frequency gain); the locus passes through infinity")
    return L


def closed_loop_poles(L, K) -> np.ndarray:
    """Roots of ``den(s) + K num(s)`` for one ``K`` (sorted) or an array of ``K`` (shape ``(len(K), n)``,
    unsorted rows; batched companion-matrix eigenvalues)."""
    L = _check_locus_loop(L)
    K_arr = np.atleast_1d(np.asarray(K, dtype=float))
    if not np.all(np.isfinite(K_arr)):
        raise ValueError("K: must be finite (contains NaN or inf)")
    n = L.den.size - 1
    num = np.zeros(n + 1)
    num[n + 1 - L.num.size:] = L.num
    C = L.den[None, :] + K_arr[:, None] * num[None, :]            # (nK, n+1)
    if n == 0:
        out = np.zeros((K_arr.size, 0), dtype=complex)
    else:
        comp = np.zeros((K_arr.size, n, n))
        comp[:, 0, :] = -C[:, 1:] / C[:, :1]
        comp[:, np.arange(1, n), np.arange(n - 1)] = 1.0
        out = np.linalg.eigvals(comp).astype(complex)
    if np.ndim(K) == 0:
        r = out[0]
        return r[np.lexsort((r.imag, r.real))]
    return out


@dataclass(frozen=True)
class RootLocus:
    """Branches of ``1 + K L = 0``: ``roots[k, j]`` is branch ``j`` at gain ``K[k]`` (continuous in k)."""

    K: np.ndarray
    roots: np.ndarray


def root_locus(L, *, K_max: float | None = None, max_step: float = 0.02, n_start: int = 200) -> RootLocus:
    """Continuous root-locus branches for ``0 <= K <= K_max``.

    Gains on a geometric grid are refined until no root moves more than ``max_step`` times the
    size of the pole-zero pattern between neighbours; branches are matched between neighbouring
    gains by the assignment that minimises the total displacement (``linear_sum_assignment``).
    ``K_max`` defaults to 100 times the largest of 1 and the imaginary-axis crossing gains.
    """
    L = _check_locus_loop(L)
    rules = locus_rules(L)
    if K_max is None:
        K_max = 100.0 * max([1.0] + [k for k in rules.crossing_K if np.isfinite(k)])
    K_max = check_scalar("K_max", K_max, low=0.0, low_open=True)
    n_start = check_int("n_start", n_start, low=10)
    pz = np.concatenate([poles(L), zeros(L)])
    size = max(1.0, float(np.ptp(pz.real)) + float(np.ptp(pz.imag)), float(np.max(np.abs(pz))) if pz.size else 1.0)
    K = np.concatenate([[0.0], np.geomspace(K_max * 1e-6, K_max, n_start)])
    R = closed_loop_poles(L, K)
    for _ in range(12):
        # displacement proxy (vectorised): farthest root of one gain from its nearest root at the next
        d = np.abs(R[1:, :, None] - R[:-1, None, :]).min(axis=2)
        allowed = max_step * np.maximum(size, np.abs(R[1:]))
        bad = np.flatnonzero(np.any(d > allowed, axis=1))
        if bad.size == 0 or K.size > 20000:
            break
        mids = np.where(K[bad] > 0, np.sqrt(K[bad] * K[bad + 1]), 0.5 * K[bad + 1])
        K = np.sort(np.concatenate([K, mids]))
        R = closed_loop_poles(L, K)
    R = np.take_along_axis(R, _match_branches(R), axis=1)
    return RootLocus(K=K, roots=R)


def _match_branches(R: np.ndarray) -> np.ndarray:
    """Column order per row that keeps branches continuous (greedy from the first row)."""
    nK, n = R.shape
    order = np.empty((nK, n), dtype=int)
    order[0] = np.arange(n)
    prev = R[0]
    for k in range(1, nK):
        cost = np.abs(prev[:, None] - R[k][None, :])
        _, cols = scipy.optimize.linear_sum_assignment(cost)
        order[k] = cols
        prev = R[k][cols]
    return order


@dataclass(frozen=True)
class LocusRules:
    """The sketching rules of the root locus (Ogata 6-2, FPE 5.2), computed."""

    poles: np.ndarray
    zeros: np.ndarray
    centroid: float | None              # (sum p - sum z)/(n - m); None when n == m
    asymptote_angles: np.ndarray        # degrees, (2q + 1) 180/(n - m)
    breakaway: np.ndarray               # points on the locus where dK/ds = 0 (K > 0)
    breakaway_K: np.ndarray
    crossing_omega: np.ndarray          # imaginary-axis crossings s = j omega, omega >= 0
    crossing_K: np.ndarray
    departure: dict                     # complex pole -> departure angle (deg)
    arrival: dict                       # complex zero -> arrival angle (deg)


def locus_rules(L) -> LocusRules:
    """Asymptotes, centroid, break-away/break-in points, departure/arrival angles and the
    imaginary-axis crossings of ``1 + K L(s) = 0``, ``K > 0``.

    * break-away points solve ``N D' - N' D = 0`` with ``K = -D/N`` real and positive;
    * crossings solve ``Im(D(jw) conj N(jw)) = 0`` (the phase of ``L(jw)`` is 180 deg) with
      ``K = -D(jw)/N(jw)`` real and positive; ``w = 0`` is a crossing when a real root passes the origin.
    """
    L = _check_locus_loop(L)
    p, z = poles(L), zeros(L)
    n, m = p.size, z.size
    if n > m:
        centroid = float((np.sum(p).real - np.sum(z).real) / (n - m))
        angles = (2 * np.arange(n - m) + 1) * 180.0 / (n - m)
    else:
        centroid, angles = None, np.zeros(0)
    N, D = L.num, L.den
    cand = _sorted_roots(_trim(np.polysub(np.polymul(N, np.polyder(D)), np.polymul(np.polyder(N), D))))
    with np.errstate(divide="ignore", invalid="ignore"):
        Kc = -np.polyval(D, cand) / np.polyval(N, cand)
    ok = np.isfinite(Kc) & (np.abs(Kc.imag) <= 1e-7 * np.maximum(1.0, np.abs(Kc))) & (Kc.real > 0)
    brk, brk_K = cand[ok], Kc[ok].real
    # imaginary-axis crossings: D(jw) = sum d_k (jw)^k as a complex polynomial in w
    Dj = _poly_jw(D)
    Nj = _poly_jw(N)
    f = _trim(np.polysub(np.polymul(Dj.imag, Nj.real), np.polymul(Dj.real, Nj.imag)))
    w = np.array(_real_roots(f)) if np.any(f) else np.zeros(0)
    w = np.unique(np.round(np.abs(w), 12))
    cw, cK = [], []
    for wk in w:
        Nw = np.polyval(N, 1j * wk)
        if abs(Nw) < 1e-12 * max(1.0, np.max(np.abs(N))):
            continue
        Kk = -np.polyval(D, 1j * wk) / Nw
        if Kk.real > 0 and abs(Kk.imag) <= 1e-7 * max(1.0, abs(Kk)):
            cw.append(float(wk))
            cK.append(float(Kk.real))
    dep, arr = {}, {}
    for i, pk in enumerate(p):
        if pk.imag > 1e-12:
            others = np.delete(p, i)
            th = 180.0 - np.sum(np.angle(pk - others, deg=True)) + np.sum(np.angle(pk - z, deg=True))
            dep[complex(pk)] = float((th + 180.0) % 360.0 - 180.0)
    for i, zk in enumerate(z):
        if zk.imag > 1e-12:
            others = np.delete(z, i)
            th = 180.0 - np.sum(np.angle(zk - others, deg=True)) + np.sum(np.angle(zk - p, deg=True))
            arr[complex(zk)] = float((th + 180.0) % 360.0 - 180.0)
    return LocusRules(poles=p, zeros=z, centroid=centroid, asymptote_angles=angles, breakaway=brk,
                      breakaway_K=brk_K, crossing_omega=np.array(cw), crossing_K=np.array(cK),
                      departure=dep, arrival=arr)


def _poly_jw(p) -> np.ndarray:
    """Coefficients (in w, highest first) of ``p(jw)``: ``p_k (j)^power``."""
    p = np.asarray(p, dtype=float)
    powers = np.arange(p.size - 1, -1, -1)
    return p * (1j ** powers)


def stable_gain_intervals(L, *, K_max: float = 1e6) -> tuple:
    """Gains ``K > 0`` with ``1 + K L`` stable, from the root-locus imaginary-axis crossings
    (independent of :func:`routh_gain_range`; the two must agree). Intervals are open."""
    L = _check_locus_loop(L)
    rules = locus_rules(L)
    cands = sorted({float(k) for k in rules.crossing_K if 0 < k < K_max})
    edges = [0.0] + cands + [K_max]
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        mid = 0.5 * (lo + hi) if hi < K_max else max(2 * lo, lo + 1.0)
        if np.all(closed_loop_poles(L, mid).real < 0):
            if out and out[-1][1] == lo:
                out[-1] = (out[-1][0], hi)
            else:
                out.append((lo, hi))
    return tuple((lo, float("inf") if hi >= K_max else hi) for lo, hi in out)
