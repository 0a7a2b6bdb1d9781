"""Chapter 3.9, *Digital Filtering* (empty in the seed): FIR and IIR design, linear phase,
zero-phase filtering and coefficient rounding.

References: A. V. Oppenheim, R. W. Schafer, *Discrete-Time Signal Processing*, 3rd ed. (O&S),
ch. 7 (filter design: the bilinear transform with pre-warping, sec. 7.2; FIR by windows and
the Kaiser formulas, sec. 7.5-7.6; Parks-McClellan, sec. 7.7), ch. 5.7 (linear phase), ch. 6.7-6.9
(coefficient quantisation, direct form against cascade of second-order sections).

The computing is ``scipy.signal``'s (``firwin``, ``kaiserord``, ``firls``, ``remez``, the analog
prototypes and ``bilinear_zpk``, ``sosfilt``, ``sosfiltfilt``); this module validates the
arguments (cutoffs strictly inside ``(0, fs/2)``, orders >= 1), spells out the IIR design
steps (analog prototype -> pre-warped frequency transformation -> bilinear transform), and
measures what a design achieves.  Frequencies are in Hz with the sampling rate ``fs``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from .signals import FrequencyResponse, check_fs, frequency_response, pole_radius, require_stable
from .validation import as_array, as_vector, check_int, check_scalar

#: Filter kinds: FIR by window, Kaiser window (from a spec), least squares, Parks-McClellan;
#: IIR Butterworth, Chebyshev type I and type II.
FIR_KINDS = ("fir_window", "fir_kaiser", "fir_ls", "fir_pm")
IIR_KINDS = ("butter", "cheby1", "cheby2")
BTYPES = ("lowpass", "highpass", "bandpass", "bandstop")
#: Display names of the kinds.
KIND_LABELS = {"fir_window": "FIR (window)", "fir_kaiser": "FIR (Kaiser)", "fir_ls": "FIR (least squares)",
               "fir_pm": "FIR (Parks-McClellan)", "butter": "IIR Butterworth", "cheby1": "IIR Chebyshev I",
               "cheby2": "IIR Chebyshev II"}


@dataclass(frozen=True)
class FilterDesign:
    """A designed filter: coefficients ``b, a`` (polynomials in ``z^-1``), second-order
    sections ``sos`` (IIR; ``None`` for FIR), zeros, poles and gain, and the design data."""

    kind: str
    btype: str
    order: int
    cutoff: tuple[float, ...]
    fs: float
    b: np.ndarray
    a: np.ndarray
    sos: np.ndarray | None
    z: np.ndarray
    p: np.ndarray
    k: float

    @property
    def is_fir(self) -> bool:
        return self.sos is None


# ----------------------------------------------------------------------------------------
# Argument checks
# ----------------------------------------------------------------------------------------


def _check_design(design) -> FilterDesign:
    if not isinstance(design, FilterDesign):
        raise ValueError(f"design: must be a FilterDesign (from a design_* function of helpers.digital_filters), "
                         f"got {type(design).__name__}")
    return design


def check_cutoff(cutoff, fs: float, btype: str = "lowpass", name: str = "cutoff") -> tuple[float, ...]:
    """Cutoff(s) in Hz strictly inside ``(0, fs/2)``: one for low/high-pass, an increasing
    pair for band-pass/stop.  At or above the Nyquist frequency ``fs/2`` a digital filter has
    no such edge (its response is periodic in ``f`` with period ``fs`` and symmetric)."""
    fs = check_fs(fs)
    if btype not in BTYPES:
        raise ValueError(f"btype: must be one of {BTYPES}, got {btype!r}")
    edges = np.atleast_1d(np.asarray(cutoff, dtype=float)) if not isinstance(cutoff, str) else None
    if edges is None or edges.ndim != 1:
        raise ValueError(f"{name}: must be a number or a pair of numbers (Hz), got {cutoff!r}")
    need = 1 if btype in ("lowpass", "highpass") else 2
    if edges.size != need:
        raise ValueError(f"{name}: a {btype} filter needs {need} cutoff{'s' if need > 1 else ''}, got {edges.size}")
    for e in edges:
        if not np.isfinite(e) or not 0 < e < fs / 2:
            raise ValueError(f"{name}: must be inside (0, fs/2) = (0, {fs / 2:g}) Hz, got {e:g} Hz")
    if need == 2 and not edges[0] < edges[1]:
        raise ValueError(f"{name}: the band edges must increase, got {edges[0]:g} >= {edges[1]:g} Hz")
    return tuple(float(e) for e in edges)


def _design(kind, btype, order, cutoff, fs, b, a, sos=None) -> FilterDesign:
    if sos is not None:
        z, p, k = scipy.signal.sos2zpk(sos)
    else:
        z, p, k = np.roots(b) if b.size > 1 else np.array([]), np.zeros(b.size - 1), float(b[0])
    return FilterDesign(kind=kind, btype=btype, order=order, cutoff=cutoff, fs=fs, b=b, a=a, sos=sos,
                        z=np.asarray(z), p=np.asarray(p), k=float(np.real(k)))


# ----------------------------------------------------------------------------------------
# FIR design
# ----------------------------------------------------------------------------------------


def _check_numtaps(numtaps, btype):
    numtaps = check_int("numtaps", numtaps, low=2)
    if btype in ("highpass", "bandstop") and numtaps % 2 == 0:
        raise ValueError(f"numtaps: a linear-phase FIR {btype} needs an odd number of taps "
                         f"(an even length has a zero at fs/2), got {numtaps}")
    return numtaps


def fir_window_design(numtaps: int, cutoff, fs: float = 1.0, window: str = "hamming",
                      btype: str = "lowpass") -> FilterDesign:
    """FIR by the window method: the ideal (brick-wall) impulse response truncated to
    ``numtaps`` samples and multiplied by ``window`` (``scipy.signal.firwin``, scaled to unit
    gain at the centre of the passband).  Symmetric, hence linear phase with a delay of
    ``(numtaps - 1)/2`` samples (O&S sec. 7.5)."""
    cutoff = check_cutoff(cutoff, fs, btype)
    numtaps = _check_numtaps(numtaps, btype)
    b = scipy.signal.firwin(numtaps, cutoff, window=window, pass_zero=btype, fs=fs)
    return _design("fir_window", btype, numtaps - 1, cutoff, float(fs), b, np.array([1.0]))


def kaiser_parameters(ripple_db: float, width: float, fs: float = 1.0) -> tuple[int, float]:
    """Kaiser's formulas (O&S eqs. 7.62-7.63, ``scipy.signal.kaiserord``): the number of taps and
    ``beta`` for a stop-band attenuation / pass-band deviation of ``ripple_db`` dB
    (``delta = 10^(-ripple_db/20)`` on both sides) and a transition width ``width`` Hz."""
    ripple_db = check_scalar("ripple_db", ripple_db, low=0.0, low_open=True)
    fs = check_fs(fs)
    width = check_scalar("width", width, low=0.0, high=fs / 2, low_open=True, high_open=True)
    numtaps, beta = scipy.signal.kaiserord(ripple_db, width / (fs / 2))
    return int(numtaps), float(beta)


def kaiser_bands(cutoff, width: float, fs: float, btype: str) -> tuple[list, list]:
    """Pass and stop bands ``[(f1, f2), ...]`` (Hz) of a window design with transition bands
    ``cutoff +- width/2`` (for :func:`measure`)."""
    cutoff = check_cutoff(cutoff, fs, btype)
    width = check_scalar("width", width, low=0.0)
    edges = [0.0]
    for c in cutoff:
        edges += [c - width / 2, c + width / 2]
    edges.append(fs / 2)
    bands = [(edges[2 * i], edges[2 * i + 1]) for i in range(len(edges) // 2)]
    starts_in_pass = btype in ("lowpass", "bandstop")
    passband = [b for i, b in enumerate(bands) if (i % 2 == 0) == starts_in_pass]
    stopband = [b for i, b in enumerate(bands) if (i % 2 == 0) != starts_in_pass]
    return passband, stopband


def fir_kaiser_design(ripple_db: float, width: float, cutoff, fs: float = 1.0,
                      btype: str = "lowpass", meet_spec: bool = True) -> FilterDesign:
    """FIR by the Kaiser window for a deviation ``delta = 10^(-ripple_db/20)`` (Kaiser's design
    assumes the same ``delta`` in the pass and stop bands), transition bands ``cutoff +- width/2`` Hz.

    Kaiser's formula for the length is an estimate (O&S: usually within +-2 of the
    necessary length); with ``meet_spec=True`` the length is increased (by 2, keeping the
    filter type) until the measured **stop-band** attenuation reaches ``ripple_db``.  The pass-band
    deviation of a window design is only close to ``delta``, not bounded by it: it oscillates around
    ``delta`` with the length (60 dB, 50 Hz at 1 kHz: 0.93 ``delta`` at 74 taps, 1.09 ``delta`` at the
    78 returned), so a pass-band specification must be checked with :func:`measure`.
    """
    cutoff = check_cutoff(cutoff, fs, btype)
    numtaps, beta = kaiser_parameters(ripple_db, width, fs)
    if any(c - width / 2 <= 0 or c + width / 2 >= fs / 2 for c in cutoff) or \
            (len(cutoff) == 2 and cutoff[1] - cutoff[0] <= width):
        raise ValueError(f"width: the transition bands cutoff +- {width / 2:g} Hz must lie inside (0, fs/2) "
                         "and must not overlap")
    if btype in ("highpass", "bandstop") and numtaps % 2 == 0:
        numtaps += 1
    passband, stopband = kaiser_bands(cutoff, width, fs, btype)
    for _ in range(20):
        b = scipy.signal.firwin(numtaps, cutoff, window=("kaiser", beta), pass_zero=btype, fs=fs)
        d = _design("fir_kaiser", btype, numtaps - 1, cutoff, float(fs), b, np.array([1.0]))
        if not meet_spec or measure(d, passband, stopband).stopband_attenuation_db >= ripple_db:
            return d
        numtaps += 2
    raise ValueError(f"ripple_db: {ripple_db:g} dB not reached within 40 taps of Kaiser's estimate")  # pragma: no cover


def _bands(bands, desired, fs, weight):
    fs = check_fs(fs)
    bands = as_vector("bands", bands)
    desired = as_vector("desired", desired)
    if bands.size % 2 or bands.size < 4:
        raise ValueError(f"bands: must hold pairs of band edges (at least two bands), got {bands.size} values")
    if np.any(np.diff(bands) < 0) or bands[0] < 0 or bands[-1] > fs / 2:
        raise ValueError(f"bands: edges must increase within [0, fs/2] = [0, {fs / 2:g}] Hz")
    if np.any(np.diff(bands)[1::2] <= 0):
        raise ValueError("bands: a transition band between two bands must have positive width")
    nb = bands.size // 2
    if desired.size != nb:
        raise ValueError(f"desired: one gain per band ({nb}), got {desired.size}")
    weight = np.ones(nb) if weight is None else as_vector("weight", weight, size=nb)
    if np.any(weight <= 0):
        raise ValueError("weight: must be > 0")
    return fs, bands, desired, weight


def _btype_of(desired):
    if desired.size == 2:
        return "lowpass" if desired[0] > desired[1] else "highpass"
    if desired.size == 3:
        return "bandpass" if desired[1] > desired[0] else "bandstop"
    return "multiband"


def fir_ls_design(numtaps: int, bands, desired, fs: float = 1.0, weight=None) -> FilterDesign:
    """FIR minimising the weighted *integrated squared* error over the bands (``firls``): one
    constant gain per band (``desired``), ``numtaps`` odd (type I, linear phase)."""
    fs, bands, desired, weight = _bands(bands, desired, fs, weight)
    numtaps = check_int("numtaps", numtaps, low=3)
    if numtaps % 2 == 0:
        raise ValueError(f"numtaps: least-squares design needs an odd number of taps, got {numtaps}")
    b = scipy.signal.firls(numtaps, bands, np.repeat(desired, 2), weight=weight, fs=fs)
    return _design("fir_ls", _btype_of(desired), numtaps - 1, tuple(bands[1:-1]), fs, b, np.array([1.0]))


def fir_pm_design(numtaps: int, bands, desired, fs: float = 1.0, weight=None) -> FilterDesign:
    """FIR minimising the weighted *maximum* error over the bands (Parks-McClellan, ``remez``):
    equiripple, with the pass/stop deviations in the inverse ratio of the weights."""
    fs, bands, desired, weight = _bands(bands, desired, fs, weight)
    numtaps = check_int("numtaps", numtaps, low=3)
    if desired[-1] != 0 and numtaps % 2 == 0:
        raise ValueError(f"numtaps: a pass band at fs/2 needs an odd number of taps, got {numtaps}")
    b = scipy.signal.remez(numtaps, bands, desired, weight=weight, fs=fs, maxiter=100)
    return _design("fir_pm", _btype_of(desired), numtaps - 1, tuple(bands[1:-1]), fs, b, np.array([1.0]))


def is_linear_phase(b, rtol: float = 1e-10) -> bool:
    """An FIR ``b`` has (generalised) linear phase iff it is symmetric or antisymmetric,
    ``b[n] = +- b[M - n]`` (the four types of O&S sec. 5.7.3); delay ``M/2`` samples."""
    b = as_vector("b", b)
    tol = rtol * float(np.max(np.abs(b)))
    return bool(np.all(np.abs(b - b[::-1]) <= tol) or np.all(np.abs(b + b[::-1]) <= tol))


# ----------------------------------------------------------------------------------------
# IIR design by the bilinear transform
# ----------------------------------------------------------------------------------------


def prewarp(f, fs: float):
    """Analog frequency (rad/s) that the bilinear transform maps onto the digital ``f`` (Hz):
    ``Omega = 2 fs tan(pi f / fs)`` (O&S eq. 7.26).  Designing the analog prototype at
    ``Omega`` puts the digital edge exactly at ``f``."""
    fs = check_fs(fs)
    f = np.asarray(f, dtype=float)
    if not np.all((f >= 0) & (f < fs / 2)):
        raise ValueError(f"f: must be inside [0, fs/2) = [0, {fs / 2:g}) Hz")
    return 2 * fs * np.tan(np.pi * f / fs)


def bilinear_frequency(Omega, fs: float):
    """Digital frequency (Hz) onto which the bilinear transform maps the analog ``Omega``
    (rad/s): ``f = (fs / pi) arctan(Omega / (2 fs))``; the whole axis ``[0, inf)`` is
    compressed into ``[0, fs/2)`` (frequency warping)."""
    fs = check_fs(fs)
    Omega = np.asarray(Omega, dtype=float)
    if not np.all(Omega >= 0):
        raise ValueError("Omega: must be >= 0 rad/s")
    return fs / np.pi * np.arctan(Omega / (2 * fs))


def iir_design(kind: str, order: int, cutoff, fs: float = 1.0, btype: str = "lowpass",
               rp: float = 1.0, rs: float = 40.0, prewarp_edges: bool = True) -> FilterDesign:
    """IIR filter by the bilinear transform, step by step (O&S sec. 7.2).

    1. analog low-pass prototype with edge 1 rad/s (``buttap``; ``cheb1ap`` with ``rp`` dB
       pass-band ripple; ``cheb2ap`` with ``rs`` dB stop-band attenuation, whose edge is the
       stop-band edge);
    2. frequency transformation to the pre-warped edge(s) ``Omega = 2 fs tan(pi f / fs)``
       (or ``2 pi f`` without pre-warping, which leaves the digital edge too low);
    3. bilinear transform ``s = 2 fs (1 - z^-1)/(1 + z^-1)`` (``bilinear_zpk``), which maps
       the left half plane into the unit disc: a stable prototype gives a stable filter;
    4. second-order sections (``zpk2sos``) for filtering, and ``b, a`` for display.

    ``order`` is the prototype's order (band filters have twice as many poles).
    """
    if kind not in IIR_KINDS:
        raise ValueError(f"kind: must be one of {IIR_KINDS}, got {kind!r}")
    order = check_int("order", order, low=1, high=40)
    cutoff = check_cutoff(cutoff, fs, btype)
    fs = float(fs)
    if kind == "butter":
        z, p, k = scipy.signal.buttap(order)
    elif kind == "cheby1":
        rp = check_scalar("rp", rp, low=0.0, low_open=True)
        z, p, k = scipy.signal.cheb1ap(order, rp)
    else:
        rs = check_scalar("rs", rs, low=0.0, low_open=True)
        z, p, k = scipy.signal.cheb2ap(order, rs)
    edges = prewarp(np.array(cutoff), fs) if prewarp_edges else 2 * np.pi * np.array(cutoff)
    if btype == "lowpass":
        z, p, k = scipy.signal.lp2lp_zpk(z, p, k, wo=edges[0])
    elif btype == "highpass":
        z, p, k = scipy.signal.lp2hp_zpk(z, p, k, wo=edges[0])
    else:
        wo, bw = float(np.sqrt(edges[0] * edges[1])), float(edges[1] - edges[0])
        transform = scipy.signal.lp2bp_zpk if btype == "bandpass" else scipy.signal.lp2bs_zpk
        z, p, k = transform(z, p, k, wo=wo, bw=bw)
    z, p, k = scipy.signal.bilinear_zpk(z, p, k, fs)
    sos = scipy.signal.zpk2sos(z, p, k)
    b, a = scipy.signal.zpk2tf(z, p, k)
    return FilterDesign(kind=kind, btype=btype, order=order, cutoff=cutoff, fs=fs, b=np.real(b), a=np.real(a),
                        sos=sos, z=z, p=p, k=float(np.real(k)))


def iir_order_for_spec(kind: str, f_pass: float, f_stop: float, gpass: float, gstop: float,
                       fs: float = 1.0) -> tuple[int, float]:
    """Smallest order (and its natural frequency in Hz) meeting a low/high-pass spec: at most
    ``gpass`` dB loss up to ``f_pass``, at least ``gstop`` dB from ``f_stop`` (``buttord``,
    ``cheb1ord``, ``cheb2ord``, which pre-warp the edges)."""
    if kind not in IIR_KINDS:
        raise ValueError(f"kind: must be one of {IIR_KINDS}, got {kind!r}")
    f_pass = check_cutoff(f_pass, fs, name="f_pass")[0]
    f_stop = check_cutoff(f_stop, fs, name="f_stop")[0]
    if f_pass == f_stop:
        raise ValueError("f_stop: must differ from f_pass (a transition band of zero width)")
    gpass = check_scalar("gpass", gpass, low=0.0, low_open=True)
    gstop = check_scalar("gstop", gstop, low=gpass, low_open=True)
    fn = {"butter": scipy.signal.buttord, "cheby1": scipy.signal.cheb1ord, "cheby2": scipy.signal.cheb2ord}[kind]
    N, wn = fn(f_pass, f_stop, gpass, gstop, fs=fs)
    return int(N), float(np.atleast_1d(wn)[0])


# ----------------------------------------------------------------------------------------
# Using and measuring a design
# ----------------------------------------------------------------------------------------


def response(design: FilterDesign, n_points: int = 2048, f=None) -> FrequencyResponse:
    """Frequency response (magnitude, phase, group delay) of a design, from its sections."""
    if _check_design(design).is_fir:
        return frequency_response(design.b, design.a, fs=design.fs, n_points=n_points, f=f)
    return frequency_response(None, sos=design.sos, fs=design.fs, n_points=n_points, f=f)


def _H(design: FilterDesign, f) -> np.ndarray:
    """Complex response at ``f`` (Hz) without the group delay (for measuring)."""
    if design.is_fir:
        return scipy.signal.freqz(design.b, design.a, worN=f, fs=design.fs)[1]
    return scipy.signal.freqz_sos(design.sos, worN=f, fs=design.fs)[1]


def apply(design: FilterDesign, x) -> np.ndarray:
    """Causal filtering (``lfilter`` for FIR, ``sosfilt`` for IIR): delay = the group delay."""
    x = as_vector("x", x)
    if design.is_fir:
        return scipy.signal.lfilter(design.b, design.a, x)
    return scipy.signal.sosfilt(design.sos, x)


def zero_phase(design: FilterDesign, x) -> np.ndarray:
    """Zero-phase filtering (``filtfilt`` / ``sosfiltfilt``): forward, then backward in time.

    The result has the magnitude ``|H|^2`` and phase exactly zero (no delay), at the price of
    being non-causal (it needs the whole record: offline only).  Edge transients are reduced by
    odd extension of ``3 (order + 1)`` samples at each end (scipy's default ``padlen``), so the
    record must be longer than that.  The filter must be stable.
    """
    x = as_vector("x", x)
    if design.is_fir:
        padlen = 3 * max(design.b.size, design.a.size)
    else:
        for s in design.sos:
            require_stable(s[3:], "design")
        padlen = 3 * (2 * design.sos.shape[0] + 1 - min((design.sos[:, 2] == 0).sum(), (design.sos[:, 5] == 0).sum()))
    if x.size <= padlen:
        raise ValueError(f"x: needs more than {padlen} samples for zero-phase filtering with this filter, got {x.size}")
    if design.is_fir:
        return scipy.signal.filtfilt(design.b, design.a, x)
    return scipy.signal.sosfiltfilt(design.sos, x)


@dataclass(frozen=True)
class SpecMeasure:
    """What a design achieves: pass-band deviation ``max ||H| - 1|``, pass-band ripple
    (max - min of ``|H|`` in dB), and the stop-band attenuation ``-max 20 log10|H|`` (dB)."""

    passband_deviation: float
    passband_ripple_db: float
    stopband_attenuation_db: float


def measure(design: FilterDesign, passband, stopband, n_points: int = 8192) -> SpecMeasure:
    """Measure a design on a dense grid of each band, given as ``[(f1, f2), ...]`` in Hz."""
    design = _check_design(design)

    def grid(bands, name):
        bands = np.atleast_2d(as_array(name, bands))
        if bands.shape[1] != 2 or np.any(bands[:, 1] < bands[:, 0]) or np.any(bands < 0) \
                or np.any(bands > design.fs / 2):
            raise ValueError(f"{name}: must be intervals (f1, f2), 0 <= f1 <= f2 <= fs/2")
        return np.concatenate([np.linspace(lo, hi, n_points) for lo, hi in bands])
    fp, fsb = grid(passband, "passband"), grid(stopband, "stopband")
    mp = np.abs(_H(design, fp))
    ms = np.abs(_H(design, fsb))
    with np.errstate(divide="ignore"):
        ripple = 20 * np.log10(mp.max() / mp.min()) if mp.min() > 0 else np.inf
        atten = -20 * np.log10(ms.max()) if ms.max() > 0 else np.inf
    return SpecMeasure(float(np.max(np.abs(mp - 1))), float(ripple), float(atten))


@dataclass(frozen=True)
class RoundedCoefficients:
    """Coefficients rounded to ``frac_bits`` fractional bits (fixed point, step ``2^-frac_bits``),
    in direct form and as second-order sections, with their largest pole radii."""

    frac_bits: int
    b: np.ndarray
    a: np.ndarray
    sos: np.ndarray
    radius_exact: float
    radius_direct: float
    radius_sos: float

    @property
    def direct_stable(self) -> bool:
        return self.radius_direct < 1.0

    @property
    def sos_stable(self) -> bool:
        return self.radius_sos < 1.0


def _round(v, step):
    return np.round(v / step) * step


def _round_numerator(b, step):
    """Round a numerator relative to its largest coefficient, keeping that gain exact (a
    narrow-band filter's numerator is far below one LSB and would otherwise round to 0)."""
    g = float(np.max(np.abs(b)))
    return g * _round(b / g, step) if g > 0 else b.copy()


def round_coefficients(design: FilterDesign, frac_bits: int) -> RoundedCoefficients:
    """Round the coefficients to multiples of ``2^-frac_bits`` (fixed point; O&S sec. 6.7).

    Denominators (which set the poles) are rounded as they are; each numerator is rounded
    relative to its largest coefficient, with that gain kept exact.  The poles of a
    direct-form denominator are very sensitive to its coefficients when they are clustered
    (narrow-band, high-order filters: a cluster of ``m`` roots moves like ``eps^(1/m)``); in
    second-order sections each pair of poles depends only on its own two coefficients, so the
    rounding moves them by ``O(eps)``.
    """
    if _check_design(design).is_fir:
        raise ValueError("design: an FIR filter has no poles to move; pass an IIR design")
    frac_bits = check_int("frac_bits", frac_bits, low=1, high=52)
    step = 2.0 ** -frac_bits
    b, a = _round_numerator(design.b, step), _round(design.a, step)
    sos = np.array([np.r_[_round_numerator(s[:3], step), _round(s[3:], step)] for s in design.sos])
    r_sos = max(pole_radius(s[3:]) for s in sos)
    return RoundedCoefficients(frac_bits=frac_bits, b=b, a=a, sos=sos, radius_exact=pole_radius(design.a),
                               radius_direct=pole_radius(a), radius_sos=r_sos)
