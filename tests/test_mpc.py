"""Chapter 6.1.1: the MPC constraint forms (6.1)-(6.3) equal the elementwise limits they encode."""

import numpy as np
import pytest

from helpers import mpc


def _random_case(rng, n=3, m=2, r=4):
    F = rng.standard_normal((r, n))
    f = rng.uniform(0.5, 2.0, r)
    u_min, u_max = -rng.uniform(0.5, 1.5, m), rng.uniform(0.5, 1.5, m)
    du_min, du_max = -rng.uniform(0.1, 0.5, m), rng.uniform(0.1, 0.5, m)
    return F, f, u_min, u_max, du_min, du_max


@pytest.mark.seed_eq("6.1")
def test_input_bounds_equal_elementwise_limits():
    rng = np.random.default_rng(61)
    u_min, u_max = np.array([-1.0, 0.0]), np.array([2.0, 0.5])
    G, h = mpc.input_bounds(u_min, u_max)
    np.testing.assert_array_equal(G, [[-1, 0], [0, -1], [1, 0], [0, 1]])
    for u in rng.uniform(-3, 3, size=(2000, 2)):
        assert mpc.satisfies(G, u, h) == bool(np.all((u_min <= u) & (u <= u_max)))


@pytest.mark.seed_eq("6.2", "6.3")
def test_augmented_form_encodes_all_three_kinds_of_constraint():
    """2000 random (x, u(k-1), u(k)) per case: (6.3) holds exactly when (6.1), (6.2) and the
    seed's rate limits hold, checked one by one."""
    rng = np.random.default_rng(63)
    for _ in range(5):
        F, f, u_min, u_max, du_min, du_max = _random_case(rng)
        Ft, E, e = mpc.augmented_constraints(F, f, u_min, u_max, du_min, du_max)
        n, m = F.shape[1], u_min.size
        assert Ft.shape == (2 * m + F.shape[0] + 2 * m, n + m) and E.shape == (Ft.shape[0], m)
        agree = 0
        for _ in range(2000):
            x, u_prev, u = rng.uniform(-2, 2, n), rng.uniform(-1.5, 1.5, m), rng.uniform(-1.5, 1.5, m)
            lhs = Ft @ np.concatenate([x, u_prev]) + E @ u
            combined = bool(np.all(lhs <= e))
            direct = (np.all((u_min <= u) & (u <= u_max)) and np.all(F @ x <= f)
                      and np.all((du_min <= u - u_prev) & (u - u_prev <= du_max)))
            assert combined == bool(direct)
            agree += combined
        assert 0 < agree < 2000  # both outcomes occurred, so the check is not vacuous


def test_without_rate_limits_and_bad_input():
    F, f = np.eye(2), np.ones(2)
    Ft, E, e = mpc.augmented_constraints(F, f, [-1.0], [1.0])
    assert Ft.shape == (4, 3) and E.shape == (4, 1) and e.shape == (4,)
    with pytest.raises(ValueError, match="u_max: must be >= u_min"):
        mpc.input_bounds([1.0], [0.0])
    with pytest.raises(ValueError, match="du_min, du_max: give both"):
        mpc.augmented_constraints(F, f, [-1.0], [1.0], du_min=[-0.1])
    with pytest.raises(ValueError, match="f: must have 2 entries"):
        mpc.augmented_constraints(F, [1.0], [-1.0], [1.0])


# =====================================================================================
# Condensed prediction, DP = batch QP = Riccati, DARE terminal cost
# =====================================================================================

import cvxpy as cp  # noqa: E402  (test-only oracle)

from helpers import lqr, qp  # noqa: E402
from helpers import optimization as opt  # noqa: E402


def _random_plant(rng, n, m, unstable):
    """A random plant with spectral radius about 0.9 (stable) or 1.2 (unstable)."""
    A = rng.standard_normal((n, n))
    A *= (1.2 if unstable else 0.9) / np.max(np.abs(np.linalg.eigvals(A)))
    return A, rng.standard_normal((n, m))


