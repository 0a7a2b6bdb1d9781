"""Chapter 7.2: least squares, RLS, forgetting, simplified estimators, model structures, excitation.

Monte-Carlo tolerances follow from the trial count T: a sample mean is compared with its
expectation within 4 standard errors (SE = std / sqrt(T)), which a correct estimator
violates with probability < 1e-4 per quantity; the seeds are fixed, so the tests are
deterministic.
"""

import numpy as np
import pytest
import scipy.signal
import scipy.stats

from helpers import identification as idf
from helpers.chapters import ch07_adaptive_control as ch7
from helpers import numdiff


def _data(rng, m=40, n=4, sigma=0.1):
    Phi = rng.standard_normal((m, n))
    theta = rng.standard_normal(n)
    return Phi, theta, Phi @ theta + sigma * rng.standard_normal(m)


# ---------------------------------------------------------------------------------------
# 7.2.1 LS and WLS
# ---------------------------------------------------------------------------------------


@pytest.mark.seed_eq("7.1", "7.2", "7.12")
def test_ls_matches_lstsq(rng):
    for _ in range(5):
        Phi, theta, y = _data(rng)
        # (7.1) row by row is (7.2) in matrix form
        rows = np.array([sum(Phi[j, i] * theta[i] for i in range(theta.size)) for j in range(Phi.shape[0])])
        np.testing.assert_allclose(rows, Phi @ theta, rtol=1e-13)
        ref = np.linalg.lstsq(Phi, y, rcond=None)[0]
        np.testing.assert_allclose(idf.ls_estimate(Phi, y), ref, rtol=1e-10, atol=1e-12)


def test_wls_matches_lstsq_on_scaled_rows(rng):
    """WLS (Phi^T W Phi)^-1 Phi^T W y is LS on rows scaled by sqrt(w)."""
    Phi, theta, y = _data(rng)
    w = rng.uniform(0.1, 5.0, y.size)
    ref = np.linalg.lstsq(Phi * np.sqrt(w)[:, None], y * np.sqrt(w), rcond=None)[0]
    np.testing.assert_allclose(idf.ls_estimate(Phi, y, w), ref, rtol=1e-10)
    # and it minimises the weighted cost: gradient zero, any perturbation increases V
    th = idf.ls_estimate(Phi, y, w)
    g = numdiff.gradient(lambda t: idf.ls_cost(t, Phi, y, w), th)
    assert np.max(np.abs(g)) < 1e-6
    assert idf.ls_cost(th + 1e-3, Phi, y, w) > idf.ls_cost(th, Phi, y, w)


@pytest.mark.seed_eq("7.3", "7.4", "7.5", "7.6", "7.7", "7.8")
def test_cost_sum_and_matrix_forms_agree(rng):
    Phi, theta, y = _data(rng)
    th = rng.standard_normal(theta.size)
    e_elem = np.array([y[i] - Phi[i] @ th for i in range(y.size)])        # (7.4) with phi(i)^T row (7.5)
    e = idf.residuals(th, Phi, y)                                          # (7.7)
    np.testing.assert_allclose(e, e_elem, rtol=1e-13)
    V_sum = 0.5 * sum(ei**2 for ei in e_elem)                              # (7.3)
    V_mat = 0.5 * (y - Phi @ th) @ (y - Phi @ th)                          # (7.6)
    assert idf.ls_cost(th, Phi, y) == pytest.approx(V_sum, rel=1e-13)
    assert idf.ls_cost(th, Phi, y) == pytest.approx(V_mat, rel=1e-13)
    assert idf.ls_cost(th, Phi, y) == pytest.approx(0.5 * e @ e, rel=1e-13)  # (7.8)


@pytest.mark.seed_eq("7.9", "7.10", "7.11")
def test_gradient_and_matrix_differentiation_note(rng):
    """The seed's note: dV/de = e^T, de/dtheta = -Phi (entry (1, n) is de(1)/dtheta_n, erratum 7-1)."""
    Phi, theta, y = _data(rng, m=7, n=3)
    th = rng.standard_normal(3)
    e = idf.residuals(th, Phi, y)
    dV_de = numdiff.gradient(lambda ee: 0.5 * ee @ ee, e)
    np.testing.assert_allclose(dV_de, e, atol=1e-8)
    de_dth = numdiff.jacobian(lambda t: idf.residuals(t, Phi, y), th)
    np.testing.assert_allclose(de_dth, -Phi, atol=1e-8)
    # (7.9) chain rule = (7.10) = finite-difference gradient of V
    np.testing.assert_allclose(dV_de @ de_dth, idf.ls_gradient(th, Phi, y), atol=1e-7)
    np.testing.assert_allclose(numdiff.gradient(lambda t: idf.ls_cost(t, Phi, y), th),
                               -e @ Phi, rtol=1e-7, atol=1e-8)
    # (7.11): the gradient vanishes at the LS estimate
    th_ls = idf.ls_estimate(Phi, y)
    assert np.max(np.abs(idf.ls_gradient(th_ls, Phi, y))) < 1e-12 * max(1.0, np.abs(Phi.T @ y).max())


# ---------------------------------------------------------------------------------------
# 7.2.2 statistics
# ---------------------------------------------------------------------------------------


