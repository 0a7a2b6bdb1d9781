"""Chapter 3, *Digital Signal Processing*: discrete signals and systems, the z-transform, the
DTFT, sampling and reconstruction, and the DFT, made executable.

The seed has text up to 3.5.1 (signals, operations on them, the accumulator (3.1)) and empty
sections 3.5.2-3.9; those are filled from the standard references:

* A. V. Oppenheim, R. W. Schafer, *Discrete-Time Signal Processing*, 3rd ed., Pearson 2010
  (O&S): ch. 2 (signals, systems, convolution, the DTFT), ch. 3 (z-transform, ROC, partial
  fractions), ch. 4 (sampling, reconstruction, quantisation), ch. 8 (the DFT).
* J. G. Proakis, D. G. Manolakis, *Digital Signal Processing*, 4th ed., Pearson 2007 (P&M):
  sec. 1.2, 2.1-2.2 (energy and power, periodicity, even/odd, system properties).
* F. J. Harris, "On the use of windows for harmonic analysis with the discrete Fourier
  transform", Proc. IEEE 66(1), 1978 (windows: side-lobe level, bandwidths).

Layers:

1. **Signals** (3.3-3.4): a finite record :class:`Signal` (samples and the index of the
   first one), the elementary signals, energy and power, periodicity and the fundamental
   period, the even/odd decomposition, fold, shift and down-sampling.
2. **Systems** (3.5): the accumulator (3.1), zero-input and zero-state responses, the state
   of a difference equation, numeric tests of linearity, time invariance, causality, BIBO
   stability and memory with counterexamples, impulse response and the convolution sum.
3. **z-transform** (O&S ch. 3): poles and zeros, the possible ROCs, the inverse z-transform
   by partial fractions for any ROC, stability from the poles.
4. **Frequency domain** (3.6): the DTFT of a finite record, the frequency response of a
   rational transfer function with magnitude, unwrapped phase and group delay.
5. **Sampling** (3.7): the aliasing (folding) formula, quantisation, the ADC -> DSP -> DAC
   chain of Fig. 3.1, sinc and zero-order-hold reconstruction and the hold's response.
6. **DFT** (3.8): the DFT as a matrix and circular convolution (teaching versions, compared
   with ``numpy.fft`` in the tests and never used where the FFT would be), amplitude spectra
   with windows and zero padding, and measured window properties.

Conventions.  A record ``Signal(x, n0)`` holds ``x(n0), ..., x(n0 + len(x) - 1)`` and is zero
outside.  Frequencies ``f`` are in Hz with the sampling rate ``fs`` (default 1, i.e. cycles per
sample); ``w = 2 pi f / fs`` is in rad/sample.  Transfer functions are polynomials in
``z^-1``: ``H(z) = (b0 + b1 z^-1 + ...) / (a0 + a1 z^-1 + ...)``, as in ``scipy.signal``.
Corrections of the seed are listed in ``ERRATA.md`` (3-1 ...).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.signal

from .validation import check_instance
from .validation import as_complex, as_vector, check_int, check_scalar

#: The four windows of the chapter, by their ``scipy.signal.get_window`` names.
WINDOWS = ("boxcar", "hann", "hamming", "blackman")
#: Display names of :data:`WINDOWS`.
WINDOW_LABELS = {"boxcar": "rectangular", "hann": "Hann", "hamming": "Hamming", "blackman": "Blackman"}
#: Peak side-lobe levels (dB) of the four windows, to one decimal as commonly quoted (after Harris 1978,
#: Table 1); reproduced from a secondary source (the issue), not checked against the paper.
HARRIS_PSLL_DB = {"boxcar": -13.3, "hann": -31.5, "hamming": -42.7, "blackman": -58.1}

# ----------------------------------------------------------------------------------------
# 0. Argument checks
# ----------------------------------------------------------------------------------------


def check_fs(fs) -> float:
    """Sampling rate ``fs > 0`` (Hz)."""
    return check_scalar("fs", fs, low=0.0, low_open=True)


def _samples(name, x, *, complex_ok=True) -> np.ndarray:
    """A finite, non-empty 1-D array of samples (complex kept when ``complex_ok``)."""
    try:
        arr = np.asarray(x)
    except Exception as exc:                                   # pragma: no cover - numpy's own message
        raise ValueError(f"{name}: must be an array of numbers ({exc})") from None
    if arr.dtype.kind not in "biufc":
        raise ValueError(f"{name}: must be an array of numbers, got dtype {arr.dtype}")
    if arr.dtype.kind == "c" and complex_ok:
        if arr.ndim != 1:
            raise ValueError(f"{name}: must be a 1-D array of samples, got shape {arr.shape}")
        if arr.size == 0:
            raise ValueError(f"{name}: must not be empty")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: must be finite (contains NaN or inf)")
        return arr.astype(complex)
    if arr.ndim != 1:
        raise ValueError(f"{name}: must be a 1-D array of samples, got shape {arr.shape}")
    return as_vector(name, arr)


def _int_array(name, n) -> np.ndarray:
    arr = np.asarray(n)
    if arr.dtype.kind == "f":
        if not np.all(np.isfinite(arr)) or np.any(arr != np.round(arr)):
            raise ValueError(f"{name}: must hold integer time indices")
        arr = arr.astype(np.int64)
    elif arr.dtype.kind not in "iu":
        raise ValueError(f"{name}: must hold integer time indices, got dtype {arr.dtype}")
    return arr.astype(np.int64)


def _check_k(name, k, *, low=0) -> int:
    """An integer shift / factor ``>= low`` (a float like 2.0 is refused: it is a type error)."""
    return check_int(name, k, low=low)


# ----------------------------------------------------------------------------------------
# 1. Signals (3.3-3.4)
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Signal:
    """A finite record of a discrete-time signal: ``x[i] = x(n0 + i)``, zero outside.

    Attributes
    ----------
    x : ndarray
        The samples (float or complex), at least one.
    n0 : int
        Time index of ``x[0]``.
    """

    x: np.ndarray
    n0: int = 0

    def __post_init__(self):
        object.__setattr__(self, "x", _samples("x", self.x))
        object.__setattr__(self, "n0", check_int("n0", self.n0))

    @property
    def n(self) -> np.ndarray:
        """The time indices ``n0, ..., n0 + len(x) - 1``."""
        return np.arange(self.n0, self.n0 + self.x.size)

    def at(self, n) -> np.ndarray:
        """Values ``x(n)`` at integer indices ``n`` (zero outside the record)."""
        n = _int_array("n", n)
        i = n - self.n0
        inside = (i >= 0) & (i < self.x.size)
        out = np.zeros(n.shape, dtype=self.x.dtype)
        out[inside] = self.x[i[inside]]
        return out

    def on(self, n_start: int, n_stop: int) -> "Signal":
        """The same signal on the index range ``n_start .. n_stop`` (zero-extended or cut)."""
        n_start, n_stop = check_int("n_start", n_start), check_int("n_stop", n_stop)
        if n_stop < n_start:
            raise ValueError(f"n_stop: must be >= n_start = {n_start}, got {n_stop}")
        return Signal(self.at(np.arange(n_start, n_stop + 1)), n_start)


def _check_signal(sig) -> "Signal":
    check_instance("sig", sig, Signal, "a Signal (helpers.signals.Signal)")
    return sig


def unit_sample(n) -> np.ndarray:
    """Unit sample ``delta(n)``: 1 at ``n = 0``, else 0 (3.3.1)."""
    return (_int_array("n", n) == 0).astype(float)


def unit_step(n) -> np.ndarray:
    """Unit step ``u(n)``: 1 for ``n >= 0``, else 0 (3.3.1)."""
    return (_int_array("n", n) >= 0).astype(float)


def unit_ramp(n) -> np.ndarray:
    """Unit ramp ``u_r(n)``: ``n`` for ``n >= 0``, else 0 (3.3.1)."""
    n = _int_array("n", n)
    return np.where(n >= 0, n, 0).astype(float)


def exponential(n, a) -> np.ndarray:
    """Exponential ``x(n) = a^n`` (3.3.1); for ``a = r e^{j theta}`` it is
    ``r^n (cos(theta n) + j sin(theta n))``.  Complex output when ``a`` is complex."""
    n = _int_array("n", n)
    if isinstance(a, bool) or not isinstance(a, numbers.Number) or not np.isfinite(a):
        raise ValueError(f"a: must be a finite real or complex number, got {a!r}")
    if a == 0 and np.any(n < 0):
        raise ValueError("a: 0^n is undefined for n < 0; pass a != 0 or n >= 0")
    with np.errstate(over="ignore"):
        if isinstance(a, complex) or np.iscomplexobj(a):
            r, theta = abs(a), np.angle(a)
            out = r ** n.astype(float) * np.exp(1j * theta * n)
        else:
            out = float(a) ** n.astype(float)
    if not np.all(np.isfinite(out)):
        raise ValueError(f"a: |a|^n overflows a float for some n in {int(n.min())}..{int(n.max())} (|a| = {abs(a):g})")
    return out


@dataclass(frozen=True)
class EnergyPower:
    """Partial sums of 3.3.2 over ``-L .. L``: ``E_L = sum |x(n)|^2`` and ``P_L = E_L / (2L+1)``.

    (The seed writes the half-width as ``N``; here ``N`` is kept for record and DFT lengths.)
    """

    L: np.ndarray
    E: np.ndarray
    P: np.ndarray


def energy_power(x: Callable[[np.ndarray], np.ndarray], L) -> EnergyPower:
    """Partial energy and power of a signal given as a function of the integer index.

    ``E = lim E_L`` and ``P = lim P_L`` (3.3.2); the limits are read off the partial sums at
    increasing ``L`` (an energy signal has ``E_L`` converge and ``P_L -> 0``; a power signal
    ``0 < P < inf``; a signal can be neither, like the ramp with ``P_L -> inf``; ERRATA 3-2).

    Parameters
    ----------
    x : callable
        ``x(n)`` for an integer array ``n`` (e.g. ``unit_step``).
    L : array_like of int
        Half-widths ``L >= 0`` of the summation windows ``-L .. L``.
    """
    if not callable(x):
        raise ValueError(f"x: must be a function of the integer index n, got {type(x).__name__}")
    L = _int_array("L", np.atleast_1d(L))
    if L.size == 0 or np.any(L < 0):
        raise ValueError("L: must be a non-empty array of integers >= 0")
    n_max = int(L.max())
    n = np.arange(-n_max, n_max + 1)
    v = np.abs(np.asarray(x(n))) ** 2
    if v.shape != n.shape or not np.all(np.isfinite(v)):
        raise ValueError("x: must return one finite value per index")
    c = np.concatenate(([0.0], np.cumsum(v)))            # c[i] = sum of v[:i]
    E = c[n_max + L + 1] - c[n_max - L]
    return EnergyPower(L=L, E=E, P=E / (2 * L + 1))


def sinusoid_period(num: int, den: int) -> int:
    """Fundamental period of ``cos(2 pi (num/den) n + phi)`` for integers ``num``, ``den > 0``.

    A discrete-time sinusoid is periodic only when its frequency ``w / 2 pi`` (cycles per
    sample) is rational; with ``num/den`` in lowest terms the fundamental period is ``den``
    samples (O&S sec. 2.1; ERRATA 3-3).  ``num = 0`` (a constant) has period 1.
    """
    num = check_int("num", num)
    den = check_int("den", den, low=1)
    return den // math.gcd(num, den) if num != 0 else 1


def fundamental_period(x, *, rtol: float = 1e-9, atol: float = 1e-12) -> int | None:
    """Smallest ``N >= 1`` with ``x(n) = x(n + N)`` over the record (periodicity, 3.3.3).

    Only periods ``N <= len(x) // 2`` are tested, so that each tested period repeats at least
    twice in the record; ``None`` means no period up to that length.  A constant record has
    ``N = 1`` (ERRATA 3-3).  Vectorised over the candidate periods (one comparison of the
    record with each of its shifts).
    """
    x = _samples("x", x)
    L = x.size
    if L < 2:
        raise ValueError(f"x: needs at least 2 samples to test a period, got {L}")
    scale = atol + rtol * float(np.max(np.abs(x)))
    for N in range(1, L // 2 + 1):
        if np.all(np.abs(x[N:] - x[:-N]) <= scale):
            return N
    return None


def even_odd(sig: Signal) -> tuple[Signal, Signal]:
    """Even and odd parts ``x_e(n) = (x(n) + x(-n))/2``, ``x_o(n) = (x(n) - x(-n))/2`` (3.3.4).

    Both are returned on the symmetric range ``-M .. M`` that covers the record; ``x = x_e +
    x_o`` there, ``x_e`` is even, ``x_o`` is odd (so ``x_o(0) = 0``), and the decomposition is
    unique.
    """
    M = max(abs(_check_signal(sig).n0), abs(sig.n0 + sig.x.size - 1))
    n = np.arange(-M, M + 1)
    xn, xm = sig.at(n), sig.at(-n)
    return Signal((xn + xm) / 2, -M), Signal((xn - xm) / 2, -M)


def fold(sig: Signal, k: int = 0) -> Signal:
    """``y(n) = x(-n + 2k)``: the fold (time reversal) of ``x`` about ``n = k`` (3.4).

    ``y(k + m) = x(k - m)`` for every ``m``, so ``k = 0`` is the fold at the origin.
    """
    k = check_int("k", k)
    _check_signal(sig)
    return Signal(sig.x[::-1].copy(), 2 * k - (sig.n0 + sig.x.size - 1))


def shift(sig: Signal, k: int, direction: str = "right") -> Signal:
    """``x(n - k)`` (``direction="right"``, a delay by ``k`` samples) or ``x(n + k)``
    (``"left"``, an advance), for an integer ``k >= 0`` (3.4)."""
    k = _check_k("k", k)
    if direction not in ("right", "left"):
        raise ValueError(f"direction: must be 'right' (delay) or 'left' (advance), got {direction!r}")
    return Signal(sig.x.copy(), sig.n0 + k if direction == "right" else sig.n0 - k)


def downsample(sig: Signal, mu: int) -> Signal:
    """``y(n) = x(mu n)``, ``mu`` a positive integer: keep every ``mu``-th sample (3.4).

    The samples between are lost (the operation is not invertible) and the spectrum aliases
    unless ``x`` is band-limited to ``|w| < pi / mu`` (O&S sec. 4.6).
    """
    mu = _check_k("mu", mu, low=1)
    first = -((-sig.n0) // mu)                              # ceil(n0 / mu)
    last = (sig.n0 + sig.x.size - 1) // mu
    if last < first:
        raise ValueError(f"sig: the record {sig.n0}..{sig.n0 + sig.x.size - 1} holds no multiple of mu = {mu}")
    m = np.arange(first, last + 1)
    return Signal(sig.at(mu * m), first)


# ----------------------------------------------------------------------------------------
# 2. Systems (3.5)
# ----------------------------------------------------------------------------------------


def accumulator(x, y0: float = 0.0) -> np.ndarray:
    """The accumulator (3.1): ``y(k) = y(k-1) + x(k-1)``, i.e. ``y(k) = y(0) + sum_{i<k} x(i)``.

    Returns ``y(0), ..., y(K)`` for the input ``x(0), ..., x(K-1)`` (one more output than
    inputs: ``y(k)`` depends on the *previous* input, ERRATA 3-1).  ``y0`` is the initial
    state ``y(0) = sum_{i<0} x(i)``, the whole past in one number.
    """
    x = _samples("x", x)
    y0 = check_scalar("y0", y0)
    return y0 + np.concatenate(([0.0], np.cumsum(x)))


@dataclass(frozen=True)
class Response:
    """Total response of a difference equation and its two parts: ``total = zir + zsr``."""

    total: np.ndarray
    zir: np.ndarray          # zero-input response: initial state, x = 0
    zsr: np.ndarray          # zero-state response: relaxed state, the input


def _ba(b, a) -> tuple[np.ndarray, np.ndarray]:
    b = as_vector("b", np.atleast_1d(b))
    a = as_vector("a", np.atleast_1d(a))
    if a[0] == 0:
        raise ValueError("a: the leading coefficient a[0] must be nonzero")
    return b, a


def lti_response(b, a, x, y_past=(), x_past=()) -> Response:
    """Response of ``sum_i a_i y(n-i) = sum_i b_i x(n-i)`` for ``n = 0 .. len(x)-1``.

    The state is the past: ``y_past = (y(-1), y(-2), ...)`` and ``x_past = (x(-1), ...)``
    (missing entries are zero).  The zero-input response uses the state with ``x = 0``; the
    zero-state response the input with a relaxed (zero) state; for this linear equation the
    total is their sum (3.5.1).  Computed with ``scipy.signal.lfilter`` and ``lfiltic``.
    """
    b, a = _ba(b, a)
    x = _samples("x", x, complex_ok=False)
    y_past = np.atleast_1d(np.asarray(y_past, dtype=float))
    x_past = np.atleast_1d(np.asarray(x_past, dtype=float))
    for name, v in (("y_past", y_past), ("x_past", x_past)):
        if v.ndim != 1 or not np.all(np.isfinite(v)):
            raise ValueError(f"{name}: must be a finite 1-D array (most recent sample first)")
    zi = scipy.signal.lfiltic(b, a, y_past, x_past) if (y_past.size or x_past.size) else \
        np.zeros(max(a.size, b.size) - 1)
    zsr = scipy.signal.lfilter(b, a, x)
    if zi.size:
        zir = scipy.signal.lfilter(b, a, np.zeros_like(x), zi=zi)[0]
        total = scipy.signal.lfilter(b, a, x, zi=zi)[0]
    else:
        zir, total = np.zeros_like(x), zsr.copy()
    return Response(total=total, zir=zir, zsr=zsr)


def filter_in_blocks(b, a, x, block: int) -> np.ndarray:
    """Filter ``x`` block by block, carrying the filter state between blocks.

    The state (``lfilter``'s ``zi``, ``max(len(a), len(b)) - 1`` numbers) is all the past the
    difference equation needs: the result equals filtering ``x`` in one go.
    """
    b, a = _ba(b, a)
    x = _samples("x", x, complex_ok=False)
    block = check_int("block", block, low=1)
    zi = np.zeros(max(a.size, b.size) - 1)
    out = []
    for start in range(0, x.size, block):
        y, zi = scipy.signal.lfilter(b, a, x[start:start + block], zi=zi)
        out.append(y)
    return np.concatenate(out)


# --- system properties: numeric tests with counterexamples --------------------------------

#: A system maps a record ``x(0..N-1)`` (zero before 0 and after N-1) to ``y(0..N-1)``.
System = Callable[[np.ndarray], np.ndarray]


def _check_system(T, rng) -> None:
    if not callable(T):
        raise ValueError(f"T: must be a system, a callable y = T(x) on a 1-D array, got {type(T).__name__}")
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng: must be a numpy.random.Generator (np.random.default_rng(seed)), "
                         f"got {type(rng).__name__}")


#: The properties tested by :func:`classify_system`, in display order.
PROPERTIES = ("linear", "time-invariant", "causal", "BIBO stable", "memoryless")


@dataclass(frozen=True)
class Verdict:
    """Outcome of a numeric property test.

    ``holds=False`` comes with a counterexample (``witness``) and is a proof that the property
    fails.  ``holds=True`` means that no counterexample was found in the trials: evidence, not
    a proof (except where the docstring of the test says otherwise).
    """

    prop: str
    holds: bool
    violation: float
    witness: str = ""


def _run(T: System, x: np.ndarray) -> np.ndarray:
    y = np.asarray(T(x), dtype=float)
    if y.shape != x.shape:
        raise ValueError(f"T: must map a record of length {x.size} to one of the same length, got {y.shape}")
    if not np.all(np.isfinite(y)):
        raise ValueError("T: returned non-finite output")
    return y


def _rel(d, ref) -> float:
    return float(np.max(np.abs(d)) / max(1.0, float(np.max(np.abs(ref)))))


def _probe(prop: str, trials: int, tol: float, trial) -> Verdict:
    """Run ``trial()`` -> ``(lhs, rhs, describe)`` ``trials`` times; the property holds when every
    ``lhs`` equals its ``rhs`` within ``tol`` (relative); ``describe(i)`` words the worst mismatch."""
    worst, witness = 0.0, ""
    for _ in range(trials):
        lhs, rhs, describe = trial()
        lhs, rhs = np.atleast_1d(lhs), np.atleast_1d(rhs)
        v = _rel(lhs - rhs, rhs)
        if v > worst:
            worst, witness = v, describe(int(np.argmax(np.abs(lhs - rhs))), lhs, rhs)
    holds = bool(worst <= tol)
    return Verdict(prop, holds, worst, "" if holds else witness)


def probe_linearity(T: System, rng: np.random.Generator, N: int = 64, trials: int = 5,
                    tol: float = 1e-9) -> Verdict:
    """Superposition ``T[a x1 + b x2] = a T[x1] + b T[x2]`` on random inputs and weights."""
    _check_system(T, rng)

    def trial():
        x1, x2 = rng.standard_normal(N), rng.standard_normal(N)
        a, b = rng.uniform(-3, 3, 2)
        return (_run(T, a * x1 + b * x2), a * _run(T, x1) + b * _run(T, x2),
                lambda i, l, r: f"a={a:.3g}, b={b:.3g}: T[a x1 + b x2]({i}) = {l[i]:.4g} but a T[x1] + b T[x2] = {r[i]:.4g}")
    return _probe("linear", trials, tol, trial)


def probe_time_invariance(T: System, rng: np.random.Generator, N: int = 64, trials: int = 5,
                          tol: float = 1e-9) -> Verdict:
    """``T[x(n - k)] = (T x)(n - k)`` for random inputs and delays ``1 <= k <= N/4``, compared on
    ``n >= k``.  The inputs are zero in their last quarter, so that the delayed record loses no
    sample (a system that looks ahead, like ``x(n+1)``, then sees the same input values)."""
    _check_system(T, rng)

    def trial():
        x = rng.standard_normal(N)
        x[N - N // 4:] = 0.0
        k = int(rng.integers(1, N // 4 + 1))
        xs = np.concatenate((np.zeros(k), x[:N - k]))
        return (_run(T, xs)[k:], _run(T, x)[:N - k],
                lambda i, l, r: f"k={k}: T[x(n-k)] at n={i + k} is {l[i]:.4g}, (Tx)(n-k) is {r[i]:.4g}")
    return _probe("time-invariant", trials, tol, trial)


def probe_causality(T: System, rng: np.random.Generator, N: int = 64, trials: int = 5,
                    tol: float = 1e-9) -> Verdict:
    """Two inputs equal up to ``n0`` must give outputs equal up to ``n0``, for random ``n0``."""
    _check_system(T, rng)

    def trial():
        x1 = rng.standard_normal(N)
        n0 = int(rng.integers(N // 4, 3 * N // 4))
        x2 = x1.copy()
        x2[n0 + 1:] = rng.standard_normal(N - n0 - 1)
        return (_run(T, x1)[:n0 + 1], _run(T, x2)[:n0 + 1],
                lambda i, l, r: f"inputs equal up to n={n0} differ at output n={i}: {l[i]:.4g} vs {r[i]:.4g}")
    return _probe("causal", trials, tol, trial)


def probe_memory(T: System, rng: np.random.Generator, N: int = 64, trials: int = 5,
                 tol: float = 1e-9) -> Verdict:
    """Memoryless: ``y(n0)`` must not change when every input sample except ``x(n0)`` changes."""
    _check_system(T, rng)

    def trial():
        x1 = rng.standard_normal(N)
        n0 = int(rng.integers(1, N - 1))
        x2 = rng.standard_normal(N)
        x2[n0] = x1[n0]
        return (_run(T, x1)[n0], _run(T, x2)[n0],
                lambda i, l, r: f"same x({n0}), other samples changed: y({n0}) = {l[0]:.4g} vs {r[0]:.4g}")
    return _probe("memoryless", trials, tol, trial)


def probe_bibo(T: System, rng: np.random.Generator, N: int = 4096, growth: float = 2 ** 0.5) -> Verdict:
    """Bounded inputs ``|x| <= 1`` (step, alternating signs, random signs, a slow cosine, and
    the sign of the reversed impulse response, the worst case for an LTI system) over ``N``
    samples; a running maximum of ``|y|`` that still grows by more than ``growth`` from
    ``N/2`` to ``N`` (and is above 10) is reported as unbounded.

    A finite record decides nothing here, in either direction: a growing output is only growth
    *on this horizon* (the stable ``y(n) = 0.9999 y(n-1) + x(n)`` still grows at ``N = 4096`` and is
    reported unbounded), and a bounded one is only evidence (``y(n) = log(1 + n) x(n)`` is unbounded
    but grows too slowly to be seen).  For an LTI system use :func:`is_stable` (poles) or
    :func:`h_abs_sum` (``sum |h(n)| < inf``), the exact tests.
    """
    _check_system(T, rng)
    n = np.arange(N)
    with np.errstate(over="ignore", invalid="ignore"):
        h = np.nan_to_num(np.asarray(T(unit_sample(n)), dtype=float), posinf=1.0, neginf=-1.0)
    probes = {
        "step u(n)": np.ones(N),
        "(-1)^n": (-1.0) ** n,
        "random signs": rng.choice([-1.0, 1.0], N),
        "cos(0.01 pi n)": np.cos(0.01 * np.pi * n),
        "sign(h(N-1-n))": np.sign(h[::-1]) + (h[::-1] == 0),
    }
    worst, witness = 1.0, ""
    for name, x in probes.items():
        with np.errstate(over="ignore", invalid="ignore"):
            y = np.abs(np.asarray(T(x), dtype=float))
        y = np.where(np.isfinite(y), y, np.inf)           # overflow is unbounded growth
        m_half, m_full = float(np.max(y[: N // 2])), float(np.max(y))
        ratio = m_full / max(m_half, 1e-300)
        if m_full > 10 and ratio > worst:
            worst, witness = ratio, f"bounded input {name}: max|y| {m_half:.3g} up to n={N // 2 - 1}, {m_full:.3g} up to n={N - 1}"
    holds = bool(worst <= growth)
    return Verdict("BIBO stable", holds, worst, "" if holds else witness)


def classify_system(T: System, rng: np.random.Generator, N: int = 64, trials: int = 5) -> dict[str, Verdict]:
    """All five numeric tests of :data:`PROPERTIES` on the system ``T`` (3.5.2)."""
    _check_system(T, rng)
    N = check_int("N", N, low=8)
    trials = check_int("trials", trials, low=1)
    return {
        "linear": probe_linearity(T, rng, N, trials),
        "time-invariant": probe_time_invariance(T, rng, N, trials),
        "causal": probe_causality(T, rng, N, trials),
        "BIBO stable": probe_bibo(T, rng),
        "memoryless": probe_memory(T, rng, N, trials),
    }


def _shifted(x, k):
    """``x(n - k)`` on the record ``0..N-1`` (zero outside); ``k < 0`` advances."""
    out = np.zeros_like(x)
    if k >= 0:
        out[k:] = x[:x.size - k]
    else:
        out[:k] = x[-k:]
    return out


def _downsample2(x):
    out = np.zeros_like(x)
    m = (x.size + 1) // 2
    out[:m] = x[::2][:m]
    return out


def _median3(x):
    p = np.concatenate((np.zeros(2), x))
    return np.median(np.stack((p[2:], p[1:-1], p[:-2])), axis=0)


#: Example systems of 3.5.2 and their properties (True/False in :data:`PROPERTIES` order).
EXAMPLE_SYSTEMS: dict[str, tuple[System, tuple[bool, bool, bool, bool, bool]]] = {
    "accumulator (3.1), y(0)=0": (lambda x: accumulator(x)[:-1], (True, True, True, False, False)),
    "accumulator (3.1), y(0)=1": (lambda x: accumulator(x, 1.0)[:-1], (False, True, True, False, False)),
    "moving average of 3": (lambda x: (x + _shifted(x, 1) + _shifted(x, 2)) / 3, (True, True, True, True, False)),
    "y = 1.1 y(n-1) + x(n)": (lambda x: scipy.signal.lfilter([1.0], [1.0, -1.1], x), (True, True, True, False, False)),
    "y = x(n)^2": (lambda x: x ** 2, (False, True, True, True, True)),
    "y = 2 x(n) + 1": (lambda x: 2 * x + 1, (False, True, True, True, True)),
    "y = n x(n)": (lambda x: np.arange(x.size) * x, (True, False, True, False, True)),
    "y = x(n+1)": (lambda x: _shifted(x, -1), (True, True, False, True, False)),
    "y = x(2n)": (_downsample2, (True, False, False, True, False)),
    "median of x(n), x(n-1), x(n-2)": (_median3, (False, True, True, True, False)),
}


def impulse_response(b, a, N: int) -> np.ndarray:
    """First ``N`` samples ``h(0..N-1)`` of the causal impulse response of ``B(z)/A(z)``."""
    b, a = _ba(b, a)
    N = check_int("N", N, low=1)
    return scipy.signal.lfilter(b, a, unit_sample(np.arange(N)))


def convolution_matrix(h, N: int) -> np.ndarray:
    """The ``(len(h) + N - 1) x N`` Toeplitz matrix ``T`` with ``T @ x = h * x`` (teaching).

    Row ``n`` holds ``h(n - k)``: the convolution sum ``y(n) = sum_k h(n - k) x(k)`` written
    as a matrix.  Use ``numpy.convolve`` / ``scipy.signal.fftconvolve`` to compute.
    """
    h = _samples("h", h)
    N = check_int("N", N, low=1)
    n = np.arange(h.size + N - 1)[:, None] - np.arange(N)[None, :]
    inside = (n >= 0) & (n < h.size)
    return np.where(inside, h[np.clip(n, 0, h.size - 1)], 0)


def convolve_sum(x, h) -> np.ndarray:
    """Linear convolution ``y(n) = sum_k x(k) h(n - k)`` by the convolution matrix (teaching)."""
    x = _samples("x", x)
    return convolution_matrix(h, x.size) @ x


# ----------------------------------------------------------------------------------------
# 3. z-transform (O&S ch. 3)
# ----------------------------------------------------------------------------------------


def poles_zeros(b, a) -> tuple[np.ndarray, np.ndarray, float]:
    """Zeros, poles and gain of ``B(z)/A(z)`` (polynomials in ``z^-1``), via ``tf2zpk``."""
    b, a = _ba(b, a)
    z, p, k = scipy.signal.tf2zpk(b, a)
    return z, p, float(np.real(k))


def pole_radius(a) -> float:
    """Largest pole magnitude ``max |p|`` of ``1/A(z)`` (0 for an FIR, ``a = [1]``)."""
    a = as_vector("a", np.atleast_1d(a))
    a = np.trim_zeros(a, "b")
    if a.size == 0 or a[0] == 0:
        raise ValueError("a: the leading coefficient a[0] must be nonzero")
    return float(np.max(np.abs(np.roots(a)))) if a.size > 1 else 0.0


#: Poles with ``|p| >= 1 - STABILITY_TOL`` count as on or outside the unit circle: the roots of
#: a polynomial are computed with rounding errors, and a pole computed at 0.9999999999 may be
#: exactly on the circle (an undamped oscillator).
STABILITY_TOL = 1e-9


def is_stable(a) -> bool:
    """A causal ``B(z)/A(z)`` is BIBO stable iff every pole is inside the unit circle
    (``max |p| < 1``; then the ROC ``|z| > max|p|`` contains the unit circle).  Poles within
    :data:`STABILITY_TOL` of the circle count as on it.  Pole-zero cancellations are not
    detected: ``a`` is taken as it is."""
    return pole_radius(a) < 1.0 - STABILITY_TOL


def require_stable(a, name: str = "a") -> np.ndarray:
    """Return ``a`` after checking :func:`is_stable`; else ``ValueError`` naming the pole radius."""
    a = as_vector(name, np.atleast_1d(a))
    if not is_stable(a):
        raise ValueError(f"{name}: the filter must be stable (largest pole radius {pole_radius(a):.6g}, must be < 1)")
    return a


def h_abs_sum(b, a, N: int = 10_000) -> float:
    """``sum_{n<N} |h(n)|``: finite as ``N -> inf`` iff the LTI system is BIBO stable."""
    return float(np.sum(np.abs(impulse_response(b, a, N))))


@dataclass(frozen=True)
class ROC:
    """Region of convergence ``r_in < |z| < r_out`` and the kind of sequence it belongs to."""

    r_in: float
    r_out: float

    @property
    def kind(self) -> str:
        if self.r_out == np.inf:
            return "right-sided (causal)"
        if self.r_in == 0:
            return "left-sided (anti-causal)"
        return "two-sided"

    def contains_unit_circle(self) -> bool:
        return self.r_in < 1.0 < self.r_out


def roc_options(a) -> list[ROC]:
    """The possible ROCs of a rational ``X(z)`` with denominator ``A(z)``: the annuli between
    consecutive distinct pole radii (O&S sec. 3.2, properties 4-8).  The first is left-sided,
    the last right-sided; the ROC containing ``|z| = 1`` (if any) is the stable one."""
    a = as_vector("a", np.atleast_1d(a))
    radii = np.unique(np.round(np.abs(np.roots(np.trim_zeros(a, "b"))), 12)) if a.size > 1 else np.array([])
    radii = radii[radii > 0]
    edges = np.concatenate(([0.0], radii, [np.inf]))
    return [ROC(float(edges[i]), float(edges[i + 1])) for i in range(edges.size - 1)]


def inverse_z(b, a, n, roc: ROC | str = "causal") -> np.ndarray:
    """Inverse z-transform of ``B(z)/A(z)`` at the indices ``n`` for the given ROC.

    Partial fractions (``scipy.signal.residuez``): ``X(z) = sum_i r_i / (1 - p_i z^-1)^m_i +
    sum_j k_j z^-j``.  A pole inside the ROC's inner radius (``|p| <= r_in``) contributes the
    right-sided ``C(n+m-1, m-1) p^n u(n)``, one outside (``|p| >= r_out``) the left-sided
    ``-C(n+m-1, m-1) p^n u(-n-1)`` (O&S Table 3.1); the direct terms give ``k_j delta(n-j)``.

    Parameters
    ----------
    n : array_like of int
        Time indices.
    roc : ROC or "causal" or "stable"
        ``"causal"`` is ``|z| > max|p|``; ``"stable"`` the ROC that contains ``|z| = 1``.
    """
    b, a = _ba(b, a)
    n = _int_array("n", np.atleast_1d(n))
    options = roc_options(a)
    if roc == "causal":
        roc = options[-1]
    elif roc == "stable":
        roc = next((r for r in options if r.contains_unit_circle()), None)
        if roc is None:
            raise ValueError("roc: no ROC contains the unit circle (a pole lies on |z| = 1)")
    elif not isinstance(roc, ROC):
        raise ValueError(f"roc: must be an ROC, 'causal' or 'stable', got {roc!r}")
    r, p, k = scipy.signal.residuez(b, a)
    out = np.zeros(n.shape, dtype=complex)
    i = 0
    while i < p.size:
        m = 1                                    # residuez lists r/(1-pz^-1), r/(1-pz^-1)^2, ...
        while i + m < p.size and abs(p[i + m] - p[i]) <= 1e-3 * max(1.0, abs(p[i])):
            m += 1
        for j in range(m):
            order = j + 1
            poly = np.ones(n.shape)
            for s in range(1, order):            # C(n + order - 1, order - 1)
                poly = poly * (n + s) / s
            pole = p[i]
            radius = abs(pole)
            with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
                if radius <= roc.r_in * (1 + 1e-9):
                    seq = np.where(n >= 0, poly * pole ** n.astype(float), 0)
                elif radius >= roc.r_out * (1 - 1e-9):
                    seq = np.where(n <= -1, -poly * pole ** n.astype(float), 0)
                else:
                    raise ValueError(f"roc: the pole {pole:.4g} lies inside the ROC {roc.r_in:.4g} < |z| < {roc.r_out:.4g}")
            out += r[i + j] * seq
        i += m
    for j, kj in enumerate(np.atleast_1d(k)):
        out += kj * (n == j)
    if np.all(np.isreal(b)) and np.all(np.isreal(a)):
        if np.max(np.abs(out.imag), initial=0.0) > 1e-8 * max(1.0, float(np.max(np.abs(out.real)))):
            raise ValueError("b: partial fractions lost accuracy (imaginary residue in a real sequence); "
                             "repeated poles may be too close")
        return out.real
    return out


def z_transform(sig: Signal, z) -> np.ndarray:
    """``X(z) = sum_n x(n) z^-n`` of a finite record, at the points ``z`` (teaching sum)."""
    _check_signal(sig)
    z = np.atleast_1d(as_complex("z", z))
    if not np.all(np.isfinite(z)) or np.any(z == 0):
        raise ValueError("z: must be finite and nonzero")
    return (z[:, None] ** (-sig.n[None, :].astype(float))) @ sig.x


# ----------------------------------------------------------------------------------------
# 4. Frequency domain (3.6)
# ----------------------------------------------------------------------------------------


def dtft(sig: Signal, w) -> np.ndarray:
    """DTFT ``X(e^{jw}) = sum_n x(n) e^{-jwn}`` of a finite record at ``w`` (rad/sample).

    Teaching version (a matrix-vector product); the DFT/FFT gives the samples at
    ``w_k = 2 pi k / M`` (:func:`dtft_by_fft`)."""
    w = as_vector("w", np.atleast_1d(w))
    return np.exp(-1j * np.outer(w, sig.n)) @ sig.x


def dtft_by_fft(sig: Signal, M: int) -> tuple[np.ndarray, np.ndarray]:
    """DTFT samples at ``w_k = 2 pi k / M``, ``k = 0..M-1``, by one zero-padded FFT (``M >=
    len(x)``); the phase factor ``e^{-j w n0}`` accounts for the record's start index."""
    M = check_int("M", M, low=_check_signal(sig).x.size)
    w = 2 * np.pi * np.arange(M) / M
    return w, np.fft.fft(sig.x, M) * np.exp(-1j * w * sig.n0)


@dataclass(frozen=True)
class FrequencyResponse:
    """``H(e^{j 2 pi f / fs})`` on a grid: complex values, magnitude (dB), unwrapped phase
    (rad) and group delay (samples; NaN where ``H`` has a zero on the grid, group delay
    undefined there)."""

    f: np.ndarray
    H: np.ndarray
    mag_db: np.ndarray
    phase: np.ndarray
    group_delay: np.ndarray
    fs: float


def _poly_group_delay(c, w):
    """Group delay ``-d arg C(e^{jw}) / dw = Re(sum n c_n e^{-jwn} / sum c_n e^{-jwn})``."""
    e = np.exp(-1j * np.outer(w, np.arange(c.size)))
    num, den = e @ (np.arange(c.size) * c), e @ c
    small = np.abs(den) <= 1e-10 * np.sum(np.abs(c))
    with np.errstate(divide="ignore", invalid="ignore"):
        gd = np.real(num / np.where(small, 1.0, den))
    return np.where(small, np.nan, gd)


def frequency_response(b, a=1.0, *, fs: float = 1.0, n_points: int = 1024, f=None,
                       sos=None, require_stable_filter: bool = True) -> FrequencyResponse:
    """Frequency response of ``B(z)/A(z)`` (or of second-order sections ``sos``) at ``f``.

    ``H(e^{jw})`` is the DTFT of the impulse response only for a stable filter (the unit
    circle must be in the ROC); ``require_stable_filter=True`` refuses an unstable ``a``.
    Default grid: ``n_points`` frequencies ``0 <= f < fs/2`` (``scipy.signal.freqz``).
    Group delay from the polynomials (``tau = tau_B - tau_A``), summed over sections.
    """
    fs = check_fs(fs)
    n_points = check_int("n_points", n_points, low=2)
    if f is None:
        f = np.arange(n_points) * (fs / 2) / n_points
    else:
        f = as_vector("f", np.atleast_1d(f))
    w = 2 * np.pi * f / fs
    if sos is not None:
        sos = np.asarray(sos, dtype=float)
        if sos.ndim != 2 or sos.shape[1] != 6 or not np.all(np.isfinite(sos)):
            raise ValueError(f"sos: must be a finite (n_sections, 6) array, got shape {sos.shape}")
        sections = [(s[:3], s[3:]) for s in sos]
    else:
        sections = [_ba(b, a)]
    H = np.ones(w.size, dtype=complex)
    gd = np.zeros(w.size)
    for bs, as_ in sections:
        if require_stable_filter:
            require_stable(as_, "a" if sos is None else "sos")
        _, Hs = scipy.signal.freqz(bs, as_, worN=w)
        H *= Hs
        gd = gd + _poly_group_delay(bs, w) - _poly_group_delay(as_, w)
    mag = np.abs(H)
    with np.errstate(divide="ignore"):
        mag_db = 20 * np.log10(np.maximum(mag, 1e-300))
    phase = np.unwrap(np.angle(H))
    return FrequencyResponse(f=f, H=H, mag_db=mag_db, phase=phase, group_delay=gd, fs=fs)


# ----------------------------------------------------------------------------------------
# 5. Sampling and reconstruction (3.7)
# ----------------------------------------------------------------------------------------


def alias_frequency(f, fs):
    """Apparent frequency in ``[0, fs/2]`` of a sinusoid at ``f`` Hz sampled at ``fs``:
    ``f_a = |f - fs round(f / fs)|`` (folding; O&S sec. 4.2).  ``cos(2 pi f n / fs + phi)``
    has the same samples as ``cos(2 pi f_a n / fs +- phi)`` (the sign of the phase flips when
    the fold reflects, i.e. when ``f - fs round(f/fs) < 0``)."""
    fs = check_fs(fs)
    f_arr = np.asarray(f, dtype=float)
    if not np.all(np.isfinite(f_arr)):
        raise ValueError("f: must be finite")
    fa = np.abs(f_arr - fs * np.round(f_arr / fs))
    return float(fa) if fa.ndim == 0 else fa


@dataclass(frozen=True)
class Quantized:
    """Output of the uniform quantiser: values, integer codes, step ``q``, error ``x - xq``
    and the number of overloaded (clipped) samples."""

    xq: np.ndarray
    codes: np.ndarray
    q: float
    error: np.ndarray
    overloads: int


def quantize(x, bits: int, full_scale: float = 1.0) -> Quantized:
    """Mid-tread uniform quantiser of ``bits`` bits on ``[-full_scale, full_scale)``.

    Step ``q = 2 full_scale / 2^bits``; codes ``-2^(bits-1) .. 2^(bits-1)-1``; rounding gives
    ``|x - xq| <= q/2`` for every sample inside ``[-full_scale - q/2, full_scale - 3q/2]``
    (outside, the converter clips: *overload*, counted).  For a busy signal the error is close
    to uniform on ``[-q/2, q/2]`` (power ``q^2/12``); a full-scale sine then has
    ``SQNR ~ 6.02 bits + 1.76 dB`` (O&S sec. 4.8.3).
    """
    x = _samples("x", x, complex_ok=False)
    bits = check_int("bits", bits, low=1, high=32)
    full_scale = check_scalar("full_scale", full_scale, low=0.0, low_open=True)
    q = 2 * full_scale / 2 ** bits
    raw = np.round(x / q)
    lo, hi = -(2 ** (bits - 1)), 2 ** (bits - 1) - 1
    codes = np.clip(raw, lo, hi).astype(np.int64)
    xq = codes * q
    return Quantized(xq=xq, codes=codes, q=q, error=x - xq, overloads=int(np.sum((raw < lo) | (raw > hi))))


def sqnr_db(x, xq) -> float:
    """Signal-to-quantisation-noise ratio ``10 log10(sum x^2 / sum (x - xq)^2)`` in dB."""
    x, xq = _samples("x", x, complex_ok=False), _samples("xq", xq, complex_ok=False)
    e = np.sum((x - xq) ** 2)
    if e == 0:
        raise ValueError("xq: equals x exactly; the SQNR is infinite")
    return float(10 * np.log10(np.sum(x ** 2) / e))


def sinc_reconstruct(x, fs: float, t, n0: int = 0) -> np.ndarray:
    """Ideal (band-limited) reconstruction ``x(t) = sum_n x[n] sinc(fs t - n)`` at times ``t``.

    Exact for a signal band-limited below ``fs/2`` and *all* samples; with a finite record
    the truncated sum is accurate away from the record's ends (Whittaker-Shannon; O&S sec.
    4.3).  A (len(t) x len(x)) matrix product.
    """
    x = _samples("x", x, complex_ok=False)
    fs = check_fs(fs)
    t = as_vector("t", np.atleast_1d(t))
    n = np.arange(n0, n0 + x.size)
    return np.sinc(fs * t[:, None] - n[None, :]) @ x


def zoh_reconstruct(x, fs: float, t, n0: int = 0) -> np.ndarray:
    """Zero-order hold: ``x_zoh(t) = x[n]`` for ``n T <= t < (n+1) T`` (zero outside the record)."""
    x = _samples("x", x, complex_ok=False)
    fs = check_fs(fs)
    t = as_vector("t", np.atleast_1d(t))
    return Signal(x, n0).at(np.floor(t * fs + 1e-9).astype(np.int64))


def zoh_response(f, fs: float) -> np.ndarray:
    """Frequency response of the hold relative to its DC gain ``T``:
    ``H(f) = sinc(f / fs) e^{-j pi f / fs}``: a sinc-shaped magnitude (-3.92 dB at ``fs/2``,
    zeros at multiples of ``fs``) and a delay of half a sample ``T/2``."""
    fs = check_fs(fs)
    f = np.asarray(f, dtype=float)
    if not np.all(np.isfinite(f)):
        raise ValueError("f: must be finite")
    return np.sinc(f / fs) * np.exp(-1j * np.pi * f / fs)


def measure_tone(t, y, f: float) -> tuple[float, float]:
    """Gain and delay of the ``f`` Hz component of ``y(t)`` relative to ``cos(2 pi f t)``: least
    squares of ``y`` on ``cos`` and ``sin`` at ``f`` gives ``y ~ g cos(2 pi f (t - tau))``;
    returns ``(g, tau)`` with ``tau`` in seconds in ``(-1/(2f), 1/(2f)]``.  Exact for a record of
    whole periods sampled uniformly (the other harmonics are then orthogonal)."""
    t = as_vector("t", t)
    y = as_vector("y", y, size=t.size)
    f = check_scalar("f", f, low=0.0, low_open=True)
    M = np.column_stack((np.cos(2 * np.pi * f * t), np.sin(2 * np.pi * f * t)))
    c, s = np.linalg.lstsq(M, y, rcond=None)[0]
    return float(np.hypot(c, s)), float(np.arctan2(s, c) / (2 * np.pi * f))


@dataclass(frozen=True)
class Chain:
    """The chain of Fig. 3.1: analog ``x(t)`` on a fine grid, samples, quantised samples,
    the digital processor's output and the DAC's zero-order-hold output."""

    t: np.ndarray
    x_t: np.ndarray
    n: np.ndarray
    t_n: np.ndarray
    x_n: np.ndarray
    quantized: Quantized
    y_n: np.ndarray
    y_t: np.ndarray
    fs: float


def adc_dsp_dac(x_of_t: Callable[[np.ndarray], np.ndarray], fs: float, duration: float, bits: int,
                full_scale: float = 1.0, b=(1.0,), a=(1.0,), oversample: int = 50) -> Chain:
    """Fig. 3.1 as a runnable chain: sample ``x(t)`` at ``fs`` over ``[0, duration)``, quantise
    (``bits``), filter with ``B(z)/A(z)`` (the digital processing; identity by default) and
    hold each output for one sample period (the DAC).  ``x(t)`` is also evaluated on a grid
    ``oversample`` times finer, for plotting and comparison."""
    if not callable(x_of_t):
        raise ValueError("x_of_t: must be a function of time t (s)")
    fs = check_fs(fs)
    duration = check_scalar("duration", duration, low=0.0, low_open=True)
    oversample = check_int("oversample", oversample, low=1)
    N = int(np.floor(duration * fs + 1e-9))
    if N < 1:
        raise ValueError(f"duration: must hold at least one sample period 1/fs = {1 / fs:g} s, got {duration:g}")
    n = np.arange(N)
    t_n = n / fs
    t = np.arange(N * oversample) / (fs * oversample)
    x_n = _samples("x_of_t", x_of_t(t_n), complex_ok=False)
    x_t = _samples("x_of_t", x_of_t(t), complex_ok=False)
    qz = quantize(x_n, bits, full_scale)
    bb, aa = _ba(b, a)
    y_n = scipy.signal.lfilter(bb, aa, qz.xq)
    y_t = np.repeat(y_n, oversample)
    return Chain(t=t, x_t=x_t, n=n, t_n=t_n, x_n=x_n, quantized=qz, y_n=y_n, y_t=y_t, fs=fs)


# ----------------------------------------------------------------------------------------
# 6. DFT (3.8)
# ----------------------------------------------------------------------------------------


def dft_matrix(N: int) -> np.ndarray:
    """The ``N x N`` DFT matrix ``W[k, n] = e^{-j 2 pi k n / N}`` (teaching; ``N <= 2048``)."""
    N = check_int("N", N, low=1, high=2048)
    kn = np.outer(np.arange(N), np.arange(N)) % N          # reduce mod N: exact angles for large kn
    return np.exp(-2j * np.pi * np.arange(N) / N)[kn]


def dft(x, block: int = 256) -> np.ndarray:
    """``X(k) = sum_n x(n) e^{-j 2 pi k n / N}`` as matrix-vector products, ``O(N^2)``.

    The teaching DFT: it builds the DFT matrix ``block`` rows at a time (memory ``O(block N)``)
    and is compared with ``numpy.fft.fft`` in the tests and the benchmark.  Never use it for
    computing; the FFT gives the same numbers in ``O(N log N)``.
    """
    x = _samples("x", x)
    block = check_int("block", block, low=1)
    N = x.size
    n = np.arange(N)
    twiddle = np.exp(-2j * np.pi * n / N)                 # e^{-j 2 pi m / N}, m = 0..N-1
    out = np.empty(N, dtype=complex)
    for k0 in range(0, N, block):
        k = np.arange(k0, min(k0 + block, N))
        # W[k, n] = twiddle[(k n) mod N]; an elementwise product and sum, not a BLAS product: the
        # cost is the O(N^2) of the definition, without a thread pool's start-up
        out[k] = (twiddle[np.outer(k, n) % N] * x).sum(axis=1)
    return out


def idft(X) -> np.ndarray:
    """Inverse DFT ``x(n) = (1/N) sum_k X(k) e^{+j 2 pi k n / N}`` (teaching, ``O(N^2)``)."""
    X = _samples("X", X)
    return np.conj(dft(np.conj(X))) / X.size


def circular_convolve(x, h, N: int | None = None) -> np.ndarray:
    """``N``-point circular convolution ``y(n) = sum_m x(m) h((n - m) mod N)`` (teaching).

    Equal to ``ifft(fft(x, N) fft(h, N))``, and to the linear convolution when ``N >=
    len(x) + len(h) - 1`` (otherwise the tail wraps around onto the start: time aliasing).
    Inputs longer than ``N`` are refused.
    """
    x, h = _samples("x", x), _samples("h", h)
    if N is None:
        N = max(x.size, h.size)
    N = check_int("N", N, low=max(x.size, h.size))
    xp, hp = np.zeros(N, dtype=np.result_type(x, h)), np.zeros(N, dtype=np.result_type(x, h))
    xp[:x.size], hp[:h.size] = x, h
    idx = (np.arange(N)[:, None] - np.arange(N)[None, :]) % N
    return hp[idx] @ xp


def window(name: str, N: int) -> np.ndarray:
    """One of :data:`WINDOWS` of length ``N``, DFT-even ("periodic", as in Harris 1978)."""
    if name not in WINDOWS:
        raise ValueError(f"name: must be one of {WINDOWS}, got {name!r}")
    N = check_int("N", N, low=1)
    return scipy.signal.get_window(name, N, fftbins=True)


@dataclass(frozen=True)
class Spectrum:
    """Single-sided amplitude spectrum: a sinusoid of amplitude ``A`` on a bin centre reads
    ``A`` (the window's coherent gain is divided out)."""

    f: np.ndarray
    amplitude: np.ndarray
    db: np.ndarray             # 20 log10(amplitude), floored at -200 dB
    fs: float
    N: int                     # record length
    nfft: int                  # transform length (>= N; > N is zero padding)
    window: str


def amplitude_spectrum(x, fs: float = 1.0, window_name: str = "boxcar", nfft: int | None = None) -> Spectrum:
    """Amplitude spectrum of a real record by ``numpy.fft.rfft`` of the windowed samples.

    Zero padding (``nfft > len(x)``) samples the same DTFT on a finer grid: it interpolates
    between bins but does not improve the resolution, which is set by the record length
    ``N / fs`` and the window's main-lobe width (:func:`window_properties`).
    """
    x = _samples("x", x, complex_ok=False)
    fs = check_fs(fs)
    N = x.size
    nfft = N if nfft is None else check_int("nfft", nfft, low=N)
    w = window(window_name, N)
    X = np.fft.rfft(x * w, nfft)
    amp = np.abs(X) / np.sum(w)
    amp[1:] *= 2
    if nfft % 2 == 0:
        amp[-1] /= 2                           # the Nyquist bin is not doubled
    f = np.fft.rfftfreq(nfft, 1 / fs)
    return Spectrum(f=f, amplitude=amp, db=20 * np.log10(np.maximum(amp, 1e-10)), fs=fs, N=N, nfft=nfft,
                    window=window_name)


def spectral_peaks(spec: Spectrum, count: int, min_db: float = -120.0) -> np.ndarray:
    """Frequencies (Hz) of the ``count`` highest local maxima of the spectrum, refined by a
    parabola through the log magnitude at the peak and its neighbours; sorted by frequency.
    Fewer are returned if there are fewer peaks above ``min_db``."""
    count = check_int("count", count, low=1)
    d = spec.db
    i = scipy.signal.find_peaks(np.concatenate(([-np.inf], d, [-np.inf])))[0] - 1
    i = i[d[i] > min_db]
    i = i[np.argsort(d[i])[::-1][:count]]
    df = spec.f[1] - spec.f[0]
    out = []
    for j in i:
        if 0 < j < d.size - 1:
            y0, y1, y2 = d[j - 1], d[j], d[j + 1]
            den = y0 - 2 * y1 + y2
            out.append(spec.f[j] + (0.5 * (y0 - y2) / den * df if den != 0 else 0.0))
        else:
            out.append(spec.f[j])
    return np.sort(np.array(out))


def spectral_peak_near(spec: Spectrum, f: float, tol: float) -> tuple[float, float] | None:
    """The local maximum of the spectrum nearest to ``f`` Hz within ``tol`` Hz, refined like
    :func:`spectral_peaks`: ``(frequency, level in dB)``, or ``None`` if there is none."""
    f = check_scalar("f", f)
    tol = check_scalar("tol", tol, low=0.0, low_open=True)
    d = spec.db
    i = scipy.signal.find_peaks(np.concatenate(([-np.inf], d, [-np.inf])))[0] - 1
    i = i[np.abs(spec.f[i] - f) <= tol]
    if i.size == 0:
        return None
    j = int(i[np.argmin(np.abs(spec.f[i] - f))])
    fj, level = spec.f[j], d[j]
    if 0 < j < d.size - 1:
        y0, y1, y2 = d[j - 1], d[j], d[j + 1]
        den = y0 - 2 * y1 + y2
        if den != 0:
            shift = 0.5 * (y0 - y2) / den
            fj = fj + shift * (spec.f[1] - spec.f[0])
            level = y1 - 0.25 * (y0 - y2) * shift
    return float(fj), float(level)


@dataclass(frozen=True)
class WindowProperties:
    """Measured properties of a window (bins are DFT bins of the record, ``fs / N``)."""

    name: str
    N: int
    peak_sidelobe_db: float      # highest side lobe relative to the main lobe
    null_width_bins: float       # main lobe, null to null
    width_3db_bins: float        # main lobe, full width at -3.01 dB
    width_6db_bins: float        # main lobe, full width at -6.02 dB
    enbw_bins: float             # equivalent noise bandwidth N sum w^2 / (sum w)^2
    coherent_gain: float         # sum w / N (the amplitude read on a bin-centred tone)


def window_properties(name: str, N: int = 256, oversample: int = 64) -> WindowProperties:
    """Measure a window's main lobe and side lobes from its DTFT sampled ``oversample`` times
    per bin (one zero-padded FFT).  The main lobe ends at the first local minimum of
    ``|W|``; the peak side-lobe level is the largest value beyond it, in dB re ``W(0)``."""
    N = check_int("N", N, low=8)
    oversample = check_int("oversample", oversample, low=8)
    w = window(name, N)
    W = np.abs(np.fft.rfft(w, N * oversample))
    W = W / W[0]
    bins = np.arange(W.size) / oversample
    rising = np.flatnonzero(np.diff(W) > 0)
    if rising.size == 0:
        raise ValueError(f"oversample: too coarse to resolve the side lobes of {name!r}")
    i_null = int(rising[0])
    db = 20 * np.log10(np.maximum(W, 1e-300))

    def crossing(level):
        i = int(np.argmax(db < level))
        return bins[i - 1] + (level - db[i - 1]) * (bins[i] - bins[i - 1]) / (db[i] - db[i - 1])

    return WindowProperties(
        name=name, N=N, peak_sidelobe_db=float(db[i_null:].max()), null_width_bins=float(2 * bins[i_null]),
        width_3db_bins=float(2 * crossing(-10 * np.log10(2))), width_6db_bins=float(2 * crossing(-20 * np.log10(2))),
        enbw_bins=float(N * np.sum(w ** 2) / np.sum(w) ** 2), coherent_gain=float(np.sum(w) / N))