def test_prediction_matrices_equal_the_simulated_model():
    rng = np.random.default_rng(1)
    A, B = _random_plant(rng, 3, 2, True)
    Bd = rng.standard_normal((3, 1))
    N = 9
    pr = mpc.prediction_matrices(A, B, N, Bd)
    x0, U, d = rng.standard_normal(3), rng.standard_normal((N, 2)), rng.standard_normal(1)
    x, X = x0, []
    for k in range(N):
        x = A @ x + B @ U[k] + Bd @ d
        X.append(x)
    np.testing.assert_allclose(pr.Phi @ x0 + pr.Gamma @ U.ravel() + pr.Gamma_d @ d, np.concatenate(X), rtol=1e-12, atol=1e-12)


@pytest.mark.seed_eq("6.4", "6.5", "6.6", "6.7")
@pytest.mark.parametrize("seed", range(6))
def test_dp_equals_batch_qp_equals_riccati_to_1e10(seed):
    """Three independent computations of the finite LQR (6.6): the seed's DP (stage Schur
    complements, u = K x), the batch QP through the solver (condensed Hessian, DAQP) and the
    Riccati recursion (5.25) (u = -K x); also chapter 5's costate solution. Relative 1e-10."""
    rng = np.random.default_rng(100 + seed)
    n, m, N = 3, 2, 12
    A, B = _random_plant(rng, n, m, unstable=seed % 2 == 1)
    G = rng.standard_normal((n, n))
    Q, R, P_f = G @ G.T + 0.1 * np.eye(n), np.diag([0.5, 2.0]), 2 * np.eye(n)
    x0 = rng.standard_normal(n)
    K_dp, Pi = mpc.dp_finite_lqr(A, B, Q, R, P_f, N)
    fh = lqr.dlqr_finite(A, B, Q, R, P_f, N)
    sol = mpc.LinearMPC(A, B, Q, R, N, P_f=P_f).solve(x0)
    xc, uc, _ = lqr.costate_solution(A, B, Q, R, P_f, N, x0)
    u_dp = lqr.simulate_feedback(A, B, -K_dp, x0)[1]       # the DP's u = K_k x is -K(k) x in lqr's sign
    scale = np.abs(u_dp).max()
    np.testing.assert_allclose(K_dp, -fh.K, rtol=0, atol=1e-10 * np.abs(fh.K).max())
    np.testing.assert_allclose(Pi, fh.S, rtol=0, atol=1e-10 * np.abs(fh.S).max())
    np.testing.assert_allclose(sol.U, u_dp, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(uc, u_dp, rtol=0, atol=1e-10 * scale)
    assert sol.cost == pytest.approx(0.5 * x0 @ Pi[0] @ x0, rel=1e-10)


@pytest.mark.parametrize("unstable", [False, True])
def test_dare_terminal_cost_first_move_is_lqr_for_every_horizon(unstable):
    """With P_f from the DARE and no active constraint, u(0) = -K_LQR x0 and V = 1/2 x0^T P x0
    for N = 1..30 (the tail cost is exactly the infinite-horizon cost to go); with P_f = 0 it is not."""
    rng = np.random.default_rng(7 + unstable)
    A, B = _random_plant(rng, 4, 2, unstable)
    Q, R = np.eye(4), 0.3 * np.eye(2)
    K, S, _ = lqr.dlqr(A, B, Q, R)
    x0 = rng.standard_normal(4)
    for N in range(1, 31):
        sol = mpc.LinearMPC(A, B, Q, R, N, u_min=-1e3, u_max=1e3).solve(x0)
        assert sol.active_counts.sum() == 0
        np.testing.assert_allclose(sol.u0, -K @ x0, rtol=1e-9, atol=1e-9 * np.abs(K @ x0).max())
        assert sol.cost == pytest.approx(0.5 * x0 @ S @ x0, rel=1e-9)
    short = mpc.LinearMPC(A, B, Q, R, 2, P_f=np.zeros((4, 4))).solve(x0)
    assert np.abs(short.u0 + K @ x0).max() > 1e-3


def test_sparse_form_equals_condensed_form():
    mpc_c, x0 = mpc.two_mass_problem(15)
    mpc_s, _ = mpc.two_mass_problem(15, formulation="sparse")
    a, b = mpc_c.solve(x0), mpc_s.solve(x0)
    np.testing.assert_allclose(b.U, a.U, atol=1e-9)
    assert b.cost == pytest.approx(a.cost, rel=1e-10)
    assert sorted(a.active) == sorted(b.active)
    np.testing.assert_allclose(b.qp.z[-15 * 4:], a.X[1:].ravel(), atol=1e-9)  # the sparse form's own states


# =====================================================================================
# Against cvxpy (test-only oracle)
# =====================================================================================


def _cvxpy_mpc(c: mpc.LinearMPC, x0, u_prev):
    """The same MPC as a cvxpy problem (states and inputs as variables, the model as equalities).

    Conventions that differ: none in the cost (both 1/2 sums, the same P_f); cvxpy's slack is
    per soft row, like ours."""
    n, m, N = c.n, c.m, c.N
    X, U = cp.Variable((N + 1, n)), cp.Variable((N, m))
    eps = cp.Variable(c._soft_rows.size, nonneg=True) if c._soft_rows.size else None
    cons = [X[0] == x0]
    cost = 0
    for k in range(N):
        cons.append(X[k + 1] == c.A @ X[k] + c.B @ U[k])
        cost += 0.5 * cp.quad_form(X[k], c.Q) + 0.5 * cp.quad_form(U[k], c.R)
        fin = np.isfinite(c.u_max)
        if fin.any():
            cons += [U[k][fin] <= c.u_max[fin], U[k][fin] >= c.u_min[fin]]
        if c.has_rate:
            prev = u_prev if k == 0 else U[k - 1]
            cons += [U[k] - prev <= c.du_max, U[k] - prev >= c.du_min]
        for i in range(c.r):
            rhs = c.f[i]
            if c.soft[i]:
                rhs = rhs + eps[list(c._soft_rows).index(i)]
            cons.append(c.F[i] @ X[k + 1] <= rhs)
    cost += 0.5 * cp.quad_form(X[N], c.P_f)
    penalty = 0 if eps is None else c.rho * cp.sum(eps) + 0.5 * c.sigma * cp.sum_squares(eps)
    prob = cp.Problem(cp.Minimize(cost + penalty), cons)
    prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-11, tol_gap_rel=1e-11, tol_feas=1e-11)
    return prob, U.value, X.value, (None if eps is None else eps.value)