@pytest.mark.seed_eq("7.13", "7.14")
def test_error_and_residual_are_linear_in_the_noise(rng):
    Phi = rng.standard_normal((12, 3))
    theta = np.array([1.0, -1.0, 2.0])
    eps = 0.3 * rng.standard_normal(12)
    y = Phi @ theta + eps
    th = idf.ls_estimate(Phi, y)
    np.testing.assert_allclose(th, theta + np.linalg.solve(Phi.T @ Phi, Phi.T @ eps), rtol=1e-10)  # (7.13)
    M = idf.residual_projector(Phi)
    np.testing.assert_allclose(idf.residuals(th, Phi, y), M @ eps, atol=1e-12)                      # (7.14)
    np.testing.assert_allclose(M @ M, M, atol=1e-12)
    np.testing.assert_allclose(M, M.T, atol=1e-14)
    assert np.trace(M) == pytest.approx(12 - 3, abs=1e-12)


@pytest.mark.seed_eq("7.13", "7.15", "7.16")
def test_monte_carlo_statistics(rng):
    """T = 4000 trials, m = 10, n = 3, sigma = 0.5.

    Mean: 4 SE per component. Covariance: a sample variance has relative SE sqrt(2/T) =
    0.022, so each variance must be within 5 * 0.022 = 11 %. e^T e / sigma^2 is
    chi-square(m - n): mean m - n = 7, SE sqrt(2 * 7 / T); 4 SE. E[e e^T]: each entry's
    SE <= sigma^2 sqrt(2 / T); 5 SE.
    """
    T, sigma = 4000, 0.5
    Phi = rng.standard_normal((10, 3))
    theta = np.array([1.0, -2.0, 0.5])
    mc = idf.ls_monte_carlo(Phi, theta, sigma, T, rng)
    Th = mc["theta_hat"]
    se = np.sqrt(np.diag(mc["cov_theory"]) / T)
    assert np.all(np.abs(Th.mean(axis=0) - theta) < 4 * se), "unbiased: E[theta_hat] = theta"
    C = np.cov(Th.T)
    rel = np.abs(np.diag(C) / np.diag(mc["cov_theory"]) - 1)
    assert np.all(rel < 5 * np.sqrt(2 / T)), f"Cov = sigma^2 (Phi^T Phi)^-1, rel. errors {rel}"
    # the seed's literal Cov = E[theta_hat theta_hat^T] is not the covariance (erratum 7-2)
    literal = Th.T @ Th / T
    assert np.max(np.abs(literal - mc["cov_theory"])) > 10 * np.max(np.abs(C - mc["cov_theory"]))
    # (7.16)
    assert abs(mc["eTe"].mean() - mc["eTe_theory"]) < 4 * sigma**2 * np.sqrt(2 * 7 / T)
    assert abs(mc["sigma2_hat"].mean() - sigma**2) < 4 * sigma**2 * np.sqrt(2 / (7 * T))
    # (7.15): E[e e^T] = sigma^2 (I - H)(I - H)^T = sigma^2 (I - H)
    Y = (Phi @ theta)[:, None] + sigma * rng.standard_normal((10, T))
    E = idf.residual_projector(Phi) @ (Y - (Phi @ theta)[:, None])
    M = idf.residual_projector(Phi)
    np.testing.assert_allclose(E @ E.T / T, sigma**2 * M @ M.T, atol=5 * sigma**2 * np.sqrt(2 / T))


def test_sigma2_estimate_formula(rng):
    Phi, theta, y = _data(rng, m=30, n=3)
    th = idf.ls_estimate(Phi, y)
    assert idf.sigma2_estimate(th, Phi, y) == pytest.approx(2 * idf.ls_cost(th, Phi, y) / 27)


# ---------------------------------------------------------------------------------------
# 7.2.3 RLS and 7.2.4 forgetting
# ---------------------------------------------------------------------------------------


@pytest.mark.seed_eq("7.17", "7.18")
def test_information_form(rng):
    Phi, theta, y = _data(rng, m=25, n=3)
    S = sum(np.outer(Phi[i], Phi[i]) for i in range(25))
    np.testing.assert_allclose(S, Phi.T @ Phi, rtol=1e-12)                   # (7.17)
    p0 = 10.0
    _, Pinv = idf.rls_information(Phi, y, p0=p0)
    for k in (0, 5, 24):
        np.testing.assert_allclose(Pinv[k], Phi[:k + 1].T @ Phi[:k + 1] + np.eye(3) / p0, rtol=1e-12)
    # the inversion-lemma recursion gives the inverse of (7.18)
    res = idf.rls(Phi, y, p0=p0)
    for k in (0, 5, 24):
        np.testing.assert_allclose(res.P[k] @ Pinv[k], np.eye(3), atol=1e-10)


@pytest.mark.seed_eq("7.19")
def test_rls_equals_batch_at_every_step(rng):
    for _ in range(3):
        Phi, theta, y = _data(rng, m=200, n=5)
        out = idf.rls_equals_batch(Phi, y)
        assert out["max_rel_diff"] < 1e-8
        assert out["k"][0] == 5 and out["k"][-1] == 200


def test_rls_arbitrary_start_is_regularised_batch(rng):
    Phi, theta, y = _data(rng, m=30, n=3)
    th0, P0 = np.array([0.3, -0.2, 1.0]), np.diag([2.0, 5.0, 1.0])
    lam = 0.97
    res = idf.rls(Phi, y, lam=lam, theta0=th0, P0=P0)
    k = 30
    w = lam ** np.arange(k - 1, -1, -1.0)
    A = lam**k * np.linalg.inv(P0) + Phi.T @ (w[:, None] * Phi)
    b = lam**k * np.linalg.solve(P0, th0) + Phi.T @ (w * y)
    np.testing.assert_allclose(res.theta[-1], np.linalg.solve(A, b), rtol=1e-9)


