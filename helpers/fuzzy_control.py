"""Chapter 12 applications: the vibration-detection example (12.5.1), a fuzzy PD controller
(12.2.3-12.2.4), a Takagi-Sugeno model identified by least squares (12.3), ANFIS-style
auto-tuning (12.4). The figures and the widget are in :mod:`helpers.chapters.ch12_fuzzy_control`.

The fuzzy-set algebra lives in :mod:`helpers.fuzzy_sets` and the Mamdani engine in
:mod:`helpers.fuzzy_inference`; this module only assembles them.

Vibration detection (12.5.1)
----------------------------
* :func:`vibration_fis` is the seed's ``mamfis`` set-up (3 + 2 input sets, 4 output sets,
  the 7 rules of :data:`VIBRATION_RULES`), with optional membership-function overrides.
* :func:`measured_torque` generates the seed's test signal with seeded Gaussian noise
  (MATLAB's ``normrnd`` stream cannot be reproduced, so the noise realisation differs);
  :func:`amplitude_spectrum` is the seed's single-sided FFT amplitude spectrum and
  :func:`dominant_oscillation` picks the peak.
* :func:`detect_vibration_scratch` translates the seed's from-scratch MATLAB program line by
  line -- including its slip ``y(1) = max(y(2), ...)`` and its missing 7th rule -- with
  switches to correct each, and to change the defuzzification method.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from . import numdiff
from .fuzzy_inference import MamdaniFIS, defuzz
from .fuzzy_sets import gbellmf, trapmf
from .validation import as_array, as_vector, check_callable, check_int, check_scalar

# ----------------------------------------------------------------------------------------
# 12.5.1 Vibration detection
# ----------------------------------------------------------------------------------------

FREQ_MFS = {"low": ("trapmf", (-1.0, 0.0, 0.05, 0.15)),
            "fine": ("trapmf", (0.05, 0.15, 0.25, 0.35)),
            "high": ("trapmf", (0.25, 0.40, 0.5, 1.0))}
AMP_MFS = {"low": ("gbellmf", (4.0, 10.0, -2.0)),
           "fine": ("gbellmf", (5.0, 5.0, 8.0))}
LIKELIHOOD_MFS = {"very_unlikely": ("gbellmf", (0.2, 5.0, 0.0)),
                  "unlikely": ("gbellmf", (0.15, 3.0, 0.3)),
                  "likely": ("gbellmf", (0.15, 3.0, 0.6)),
                  "very_likely": ("gbellmf", (0.3, 5.0, 1.0))}
FREQ_RANGE, AMP_RANGE, LIKELIHOOD_RANGE = (0.0, 0.5), (0.0, 10.0), (0.0, 1.0)

#: The seed's 7 rules, verbatim (the first six are the from-scratch program's).
VIBRATION_RULES = (
    "if torque_frequency is fine and torque_amplitude is fine then vibration_likelihood is very_likely",
    "if torque_frequency is fine and torque_amplitude is low then vibration_likelihood is likely",
    "if torque_frequency is high and torque_amplitude is fine then vibration_likelihood is likely",
    "if torque_frequency is high and torque_amplitude is low then vibration_likelihood is unlikely",
    "if torque_frequency is low and torque_amplitude is fine then vibration_likelihood is likely",
    "if torque_frequency is low and torque_amplitude is low then vibration_likelihood is very_unlikely",
    "if torque_amplitude is fine then vibration_likelihood is likely",
)


def vibration_fis(freq_mfs=None, amp_mfs=None, *, rules=VIBRATION_RULES,
                  defuzz_method: str = "centroid", num_points: int = 101) -> MamdaniFIS:
    """The seed's ``vd_fis`` (``mamfis`` defaults: min / max / min / max / centroid, 101 points).

    ``freq_mfs`` / ``amp_mfs`` override the parameter vectors by term name, e.g.
    ``{"fine": (0.05, 0.15, 0.25, 0.35)}``; invalid vectors raise ``ValueError``.
    """
    fis = MamdaniFIS("vd_fis", defuzz_method=defuzz_method, num_points=num_points)
    fis.add_input("torque_frequency", FREQ_RANGE)
    fis.add_input("torque_amplitude", AMP_RANGE)
    fis.add_output("vibration_likelihood", LIKELIHOOD_RANGE)
    for var, table, over in (("torque_frequency", FREQ_MFS, freq_mfs),
                             ("torque_amplitude", AMP_MFS, amp_mfs)):
        over = {} if over is None else dict(over)
        unknown = set(over) - set(table)
        if unknown:
            raise ValueError(f"{'freq_mfs' if var.endswith('frequency') else 'amp_mfs'}: unknown "
                             f"term(s) {sorted(unknown)}")
        for name, (kind, params) in table.items():
            try:
                fis.add_mf("input", var, name, kind, over.get(name, params))
            except ValueError as exc:
                raise ValueError(f"{var} {name}: {exc}") from None
    for name, (kind, params) in LIKELIHOOD_MFS.items():
        fis.add_mf("output", "vibration_likelihood", name, kind, params)
    fis.add_rule(list(rules))
    return fis


#: The three signals of the seed: (amplitude at f0, f0, amplitude of the 0.02 Hz drift).
SEED_CASES = {"0.2 Hz, amplitude 5": (5.0, 0.2, 2.0),
              "0.4 Hz, amplitude 5": (5.0, 0.4, 2.0),
              "0.4 Hz, amplitude 2": (2.0, 0.4, 1.0)}
#: The likelihoods the seed quotes for them.
SEED_QUOTED = {"0.2 Hz, amplitude 5": 0.84, "0.4 Hz, amplitude 5": 0.60, "0.4 Hz, amplitude 2": 0.30}


def measured_torque(amplitude=5.0, frequency=0.2, drift=2.0, *, L: int = 600, fs: float = 1.0,
                    noise_std: float = 1.0, seed: int = 0):
    """The seed's signal ``A sin(2 pi f t) + drift sin(2 pi 0.02 t) + normrnd(0, 1)``.

    Returns ``(t, torque)``; the noise comes from ``np.random.default_rng(seed)``.
    """
    L = check_int("L", L, low=4)
    fs = check_scalar("fs", fs, low=0.0, low_open=True)
    noise_std = check_scalar("noise_std", noise_std, low=0.0)
    t = np.arange(L) / fs
    rng = np.random.default_rng(seed)
    x = (amplitude * np.sin(2 * np.pi * frequency * t) + drift * np.sin(2 * np.pi * 0.02 * t)
         + noise_std * rng.standard_normal(L))
    return t, x


def amplitude_spectrum(x, fs: float = 1.0):
    """Single-sided amplitude spectrum ``(f, P1)`` exactly as the seed's MATLAB code.

    ``P2 = |fft(x)/L|``, ``P1 = P2(1:L/2+1)``, ``P1(2:end-1) *= 2``, ``f = fs (0:L/2)/L``
    (``L`` even).  A sinusoid of amplitude ``A`` on an FFT bin gives ``P1 = A``.
    """
    x = as_vector("x", x)
    L = x.size
    if L % 2:
        raise ValueError(f"x: the seed's spectrum assumes an even length, got {L}")
    P2 = np.abs(np.fft.fft(x) / L)
    P1 = P2[: L // 2 + 1].copy()
    P1[1:-1] *= 2.0
    f = fs * np.arange(L // 2 + 1) / L
    return f, P1


def dominant_oscillation(x, fs: float = 1.0) -> tuple[float, float]:
    """``(maj_f, maj_P1)``: frequency and amplitude of the spectral peak (first one on ties)."""
    f, P1 = amplitude_spectrum(x, fs)
    k = int(np.argmax(P1))
    return float(f[k]), float(P1[k])


@dataclass(frozen=True)
class ScratchResult:
    """Intermediate values of the from-scratch program."""

    frequency: float
    amplitude: float
    freq_fuzzy: np.ndarray       # [low, fine, high]
    amp_fuzzy: np.ndarray        # [low, fine]
    likelihood_fuzzy: np.ndarray  # [very unlikely, unlikely, likely, very likely]
    x_likelihood: np.ndarray
    mf: np.ndarray
    likelihood: float


def detect_vibration_scratch(x, fs: float = 1.0, *, method: str = "mom", fix_slip: bool = False,
                             rule7: bool = False) -> ScratchResult:
    """The seed's ``detect_vibration`` translated line by line.

    Fuzzification looks the peak up on the grids ``0:0.01:0.5`` and ``0:0.01:10`` (nearest
    sample); inference is max-min over the six hard-coded rules; the output set is the max
    of the clipped likelihood sets on ``0:0.01:1``, defuzzified with ``method`` (the seed's
    code says ``'mom'``).

    ``fix_slip=True`` corrects the line ``y(1) = max(y(2), min(low, low))`` to ``y(1)``
    (erratum 12-6); ``rule7=True`` adds the seventh rule ("amplitude fine -> likely") that
    the FIS path has and the program lacks.
    """
    maj_f, maj_P1 = dominant_oscillation(x, fs)
    x_freq = np.arange(51) * 0.01
    mf_freq = [trapmf(x_freq, FREQ_MFS[k][1]) for k in ("low", "fine", "high")]
    i = int(np.argmin(np.abs(maj_f - x_freq)))
    F = np.array([m[i] for m in mf_freq])
    x_amp = np.arange(1001) * 0.01
    mf_amp = [gbellmf(x_amp, AMP_MFS[k][1]) for k in ("low", "fine")]
    j = int(np.argmin(np.abs(maj_P1 - x_amp)))
    A = np.array([m[j] for m in mf_amp])
    y = np.zeros(4)
    y[3] = max(y[3], min(F[1], A[1]))
    y[2] = max(y[2], min(F[1], A[0]))
    y[2] = max(y[2], min(F[2], A[1]))
    y[2] = max(y[2], min(F[0], A[1]))
    y[1] = max(y[1], min(F[2], A[0]))
    y[0] = max(y[0] if fix_slip else y[1], min(F[0], A[0]))
    if rule7:
        y[2] = max(y[2], A[1])
    x_lik = np.arange(101) * 0.01
    outs = [gbellmf(x_lik, LIKELIHOOD_MFS[k][1]) for k in LIKELIHOOD_MFS]
    mf = np.maximum(np.minimum(y[0], outs[0]),
                    np.maximum(np.minimum(y[1], outs[1]),
                               np.maximum(np.minimum(y[2], outs[2]), np.minimum(y[3], outs[3]))))
    return ScratchResult(maj_f, maj_P1, F, A, y, x_lik, mf, defuzz(x_lik, mf, method))


def clip_aggregate(levels, x=None):
    """Aggregated likelihood set for a likelihood fuzzy variable ``[vu, u, l, vl]`` (max of clipped sets)."""
    levels = as_vector("levels", levels, size=4)
    if np.any(levels < 0) or np.any(levels > 1):
        raise ValueError("levels: grades must lie in [0, 1]")
    if x is None:
        x, outs = _likelihood_sets()
    else:
        x = as_vector("x", x)
        outs = [gbellmf(x, p) for _, p in LIKELIHOOD_MFS.values()]
    return x, np.max([np.minimum(w, o) for w, o in zip(levels, outs)], axis=0)


@functools.lru_cache(maxsize=1)
def _likelihood_sets():
    """The default grid (101 points on [0, 1]) and the four likelihood sets on it, read-only."""
    x = np.linspace(0.0, 1.0, 101)
    outs = [gbellmf(x, p) for _, p in LIKELIHOOD_MFS.values()]
    for a in (x, *outs):
        a.setflags(write=False)
    return x, outs


# ----------------------------------------------------------------------------------------
# Figures for 12.1 and 12.5.1
# ----------------------------------------------------------------------------------------


def scratch_surface(n_freq: int = 51, n_amp: int = 51, **kw):
    """Fig. 12.9: the from-scratch program's likelihood on a (frequency, amplitude) grid.

    The peak detection is bypassed: each grid point is fed to the program's fuzzification
    (nearest sample of its 0.01 grids) as if it were the spectral peak.
    """
    fr = np.linspace(*FREQ_RANGE, n_freq)
    am = np.linspace(*AMP_RANGE, n_amp)
    F, A = np.meshgrid(fr, am)
    Z = np.empty_like(F)
    for idx in np.ndindex(F.shape):
        Z[idx] = _scratch_point(F[idx], A[idx], **kw)
    return F, A, Z


_X_FREQ = np.arange(51) * 0.01      # the program's 0.01 grids of frequency and amplitude
_X_AMP = np.arange(1001) * 0.01
_X_FREQ.setflags(write=False)
_X_AMP.setflags(write=False)


@functools.lru_cache(maxsize=None)
def _freq_grades(i: int) -> tuple:
    """Grades (low, fine, high) of the frequency-grid sample ``i`` (computed once per sample)."""
    return tuple(float(trapmf(_X_FREQ[i:i + 1], FREQ_MFS[k][1])[0]) for k in ("low", "fine", "high"))


@functools.lru_cache(maxsize=None)
def _amp_grades(j: int) -> tuple:
    """Grades (low, fine) of the amplitude-grid sample ``j`` (computed once per sample)."""
    return tuple(float(gbellmf(_X_AMP[j:j + 1], AMP_MFS[k][1])[0]) for k in ("low", "fine"))


def _scratch_point(freq, amp, *, method="mom", fix_slip=False, rule7=False):
    # Feed a (frequency, amplitude) pair through the program's fuzzification and inference; the
    # grades of each grid sample are the same at every point of a surface, so they are cached.
    i = int(np.argmin(np.abs(freq - _X_FREQ)))
    j = int(np.argmin(np.abs(amp - _X_AMP)))
    F = np.array(_freq_grades(i))
    A = np.array(_amp_grades(j))
    y = np.zeros(4)
    y[3] = min(F[1], A[1])
    y[2] = max(min(F[1], A[0]), min(F[2], A[1]), min(F[0], A[1]))
    y[1] = min(F[2], A[0])
    y[0] = max(0.0 if fix_slip else y[1], min(F[0], A[0]))
    if rule7:
        y[2] = max(y[2], A[1])
    x, mf = clip_aggregate(y)
    if mf.sum() == 0:
        return 0.5
    return defuzz(x, mf, method)


# ----------------------------------------------------------------------------------------
# Membership-function widget
# ----------------------------------------------------------------------------------------


# ----------------------------------------------------------------------------------------
# 12.2.3-12.2.4 A fuzzy PD controller on a second-order plant
# ----------------------------------------------------------------------------------------

PD_TERMS_IN = {"N": ("trimf", (-2.0, -1.0, 0.0)), "Z": ("trimf", (-1.0, 0.0, 1.0)),
               "P": ("trimf", (0.0, 1.0, 2.0))}
PD_TERMS_OUT = {"NB": ("trimf", (-1.5, -1.0, -0.5)), "NS": ("trimf", (-1.0, -0.5, 0.0)),
                "Z": ("trimf", (-0.5, 0.0, 0.5)), "PS": ("trimf", (0.0, 0.5, 1.0)),
                "PB": ("trimf", (0.5, 1.0, 1.5))}
#: The diagonal rule table of a PD controller: rows e = N, Z, P; columns de = N, Z, P.
PD_TABLE = (("NB", "NS", "Z"), ("NS", "Z", "PS"), ("Z", "PS", "PB"))


def fuzzy_pd_fis(num_points: int = 101) -> MamdaniFIS:
    """A 3 x 3-rule Mamdani PD on normalized error ``e`` and error rate ``de`` (both in [-1, 1])."""
    fis = MamdaniFIS("fuzzy_pd", num_points=num_points)
    fis.add_input("e", (-1.0, 1.0)).add_input("de", (-1.0, 1.0)).add_output("u", (-1.0, 1.0))
    for var in ("e", "de"):
        for name, (kind, p) in PD_TERMS_IN.items():
            fis.add_mf("input", var, name, kind, p)
    for name, (kind, p) in PD_TERMS_OUT.items():
        fis.add_mf("output", "u", name, kind, p)
    for i, e in enumerate(("N", "Z", "P")):
        for j, de in enumerate(("N", "Z", "P")):
            fis.add_rule(f"if e is {e} and de is {de} then u is {PD_TABLE[i][j]}")
    return fis


@dataclass(frozen=True)
class Plant:
    """Second-order plant ``y'' + a1 y' + a0 y = b u`` (default: DC motor position, 1/(s(s+1)))."""

    a1: float = 1.0
    a0: float = 0.0
    b: float = 1.0

    def discretize(self, dt: float):
        """Exact zero-order-hold discretization ``x+ = Ad x + Bd u`` with ``x = [y, y']``."""
        A = np.array([[0.0, 1.0], [-self.a0, -self.a1]])
        B = np.array([[0.0], [self.b]])
        M = scipy.linalg.expm(np.block([[A, B], [np.zeros((1, 3))]]) * dt)
        return M[:2, :2], M[:2, 2]