def _random_feasible_problem(rng, unstable, soft=False):
    """Random plant, weights and bounds; x0 drawn inside the state box until the hard problem is feasible."""
    n, m = 3, 2
    A, B = _random_plant(rng, n, m, unstable)
    G = rng.standard_normal((n, n))
    Q, R = G @ G.T + 0.1 * np.eye(n), np.diag(rng.uniform(0.1, 1.0, m))
    u_lim, du_lim = rng.uniform(0.3, 1.0, m), rng.uniform(0.1, 0.4, m)
    x_lim = rng.uniform(1.0, 2.0, n)
    F, f = mpc.state_bounds(-x_lim, x_lim)
    N = int(rng.integers(5, 16))
    c = mpc.LinearMPC(A, B, Q, R, N, u_min=-u_lim, u_max=u_lim, du_min=-du_lim, du_max=du_lim, F=F, f=f, soft=soft)
    for _ in range(200):
        x0 = rng.uniform(-1, 1, n) * x_lim * 0.9
        u_prev = rng.uniform(-1, 1, m) * u_lim
        try:
            return c, x0, u_prev, c.solve(x0, u_prev)
        except mpc.InfeasibleError:
            continue
    raise AssertionError("no feasible start found")


@pytest.mark.parametrize("seed", range(12))
def test_against_cvxpy_on_random_feasible_problems(seed):
    """Objective to 1e-6 relative, our constraint violation below 1e-8, and the first move
    within the strong-convexity bound |U - U*| <= sqrt(2 (V(U_cvx) - V*) / mu) + 1e-6, mu the
    smallest eigenvalue of the condensed Hessian (the QP has a unique minimiser because R > 0,
    so the bound holds even where the multipliers are not unique)."""
    rng = np.random.default_rng(seed)
    c, x0, u_prev, sol = _random_feasible_problem(rng, unstable=seed % 2 == 1, soft=seed % 3 == 0)
    prob, U_cvx, X_cvx, _ = _cvxpy_mpc(c, x0, u_prev)
    assert prob.status == "optimal"
    V_ours = sol.cost + c.rho * sol.slack.sum() + 0.5 * c.sigma * sol.slack @ sol.slack
    assert V_ours == pytest.approx(prob.value, rel=1e-6)
    X = sol.X
    du = np.diff(np.vstack([u_prev, sol.U]), axis=0)
    viol = max(np.max(np.abs(sol.U) - c.u_max), np.max(np.abs(du) - c.du_max),
               np.max(X[1:] @ c.F.T - c.f - (np.max(sol.slack) if c.soft.any() else 0)))
    assert viol < 1e-8
    mu = np.linalg.eigvalsh(c._H)[0]
    gap = max(prob.value - V_ours, 0.0)
    assert np.abs(U_cvx[0] - sol.u0).max() <= np.sqrt(2 * gap / mu) + 1e-6