def test_rls_agrees_with_filterpy_kalman_filter(rng):
    """RLS is a Kalman filter with F = I, Q = 0, H = phi(k)^T and R = 1 (7.2.3); filterpy
    parameterises the same filter by (x, P, F, Q, H, R)."""
    from filterpy.kalman import KalmanFilter

    Phi, theta, y = _data(rng, m=50, n=3)
    kf = KalmanFilter(dim_x=3, dim_z=1)
    kf.x = np.zeros((3, 1))
    kf.P = 100.0 * np.eye(3)
    kf.F, kf.Q, kf.R = np.eye(3), np.zeros((3, 3)), np.array([[1.0]])
    est = []
    for k in range(50):
        kf.H = Phi[k][None, :]
        kf.predict()
        kf.update(np.array([[y[k]]]))
        est.append(kf.x.ravel().copy())
    np.testing.assert_allclose(idf.rls(Phi, y, p0=100.0).theta, np.array(est), rtol=1e-8, atol=1e-10)


@pytest.mark.seed_eq("7.20")
def test_forgetting_recursive_equals_weighted_batch(rng):
    Phi, theta, y = _data(rng, m=150, n=4)
    for lam in (0.99, 0.95, 0.85):
        out = idf.rls_equals_batch(Phi, y, lam=lam, k0=8)
        assert out["max_rel_diff"] < 1e-8, lam
    # the weighted batch minimises the cost (7.20)
    lam, k = 0.9, 150
    th = idf.ls_estimate(Phi, y, lam ** np.arange(k - 1, -1, -1.0))
    V = lambda t: 0.5 * sum(lam ** (k - 1 - i) * (y[i] - Phi[i] @ t) ** 2 for i in range(k))  # noqa: E731
    assert np.max(np.abs(numdiff.gradient(V, th))) < 1e-6


def test_seed_forgetting_update_with_phi_k_is_wrong(rng):
    """Erratum 7-4: P(k+1)^-1 = lam P(k)^-1 + phi(k+1) phi(k+1)^T, not ... phi(k)^T."""
    Phi, theta, y = _data(rng, m=20, n=3)
    lam = 0.9
    right = lam * (Phi[:10].T @ (lam ** np.arange(9, -1, -1.0)[:, None] * Phi[:10])) + np.outer(Phi[10], Phi[10])
    batch = Phi[:11].T @ (lam ** np.arange(10, -1, -1.0)[:, None] * Phi[:11])
    np.testing.assert_allclose(right, batch, rtol=1e-12)
    literal = right - np.outer(Phi[10], Phi[10]) + np.outer(Phi[10], Phi[9])
    assert np.max(np.abs(literal - batch)) > 0.1
    assert np.max(np.abs(literal - literal.T)) > 0.1   # not even symmetric


def test_forgetting_tracks_and_lambda_trades_noise_for_speed():
    """Smaller lambda: faster after the jump, noisier when constant."""
    Phi, y, theta = ch7.tracking_problem()
    err = {}
    for lam in (1.0, 0.95, 0.8):
        th = idf.rls(Phi, y, lam=lam, p0=100.0).theta
        err[lam] = (np.linalg.norm(th[230] - theta[230]), np.std(th[120:190, 1]))
    assert err[0.8][0] < err[0.95][0] < err[1.0][0]          # tracking error after the step at 200
    assert err[0.8][1] > err[0.95][1] > err[1.0][1]          # estimate noise on a constant parameter


def test_windup_and_constant_trace_remedy():
    Phi, y, theta = ch7.tracking_problem(poor_excitation_from=200)
    plain = idf.rls(Phi, y, lam=0.95, p0=100.0)
    assert plain.trace_P[-1] > 1e3 * plain.trace_P[199], "trace P winds up without excitation"
    fixed = idf.rls(Phi, y, lam=0.95, p0=100.0, trace_P=1.0)
    assert fixed.trace_P.max() <= 1.0 + 1e-12
    # wound-up P is huge in the unexcited direction [1, -1]; constant trace keeps it bounded
    d = np.array([1.0, -1.0]) / np.sqrt(2)
    assert d @ plain.P[-1] @ d > 1e3 and d @ fixed.P[-1] @ d <= 1.0
    # while excited, the remedy still tracks as well as plain forgetting to within noise
    err_fixed = np.linalg.norm(fixed.theta[150:200] - theta[150:200], axis=1).mean()
    err_plain = np.linalg.norm(plain.theta[150:200] - theta[150:200], axis=1).mean()
    assert err_fixed < 2 * err_plain


