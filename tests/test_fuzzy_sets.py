"""Chapter 12.1: fuzzy sets, operations, membership functions (cross-checked with scikit-fuzzy)
and fuzzy relations.  Chapter 12 has no numbered equations, so no seed_eq markers."""

import itertools

import numpy as np
import pytest
import skfuzzy

from helpers import fuzzy_sets as fs

X = np.linspace(-2.0, 12.0, 1401)


# ---------------------------------------------------------------- membership functions

def test_trimf_trapmf_hand_values():
    x = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    assert np.allclose(fs.trimf(x, [1, 3, 4]), [0, 0, 0.5, 1, 0, 0])
    assert np.allclose(fs.trapmf(x, [1, 2, 3, 5]), [0, 0, 1, 1, 0.5, 0])
    # vertical sides (a == b, c == d) as in MATLAB
    assert np.allclose(fs.trimf(x, [2, 2, 4]), [0, 0, 1, 0.5, 0, 0])
    assert np.allclose(fs.trapmf(x, [1, 1, 3, 3]), [0, 1, 1, 1, 0, 0])


def test_seed_fuzzification_of_012_hz():
    """12.5.1: 0.12 Hz -> [low, fine, high] = [0.3, 0.7, 0]."""
    grades = [fs.trapmf(np.array([0.12]), p)[0] for p in
              ([-1, 0, 0.05, 0.15], [0.05, 0.15, 0.25, 0.35], [0.25, 0.40, 0.5, 1])]
    assert np.allclose(grades, [0.3, 0.7, 0.0], atol=1e-12)


def test_bell_gauss_sigmoid_shapes():
    # gbellmf: mu(c +- a) = 1/2, mu(c) = 1, slope -b/(2a) at c + a
    a, b, c = 2.0, 3.0, 5.0
    assert np.allclose(fs.gbellmf(np.array([c - a, c, c + a]), [a, b, c]), [0.5, 1.0, 0.5])
    h = 1e-6
    slope = (fs.gbellmf(np.array([c + a + h]), [a, b, c]) - fs.gbellmf(np.array([c + a - h]), [a, b, c])) / (2 * h)
    assert slope[0] == pytest.approx(-b / (2 * a), rel=1e-6)
    # gaussmf [sigma c]: value exp(-1/2) one sigma away
    assert fs.gaussmf(np.array([4.0]), [1.5, 5.5])[0] == pytest.approx(np.exp(-0.5))
    # sigmf [a c]: 1/2 at c, a/4 slope there
    assert fs.sigmf(np.array([3.0]), [2.0, 3.0])[0] == pytest.approx(0.5)
    # smf/zmf: 1/2 at the midpoint, complementary, pimf = smf * zmf
    assert fs.smf(np.array([3.0]), [1, 5])[0] == pytest.approx(0.5)
    assert np.allclose(fs.smf(X, [1, 5]) + fs.zmf(X, [1, 5]), 1.0)
    assert np.allclose(fs.pimf(X, [0, 2, 6, 9]), fs.smf(X, [0, 2]) * fs.zmf(X, [6, 9]))
    # gauss2mf: flat top between c1 and c2; c1 > c2 gives height < 1 (MATLAB convention)
    assert np.allclose(fs.gauss2mf(np.array([3.0, 4.0, 5.0]), [1, 3, 1, 5]), 1.0)
    assert fs.gauss2mf(X, [1, 5, 1, 3]).max() < 1.0
    # dsigmf is |f1 - f2| >= 0
    assert fs.dsigmf(X, [5, 2, 5, 7]).min() >= 0


def test_all_mfs_bounded_in_unit_interval():
    for name, (func, n) in fs.MF_FUNCTIONS.items():
        params = {"trimf": (1, 4, 8), "trapmf": (0, 2, 5, 9), "gaussmf": (1.5, 5), "gbellmf": (2, 3, 5),
                  "sigmf": (-2, 4), "smf": (1, 8), "zmf": (1, 8), "pimf": (0, 3, 6, 10),
                  "gauss2mf": (1, 3, 2, 6), "dsigmf": (5, 2, 5, 7)}[name]
        y = func(X, params)
        assert y.shape == X.shape and y.min() >= 0 and y.max() <= 1, name