def simulate_loop(controller, plant: Plant = Plant(), *, r: float = 1.0, T: float = 10.0,
                  dt: float = 0.01, u_max: float = 1.0):
    """Closed loop with a sampled controller ``u = controller(e, de)`` (``de = -y'``, no kick).

    The actuator saturates at ``|u| <= u_max``.  Returns ``(t, y, u)``.
    """
    check_callable("controller", controller, " as u = controller(e, de)")
    dt = check_scalar("dt", dt, low=0.0, low_open=True)
    n = int(round(check_scalar("T", T, low=0.0, low_open=True) / dt))
    Ad, Bd = plant.discretize(dt)
    x = np.zeros(2)
    t = np.arange(n + 1) * dt
    y, u = np.empty(n + 1), np.empty(n + 1)
    for k in range(n + 1):
        y[k] = x[0]
        e, de = r - x[0], -x[1]
        u[k] = float(np.clip(controller(e, de), -u_max, u_max))
        x = Ad @ x + Bd * u[k]
    return t, y, u


def step_metrics(t, y, r: float = 1.0, *, band: float = 0.02) -> dict[str, float]:
    """Rise time (10-90 %), overshoot (%), settling time (``band``), IAE and final error."""
    t, y = as_vector("t", t), as_vector("y", y, size=len(t))
    e = r - y

    def first(level):
        idx = np.nonzero(y >= level * r)[0]
        return float(t[idx[0]]) if idx.size else float("nan")

    outside = np.nonzero(np.abs(e) > band * abs(r))[0]
    settle = float(t[outside[-1] + 1]) if outside.size and outside[-1] + 1 < t.size else \
        (0.0 if not outside.size else float("nan"))
    dt = t[1] - t[0]
    return {"rise_time": first(0.9) - first(0.1),
            "overshoot_pct": float(max(0.0, (y.max() - r) / r * 100.0)),
            "settling_time": settle,
            "IAE": float(np.sum(np.abs(e)) * dt),
            "final_error": float(e[-1])}