def test_windup_directional_forgetting_remedy():
    """Directional forgetting forgets only along phi(k): no wind-up, no bound to choose."""
    Phi, y, theta = ch7.tracking_problem(poor_excitation_from=200)
    plain = idf.rls(Phi, y, lam=0.95, p0=100.0)
    dirf = idf.rls(Phi, y, lam=0.95, p0=100.0, forgetting="directional")
    d, e = np.array([1.0, -1.0]) / np.sqrt(2), np.array([1.0, 1.0])
    # the unexcited direction keeps its covariance (it does not grow); plain forgetting's explodes
    assert d @ dirf.P[-1] @ d <= 1.01 * (d @ dirf.P[199] @ d) and d @ plain.P[-1] @ d > 1e3
    assert dirf.trace_P[200:].max() <= dirf.trace_P[199] * 1.01
    # along the constantly repeated phi = [1, 1] the variance settles at 1 - lam
    assert abs(e @ dirf.P[-1] @ e - (1 - 0.95)) < 1e-6
    # and it stays positive definite over the 16 000-sample run that overflows plain forgetting
    Phi_l, y_l, _ = ch7.tracking_problem(N=16000, poor_excitation_from=200)
    long = idf.rls(Phi_l, y_l, lam=0.95, p0=100.0, forgetting="directional", store_P=False)
    assert np.all(np.isfinite(long.theta)) and np.linalg.eigvalsh(long.P[0]).min() > 0