def test_kkt_conditions_hold_at_the_active_set_solution():
    """DAQP's active set and multipliers satisfy (5.18)-(5.22) of 5.1.3 to rounding; the active
    rows are exactly those where a bound holds with equality and the multiplier is nonzero."""
    c, x0 = mpc.two_mass_problem(20)
    sol = c.solve(x0)
    fz, up, lo = c.qp_data(x0)
    res = qp.kkt_report(c._H, fz, c._A_rows, up, lo, sol.qp.z, sol.qp.lam, n_simple=c._n_simple)
    assert res["n_active"] == len(sol.qp.active) > 5
    for key in ("stationarity", "complementarity", "primal", "dual"):
        assert res[key] < 1e-9, key
    G = np.vstack([np.eye(c._H.shape[0])[:c._n_simple], c._A_rows])
    Gz = G @ sol.qp.z
    act = sol.qp.active
    assert np.all(np.minimum(np.abs(Gz[act] - up[act]), np.abs(Gz[act] - lo[act])) < 1e-9)


# =====================================================================================
# Soft constraints, infeasibility
# =====================================================================================


def _velocity_limited():
    A, B = lqr.c2d(np.array([[0, 1.0], [0, 0]]), np.array([[0], [1.0]]), 0.1)
    F, f = mpc.state_bounds([-np.inf, -0.5], [np.inf, 0.5])
    kw = dict(u_min=-1, u_max=1, du_min=-0.2, du_max=0.2, F=F, f=f, state_names=["p", "v"])
    return A, B, kw


def test_infeasible_hard_problem_names_the_constraint_and_the_least_violation():
    """v(0) = 0.49 m/s, u(-1) = 1 N, |du| <= 0.2 N per 0.1 s: the speed must keep rising to
    0.49 + 0.1 (0.8 + 0.6 + 0.4 + 0.2) = 0.69 m/s, so 'v <= 0.5' is exceeded by at least 0.19 at k = 4, 5."""
    A, B, kw = _velocity_limited()
    c = mpc.LinearMPC(A, B, np.diag([1, 0.1]), [[0.1]], 20, **kw)
    with pytest.raises(mpc.InfeasibleError, match=r"x0: the hard MPC problem is infeasible.*'v <= 0.5'.*k=1\.\.8") as exc:
        c.solve([3.0, 0.49], u_prev=[1.0])
    name, viol, steps = exc.value.diagnosis[0]
    assert name == "v <= 0.5" and viol == pytest.approx(0.19, abs=1e-6) and steps == tuple(range(1, 9))


def test_soft_constraints_give_a_move_and_say_what_was_softened():
    A, B, kw = _velocity_limited()
    soft = mpc.LinearMPC(A, B, np.diag([1, 0.1]), [[0.1]], 20, soft=True, **kw)
    sol = soft.solve([3.0, 0.49], u_prev=[1.0])
    (name, eps, steps), = sol.softened
    assert name == "v <= 0.5" and eps == pytest.approx(0.19, abs=1e-6) and steps == (1, 2, 3, 4, 5, 6, 7, 8)
    assert sol.u0[0] == pytest.approx(0.8)                      # brake as fast as the rate limit allows
    assert sol.active_counts[mpc.KINDS.index("slack")] == 1