def _random_params(rng, name):
    s = np.sort(rng.uniform(-1, 11, 4))
    if name == "trimf":
        return s[:3]
    if name in ("trapmf", "pimf"):
        return s
    if name == "gaussmf":
        return np.array([rng.uniform(0.3, 3), rng.uniform(0, 10)])
    if name == "gbellmf":
        return np.array([rng.uniform(0.3, 3), rng.uniform(0.5, 5), rng.uniform(0, 10)])
    if name == "sigmf":
        return np.array([rng.uniform(-4, 4), rng.uniform(0, 10)])
    if name in ("smf", "zmf"):
        return s[[0, 3]]
    if name == "gauss2mf":
        return np.array([rng.uniform(0.3, 3), s[1], rng.uniform(0.3, 3), s[2]])
    return np.array([rng.uniform(0.5, 5), s[1], rng.uniform(0.5, 5), s[2]])


def _skfuzzy(name, p):
    """The same function in scikit-fuzzy, mapping MATLAB's parameter vector to its arguments."""
    if name in ("trimf", "trapmf"):
        return getattr(skfuzzy, name)(X, p)
    if name == "gaussmf":            # MATLAB [sigma c] -> skfuzzy (mean, sigma)
        return skfuzzy.gaussmf(X, p[1], p[0])
    if name == "gbellmf":
        return skfuzzy.gbellmf(X, *p)
    if name == "sigmf":              # MATLAB [a c] -> skfuzzy (b=centre, c=slope)
        return skfuzzy.sigmf(X, p[1], p[0])
    if name in ("smf", "zmf"):
        return getattr(skfuzzy, name)(X, *p)
    if name == "pimf":
        return skfuzzy.pimf(X, *p)
    if name == "gauss2mf":           # MATLAB [sig1 c1 sig2 c2] -> skfuzzy (mean1, sigma1, mean2, sigma2)
        return skfuzzy.gauss2mf(X, p[1], p[0], p[3], p[2])
    # dsigmf: MATLAB |f1 - f2| with [a1 c1 a2 c2]; skfuzzy signed f1 - f2 with (b1, c1, b2, c2)
    return np.abs(skfuzzy.dsigmf(X, p[1], p[0], p[3], p[2]))


@pytest.mark.parametrize("name", sorted(fs.MF_FUNCTIONS))
def test_membership_functions_match_skfuzzy(name):
    """Ten seeded random parameter sets per function; conventions mapped in _skfuzzy."""
    rng = np.random.default_rng(12)
    for _ in range(10):
        p = _random_params(rng, name)
        assert np.allclose(fs.MF_FUNCTIONS[name][0](X, p), _skfuzzy(name, p), atol=1e-12), (name, p)


@pytest.mark.parametrize("name,params,match", [
    ("trimf", (3, 2, 4), r"a <= b <= c"),
    ("trapmf", (0, 2, 1, 4), r"a <= b <= c <= d"),
    ("pimf", (0, 5, 4, 9), r"a <= b <= c <= d"),
    ("smf", (5, 1), r"a <= b"),
    ("gaussmf", (0.0, 1), r"sigma > 0"),
    ("gaussmf", (-1.0, 1), r"sigma > 0"),
    ("gbellmf", (0.0, 2, 1), r"a \(width\) > 0"),
    ("gbellmf", (1.0, -2, 1), r"b \(slope\) > 0"),
    ("gauss2mf", (1, 0, 0, 1), r"sig2 > 0"),
    ("trimf", (1, 2), r"needs 3 parameters"),
    ("trimf", (1, np.nan, 2), r"finite"),
])
def test_bad_mf_parameters_raise(name, params, match):
    with pytest.raises(ValueError, match=match):
        fs.MF_FUNCTIONS[name][0](X, params)
    with pytest.raises(ValueError, match=r"^params: "):
        fs.check_mf_params(name, params)


def test_unknown_mf_type_and_nan_input():
    with pytest.raises(ValueError, match="unknown membership function"):
        fs.check_mf_params("bellmf", (1, 2, 3))
    with pytest.raises(ValueError, match="^x: must be finite"):
        fs.trimf([0.0, np.nan], (0, 1, 2))


# ---------------------------------------------------------------- fuzzy sets

