"""Chapter 12.1, *Fuzzy Set and Fuzzy Relation*: fuzzy sets, operations, membership functions.

The module has four parts:

1. **Membership functions** with MATLAB's Fuzzy Logic Toolbox parameter conventions:
   :func:`trimf` ``[a b c]``, :func:`trapmf` ``[a b c d]``, :func:`gaussmf` ``[sigma c]``,
   :func:`gbellmf` ``[a b c]``, :func:`sigmf` ``[a c]``, :func:`smf` / :func:`zmf` ``[a b]``,
   :func:`pimf` ``[a b c d]``, :func:`gauss2mf` ``[sig1 c1 sig2 c2]`` and
   :func:`dsigmf` ``[a1 c1 a2 c2]``.  :data:`MF_FUNCTIONS` maps the MATLAB names to them and
   :func:`check_mf_params` validates a parameter vector (order, positive widths).
2. **Fuzzy sets** (:class:`FuzzySet`) on a sampled universe: height, crossover points,
   alpha-cuts, support, core and the resolution identity (rebuilding the set from its
   alpha-cuts).
3. **Operations**: Table 12.1 (max / min / ``1 - mu``), the Sugeno and Yager complements,
   the t-norm / s-norm pairs of :data:`TNORMS` / :data:`SNORMS` (min/max, product /
   probabilistic sum, bounded difference / bounded sum, drastic product / drastic sum) and
   property checks (:func:`check_tnorm`, :func:`check_snorm`, :func:`check_complement`,
   :func:`check_de_morgan`).
4. **Fuzzy relations**: Cartesian product of two sets and the sup-min / max-product
   compositions of fuzzy matrices (:func:`compose`).

Where our definitions differ from MATLAB's or scikit-fuzzy's, the docstring says so.
Chapter 12 has no numbered equations, so nothing here carries an equation label.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.optimize import brentq

from .validation import check_callable
from .validation import as_array, as_matrix, as_vector, check_int, check_scalar

# ----------------------------------------------------------------------------------------
# 1. Membership functions (MATLAB conventions)
# ----------------------------------------------------------------------------------------


def _x(x) -> np.ndarray:
    return as_array("x", x, finite=True)


def _params(name: str, params, size: int) -> np.ndarray:
    p = as_array("params", params).reshape(-1)
    if p.size != size:
        raise ValueError(f"params: {name} needs {size} parameters, got {p.size}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"params: {name} parameters must be finite, got {p.tolist()}")
    return p


def _ordered(name: str, p: np.ndarray, letters: str) -> None:
    if np.any(np.diff(p) < 0):
        order = " <= ".join(letters)
        raise ValueError(f"params: {name} needs {order}, got {p.tolist()}")


def _positive(name: str, value: float, what: str, p: np.ndarray) -> None:
    if not value > 0:
        raise ValueError(f"params: {name} needs {what} > 0, got {p.tolist()}")


def trimf(x, params) -> np.ndarray:
    """Triangular membership function, MATLAB ``trimf(x, [a b c])``.

    ``max(min((x - a)/(b - a), (c - x)/(c - b)), 0)`` with ``a <= b <= c``; ``a == b`` or
    ``b == c`` give a vertical left / right side (value 1 at ``x == b``), as in MATLAB.
    """
    a, b, c = p = _params("trimf", params, 3)
    _ordered("trimf", p, "abc")
    x = _x(x)
    y = np.zeros_like(x)
    if a != b:
        m = (a < x) & (x < b)
        y[m] = (x[m] - a) / (b - a)
    if b != c:
        m = (b < x) & (x < c)
        y[m] = (c - x[m]) / (c - b)
    y[x == b] = 1.0
    return y


def trapmf(x, params) -> np.ndarray:
    """Trapezoidal membership function, MATLAB ``trapmf(x, [a b c d])``.

    Rises linearly on ``[a, b]``, equals 1 on ``[b, c]`` and falls on ``[c, d]``;
    ``a <= b <= c <= d`` is required (the order MATLAB documents); parameters out of order
    raise ``ValueError`` instead of being evaluated.
    """
    a, b, c, d = p = _params("trapmf", params, 4)
    _ordered("trapmf", p, "abcd")
    x = _x(x)
    y1 = np.where(x >= b, 1.0, 0.0)
    if a != b:
        m = (a <= x) & (x < b)
        y1[m] = (x[m] - a) / (b - a)
    y2 = np.where(x <= c, 1.0, 0.0)
    if c != d:
        m = (c < x) & (x <= d)
        y2[m] = (d - x[m]) / (d - c)
    return np.minimum(y1, y2)


def gaussmf(x, params) -> np.ndarray:
    """Gaussian membership function, MATLAB ``gaussmf(x, [sigma c])``: ``exp(-(x-c)^2/(2 sigma^2))``.

    Note the order: MATLAB's vector is ``[sigma c]``; scikit-fuzzy's
    ``gaussmf(x, mean, sigma)`` takes the centre first.  ``sigma > 0`` is required
    (MATLAB accepts a negative sigma, which gives the same curve).
    """
    sigma, c = p = _params("gaussmf", params, 2)
    _positive("gaussmf", sigma, "sigma", p)
    x = _x(x)
    return np.exp(-((x - c) ** 2) / (2.0 * sigma**2))


def gbellmf(x, params) -> np.ndarray:
    """Generalized bell, MATLAB ``gbellmf(x, [a b c])``: ``1 / (1 + |(x - c)/a|^(2 b))``.

    ``a`` is the half width (``mu(c +- a) = 1/2``), ``b`` sets the slope
    (``-b/(2a)`` at ``x = c + a``), ``c`` the centre.  ``a > 0`` and ``b > 0`` are required
    (MATLAB only refuses ``a = 0``; a negative ``b`` would turn the bell upside down).
    """
    a, b, c = p = _params("gbellmf", params, 3)
    _positive("gbellmf", a, "a (width)", p)
    _positive("gbellmf", b, "b (slope)", p)
    x = _x(x)
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.abs((x - c) / a) ** (2.0 * b))


def sigmf(x, params) -> np.ndarray:
    """Sigmoid, MATLAB ``sigmf(x, [a c])``: ``1 / (1 + exp(-a (x - c)))``.

    ``a`` (any sign) is the slope, ``c`` the crossover.  scikit-fuzzy's ``sigmf(x, b, c)``
    takes the centre ``b`` first and the slope ``c`` second.
    """
    a, c = _params("sigmf", params, 2)
    x = _x(x)
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.exp(-a * (x - c)))


def smf(x, params) -> np.ndarray:
    """S-shaped spline, MATLAB ``smf(x, [a b])``: 0 below ``a``, 1 above ``b``, two parabolas between.

    ``a <= b`` is required; ``a == b`` is the step ``x >= a`` (MATLAB's limit case; MATLAB
    also accepts ``a > b`` and then returns a step at ``(a + b)/2``, which we refuse).
    """
    a, b = p = _params("smf", params, 2)
    _ordered("smf", p, "ab")
    x = _x(x)
    if a == b:
        return np.where(x >= a, 1.0, 0.0)
    y = np.where(x >= b, 1.0, 0.0)
    mid = 0.5 * (a + b)
    m = (a < x) & (x <= mid)
    y[m] = 2.0 * ((x[m] - a) / (b - a)) ** 2
    m = (mid < x) & (x < b)
    y[m] = 1.0 - 2.0 * ((x[m] - b) / (b - a)) ** 2
    return y


def zmf(x, params) -> np.ndarray:
    """Z-shaped spline, MATLAB ``zmf(x, [a b])``: ``1 - smf(x, [a b])`` (1 below ``a``, 0 above ``b``).

    ``a <= b`` is required; ``a == b`` is the step ``x < a``.
    """
    return 1.0 - smf(x, params)


def pimf(x, params) -> np.ndarray:
    """Pi-shaped spline, MATLAB ``pimf(x, [a b c d])`` = ``smf(x, [a b]) * zmf(x, [c d])``.

    ``a <= b <= c <= d`` is required.
    """
    p = _params("pimf", params, 4)
    _ordered("pimf", p, "abcd")
    return smf(x, p[:2]) * zmf(x, p[2:])


def gauss2mf(x, params) -> np.ndarray:
    """Two-sided Gaussian, MATLAB ``gauss2mf(x, [sig1 c1 sig2 c2])``.

    Left Gaussian ``gaussmf([sig1 c1])`` for ``x < c1`` (1 above), right Gaussian
    ``gaussmf([sig2 c2])`` for ``x > c2`` (1 below), multiplied.  Both sigmas must be
    positive.  As in MATLAB, ``c1 > c2`` is allowed and gives a height below 1
    (scikit-fuzzy asserts ``mean1 <= mean2`` and takes ``(mean1, sigma1, mean2, sigma2)``).
    """
    s1, c1, s2, c2 = p = _params("gauss2mf", params, 4)
    _positive("gauss2mf", s1, "sig1", p)
    _positive("gauss2mf", s2, "sig2", p)
    x = _x(x)
    left = np.where(x < c1, np.exp(-((x - c1) ** 2) / (2 * s1**2)), 1.0)
    right = np.where(x > c2, np.exp(-((x - c2) ** 2) / (2 * s2**2)), 1.0)
    return left * right


def dsigmf(x, params) -> np.ndarray:
    """Difference of sigmoids, MATLAB ``dsigmf(x, [a1 c1 a2 c2])`` = ``|sigmf(a1,c1) - sigmf(a2,c2)|``.

    MATLAB takes the absolute value; scikit-fuzzy's ``dsigmf(x, b1, c1, b2, c2)`` returns the
    signed difference ``f1 - f2`` with (centre, slope) argument pairs.
    """
    a1, c1, a2, c2 = _params("dsigmf", params, 4)
    return np.abs(sigmf(x, [a1, c1]) - sigmf(x, [a2, c2]))


#: MATLAB name -> (function, number of parameters).
MF_FUNCTIONS: dict[str, tuple[Callable, int]] = {
    "trimf": (trimf, 3), "trapmf": (trapmf, 4), "gaussmf": (gaussmf, 2),
    "gbellmf": (gbellmf, 3), "sigmf": (sigmf, 2), "smf": (smf, 2), "zmf": (zmf, 2),
    "pimf": (pimf, 4), "gauss2mf": (gauss2mf, 4), "dsigmf": (dsigmf, 4),
}


def check_mf_params(mf_type: str, params) -> np.ndarray:
    """Validate a membership-function type and parameter vector; return the parameters.

    Raises ``ValueError`` for an unknown type, the wrong number of parameters, parameters
    out of order or non-positive widths (by evaluating the function once).
    """
    if mf_type not in MF_FUNCTIONS:
        raise ValueError(f"mf_type: unknown membership function {mf_type!r}; "
                         f"known: {', '.join(MF_FUNCTIONS)}")
    func, n = MF_FUNCTIONS[mf_type]
    p = _params(mf_type, params, n)
    func(np.zeros(1), p)
    return p


def evalmf(x, mf_type: str, params) -> np.ndarray:
    """MATLAB ``evalmf``: evaluate the named membership function at ``x``."""
    p = check_mf_params(mf_type, params)
    return MF_FUNCTIONS[mf_type][0](x, p)


# ----------------------------------------------------------------------------------------
# 2. Fuzzy sets
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class FuzzySet:
    """A fuzzy set ``A = sum_i mu(x_i)/x_i`` on a sampled (discrete) universe.

    A set on a continuous universe is represented by its samples on a grid
    (:meth:`from_function`) and keeps the generating function, so that crossover points can
    be located exactly by root finding.

    Attributes
    ----------
    x : ndarray
        The universe, strictly increasing.
    mu : ndarray
        Membership grades in ``[0, 1]``.
    func : callable or None
        ``mu = func(x)`` for a continuous universe.
    """

    x: np.ndarray
    mu: np.ndarray
    func: Callable | None = None

    def __post_init__(self):
        x = as_vector("x", self.x)
        mu = as_vector("mu", self.mu, size=x.size)
        if x.size > 1 and np.any(np.diff(x) <= 0):
            raise ValueError("x: the universe must be strictly increasing")
        if np.any(mu < 0) or np.any(mu > 1):
            raise ValueError(f"mu: grades must lie in [0, 1], got range "
                             f"[{mu.min():.3g}, {mu.max():.3g}]")
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "mu", mu)

    @classmethod
    def from_function(cls, func: Callable, x) -> "FuzzySet":
        """Sample ``func`` on the grid ``x`` (a continuous universe)."""
        x = as_vector("x", x)
        return cls(x, np.asarray(func(x), dtype=float), func)

    # -- scalar features ---------------------------------------------------------------
    @property
    def height(self) -> float:
        """``max_x mu(x)`` (1 for a normal set)."""
        return float(self.mu.max())

    def is_normal(self) -> bool:
        return self.height == 1.0

    def crossover_points(self) -> np.ndarray:
        """Points where ``mu = height / 2`` (the seed's definition; 0.5 for a normal set).

        On a discrete universe: sample points hitting the level exactly, plus linear
        interpolation where ``mu - h/2`` changes sign between neighbours.  With ``func`` set,
        each bracket is refined by Brent's method to machine precision.
        """
        level = self.height / 2.0
        g = self.mu - level
        pts = list(self.x[g == 0])
        for i in np.nonzero(g[:-1] * g[1:] < 0)[0]:
            x0, x1 = self.x[i], self.x[i + 1]
            if self.func is not None:
                f = self.func
                pts.append(brentq(lambda t: float(np.asarray(f(np.array([t])))[0]) - level,
                                  x0, x1, xtol=1e-14))
            else:
                pts.append(x0 + (x1 - x0) * (-g[i]) / (g[i + 1] - g[i]))
        return np.sort(np.array(pts, dtype=float))

    # -- crisp sets derived from A -----------------------------------------------------
    def alpha_cut(self, alpha: float, *, strong: bool = False) -> np.ndarray:
        """``A_alpha = {x | mu(x) >= alpha}`` (``> alpha`` for the strong cut), as a boolean mask."""
        alpha = check_scalar("alpha", alpha, low=0.0, high=1.0)
        return self.mu > alpha if strong else self.mu >= alpha

    def support(self) -> np.ndarray:
        """``supp(A) = {x | mu(x) > 0}`` (the strong 0-cut), as a boolean mask."""
        return self.mu > 0

    def core(self) -> np.ndarray:
        """``C(A) = {x | mu(x) = 1}`` (the 1-cut), as a boolean mask; empty if the height is below 1."""
        return self.mu == 1.0

    @staticmethod
    def intervals(x, mask) -> list[tuple[float, float]]:
        """Maximal runs of ``True`` in ``mask`` as ``(x_first, x_last)`` pairs."""
        x = np.asarray(x, dtype=float)
        m = np.asarray(mask, dtype=bool)
        edges = np.diff(np.concatenate([[0], m.astype(int), [0]]))
        starts, stops = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1
        return [(float(x[a]), float(x[b])) for a, b in zip(starts, stops)]

    def resolution(self, alphas=None) -> np.ndarray:
        """Rebuild ``mu`` from alpha-cuts: ``mu(x) = sup_alpha alpha * 1[x in A_alpha]``.

        This is the seed's ``A = U_alpha alpha A_alpha`` with the union taken as ``max``.
        ``alphas=None`` uses the distinct grades of the set, which rebuilds a discrete set
        exactly; with a grid of ``n`` levels the error is below the level spacing.
        """
        if alphas is None:
            alphas = np.unique(self.mu[self.mu > 0])
        alphas = as_vector("alphas", alphas)
        if np.any(alphas < 0) or np.any(alphas > 1):
            raise ValueError("alphas: levels must lie in [0, 1]")
        cuts = self.mu[None, :] >= alphas[:, None]
        return np.max(np.where(cuts, alphas[:, None], 0.0), axis=0, initial=0.0)

    # -- Table 12.1 ---------------------------------------------------------------------
    def _same(self, other: "FuzzySet") -> None:
        if self.x.shape != other.x.shape or not np.array_equal(self.x, other.x):
            raise ValueError("other: fuzzy sets must share the same universe")

    def union(self, other: "FuzzySet", snorm: str = "max") -> "FuzzySet":
        self._same(other)
        return FuzzySet(self.x, SNORMS[_check_norm("snorm", snorm, SNORMS)](self.mu, other.mu))

    def intersection(self, other: "FuzzySet", tnorm: str = "min") -> "FuzzySet":
        self._same(other)
        return FuzzySet(self.x, TNORMS[_check_norm("tnorm", tnorm, TNORMS)](self.mu, other.mu))

    def complement(self, kind: str = "standard", param: float | None = None) -> "FuzzySet":
        return FuzzySet(self.x, complement(self.mu, kind, param))

    def __or__(self, other):
        return self.union(other)

    def __and__(self, other):
        return self.intersection(other)

    def __invert__(self):
        return self.complement()


# ----------------------------------------------------------------------------------------
# 3. Operations: complements, t-norms, s-norms and their properties
# ----------------------------------------------------------------------------------------


def _grades(name: str, a) -> np.ndarray:
    arr = as_array(name, a)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be finite (contains NaN or inf)")
    if np.any(arr < 0) or np.any(arr > 1):
        raise ValueError(f"{name}: grades must lie in [0, 1]")
    return arr


def complement(a, kind: str = "standard", param: float | None = None) -> np.ndarray:
    """Fuzzy complement of grades ``a``.

    ``"standard"``: ``1 - a`` (Table 12.1).
    ``"sugeno"``: ``N_lambda(a) = (1 - a) / (1 + lambda a)``, ``lambda > -1`` (``param``).
    ``"yager"``: ``N_w(a) = (1 - a^w)^(1/w)``, ``w > 0`` (``param``).  The seed prints it as
    ``N_w(e) = (1 - a^w)^(1/w)``, mixing the argument names ``e`` and ``a`` (erratum 12-2).
    All three are involutive (``N(N(a)) = a``); ``lambda = 0`` and ``w = 1`` give the standard one.
    """
    a = _grades("a", a)
    if kind == "standard":
        return 1.0 - a
    if kind == "sugeno":
        lam = check_scalar("param", 0.0 if param is None else param, low=-1.0, low_open=True)
        return (1.0 - a) / (1.0 + lam * a)
    if kind == "yager":
        w = check_scalar("param", 1.0 if param is None else param, low=0.0, low_open=True)
        return np.clip(1.0 - a**w, 0.0, 1.0) ** (1.0 / w)
    raise ValueError(f"kind: unknown complement {kind!r}; use 'standard', 'sugeno' or 'yager'")


def _drastic_product(a, b):
    a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
    return np.where(b == 1.0, a, np.where(a == 1.0, b, 0.0))


def _drastic_sum(a, b):
    a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
    return np.where(b == 0.0, a, np.where(a == 0.0, b, 1.0))


#: t-norms (fuzzy AND / intersection).
TNORMS: dict[str, Callable] = {
    "min": np.minimum,
    "prod": np.multiply,
    "bounded": lambda a, b: np.maximum(0.0, np.add(a, b) - 1.0),   # Lukasiewicz
    "drastic": _drastic_product,
}

#: s-norms (fuzzy OR / union); SNORMS[k] is the De Morgan dual of TNORMS[k] under 1 - a.
SNORMS: dict[str, Callable] = {
    "max": np.maximum,
    "probor": lambda a, b: np.add(a, b) - np.multiply(a, b),
    "bounded": lambda a, b: np.minimum(1.0, np.add(a, b)),
    "drastic": _drastic_sum,
}

#: The dual pairs: t-norm name -> s-norm name.
DUAL_PAIRS = {"min": "max", "prod": "probor", "bounded": "bounded", "drastic": "drastic"}


def _check_norm(name, key, table):
    if key not in table:
        raise ValueError(f"{name}: unknown {name} {key!r}; known: {', '.join(table)}")
    return key


def _grid(n: int = 21) -> np.ndarray:
    return np.linspace(0.0, 1.0, n)


def _max_abs(x) -> float:
    return float(np.max(np.abs(x)))


def check_tnorm(T: Callable, n: int = 21) -> dict[str, float]:
    """Largest violation of each t-norm axiom on an ``n``-point grid of ``[0, 1]``.

    Boundary ``T(a, 1) = a`` and ``T(a, 0) = 0``, commutativity, associativity and
    monotonicity (``T`` non-decreasing in ``b``).  Returns ``{axiom: violation}``; all zero
    for a t-norm (up to rounding).
    """
    check_callable("T", T, " as T(a, b) on arrays of grades")
    g = _grid(check_int("n", n, low=2))
    A, B = np.meshgrid(g, g, indexing="ij")
    A3, B3, C3 = np.meshgrid(g, g, g, indexing="ij")
    TAB = T(A, B)
    return {
        "boundary T(a,1)=a": _max_abs(T(g, np.ones_like(g)) - g),
        "boundary T(a,0)=0": _max_abs(T(g, np.zeros_like(g))),
        "commutative": _max_abs(TAB - TAB.T),
        "associative": _max_abs(T(A3, T(B3, C3)) - T(T(A3, B3), C3)),
        "monotone": float(max(0.0, -np.min(np.diff(TAB, axis=1)))),
        "range [0,1]": float(max(0.0, -TAB.min(), TAB.max() - 1.0)),
    }


def check_snorm(S: Callable, n: int = 21) -> dict[str, float]:
    """Largest violation of each s-norm axiom (``S(a, 0) = a``, ``S(a, 1) = 1``, ...)."""
    check_callable("S", S, " as S(a, b) on arrays of grades")
    g = _grid(check_int("n", n, low=2))
    A, B = np.meshgrid(g, g, indexing="ij")
    A3, B3, C3 = np.meshgrid(g, g, g, indexing="ij")
    SAB = S(A, B)
    return {
        "boundary S(a,0)=a": _max_abs(S(g, np.zeros_like(g)) - g),
        "boundary S(a,1)=1": _max_abs(S(g, np.ones_like(g)) - 1.0),
        "commutative": _max_abs(SAB - SAB.T),
        "associative": _max_abs(S(A3, S(B3, C3)) - S(S(A3, B3), C3)),
        "monotone": float(max(0.0, -np.min(np.diff(SAB, axis=1)))),
        "range [0,1]": float(max(0.0, -SAB.min(), SAB.max() - 1.0)),
    }


def check_complement(kind: str, param: float | None = None, n: int = 101) -> dict[str, float]:
    """Violations of the complement axioms: ``N(0)=1``, ``N(1)=0``, non-increasing, involution."""
    g = _grid(n)
    N = complement(g, kind, param)
    return {
        "N(0)=1": abs(float(N[0]) - 1.0),
        "N(1)=0": abs(float(N[-1])),
        "non-increasing": float(max(0.0, np.max(np.diff(N)))),
        "involution N(N(a))=a": _max_abs(complement(np.clip(N, 0, 1), kind, param) - g),
    }


def check_de_morgan(tnorm: str, snorm: str, kind: str = "standard", param: float | None = None,
                    n: int = 21) -> float:
    """Largest violation of De Morgan's law ``S(a, b) = N(T(N(a), N(b)))`` on a grid."""
    T = TNORMS[_check_norm("tnorm", tnorm, TNORMS)]
    S = SNORMS[_check_norm("snorm", snorm, SNORMS)]
    g = _grid(n)
    A, B = np.meshgrid(g, g, indexing="ij")
    N = lambda a: complement(np.clip(a, 0.0, 1.0), kind, param)  # noqa: E731
    return _max_abs(S(A, B) - N(T(N(A), N(B))))


# ----------------------------------------------------------------------------------------
# 4. Fuzzy relations
# ----------------------------------------------------------------------------------------


def cartesian_relation(mu_a, mu_b, tnorm: str = "min") -> np.ndarray:
    """Fuzzy relation ``R(u, v) = T(mu_A(u), mu_B(v))`` on ``U x V`` as a fuzzy matrix."""
    a = _grades("mu_a", as_vector("mu_a", mu_a))
    b = _grades("mu_b", as_vector("mu_b", mu_b))
    return TNORMS[_check_norm("tnorm", tnorm, TNORMS)](a[:, None], b[None, :])


def compose(P, Q, kind: str = "max-min") -> np.ndarray:
    """Composition of fuzzy relations ``P`` on ``X x Y`` and ``Q`` on ``Y x Z``.

    ``"max-min"`` (the seed's sup-min): ``R(x, z) = max_y min(P(x, y), Q(y, z))``;
    ``"max-prod"``: ``R(x, z) = max_y P(x, y) Q(y, z)``.  A 1-D ``P`` is a fuzzy set on ``Y``
    (the compositional rule of inference) and gives a 1-D result.
    """
    P = as_array("P", P)
    vector = P.ndim == 1
    P = as_matrix("P", P[None, :] if vector else P)
    Q = as_matrix("Q", Q)
    _grades("P", P)
    _grades("Q", Q)
    if P.shape[1] != Q.shape[0]:
        raise ValueError(f"Q: must have {P.shape[1]} rows to compose with P of shape {P.shape}, "
                         f"got {Q.shape}")
    if kind == "max-min":
        R = np.max(np.minimum(P[:, :, None], Q[None, :, :]), axis=1)
    elif kind == "max-prod":
        R = np.max(P[:, :, None] * Q[None, :, :], axis=1)
    else:
        raise ValueError(f"kind: unknown composition {kind!r}; use 'max-min' or 'max-prod'")
    return R[0] if vector else R


# ----------------------------------------------------------------------------------------
# The age example of Fig. 12.1
# ----------------------------------------------------------------------------------------

#: Fig. 12.1 is not reproduced in the seed's text; these trapezoids are chosen to give the
#: values it quotes: mu_A(5) = mu_B(5) = 0, mu_A(27) = 0.8, mu_B(27) = 0.3.
AGE_YOUNG = ("trapmf", (15.0, 20.0, 25.0, 35.0))
AGE_MIDDLE = ("trapmf", (24.0, 34.0, 50.0, 65.0))


def age_sets(x=None) -> tuple[FuzzySet, FuzzySet]:
    """The fuzzy sets "young adult" (A) and "middle-aged adult" (B) of Fig. 12.1 on ages ``x``."""
    x = np.linspace(0.0, 100.0, 1001) if x is None else x
    A = FuzzySet.from_function(lambda t: evalmf(t, *AGE_YOUNG), x)
    B = FuzzySet.from_function(lambda t: evalmf(t, *AGE_MIDDLE), x)
    return A, B