def test_directional_forgetting_tracks_and_reduces_to_rls():
    Phi, y, theta = ch7.tracking_problem()
    err = {}
    for name, lam, f in (("none", 1.0, "exponential"), ("exp", 0.95, "exponential"), ("dir", 0.95, "directional")):
        res = idf.rls(Phi, y, lam=lam, p0=100.0, forgetting=f)
        err[name] = np.linalg.norm(res.theta - theta, axis=1)[len(Phi) // 2 + 20:].mean()
    # after the parameter jump: it forgets less than exponential forgetting, but tracks
    assert err["exp"] < err["dir"] < 0.5 * err["none"]
    a = idf.rls(Phi, y, lam=1.0, forgetting="directional")
    b = idf.rls(Phi, y, lam=1.0)
    assert np.allclose(a.theta, b.theta, atol=1e-12) and np.allclose(a.P, b.P, atol=1e-12)
    with pytest.raises(ValueError, match="^forgetting: must be one of"):
        idf.rls(Phi, y, forgetting="sliding")


def test_directional_step_matches_its_two_stage_definition(rng):
    """Closed form = forgetting P_bar = P + (1-lam)/lam P phi phi^T P / r, then the lam = 1 update."""
    A = rng.standard_normal((4, 4))
    P = A @ A.T + np.eye(4)
    phi, theta, eps, lam = rng.standard_normal(4), rng.standard_normal(4), 0.7, 0.9
    r = phi @ P @ phi
    P_bar = P + (1 - lam) / lam * np.outer(P @ phi, P @ phi) / r
    th_ref, P_ref = idf._rls_step(theta, P_bar, phi, eps, 1.0)
    th, P_new = idf._rls_step_directional(theta, P, phi, eps, lam)
    assert np.allclose(th, th_ref, atol=1e-12) and np.allclose(P_new, P_ref, atol=1e-12)
    # directions uncorrelated with phi^T theta keep their variance
    d = np.linalg.solve(P, rng.standard_normal(4))
    d -= (d @ P @ phi) / r * phi
    assert abs(d @ P_bar @ d - d @ P @ d) < 1e-10


def _jump_problem(seed, N=600, jump=300):
    rng = np.random.default_rng(seed)
    Phi = np.column_stack([rng.standard_normal(N), np.ones(N)])
    th = np.where(np.arange(N)[:, None] < jump, [1.0, 0.5], [2.0, -0.5])
    return Phi, np.einsum("ij,ij->i", Phi, th) + 0.1 * rng.standard_normal(N), th


def test_abrupt_change_detection_and_reset():
    """20 seeded runs: the jump at 300 is flagged within 10 samples, never before, and the
    reset estimate beats plain RLS at the end."""
    for seed in range(20):
        Phi, y, th = _jump_problem(seed)
        res = idf.rls_detect(Phi, y, 0.01, window=10, alpha=1e-4)
        assert res.alarms and all(a >= 300 for a in res.alarms) and res.alarms[0] < 310, res.alarms
        plain = idf.rls(Phi, y)
        assert np.linalg.norm(res.theta[-1] - th[-1]) < 0.2 * np.linalg.norm(plain.theta[-1] - th[-1])


def test_normalised_innovations_are_chi2_under_constant_parameters():
    """z = eps^2 / (sigma^2 (1 + phi^T P phi)) has mean 1 and variance 2 (chi-square(1)); over
    N = 3000 samples the mean is within 4 * sqrt(2 / N) = 0.10 of 1."""
    rng = np.random.default_rng(11)
    N = 3000
    Phi = np.column_stack([rng.standard_normal(N), np.ones(N)])
    y = Phi @ [1.0, 0.5] + 0.1 * rng.standard_normal(N)
    res = idf.rls_detect(Phi, y, 0.01, window=10, alpha=1e-6)
    assert res.alarms == []
    # rebuild z from the run: P(k-1) before each sample
    P_prev = np.concatenate([[1e4 * np.eye(2)], res.P[:-1]])
    z = res.innovation**2 / (0.01 * (1 + np.einsum("ki,kij,kj->k", Phi, P_prev, Phi)))
    assert abs(z[4:].mean() - 1) < 4 * np.sqrt(2 / N)


# ---------------------------------------------------------------------------------------
# 7.2.5 simplified estimators
# ---------------------------------------------------------------------------------------


@pytest.mark.seed_eq("7.21", "7.22", "7.23")
def test_recursive_cost_decomposition(rng):
    Phi, theta, y = _data(rng, m=20, n=3)
    Vk = lambda t, k: 0.5 * np.sum((y[:k] - Phi[:k] @ t) ** 2)  # noqa: E731
    k = 12
    th_k, th_k1 = idf.ls_estimate(Phi[:k], y[:k]), idf.ls_estimate(Phi[:k + 1], y[:k + 1])
    for th, kk in ((th_k, k), (th_k1, k + 1)):                                  # (7.21), (7.22)
        assert np.max(np.abs(numdiff.gradient(lambda t: Vk(t, kk), th))) < 1e-6
    t = rng.standard_normal(3)
    assert Vk(t, k + 1) == pytest.approx(Vk(t, k) + 0.5 * (y[k] - Phi[k] @ t) ** 2)  # (7.23)
    # the recursive solution of (7.23) is RLS from the batch at k
    th0, P0 = idf.rls_init_batch(Phi[:k], y[:k])
    np.testing.assert_allclose(idf.rls(Phi[k:k + 1], y[k:k + 1], theta0=th0, P0=P0).theta[0], th_k1, rtol=1e-9)


@pytest.mark.seed_eq("7.24", "7.25", "7.26", "7.27", "7.28")
def test_projection_solves_the_constrained_problem(rng):
    """(7.28) is the KKT solution of min |theta - theta(k)|^2/2 s.t. y = phi^T theta; checked
    against an independent KKT solve and against cvxpy."""
    import cvxpy as cp

    for _ in range(5):
        th_k, phi, yk = rng.standard_normal(4), rng.standard_normal(4), float(rng.standard_normal())
        new = idf.projection_step(th_k, phi, yk)
        kkt = np.block([[np.eye(4), phi[:, None]], [phi[None, :], np.zeros((1, 1))]])
        sol = np.linalg.solve(kkt, np.concatenate([th_k, [yk]]))
        np.testing.assert_allclose(new, sol[:4], rtol=1e-10)
        assert abs(yk - phi @ new) < 1e-12                                 # (7.27), i.e. (7.25) is zero
        x = cp.Variable(4)
        cp.Problem(cp.Minimize(0.5 * cp.sum_squares(x - th_k)), [phi @ x == yk]).solve()
        np.testing.assert_allclose(new, x.value, atol=1e-6)
        # (7.24): any other point on the constraint is farther from theta(k)
        other = new + 0.1 * (np.eye(4)[0] - phi * phi[0] / (phi @ phi))   # moved along the constraint
        assert abs(yk - phi @ other) < 1e-12
        assert np.linalg.norm(other - th_k) > np.linalg.norm(new - th_k)
    # (7.26) is an approximation: it differs from the RLS solution of (7.23)
    Phi, theta, y = _data(rng, m=10, n=3)
    th0, P0 = idf.rls_init_batch(Phi[:6], y[:6])
    assert np.linalg.norm(idf.projection_step(th0, Phi[6], y[6]) - idf.ls_estimate(Phi[:7], y[:7])) > 1e-3
    with pytest.raises(ValueError, match="phi: must be nonzero"):
        idf.projection_step(th0, np.zeros(3), 1.0)


@pytest.mark.seed_eq("7.29")
def test_projection_gamma_condition():
    """Noise-free data. Per step, |err+|^2 - |err|^2 = -gamma e^2/(alpha+r) (2 - gamma r/(alpha+r)),
    r = phi^T phi: non-increasing for 0 < gamma < 2; gamma = 2 (alpha -> 0) does not converge,
    gamma > 2 diverges."""
    Phi, y = ch7.projection_problem(sigma=0.0)
    theta = ch7.PROJ_THETA
    for gamma, alpha in ((0.5, 0.1), (1.0, 1e-6), (1.9, 1e-6), (1.0, 10.0)):
        th = idf.projection(Phi, y, gamma=gamma, alpha=alpha)
        err = np.linalg.norm(th - theta, axis=1)
        assert np.all(np.diff(err) <= 1e-12) and err[-1] < 1e-3, (gamma, alpha, err[-1])
        prev = np.concatenate([[np.zeros(3)], th[:-1]])
        e = y - np.einsum("ij,ij->i", Phi, prev)
        r = np.einsum("ij,ij->i", Phi, Phi)
        lhs = np.sum((th - theta) ** 2, axis=1) - np.sum((prev - theta) ** 2, axis=1)
        np.testing.assert_allclose(lhs, -gamma * e**2 / (alpha + r) * (2 - gamma * r / (alpha + r)), atol=1e-10)
    err2 = np.linalg.norm(idf.projection(Phi, y, gamma=2.0, alpha=1e-9, strict=False)[-1] - theta)
    err25 = np.linalg.norm(idf.projection(Phi, y, gamma=2.5, alpha=1e-9, strict=False)[-1] - theta)
    assert err2 > 0.5 * np.linalg.norm(theta)          # no convergence: the error norm is preserved
    assert err25 > 1e6                                  # divergence


@pytest.mark.seed_eq("7.30")
def test_stochastic_approximation(rng):
    # one step is the formula of (7.30)
    Phi, theta, y = _data(rng, m=6, n=3)
    sa = idf.stochastic_approximation(Phi, y)
    S = np.sum(Phi[:4] ** 2)
    np.testing.assert_allclose(sa[3], sa[2] + Phi[3] * (y[3] - Phi[3] @ sa[2]) / S, rtol=1e-12)
    # for n = 1 the scalar gain is exactly (Phi^T Phi)^-1: SA equals batch LS at every k
    Phi1, _, y1 = _data(rng, m=30, n=1)
    sa1 = idf.stochastic_approximation(Phi1, y1)
    for k in (1, 10, 30):
        np.testing.assert_allclose(sa1[k - 1], idf.ls_estimate(Phi1[:k], y1[:k]), rtol=1e-10)


def test_lms_step_condition_depends_on_signal_level():
    """LMS converges in the mean iff 0 < gamma < 2 / lambda_max(E[phi phi^T]) = 2/4 here."""
    Phi, y = ch7.projection_problem(sigma=0.0)
    ok = idf.lms(Phi, y, gamma=0.1)
    assert np.linalg.norm(ok[-1] - ch7.PROJ_THETA) < 1e-3
    bad = idf.lms(Phi, y, gamma=0.7)
    assert np.linalg.norm(bad[-1] - ch7.PROJ_THETA) > 1e3


# ---------------------------------------------------------------------------------------
# 7.2.6 model structures
# ---------------------------------------------------------------------------------------


def _chi2_ok(th_hat, th, Phi, sigma, p=0.999):
    """Normalised error (th_hat - th)^T Phi^T Phi (th_hat - th) / sigma^2 ~ chi-square(n)."""
    d = th_hat - th
    return d @ (Phi.T @ Phi) @ d / sigma**2 < scipy.stats.chi2.ppf(p, th.size)


@pytest.mark.seed_eq("7.31")
def test_fir_identification(rng):
    b = np.array([0.0, 0.5, 0.3, 0.15, 0.075])         # a delayed, decaying impulse response
    u = rng.standard_normal(500)
    e = 0.05 * rng.standard_normal(500)
    y = idf.simulate_armax([], b, u, e)
    np.testing.assert_allclose(y, scipy.signal.lfilter(np.r_[0.0, b], [1.0], u) + e, atol=1e-12)
    Phi, Y = idf.fir_regression(u, y, 5)
    assert Phi.shape == (495, 5)
    np.testing.assert_array_equal(Phi[0], u[4::-1])
    assert _chi2_ok(idf.ls_estimate(Phi, Y), b, Phi, 0.05)


@pytest.mark.seed_eq("7.32")
def test_arx_simulation_and_identification(rng):
    a, b = np.array([-1.5, 0.7]), np.array([1.0, 0.5])
    u = rng.standard_normal(800)
    e = 0.1 * rng.standard_normal(800)
    y = idf.simulate_armax(a, b, u, e)
    ref = scipy.signal.lfilter(np.r_[0.0, b], np.r_[1.0, a], u) + scipy.signal.lfilter([1.0], np.r_[1.0, a], e)
    np.testing.assert_allclose(y, ref, atol=1e-10)
    Phi, Y = idf.arx_regression(y, u, 2, 2)
    assert _chi2_ok(idf.ls_estimate(Phi, Y), np.r_[a, b], Phi, 0.1)
    # noise free: exact recovery
    y0 = idf.simulate_armax(a, b, u)
    Phi0, Y0 = idf.arx_regression(y0, u, 2, 2)
    np.testing.assert_allclose(idf.ls_estimate(Phi0, Y0), np.r_[a, b], atol=1e-9)


def test_arx_index_when_deg_b_below_n_minus_1(rng):
    """Erratum 7-6: A(q) = q^2 + a1 q + a2, B(q) = b1 (m = 1) gives y(k) = -a1 y(k-1) - a2 y(k-2)
    + b1 u(k-2): the delay is n - m + 1 = 2, not the u(k-1) of the seed's (7.32)."""
    import control

    a1, a2, b1 = -1.2, 0.5, 0.8
    u = rng.standard_normal(60)
    G = control.TransferFunction([b1], [1.0, a1, a2], dt=1)       # B(z)/A(z) in positive powers
    _, y_ref = control.forced_response(G, T=np.arange(60), U=u)
    y_right = idf.simulate_armax([a1, a2], [0.0, b1], u)           # b1 u(k-2)
    y_seed = idf.simulate_armax([a1, a2], [b1], u)                 # b1 u(k-1), the seed's reading
    np.testing.assert_allclose(y_right, y_ref, atol=1e-10)
    assert np.max(np.abs(y_seed - y_ref)) > 0.1


def test_nonlinear_in_regressor_model(rng):
    a, b1, b2 = -0.6, 1.0, 0.4
    u = rng.uniform(-2, 2, 300)
    y = np.zeros(300)
    for k in range(2, 300):
        y[k] = -a * y[k - 1] + b1 * u[k - 1] + b2 * np.sin(u[k - 2])
    Phi, Y = idf.nonlinear_regression(y, u)
    np.testing.assert_allclose(idf.ls_estimate(Phi, Y), [a, b1, b2], atol=1e-10)


def _armax_trial(seed, N=1000):
    rr = np.random.default_rng([2026, seed])
    u = rr.choice([-1.0, 1.0], N)
    e = 0.5 * rr.standard_normal(N)
    return idf.simulate_armax([-0.8], [1.0], u, e, [0.7]), u, e


@pytest.mark.seed_eq("7.33")
def test_armax_simulation_matches_lfilter(rng):
    a, b, c = [-0.8], [1.0], [0.7]
    u, e = rng.standard_normal(300), rng.standard_normal(300)
    ref = (scipy.signal.lfilter([0.0, 1.0], [1.0, -0.8], u)
           + scipy.signal.lfilter([1.0, 0.7], [1.0, -0.8], e))
    np.testing.assert_allclose(idf.simulate_armax(a, b, u, e, c), ref, atol=1e-10)
    # the seed's expansion of (7.33) without the e(k) term is a different signal (erratum 7-7)
    seed_literal = idf.simulate_armax(a, b, u, e, c) - scipy.signal.lfilter([1.0], [1.0, -0.8], e)
    assert np.max(np.abs(seed_literal - ref)) > 0.5


@pytest.mark.seed_eq("7.33", "7.34")
def test_plain_ls_biased_extended_ls_not():
    """T = 60 trials of N = 1000 samples of y(k) - 0.8 y(k-1) = u(k-1) + e(k) + 0.7 e(k-1).

    Plain LS converges to a1 - c1 sigma^2 / E[y^2] = -0.8381 (ls_limit_first_order_armax);
    ELS (posterior residuals) is consistent. Both means are compared with their limits within 4 SE + 2/N (the
    O(1/N) finite-sample bias of these recursive/batch estimators), and the LS bias is
    shown to exceed 10 SE.
    """
    T, N = 60, 1000
    ls, els, prior = [], [], []
    for s in range(T):
        y, u, _ = _armax_trial(s, N)
        Phi, Y = idf.arx_regression(y, u, 1, 1)
        ls.append(idf.ls_estimate(Phi, Y))
        els.append(idf.extended_ls(y, u, 1, 1, 1).final)
        prior.append(idf.extended_ls(y, u, 1, 1, 1, residual="prior").final)
    ls, els, prior = np.array(ls), np.array(els), np.array(prior)
    limit = idf.ls_limit_first_order_armax(-0.8, 1.0, 0.7, 0.5, 1.0)
    se_ls = ls.std(axis=0, ddof=1) / np.sqrt(T)
    se_els = els.std(axis=0, ddof=1) / np.sqrt(T)
    assert abs(ls[:, 0].mean() - limit[0]) < 4 * se_ls[0] + 2 / N
    assert abs(ls[:, 0].mean() - (-0.8)) > 10 * se_ls[0]
    assert np.all(np.abs(els.mean(axis=0) - [-0.8, 1.0, 0.7]) < 4 * se_els + 2 / N)
    # the seed's a priori residuals (7.34): A and B are fine, C converges much more slowly
    se_prior = prior.std(axis=0, ddof=1) / np.sqrt(T)
    assert np.all(np.abs(prior[:, :2].mean(axis=0) - [-0.8, 1.0]) < 4 * se_prior[:2] + 2 / N)
    assert np.mean(np.abs(prior[:, 2] - 0.7)) > 2 * np.mean(np.abs(els[:, 2] - 0.7))


def test_recursive_ml_consistent_and_posterior_els():
    """T = 30 trials: RML and ELS with posterior residuals recover [a1, b1, c1] within 4 SE + 2/N."""
    T, N = 30, 1000
    rml, elsp = [], []
    for s in range(T):
        y, u, _ = _armax_trial(100 + s, N)
        rml.append(idf.recursive_ml(y, u, 1, 1, 1).final)
        elsp.append(idf.extended_ls(y, u, 1, 1, 1).final)
    for est in (np.array(rml), np.array(elsp)):
        se = est.std(axis=0, ddof=1) / np.sqrt(T)
        assert np.all(np.abs(est.mean(axis=0) - [-0.8, 1.0, 0.7]) < 4 * se + 2 / N), est.mean(axis=0)


# ---------------------------------------------------------------------------------------
# 7.2.7 excitation
# ---------------------------------------------------------------------------------------


def test_prbs_is_maximal_length():
    for bits in (3, 4, 5, 7):
        s = idf.prbs(bits, 2)
        M = 2**bits - 1
        assert s.size == 2 * M and set(np.unique(s)) == {-1.0, 1.0}
        np.testing.assert_array_equal(s[:M], s[M:])
        # circular autocorrelation 1 at lag 0 and -1/M elsewhere
        r = np.array([np.mean(s[:M] * np.roll(s[:M], k)) for k in range(M)])
        np.testing.assert_allclose(r[1:], -1 / M, atol=1e-12)


def test_persistent_excitation_orders():
    N = 630
    rng = np.random.default_rng(4)
    assert idf.pe_order(np.ones(N), 10) == 1                          # step
    assert idf.pe_order(np.sin(0.3 * np.arange(N)), 10) == 2          # sinusoid
    assert idf.pe_order(idf.prbs(4, 42), 20) == 15                    # PRBS of period M = 15
    assert idf.pe_order(idf.prbs(3, 90), 20) == 7
    assert idf.pe_order(rng.standard_normal(N), 20) == 20             # white noise: any order
    # the excitation matrix tends to the Toeplitz matrix of the autocovariance
    u = rng.standard_normal(20000)
    np.testing.assert_allclose(idf.excitation_matrix(u, 4), np.eye(4), atol=4 * 4 / np.sqrt(20000))


def test_fir_with_insufficient_excitation_is_reported(rng):
    b = np.array([0.5, 0.3, 0.15, 0.075])
    u = np.sin(0.3 * np.arange(400))                                   # PE of order 2 only
    y = idf.simulate_armax([], b, u)
    Phi, Y = idf.fir_regression(u, y, 4)
    with pytest.raises(ValueError, match="excitation condition fails.*rank 2 of n=4"):
        idf.ls_estimate(Phi, Y)
    # a white-noise input identifies the same FIR exactly
    u = rng.standard_normal(400)
    Phi, Y = idf.fir_regression(u, idf.simulate_armax([], b, u), 4)
    np.testing.assert_allclose(idf.ls_estimate(Phi, Y), b, atol=1e-10)


# ---------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------


def test_bad_input_raises_clear_errors(rng):
    Phi, theta, y = _data(rng, m=20, n=3)
    for lam in (0.0, -0.5, 1.01):
        with pytest.raises(ValueError, match="^lam: must be"):
            idf.rls(Phi, y, lam=lam)
    with pytest.raises(ValueError, match="^lam"):
        idf.extended_ls(y, y, 1, 1, 1, lam=1.5)
    for gamma in (0.0, 2.0, 2.5, -1.0):
        with pytest.raises(ValueError, match="^gamma: must be"):
            idf.projection(Phi, y, gamma=gamma)
    for alpha in (0.0, -1.0):
        with pytest.raises(ValueError, match="^alpha: must be >"):
            idf.projection(Phi, y, alpha=alpha)
    with pytest.raises(ValueError, match="^y: must have one entry per row"):
        idf.ls_estimate(Phi, y[:-1])
    with pytest.raises(ValueError, match="signals must have equal lengths"):
        idf.arx_regression(y, y[:-2], 1, 1)
    with pytest.raises(ValueError, match="^w: must have one weight"):
        idf.ls_estimate(Phi, y, np.ones(5))
    with pytest.raises(ValueError, match="^w: all weights must be > 0"):
        idf.ls_estimate(Phi, y, np.r_[0.0, np.ones(19)])
    bad = y.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match="^y: must be finite"):
        idf.rls(Phi, bad)
    badPhi = Phi.copy()
    badPhi[0, 0] = np.inf
    with pytest.raises(ValueError, match="^Phi: must be finite"):
        idf.ls_estimate(badPhi, y)
    with pytest.raises(ValueError, match="^Phi: needs at least as many rows"):
        idf.ls_estimate(Phi[:2], y[:2])
    collinear = np.column_stack([Phi[:, 0], Phi[:, 1], Phi[:, 0] + Phi[:, 1]])
    with pytest.raises(ValueError, match="^Phi: excitation condition fails"):
        idf.ls_estimate(collinear, y)
    with pytest.raises(ValueError, match="^P0: must be positive definite"):
        idf.rls(Phi, y, P0=-np.eye(3))
    with pytest.raises(ValueError, match="^lms|^gamma"):
        idf.lms(Phi, y, gamma=0.0)