def _check_fis(fis):
    if not callable(getattr(fis, "evalfis", None)):
        raise ValueError(f"fis: must be a fuzzy inference system with an evalfis method (e.g. a MamdaniFIS), "
                         f"got {type(fis).__name__}")
    return fis


def fuzzy_pd_controller(fis: MamdaniFIS, Ke: float, Kd: float, Ku: float):
    """``u = Ku * FIS(clip(Ke e), clip(Kd de))``: scaled inputs saturate at the range edges."""
    fis = _check_fis(fis)
    Ke, Kd, Ku = check_scalar("Ke", Ke), check_scalar("Kd", Kd), check_scalar("Ku", Ku)

    def controller(e, de):
        z = np.clip([Ke * e, Kd * de], -1.0, 1.0)
        return Ku * fis.evalfis(z)

    return controller


def fuzzy_pd_linearization(fis: MamdaniFIS, Ke: float, Kd: float, Ku: float) -> tuple[float, float]:
    """Equivalent linear PD gains ``(Kp, Kd_lin)``: the FIS slope at the origin times the scalings."""
    fis = _check_fis(fis)
    Ke, Kd, Ku = check_scalar("Ke", Ke), check_scalar("Kd", Kd), check_scalar("Ku", Ku)
    g = numdiff.gradient(lambda z: fis.evalfis(z), np.zeros(2), h=1e-3)
    return Ku * Ke * float(g[0]), Ku * Kd * float(g[1])