@pytest.mark.parametrize("seed", range(5))
def test_exact_penalty_soft_equals_hard_when_feasible(seed):
    rng = np.random.default_rng(50 + seed)
    c, x0, u_prev, hard = _random_feasible_problem(rng, unstable=True)
    soft = mpc.LinearMPC(c.A, c.B, c.Q, c.R, c.N, u_min=c.u_min, u_max=c.u_max, du_min=c.du_min,
                         du_max=c.du_max, F=c.F, f=c.f, soft=True)
    s = soft.solve(x0, u_prev)
    assert s.softened == [] and s.needed_rho < soft.rho
    np.testing.assert_allclose(s.U, hard.U, atol=1e-8)


def test_a_too_small_penalty_is_not_exact():
    """rho below the multiplier sum: the soft solution leaves the feasible set although the hard problem is feasible."""
    A, B, kw = _velocity_limited()
    hard = mpc.LinearMPC(A, B, np.diag([1, 0.1]), [[0.1]], 20, **kw).solve([-3.0, 0.4])
    need = mpc.LinearMPC(A, B, np.diag([1, 0.1]), [[0.1]], 20, soft=True, **kw).solve([-3.0, 0.4]).needed_rho
    assert need > 1
    weak = mpc.LinearMPC(A, B, np.diag([1, 0.1]), [[0.1]], 20, soft=True, rho=0.2 * need, **kw).solve([-3.0, 0.4])
    assert weak.softened and weak.cost < hard.cost


# =====================================================================================
# Closed loop: status, active set, time; LQR / clipped LQR / MPC
# =====================================================================================


def _di():
    return lqr.c2d(np.array([[0, 1.0], [0, 0]]), np.array([[0], [1.0]]), 0.1)


def test_closed_loop_records_each_step():
    c, x0 = mpc.two_mass_problem(20)
    run = mpc.simulate(mpc.MPCController(c), c.A, c.B, x0, 40)
    assert run.steps == 40 and run.stopped == ""
    assert set(run.status) <= {"optimal"} and np.all(run.solve_time > 0) and np.all(run.iterations >= 1)
    assert run.active_counts.shape == (40, 4) and run.active_counts[:10].sum() > 0
    assert run.pred_x.shape == (40, 21, 4)
    np.testing.assert_allclose(run.pred_x[:, 0], run.x[:-1])      # prediction starts at the measured state
    np.testing.assert_allclose(run.pred_u[:, 0], run.u)           # and its first move is applied
    v = mpc.violation(run, c.F, c.f, u_min=c.u_min, u_max=c.u_max, du_min=c.du_min, du_max=c.du_max)
    assert max(v.values()) < 1e-8


def test_clipping_overshoots_into_the_wall_mpc_does_not():
    """Double integrator from p = -4 m to 0 with a wall at p <= 0.2 m, |v| <= 1 m/s, |u| <= 1 N."""
    A, B = _di()
    F, f = mpc.state_bounds([-np.inf, -1.0], [0.2, 1.0])
    out = mpc.compare_controllers(A, B, np.diag([1, 0.1]), [[0.01]], 20, [-4, 0], 100, u_min=-1, u_max=1, F=F, f=f)
    run_c, _, v_c = out["clipped LQR"]
    run_m, _, v_m = out["MPC"]
    assert run_c.x[:, 0].max() > 1.0 and v_c["state"] > 1.0
    assert v_m["state"] < 1e-9 and v_m["input"] < 1e-9
    assert out["LQR"][2]["input"] > 20                            # unconstrained LQR asks for 30 N


def test_clipped_lqr_with_rate_limits_does_not_converge_mpc_does():
    A, B = _di()
    lims = dict(u_min=-1, u_max=1, du_min=-0.2, du_max=0.2)
    out = mpc.compare_controllers(A, B, np.diag([1, 0.1]), [[0.01]], 20, [-3.0, 0.0], 200, **lims)
    assert np.abs(out["clipped LQR"][0].x[-1]).max() > 0.5
    assert np.abs(out["MPC"][0].x[-1]).max() < 1e-3
    assert out["MPC"][1] < 0.5 * out["clipped LQR"][1]