def test_age_example_of_fig_12_1():
    A, B = fs.age_sets()
    at = lambda S, age: float(S.mu[np.argmin(np.abs(S.x - age))])  # noqa: E731
    assert at(A, 5) == 0 and at(B, 5) == 0
    assert at(A, 27) == pytest.approx(0.8) and at(B, 27) == pytest.approx(0.3)
    assert A.height == 1.0 and A.is_normal()
    assert np.allclose(A.crossover_points(), [17.5, 30.0], atol=1e-12)
    assert fs.FuzzySet.intervals(A.x, A.core()) == [(20.0, 25.0)]
    assert fs.FuzzySet.intervals(A.x, A.support()) == [pytest.approx((15.1, 34.9))]


def test_height_crossover_of_subnormal_set():
    """Seed's definition: crossover where mu = height / 2 (not 0.5) -- for a set of height 0.6."""
    x = np.linspace(0, 10, 101)
    S = fs.FuzzySet.from_function(lambda t: 0.6 * fs.gaussmf(t, [1.0, 5.0]), x)
    assert S.height == pytest.approx(0.6)
    half = 5.0 + np.array([-1, 1]) * np.sqrt(2 * np.log(2))
    assert np.allclose(S.crossover_points(), half, atol=1e-12)
    assert not S.core().any()              # the core of a subnormal set is empty
    # without the generating function: linear interpolation, error O(h^2)
    S2 = fs.FuzzySet(S.x, S.mu)
    assert np.allclose(S2.crossover_points(), half, atol=2e-3)


def test_alpha_cuts_nested_and_resolution_identity():
    rng = np.random.default_rng(3)
    mu = np.round(rng.uniform(0, 1, 40), 2)
    mu[5] = 1.0
    S = fs.FuzzySet(np.arange(40.0), mu)
    alphas = np.linspace(0, 1, 11)
    cuts = [S.alpha_cut(a) for a in alphas]
    for big, small in zip(cuts, cuts[1:]):
        assert np.all(small <= big)                 # A_beta subset of A_alpha for beta > alpha
    assert np.array_equal(S.alpha_cut(0.0, strong=True), S.support())
    assert np.array_equal(S.alpha_cut(1.0), S.core())
    # resolution identity: exact with the set's own levels ...
    assert np.array_equal(S.resolution(), S.mu)
    # ... and within the level spacing on a grid of n levels (continuous universe)
    A, _ = fs.age_sets()
    for n in (11, 101):
        err = np.max(np.abs(A.resolution(np.linspace(0, 1, n)) - A.mu))
        assert err <= 1.0 / (n - 1) + 1e-12


def test_fuzzy_set_validation():
    with pytest.raises(ValueError, match="grades must lie in"):
        fs.FuzzySet([0, 1, 2], [0, 1.2, 0])
    with pytest.raises(ValueError, match="strictly increasing"):
        fs.FuzzySet([0, 2, 1], [0, 1, 0])
    with pytest.raises(ValueError, match="alpha: must be <= 1"):
        fs.FuzzySet([0, 1], [0, 1]).alpha_cut(1.5)
    A, B = fs.age_sets()
    with pytest.raises(ValueError, match="same universe"):
        A | fs.FuzzySet([0, 1], [0, 1])


# ---------------------------------------------------------------- Table 12.1 and norms

def test_table_12_1_operations_and_excluded_middle():
    A, B = fs.age_sets()
    assert np.array_equal((A | B).mu, np.maximum(A.mu, B.mu))
    assert np.array_equal((A & B).mu, np.minimum(A.mu, B.mu))
    assert np.array_equal((~A).mu, 1 - A.mu)
    # fuzzy sets break the laws of excluded middle / contradiction: A | A' != U
    assert (A | ~A).mu.min() == pytest.approx(0.5)
    assert (A & ~A).mu.max() == pytest.approx(0.5)


@pytest.mark.parametrize("name", sorted(fs.TNORMS))
def test_tnorm_axioms(name):
    v = fs.check_tnorm(fs.TNORMS[name])
    assert max(v.values()) <= 1e-12, v


@pytest.mark.parametrize("name", sorted(fs.SNORMS))
def test_snorm_axioms(name):
    v = fs.check_snorm(fs.SNORMS[name])
    assert max(v.values()) <= 1e-12, v


def test_tnorm_ordering_drastic_to_min():
    """drastic <= bounded <= prod <= min <= max <= probor <= bounded sum <= drastic sum."""
    g = np.linspace(0, 1, 21)
    A, B = np.meshgrid(g, g)
    chain = [fs.TNORMS[k](A, B) for k in ("drastic", "bounded", "prod", "min")] + \
            [fs.SNORMS[k](A, B) for k in ("max", "probor", "bounded", "drastic")]
    for lo, hi in zip(chain, chain[1:]):
        assert np.all(lo <= hi + 1e-15)