# ----------------------------------------------------------------------------------------
# 12.3 Takagi-Sugeno modelling and 12.4 auto-tuning
# ----------------------------------------------------------------------------------------


def ts_weights(x, centers, sigmas) -> np.ndarray:
    """Normalized Gaussian rule weights ``w_i(x) / sum_j w_j(x)``: shape ``(N, M)``."""
    x = as_vector("x", x)
    c = as_vector("centers", centers)
    s = as_vector("sigmas", sigmas, size=c.size)
    if np.any(s <= 0):
        raise ValueError("sigmas: must be > 0")
    # log-domain normalization keeps far-away points finite (no 0/0)
    logw = -((x[:, None] - c[None, :]) ** 2) / (2 * s[None, :] ** 2)
    logw -= logw.max(axis=1, keepdims=True)
    w = np.exp(logw)
    return w / w.sum(axis=1, keepdims=True)


def ts_regressors(x, centers, sigmas) -> np.ndarray:
    """Regressor matrix ``[wbar_i x, wbar_i]`` (``N x 2M``) for consequents ``y_i = p_i x + q_i``."""
    x = as_vector("x", x)
    W = ts_weights(x, centers, sigmas)
    return np.hstack([W * x[:, None], W])


def ts_fit(x, y, centers, sigmas) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares consequents ``(p, q)`` of a first-order TS model with fixed premises."""
    Phi = ts_regressors(x, centers, sigmas)
    y = as_vector("y", y, size=Phi.shape[0])
    theta, *_ = np.linalg.lstsq(Phi, y, rcond=None)
    M = len(np.atleast_1d(centers))
    return theta[:M], theta[M:]


def ts_predict(x, centers, sigmas, p, q) -> np.ndarray:
    """TS model output ``sum_i wbar_i(x) (p_i x + q_i)``."""
    Phi = ts_regressors(x, centers, sigmas)
    return Phi @ np.concatenate([as_vector("p", p), as_vector("q", q)])


def target_function(x):
    """The nonlinear function identified in 12.3/12.4: ``sin(x) + 0.3 x``."""
    x = as_array("x", x)
    return np.sin(x) + 0.3 * x


def ts_data(n: int = 200, noise_std: float = 0.05, seed: int = 0, span: float = 3.0):
    """Seeded samples ``x ~ U(-span, span)``, ``y = target + N(0, noise_std^2)``."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-span, span, n)
    return x, target_function(x) + rng.normal(0.0, noise_std, n)


