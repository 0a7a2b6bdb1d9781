"""Property-based tests (hypothesis): invariants that hold for every valid input (issue 20).

Settings come from the one profile registered in ``tests/conftest.py``: ``"ci"`` (default) is
derandomized with ``HYPOTHESIS_EXAMPLES`` examples per property, so CI sees the same examples on
every run; ``HYPOTHESIS_PROFILE=explore`` hunts for new counterexamples. Random matrices are built
from a hypothesis-drawn seed and size (shrinking then finds the smallest failing size).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from helpers import fuzzy_inference as fi
from helpers import fuzzy_sets as fs
from helpers import identification as ident
from helpers import kalman as km
from helpers import lqr
from helpers import matrix_algebra as ma
from helpers import mpc
from helpers import unscented as ut
from helpers.validation import first_indefinite

unit = st.floats(0.0, 1.0, allow_nan=False)
coord = st.floats(-50.0, 50.0, allow_nan=False, allow_infinity=False)
seeds = st.integers(0, 2**32 - 1)
X = np.linspace(-60.0, 60.0, 241)


def _rng(seed):
    return np.random.default_rng(seed)


def _spd(rng, n, scale=1.0):
    M = rng.standard_normal((n, n))
    return scale * (M @ M.T / n + 0.1 * np.eye(n))


# --- membership functions, norms, defuzzification ---------------------------------------------------

@given(st.lists(coord, min_size=3, max_size=3).map(sorted))
def test_trimf_in_unit_interval_and_matlab_definition(p):
    a, b, c = p
    assume(a < b < c)
    y = fs.trimf(X, p)
    assert np.all((0.0 <= y) & (y <= 1.0))
    with np.errstate(over="ignore"):
        ref = np.maximum(np.minimum((X - a) / (b - a), (c - X) / (c - b)), 0.0)
    np.testing.assert_allclose(y, ref, atol=1e-12)


@given(st.lists(coord, min_size=4, max_size=4).map(sorted))
def test_trapmf_in_unit_interval_and_matlab_definition(p):
    a, b, c, d = p
    assume(a < b <= c < d)
    y = fs.trapmf(X, p)
    assert np.all((0.0 <= y) & (y <= 1.0))
    with np.errstate(over="ignore"):
        ref = np.maximum(np.minimum(np.minimum((X - a) / (b - a), 1.0), (d - X) / (d - c)), 0.0)
    np.testing.assert_allclose(y, ref, atol=1e-12)


@given(st.floats(0.05, 30.0), coord, st.floats(0.05, 30.0), st.floats(0.1, 10.0))
def test_gauss_bell_sigmoid_in_unit_interval_and_matlab_definition(sigma, c, a, b):
    with np.errstate(over="ignore"):
        sig = 1.0 / (1.0 + np.exp(-b * (X - c)))
    for y, ref in ((fs.gaussmf(X, [sigma, c]), np.exp(-((X - c) ** 2) / (2 * sigma**2))),
                   (fs.gbellmf(X, [a, b, c]), 1.0 / (1.0 + np.abs((X - c) / a) ** (2 * b))),
                   (fs.sigmf(X, [b, c]), sig)):
        assert np.all((0.0 <= y) & (y <= 1.0))
        np.testing.assert_allclose(y, ref, rtol=1e-12, atol=1e-300)


@pytest.mark.parametrize("name", list(fs.TNORMS))
@given(a=unit, b=unit, c=unit, b2=unit)
def test_tnorm_axioms(name, a, b, c, b2):
    T = fs.TNORMS[name]
    t = lambda x, y: float(T(np.float64(x), np.float64(y)))   # noqa: E731
    assert 0.0 <= t(a, b) <= 1.0
    assert t(a, 1.0) == pytest.approx(a, abs=1e-15) and t(a, 0.0) == 0.0
    assert t(a, b) == t(b, a)
    assert t(a, t(b, c)) == pytest.approx(t(t(a, b), c), abs=1e-15)
    lo, hi = sorted((b, b2))
    assert t(a, lo) <= t(a, hi) + 1e-15


@pytest.mark.parametrize("tname", list(fs.DUAL_PAIRS))
@given(a=unit, b=unit, c=unit, b2=unit)
def test_snorm_axioms_and_de_morgan(tname, a, b, c, b2):
    S, T = fs.SNORMS[fs.DUAL_PAIRS[tname]], fs.TNORMS[tname]
    s = lambda x, y: float(S(np.float64(x), np.float64(y)))   # noqa: E731
    assert 0.0 <= s(a, b) <= 1.0
    assert s(a, 0.0) == pytest.approx(a, abs=1e-15) and s(a, 1.0) == pytest.approx(1.0, abs=1e-15)
    assert s(a, b) == s(b, a)
    assert s(a, s(b, c)) == pytest.approx(s(s(a, b), c), abs=1e-15)
    lo, hi = sorted((b, b2))
    assert s(a, lo) <= s(a, hi) + 1e-15
    # De Morgan under 1 - x, on grades where 1 - (1 - x) == x in floating point (the drastic norms jump at 0 and 1)
    if 1.0 - (1.0 - a) == a and 1.0 - (1.0 - b) == b:
        assert s(a, b) == pytest.approx(1.0 - float(T(1.0 - a, 1.0 - b)), abs=1e-15)


@pytest.mark.parametrize("method", fi.DEFUZZ_METHODS)
@given(seed=seeds, lo=coord, width=st.floats(0.1, 100.0))
def test_defuzzified_value_inside_the_output_range(method, seed, lo, width):
    x = np.linspace(lo, lo + width, 101)
    mf = _rng(seed).uniform(0.0, 1.0, 101) * _rng(seed + 1).integers(0, 2, 101)
    assume(mf.max() > 0)
    z = float(fi.defuzz(x, mf, method))
    assert x[0] - 1e-9 * width <= z <= x[-1] + 1e-9 * width


# --- Kalman filter and unscented transform ------------------------------------------------------------

@pytest.mark.parametrize("form", km.FORMS)
@given(seed=seeds, n=st.integers(1, 4), m=st.integers(1, 3))
def test_kf_covariances_symmetric_psd_for_random_models(form, seed, n, m):
    rng = _rng(seed)
    A = rng.standard_normal((n, n))
    A /= max(1.0, 1.2 * np.max(np.abs(np.linalg.eigvals(A))))   # keep it away from overflow
    C = rng.standard_normal((m, n))
    Q, R, P0 = _spd(rng, n, 0.1), _spd(rng, m), _spd(rng, n, 10.0)
    ys = rng.standard_normal((15, m))
    res = km.kalman_filter(ys, np.zeros(n), P0, A, C, Q, R, form=form)   # a DefinitenessWarning fails the test
    for P in (res.P, res.P_prior):
        assert first_indefinite(P) is None
        np.testing.assert_allclose(P, np.swapaxes(P, 1, 2), rtol=1e-9, atol=1e-12)


@given(seed=seeds, n=st.integers(1, 3))
def test_ukf_covariances_symmetric_psd(seed, n):
    rng = _rng(seed)
    A = 0.9 * np.eye(n) + 0.1 * rng.standard_normal((n, n))
    f = lambda x: A @ x + 0.05 * np.sin(x)            # noqa: E731
    g = lambda x: np.array([x[0] + 0.1 * x[-1] ** 2])  # noqa: E731
    ys = rng.standard_normal((10, 1))
    _, Ps = ut.unscented_kalman_filter(ys, np.zeros(n), _spd(rng, n), f, g, _spd(rng, n, 0.1), [[0.5]],
                                       augmented=False, alpha=1.0, kappa=0.0)
    assert first_indefinite(Ps) is None


@given(seed=seeds, n=st.integers(1, 3))
def test_ut_mean_exact_for_polynomials_up_to_degree_3(seed, n):
    """For Gaussian x, E[f(x)] of a cubic polynomial is matched exactly by the UT (any alpha, beta, kappa)."""
    rng = _rng(seed)
    mu, P = rng.standard_normal(n), _spd(rng, n)
    a, b, c, d = rng.standard_normal(4)
    w = rng.standard_normal(n)
    f = lambda x: np.array([a + b * (w @ x) + c * (w @ x) ** 2 + d * (w @ x) ** 3])   # noqa: E731
    m, s2 = w @ mu, w @ P @ w                          # w^T x ~ N(m, s2)
    exact = a + b * m + c * (m**2 + s2) + d * (m**3 + 3 * m * s2)
    got = ut.unscented_transform(f, mu, P, alpha=1.0, beta=2.0, kappa=3.0 - n).mean[0]
    assert got == pytest.approx(exact, rel=1e-9, abs=1e-9 * (1 + abs(a) + abs(b) + abs(c) + abs(d)) * (1 + s2) ** 2)


# --- RLS ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("lam", [1.0, 0.95])
@given(seed=seeds, n=st.integers(1, 4), N=st.integers(8, 40))
def test_rls_equals_weighted_batch_ls(lam, seed, n, N):
    rng = _rng(seed)
    Phi = rng.standard_normal((N + n, n))
    y = Phi @ rng.standard_normal(n) + 0.1 * rng.standard_normal(N + n)
    assume(np.linalg.cond(Phi[:n]) < 1e6)
    assert ident.rls_equals_batch(Phi, y, lam=lam)["max_rel_diff"] < 1e-8


# --- LQR, Riccati, DP ----------------------------------------------------------------------------------

@given(seed=seeds, n=st.integers(1, 4), m=st.integers(1, 2))
def test_dlqr_stable_optimal_and_dare_residual_small(seed, n, m):
    rng = _rng(seed)
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, m))
    Q, R = _spd(rng, n), _spd(rng, m)
    K, S, eig = lqr.dlqr(A, B, Q, R)
    assert np.max(np.abs(eig)) < 1.0
    assert lqr.dare_residual(S, A, B, Q, R) < 1e-9
    # any other stabilising gain K' = K + small perturbation costs at least as much: S' >= S
    x0 = rng.standard_normal(n)
    for _ in range(3):
        K2 = K + 0.1 * rng.standard_normal(K.shape)
        Acl = A - B @ K2
        if np.max(np.abs(np.linalg.eigvals(Acl))) >= 0.999:
            continue
        import scipy.linalg
        S2 = scipy.linalg.solve_discrete_lyapunov(Acl.T, Q + K2.T @ R @ K2)
        assert x0 @ S @ x0 <= x0 @ S2 @ x0 * (1 + 1e-9) + 1e-12


@given(seed=seeds, n=st.integers(1, 4), m=st.integers(1, 2))
def test_care_residual_small_and_closed_loop_stable(seed, n, m):
    rng = _rng(seed)
    A, B = rng.standard_normal((n, n)), rng.standard_normal((n, m))
    Q, R = _spd(rng, n), _spd(rng, m)
    S = lqr.care(A, B, Q, R)
    assert lqr.care_residual(S, A, B, Q, R) < 1e-8 * max(1.0, np.abs(A).max() ** 2)
    K = np.linalg.solve(R, B.T @ S)
    assert np.max(np.linalg.eigvals(A - B @ K).real) < 0


@given(seed=seeds, n=st.integers(1, 4), m=st.integers(1, 2), N=st.integers(1, 15))
def test_dp_and_riccati_finite_horizon_agree(seed, n, m, N):
    rng = _rng(seed)
    A, B = rng.standard_normal((n, n)), rng.standard_normal((n, m))
    Q, R, Pf = _spd(rng, n), _spd(rng, m), _spd(rng, n)
    K_dp, Pi = mpc.dp_finite_lqr(A, B, Q, R, Pf, N)
    fh = lqr.dlqr_finite(A, B, Q, R, Pf, N)
    scale = max(1.0, np.abs(fh.S[0]).max())
    np.testing.assert_allclose(Pi[0], fh.S[0], rtol=1e-8, atol=1e-8 * scale)
    np.testing.assert_allclose(K_dp[0], -fh.K[0], rtol=1e-7, atol=1e-7 * max(1.0, np.abs(fh.K[0]).max()))


# --- Appendix A ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("key", [i.key for i in ma.IDENTITIES])
@given(n=st.integers(2, ma.N_MAX), seed=st.integers(0, 2**31 - 1))
def test_appendix_a_identities_on_random_shapes(key, n, seed):
    result = ma.check_identity(key, n=n, seed=seed)
    assert result.ok, (key, n, seed, result.residual, result.tol)


# --- the MPC QP (chapter 6) ------------------------------------------------------------------------------

@given(seed=seeds, n=st.integers(1, 3), m=st.integers(1, 2), N=st.integers(1, 8),
       u_lim=st.floats(0.05, 2.0), du_lim=st.one_of(st.none(), st.floats(0.05, 1.0)),
       x_lim=st.one_of(st.none(), st.floats(0.5, 5.0)), formulation=st.sampled_from(["condensed", "sparse"]))
def test_mpc_solution_satisfies_every_constraint_and_matches_the_other_formulation(
        seed, n, m, N, u_lim, du_lim, x_lim, formulation):
    """A solved MPC QP satisfies (6.1)-(6.3) at every step of the horizon, and the condensed and sparse
    formulations give the same cost; an infeasible problem is refused with InfeasibleError (and not
    counted). ``x(0)`` is drawn inside the state box: one outside is refused before any QP is solved."""
    rng = _rng(seed)
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    B = rng.standard_normal((n, m))
    Q, R = _spd(rng, n), _spd(rng, m)
    x0 = rng.uniform(-1.0, 1.0, n) * (1.0 if x_lim is None else min(1.0, 0.9 * x_lim))   # x(0) inside the box
    u_prev = rng.uniform(-u_lim, u_lim, m)
    kw = dict(u_min=-u_lim, u_max=u_lim, P_f=_spd(rng, n))
    if du_lim is not None:
        kw.update(du_min=-du_lim, du_max=du_lim)
    if x_lim is not None:
        kw.update(zip(("F", "f"), mpc.state_bounds(-x_lim * np.ones(n), x_lim * np.ones(n))))
    try:
        sol = mpc.LinearMPC(A, B, Q, R, N, formulation=formulation, **kw).solve(x0, u_prev=u_prev)
    except mpc.InfeasibleError:
        assume(False)
    tol = 1e-6
    assert np.all(np.abs(sol.U) <= u_lim + tol)
    if du_lim is not None:
        dU = np.diff(np.vstack([u_prev, sol.U]), axis=0)
        assert np.all(np.abs(dU) <= du_lim + tol)
    X = sol.X
    np.testing.assert_allclose(X[1:], np.array([A @ x + B @ u for x, u in zip(X[:-1], sol.U)]), atol=1e-9)
    if x_lim is not None:
        assert np.all(np.abs(X[1:]) <= x_lim + tol)
    other = "sparse" if formulation == "condensed" else "condensed"
    sol2 = mpc.LinearMPC(A, B, Q, R, N, formulation=other, **kw).solve(x0, u_prev=u_prev)
    assert sol2.cost == pytest.approx(sol.cost, rel=1e-6, abs=1e-9)


@given(seed=seeds, n=st.integers(1, 3), m=st.integers(1, 2), N=st.integers(1, 10))
def test_unconstrained_mpc_equals_dp_and_riccati(seed, n, m, N):
    """Without constraints the batch QP, the DP recursion and the Riccati recursion give the same u(0)."""
    rng = _rng(seed)
    A, B = rng.standard_normal((n, n)), rng.standard_normal((n, m))
    Q, R, Pf = _spd(rng, n), _spd(rng, m), _spd(rng, n)
    x0 = rng.standard_normal(n)
    sol = mpc.LinearMPC(A, B, Q, R, N, P_f=Pf).solve(x0)
    K_dp, _ = mpc.dp_finite_lqr(A, B, Q, R, Pf, N)
    fh = lqr.dlqr_finite(A, B, Q, R, Pf, N)
    scale = max(1.0, np.abs(sol.u0).max(), np.abs(fh.K[0] @ x0).max())
    np.testing.assert_allclose(sol.u0, K_dp[0] @ x0, atol=1e-6 * scale)
    np.testing.assert_allclose(sol.u0, -fh.K[0] @ x0, atol=1e-6 * scale)