@pytest.mark.parametrize("tnorm,snorm", sorted(fs.DUAL_PAIRS.items()))
def test_de_morgan_duality_with_standard_complement(tnorm, snorm):
    assert fs.check_de_morgan(tnorm, snorm) <= 1e-12


@pytest.mark.parametrize("kind,param", [("sugeno", -0.5), ("sugeno", 3.0), ("yager", 0.5), ("yager", 2.0)])
def test_min_max_dual_under_any_involutive_complement(kind, param):
    """max(a, b) = N(min(N a, N b)) holds for every decreasing involution N, but prod/probor do not."""
    assert fs.check_de_morgan("min", "max", kind, param) <= 1e-12
    assert fs.check_de_morgan("prod", "probor", kind, param) > 1e-2


@pytest.mark.parametrize("kind,param", [("standard", None), ("sugeno", -0.9), ("sugeno", 0.0),
                                        ("sugeno", 5.0), ("yager", 0.3), ("yager", 1.0), ("yager", 4.0)])
def test_complement_axioms_and_involution(kind, param):
    """Tolerance 1e-9: Yager's (1 - a^w)^(1/w) loses digits near a = 1 for large w
    (the inner 1 - a^w cancels), e.g. 1.5e-11 for w = 4; the axioms themselves hold exactly."""
    v = fs.check_complement(kind, param)
    assert max(v.values()) <= 1e-9, v


def test_sugeno_yager_special_cases_and_values():
    a = np.linspace(0, 1, 11)
    assert np.allclose(fs.complement(a, "sugeno", 0.0), 1 - a)
    assert np.allclose(fs.complement(a, "yager", 1.0), 1 - a)
    assert fs.complement(np.array(0.5), "sugeno", 2.0) == pytest.approx(0.5 / 2.0)
    assert fs.complement(np.array(0.5), "yager", 2.0) == pytest.approx(np.sqrt(0.75))
    with pytest.raises(ValueError, match="param: must be > -1"):
        fs.complement(a, "sugeno", -1.0)
    with pytest.raises(ValueError, match="param: must be > 0"):
        fs.complement(a, "yager", 0.0)
    with pytest.raises(ValueError, match="kind: unknown complement"):
        fs.complement(a, "hamacher")
    with pytest.raises(ValueError, match="grades must lie"):
        fs.complement([1.5])


# ---------------------------------------------------------------- relations

def _brute(P, Q, op):
    R = np.zeros((P.shape[0], Q.shape[1]))
    for i, k in itertools.product(range(P.shape[0]), range(Q.shape[1])):
        R[i, k] = max(op(P[i, j], Q[j, k]) for j in range(P.shape[1]))
    return R


def test_compositions_against_brute_force():
    rng = np.random.default_rng(7)
    for _ in range(5):
        P, Q = rng.uniform(0, 1, (4, 6)), rng.uniform(0, 1, (6, 3))
        assert np.array_equal(fs.compose(P, Q), _brute(P, Q, min))
        assert np.allclose(fs.compose(P, Q, "max-prod"), _brute(P, Q, lambda a, b: a * b), atol=0)
    # a fuzzy set composed with a relation (compositional rule of inference) gives a fuzzy set
    a = rng.uniform(0, 1, 6)
    assert np.array_equal(fs.compose(a, Q), _brute(a[None, :], Q, min)[0])


def test_cartesian_relation_and_composition_properties():
    a, b = np.array([0.2, 1.0, 0.5]), np.array([0.7, 0.1])
    R = fs.cartesian_relation(a, b)
    assert np.array_equal(R, np.minimum.outer(a, b))
    # max-min composition is associative and has the identity relation as unit
    rng = np.random.default_rng(8)
    P, Q, S = rng.uniform(0, 1, (3, 4)), rng.uniform(0, 1, (4, 5)), rng.uniform(0, 1, (5, 2))
    assert np.array_equal(fs.compose(fs.compose(P, Q), S), fs.compose(P, fs.compose(Q, S)))
    assert np.array_equal(fs.compose(P, np.eye(4)), P)
    with pytest.raises(ValueError, match="^Q: must have 4 rows"):
        fs.compose(P, S)
    with pytest.raises(ValueError, match="kind: unknown composition"):
        fs.compose(P, Q, "sum-prod")