@dataclass(frozen=True)
class TuneResult:
    centers: np.ndarray
    sigmas: np.ndarray
    p: np.ndarray
    q: np.ndarray
    history: np.ndarray   # training RMSE per iteration (index 0 = initial)


def _premise_split(theta):
    M = theta.size // 2
    return theta[:M], np.exp(theta[M:])


def ts_rmse(theta, x, y) -> float:
    """Training RMSE of premises ``theta = [centers, log sigmas]`` with LS consequents."""
    c, s = _premise_split(as_vector("theta", theta))
    p, q = ts_fit(x, y, c, s)
    return float(np.sqrt(np.mean((ts_predict(x, c, s, p, q) - y) ** 2)))


def ts_autotune(x, y, centers0, sigmas0, *, iters: int = 40, step0: float = 1.0) -> TuneResult:
    """ANFIS-style hybrid learning: LS consequents, gradient descent on the premises.

    Each iteration re-solves the consequents by least squares (the forward pass of ANFIS's
    hybrid rule) and takes a gradient step on ``theta = [centers, log sigmas]`` (log keeps the
    widths positive); the gradient is a central difference (:func:`helpers.numdiff.gradient`)
    and the step is found by Armijo backtracking, so the training RMSE never increases.
    """
    x = as_vector("x", x)
    y = as_vector("y", y, size=x.size)
    iters = check_int("iters", iters, low=0)
    theta = np.concatenate([as_vector("centers0", centers0), np.log(as_vector("sigmas0", sigmas0))])
    f = lambda th: ts_rmse(th, x, y)  # noqa: E731
    hist = [f(theta)]
    step = step0
    for _ in range(iters):
        g = numdiff.gradient(f, theta, h=1e-6)
        gg = float(g @ g)
        if gg < 1e-20:
            hist.append(hist[-1])
            continue
        step = min(step * 2.0, 10.0)
        while step > 1e-10:
            cand = theta - step * g
            fc = f(cand)
            if fc <= hist[-1] - 1e-4 * step * gg:
                break
            step *= 0.5
        else:
            hist.append(hist[-1])
            continue
        theta = cand
        hist.append(fc)
    c, s = _premise_split(theta)
    p, q = ts_fit(x, y, c, s)
    return TuneResult(c, s, p, q, np.array(hist))