def test_mpc_cost_never_above_clipped_lqr_with_input_limits():
    """With input limits only, clipped LQR is a feasible policy; over 7 horizons x 10 seeded starts
    the realised MPC cost is never above it (relative 1e-9)."""
    A, B = _di()
    rng = np.random.default_rng(5)
    for N in (1, 2, 3, 5, 10, 20, 40):
        for _ in range(10):
            x0 = rng.uniform(-5, 5, 2)
            out = mpc.compare_controllers(A, B, np.diag([1, 0.1]), [[0.01]], N, x0, 150, u_min=-1, u_max=1)
            assert out["MPC"][1] <= out["clipped LQR"][1] * (1 + 1e-9)


def test_hard_mpc_stops_with_the_reason_and_hold_keeps_going():
    A, B, kw = _velocity_limited()
    c = mpc.LinearMPC(A, B, np.diag([1, 0.1]), [[0.1]], 10, **kw)
    push = np.zeros(60)
    push[20] = 0.3                                                # a 0.3 m/s kick at step 20
    run = mpc.simulate(mpc.MPCController(c), A, B, [-2.0, 0.0], 60, Bd_plant=[[0.0], [1.0]], disturbance=push[:, None])
    assert run.steps == 21 and "step 21" in run.stopped and "v <= 0.5" in run.stopped
    soft = mpc.LinearMPC(A, B, np.diag([1, 0.1]), [[0.1]], 10, soft=True, **kw)
    run_s = mpc.simulate(mpc.MPCController(soft), A, B, [-2.0, 0.0], 60, Bd_plant=[[0.0], [1.0]], disturbance=push[:, None])
    assert run_s.steps == 60 and "softened" in run_s.status and run_s.slack.max() > 0.05


# =====================================================================================
# Offset-free tracking
# =====================================================================================


def test_offset_without_disturbance_model_and_none_with_it():
    """Constant unmeasured force d = 0.3 N on the double integrator, position measured.
    Without a disturbance model (Kalman filter on x only, targets without d) the position
    settles away from r; with the input-disturbance model and a Kalman filter on [x; d]
    the offset is gone (1e-6 after 30 s) and d_hat = d."""
    A, B = _di()
    C = np.array([[1.0, 0.0]])
    Q, R = np.diag([10.0, 0.1]), np.array([[0.1]])
    r, d = 1.0, 0.3
    c = mpc.LinearMPC(A, B, Q, R, 20, u_min=-2, u_max=2)
    kf_x = mpc.SteadyStateKF(A, B, C, 1e-4 * np.eye(2), [[1e-4]])
    run0 = mpc.simulate(mpc.MPCController(c), A, B, [0, 0], 300, C=C, reference=[r], Bd_plant=B, disturbance=[d],
                        estimator=kf_x)
    assert abs(run0.y[-1, 0] - r) > 0.02 and abs(run0.y[-1, 0] - run0.y[-20, 0]) < 1e-6   # settled, with an offset
    # with the disturbance model
    dm = mpc.disturbance_model(A, B, C, Bd=B)
    Aa, Ba, Ca = dm.augmented
    kf = mpc.SteadyStateKF(Aa, Ba, Ca, np.diag([1e-4, 1e-4, 1e-3]), [[1e-4]])
    c_d = mpc.LinearMPC(A, B, Q, R, 20, u_min=-2, u_max=2, Bd=B)
    run1 = mpc.simulate(mpc.MPCController(c_d), A, B, [0, 0], 300, C=C, reference=[r], Bd_plant=B, disturbance=[d],
                        estimator=kf, model=dm)
    assert abs(run1.y[-1, 0] - r) < 1e-6
    assert run1.d_hat[-1, 0] == pytest.approx(d, abs=1e-6)