def test_rls_without_stored_covariances_is_the_same_run(rng):
    Phi, theta, y = _data(rng, m=60, n=3)
    full, lean = idf.rls(Phi, y, lam=0.97), idf.rls(Phi, y, lam=0.97, store_P=False)
    np.testing.assert_array_equal(full.theta, lean.theta)
    np.testing.assert_array_equal(full.trace_P, lean.trace_P)
    assert lean.P.shape == (1, 3, 3)
    np.testing.assert_array_equal(lean.P[0], full.P[-1])


def test_pe_order_of_zero_input_and_detection_arguments(rng):
    assert idf.pe_order(np.zeros(50), 5) == 0
    Phi, theta, y = _data(rng, m=40, n=2)
    with pytest.raises(ValueError, match="^sigma2: must be >"):
        idf.rls_detect(Phi, y, 0.0)
    with pytest.raises(ValueError, match="^alpha: must be <"):
        idf.rls_detect(Phi, y, 0.01, alpha=1.0)
    with pytest.raises(ValueError, match="^window: must be <="):
        idf.rls_detect(Phi, y, 0.01, window=41)
    with pytest.raises(ValueError, match="^residual: must be"):
        idf.extended_ls(y, y, 1, 1, 1, residual="both")


def test_windup_overflow_is_reported_not_returned_as_nan():
    """0.95^-k overflows after ~14000 unexcited samples: rls raises instead of returning NaN."""
    Phi, y, _ = ch7.tracking_problem(N=16000, poor_excitation_from=200)
    with pytest.raises(ValueError, match="^lam: covariance wind-up: trace P overflowed at sample 14"):
        idf.rls(Phi, y, lam=0.95, p0=100.0, store_P=False)
    ok = idf.rls(Phi, y, lam=0.95, p0=100.0, trace_P=1.0, store_P=False)
    assert np.all(np.isfinite(ok.theta)) and ok.trace_P.max() <= 1.0 + 1e-12


def test_stability_step_down_test_agrees_with_the_roots():
    """RML's per-sample stability test of C_hat (Schur-Cohn step-down) against ``np.roots``, on
    seeded random polynomials of degree 1 to 5 away from the unit circle."""
    from helpers.identification import _stable_poly

    rng = np.random.default_rng(7)
    checked = 0
    for n in range(1, 6):
        for _ in range(300):
            c = rng.uniform(-2.0, 2.0, n) * rng.choice([0.3, 1.0, 2.0])
            radius = np.max(np.abs(np.roots(np.concatenate([[1.0], c]))))
            if abs(radius - 1.0) > 1e-9:
                assert _stable_poly(c) == (radius < 1.0), c
                checked += 1
    assert checked > 1400 and _stable_poly(np.array([]))