def test_steady_state_target_and_disturbance_model_checks():
    A, B = _di()
    C = np.array([[1.0, 0.0]])
    x_s, u_s = mpc.steady_state_target(A, B, C, [2.0], Bd=B, d=[0.5])
    np.testing.assert_allclose(x_s, [2.0, 0.0], atol=1e-12)
    assert u_s[0] == pytest.approx(-0.5)
    with pytest.raises(ValueError, match="Bd: \\[\\[A - I, Bd\\], \\[C, Cd\\]\\] must have full column rank"):
        mpc.disturbance_model(A, B, C, Bd=[[1.0], [0.0]])         # a position drift: [A - I, Bd] has rank 1
    with pytest.raises(ValueError, match="Bd: at most as many disturbances"):
        mpc.disturbance_model(A, B, C, Bd=np.eye(2))
    with pytest.raises(ValueError, match="r: no steady state"):
        mpc.steady_state_target(A, B, np.eye(2), [1.0, 1.0])      # a moving position is no steady state


# =====================================================================================
# Bad input
# =====================================================================================


@pytest.mark.parametrize("kwargs, match", [
    (dict(u_min=1, u_max=0), "u_max: must be >= u_min"),
    (dict(du_min=0.1, du_max=-0.1), "du_max: must be >= du_min"),
    (dict(du_min=0.1, du_max=0.2), "du_min: must be <= 0 <= du_max"),
    (dict(du_min=-0.1), "du_min, du_max: give both"),
    (dict(F=np.eye(3), f=np.ones(3)), r"F: must have shape \(r, 2\)"),
    (dict(F=np.eye(2), f=np.ones(3)), "f: must have 2 entries"),
    (dict(F=np.eye(2)), "F, f: give both"),
    (dict(F=[[np.nan, 0.0]], f=[1.0]), "F: must be finite"),
    (dict(soft=[True, False, True], F=np.eye(2), f=np.ones(2)), "soft: must be a bool or one bool per row"),
    (dict(rho=0.0), "rho: must be > 0"),
    (dict(u_min=[np.nan], u_max=[1.0]), "u_min: must not contain NaN"),
    (dict(P_f="lyap"), "P_f: must be 'dare'"),
    (dict(P_f=-np.eye(2)), "P_f: must be positive semidefinite"),
    (dict(formulation="banded"), "formulation: must be"),
    (dict(backend="cplex"), "backend: must be one of"),
])
def test_bad_constructor_arguments(kwargs, match):
    A, B = _di()
    with pytest.raises(ValueError, match=match):
        mpc.LinearMPC(A, B, np.eye(2), [[1.0]], 10, **kwargs)


@pytest.mark.parametrize("N, match", [(0, "N: must be >= 1"), (2.5, "N: must be an integer"),
                                      ("3", "N: must be an integer"), (True, "N: must be an integer")])
def test_bad_horizon(N, match):
    A, B = _di()
    with pytest.raises(ValueError, match=match):
        mpc.LinearMPC(A, B, np.eye(2), [[1.0]], N)


@pytest.mark.parametrize("Q, R, match", [([[1, 0], [0, -1]], [[1.0]], "Q: must be positive semidefinite"),
                                         (np.eye(2), [[0.0]], "R: must be positive definite"),
                                         (np.eye(2), [[-1.0]], "R: must be positive definite"),
                                         ([[1, 2], [0, 1]], [[1.0]], "Q: must be symmetric"),
                                         ([[np.nan, 0], [0, 1]], [[1.0]], "Q: must be finite")])
def test_bad_weights(Q, R, match):
    A, B = _di()
    with pytest.raises(ValueError, match=match):
        mpc.LinearMPC(A, B, Q, R, 5)


def test_bad_model_and_solve_arguments():
    A, B = _di()
    with pytest.raises(ValueError, match="A: must be finite"):
        mpc.LinearMPC([[np.nan, 1], [0, 1]], B, np.eye(2), [[1.0]], 5)
    with pytest.raises(ValueError, match="B: must have 2 rows"):
        mpc.LinearMPC(A, [[1.0]], np.eye(2), [[1.0]], 5)
    F, f = mpc.state_bounds([-1, -1], [1, 1])
    c = mpc.LinearMPC(A, B, np.eye(2), [[1.0]], 5, u_min=-1, u_max=1, du_min=-0.5, du_max=0.5, F=F, f=f)
    with pytest.raises(ValueError, match="x0: must be finite"):
        c.solve([np.nan, 0.0])
    with pytest.raises(ValueError, match="x0: must have 2 entries"):
        c.solve([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="x0: violates the hard state constraint x_1 <= 1"):
        c.solve([1.5, 0.0])
    with pytest.raises(ValueError, match="u_prev: must satisfy the input bounds"):
        c.solve([0.0, 0.0], u_prev=[2.0])
    with pytest.raises(ValueError, match="u_prev: must be finite"):
        c.solve([0.0, 0.0], u_prev=[np.inf])
    with pytest.raises(ValueError, match="d: the model has no disturbance input"):
        c.solve([0.0, 0.0], d=[1.0])
    with pytest.raises(ValueError, match="x0: outside the hard state constraint x_1 <= 1"):
        mpc.simulate(mpc.MPCController(c), A, B, [1.5, 0.0], 5)
    with pytest.raises(ValueError, match="x_max: must be >= x_min"):
        mpc.state_bounds([1.0, 0.0], [0.0, 1.0])
    with pytest.raises(ValueError, match="rng: a numpy Generator is required"):
        mpc.simulate(mpc.MPCController(c), A, B, [0.0, 0.0], 5, meas_std=0.1)


# =====================================================================================
# The QP layer
# =====================================================================================


@pytest.mark.parametrize("seed", range(5))
def test_solve_qp_against_cvxpy_and_kkt(seed):
    rng = np.random.default_rng(seed)
    n, r = 8, 6
    G = rng.standard_normal((n, n))
    H, f = G @ G.T + 0.1 * np.eye(n), 5 * rng.standard_normal(n)
    A = rng.standard_normal((r, n))
    ub = np.concatenate([rng.uniform(0.2, 1, n), rng.uniform(0.2, 1, r)])
    lb = -np.concatenate([rng.uniform(0.2, 1, n), np.full(r, np.inf)])
    res = qp.solve_qp(H, f, A, ub, lb)
    z = cp.Variable(n)
    prob = cp.Problem(cp.Minimize(0.5 * cp.quad_form(z, H) + f @ z),
                      [z <= ub[:n], z >= lb[:n], A @ z <= ub[n:]])
    prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    assert res.ok and res.objective == pytest.approx(prob.value, rel=1e-7)
    k = qp.kkt_report(H, f, A, ub, lb, res.z, res.lam)
    assert max(k["stationarity"], k["complementarity"], k["primal"], k["dual"]) < 1e-9


def test_qp_statuses_and_bad_input():
    H = np.eye(2)
    res = qp.solve_qp(H, [1.0, 1.0], [[1.0, 0.0], [1.0, 0.0]], [np.inf, np.inf, -1.0, 5.0], [-np.inf, -np.inf, -5.0, 2.0])
    assert res.status == "infeasible" and res.z is None and not res.ok and res.active.size == 0
    eq = qp.solve_qp(H, [0.0, 0.0], [[1.0, 1.0]], [np.inf, np.inf, 1.0], [-np.inf, -np.inf, 1.0], equality=[True])
    np.testing.assert_allclose(eq.z, [0.5, 0.5], atol=1e-12)
    with pytest.raises(ValueError, match="H: must be positive definite"):
        qp.solve_qp([[1.0, 0], [0, 0]], [0, 0])
    with pytest.raises(ValueError, match="lower: must be <= upper in every row, row 1"):
        qp.solve_qp(H, [0, 0], upper=[1, 0], lower=[0, 1])
    with pytest.raises(ValueError, match="A: must have 2 columns"):
        qp.solve_qp(H, [0, 0], [[1.0, 2.0, 3.0]])
    with pytest.raises(ValueError, match="upper: must have 3 entries"):
        qp.solve_qp(H, [0, 0], [[1.0, 2.0]], upper=[1.0])
    with pytest.raises(ValueError, match="backend: must be one of"):
        qp.solve_qp(H, [0, 0], backend="gurobi")


def test_osqp_backend_agrees_to_its_tolerance():
    c, x0 = mpc.two_mass_problem(10)
    o, _ = mpc.two_mass_problem(10, backend="osqp")
    a, b = c.solve(x0), o.solve(x0)
    assert b.cost == pytest.approx(a.cost, rel=1e-2)
    assert np.abs(b.U - a.U).max() < 0.05
