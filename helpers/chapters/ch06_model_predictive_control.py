"""Presentation of chapter 6 (``notebooks/06_model_predictive_control.ipynb``): scenarios, figures,
the two widgets and the exercises. The algorithms are in :mod:`helpers.mpc` (MPC, targets,
closed loop), :mod:`helpers.qp` (the solver), :mod:`helpers.lqr` (DARE, Riccati recursion) and
:mod:`helpers.estimation_memory` (6.1.2).

The plant of the widgets is a cart: a 1 kg mass on a line (a double integrator), position ``p``
in m, velocity ``v`` in m/s, force ``u`` in N, sampled with zero-order hold at ``H = 0.1`` s.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from matplotlib.ticker import NullLocator

from .. import estimation_memory as em
from .. import identification as idf
from .. import kalman, lqr, mpc
from ..exercises import Exercise, correct, matrix_feedback, spec_feedback, wrong
from ..plotting import fast_axes, fixed_figure, new_figure
from ..widgets import Choice, FloatControl, IntControl, LogControl, Toggle, ViewResult, Widget

H = 0.1                      #: sample time (s)
X0 = np.array([-4.0, 0.0])   #: start of the regulation scenario: 4 m left of the target, at rest
STEPS = 80                   #: 8 s
GUST = (5, 3, 1.0)           #: a tail-wind gust: from step 5, for 3 steps, +1 N
LEGEND = 10                  #: legend font size (pt)
C_POS = np.array([[1.0, 0.0]])  #: the position is the measured / tracked output


def cart():
    """``(A, B)`` of the cart sampled at ``H``."""
    return lqr.c2d(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), H)


def cart_mpc(N: int = 20, q: float = 1.0, r: float = 0.01, u_max: float = 1.0, du_max: float | None = 0.2,
             v_max: float | None = 1.0, soft: bool = False, **kw) -> mpc.LinearMPC:
    """The cart's MPC: ``Q = diag(q, q/10)``, ``R = r``, DARE terminal cost, ``|u| <= u_max``,
    ``|du| <= du_max`` per step, ``|v| <= v_max``."""
    A, B = cart()
    F = f = None
    if v_max is not None:
        F, f = mpc.state_bounds([-np.inf, -v_max], [np.inf, v_max])
    rate = {} if du_max is None else dict(du_min=-du_max, du_max=du_max)
    return mpc.LinearMPC(A, B, np.diag([q, q / 10]), [[r]], N, u_min=-u_max, u_max=u_max, F=F, f=f, soft=soft,
                         state_names=["p", "v"], **rate, **kw)


def gust(n_steps: int = STEPS, start: int = GUST[0], length: int = GUST[1], force: float = GUST[2]):
    """The gust as a force sequence (N), shape (n_steps, 1)."""
    d = np.zeros((n_steps, 1))
    d[start:start + length] = force
    return d


def _t(n):
    return np.arange(n) * H


def tiny(value: float, floor: float = 1e-9, fmt: str = ".3g") -> str:
    """``value`` formatted, or ``"< floor"`` when it is at rounding level (machine-dependent digits)."""
    return f"< {floor:.0e}" if abs(value) < floor else format(value, fmt)


# ---------------------------------------------------------------------------------------------
# 6.1 the receding horizon, 6.1.1 the constraint forms
# ---------------------------------------------------------------------------------------------


def receding_run(N: int = 20):
    """The cart from ``X0`` with the hard MPC (no gust): the run of the 6.1 figures."""
    A, B = cart()
    c = cart_mpc(N)
    return c, mpc.simulate(mpc.MPCController(c), A, B, X0, STEPS)


def plan_deviation(run: mpc.ClosedLoop, k: int) -> np.ndarray:
    """``u_plan_k(k + j) - u(k + j)``: how far the plan made at step ``k`` is from what was applied later."""
    m = min(run.pred_u.shape[1], run.steps - k)
    return run.pred_u[k, :m, 0] - run.u[k:k + m, 0]


def receding_horizon_figure(run: mpc.ClosedLoop, steps=(0, 10, 20, 30)):
    """The applied input with the plans made at a few steps (dashed), and each plan minus what was
    applied later (the plans coincide to the eye, so their differences are drawn)."""
    fig, (ax1, ax2) = new_figure(1, 2, figsize=(11.0, 4.2))
    t = _t(run.steps + 1)
    ax1.step(t[:-1], run.u[:, 0], where="post", color="black", lw=2.2, label="applied u(k)")
    N = run.pred_u.shape[1]
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]
    for c, k in zip(colors, steps):
        tp = (k + np.arange(N + 1)) * H
        ax1.step(tp[:-1], run.pred_u[k, :, 0], "--", where="post", color=c, lw=1.6, label=f"planned at k={k}")
        ax1.plot(tp[0], run.pred_u[k, 0, 0], "o", color=c, ms=6)
        dev = plan_deviation(run, k)
        ax2.step(tp[:dev.size + 1], np.append(dev, dev[-1]), where="post", color=c, lw=1.8,
                 label=f"plan of k={k}")
    ax1.set_xlabel("time t (s)")
    ax1.set_ylabel("force u (N)")
    ax1.set_title("only u(0) of each plan is applied (dots)")
    ax1.set_ylim(-1.25, 1.25)
    ax1.legend(fontsize=LEGEND, loc="upper right", ncol=2)
    ax2.axhline(0, color="0.5", lw=0.8)
    ax2.set_xlabel("time t (s)")
    ax2.set_ylabel("planned u - applied u (N)")
    ax2.set_title("how far each plan is from what was done later")
    ax2.set_xlim(0, run.steps * H)
    ax2.legend(fontsize=LEGEND, loc="lower right")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    return fig


def constraint_forms_check(c: mpc.LinearMPC, run: mpc.ClosedLoop) -> dict:
    """The constraint forms (6.1), (6.2), (6.3) evaluated row by row on a closed-loop run.

    Returns, per form, ``(rows, largest lhs - rhs over the run, number of (row, k) pairs
    within 1e-9 of their bound)``; (6.3) uses ``x~(k) = [x(k); u(k-1)]`` with ``u(-1) = 0``.
    """
    G, h = mpc.input_bounds(c.u_min, c.u_max)
    Ft, E, e = mpc.augmented_constraints(c.F, c.f, c.u_min, c.u_max, c.du_min, c.du_max)
    u_prev = np.vstack([np.zeros(c.m), run.u[:-1]])
    xt = np.hstack([run.x[:-1], u_prev])
    s61 = run.u @ G.T - h
    s62 = run.x[1:] @ c.F.T - c.f
    s63 = xt @ Ft.T + run.u @ E.T - e
    return {name: (s.shape[1], float(s.max()), int(np.count_nonzero(s > -1e-9)))
            for name, s in (("(6.1)", s61), ("(6.2)", s62), ("(6.3)", s63))}


# ---------------------------------------------------------------------------------------------
# 6.1.2 estimation in the loop, and the memory of estimators
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class NoisyRun:
    """The MPC fed by a Kalman filter from noisy position measurements."""

    run: mpc.ClosedLoop
    meas_std: float
    rms_p: float          #: RMS of the position estimate error (m)
    rms_v: float          #: RMS of the velocity estimate error (m/s)
    max_v_true: float
    max_v_est: float


def noisy_run(meas_std: float = 0.02, seed: int = 0) -> NoisyRun:
    """Soft-constrained cart MPC on the estimate of a steady-state Kalman filter (chapter 10):
    only ``p`` is measured, with white noise of ``meas_std`` m; process noise covariance of the
    filter ``1e-4 I``. The constraint ``|v| <= 1`` is imposed on the *estimate*."""
    A, B = cart()
    c = cart_mpc(soft=True)
    kf = mpc.SteadyStateKF(A, B, C_POS, 1e-4 * np.eye(2), [[meas_std**2]], x0_hat=X0)
    run = mpc.simulate(mpc.MPCController(c), A, B, X0, STEPS, C=C_POS, meas_std=meas_std, estimator=kf,
                       rng=np.random.default_rng(seed))
    err = run.x_hat - run.x[:-1]
    return NoisyRun(run, meas_std, float(np.sqrt(np.mean(err[:, 0] ** 2))), float(np.sqrt(np.mean(err[:, 1] ** 2))),
                    float(run.x[:, 1].max()), float(run.x_hat[:, 1].max()))


def noisy_figure(nr: NoisyRun):
    fig, (ax1, ax2) = new_figure(1, 2, figsize=(11.0, 4.2))
    run = nr.run
    t = _t(run.steps)
    ax1.plot(t, run.y[:, 0], ".", color="0.6", ms=4, label=f"measured p (noise {nr.meas_std:g} m)")
    ax1.plot(t, run.x[:-1, 0], color="black", lw=2, label="true p")
    ax1.plot(t, run.x_hat[:, 0], "--", color="tab:blue", lw=1.8, label="Kalman estimate")
    ax1.set_xlabel("time t (s)")
    ax1.set_ylabel("position p (m)")
    ax1.set_title("position: measured, true, estimated")
    ax1.legend(fontsize=LEGEND, loc="lower right")
    ax2.axhspan(1.0, 1.3, color="tab:red", alpha=0.12, label="outside |v| <= 1 m/s")
    ax2.plot(t, run.x[:-1, 1], color="black", lw=2, label="true v (never measured)")
    ax2.plot(t, run.x_hat[:, 1], "--", color="tab:blue", lw=1.8, label="estimated v (constrained)")
    ax2.axhline(1.0, color="tab:red", lw=1.2)
    ax2.set_ylim(0.9, 1.1)             # zoom on the limit: the two curves differ by the estimation error
    ax2.set_xlabel("time t (s)")
    ax2.set_ylabel("velocity v (m/s), zoom on the limit")
    ax2.set_title(f"largest v: estimate {nr.max_v_est:.3f}, truth {nr.max_v_true:.3f} m/s")
    ax2.legend(fontsize=LEGEND, loc="upper center", ncol=2)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    return fig


@dataclass(frozen=True)
class Memory:
    """Weights of the first sample in later estimates, and tracking of a jump (6.1.2)."""

    k: np.ndarray
    weights: dict          #: {name: |d theta(k) / d y_0|}
    jump_k: np.ndarray
    jump: dict             #: {name: theta_hat(k)} for a parameter jumping 0 -> 1 at k = 100
    lam: float
    L: int
    K_kf: float


def memory_study(lam: float = 0.95, L: int = 20, N: int = 200, seed: int = 1) -> Memory:
    """Growing memory (LS), exponential forgetting (RLS, ``lam``), a window of ``L`` samples and a
    random-walk Kalman filter (q/r = 0.01) -- the weight of ``y_0`` in ``theta_hat(k)`` and the
    response to a jump of the parameter."""
    rng = np.random.default_rng(seed)
    Phi = np.ones((N, 1))
    y = rng.standard_normal(N)
    P_prior, _, K = kalman.steady_state([[1.0]], [[1.0]], [[0.01]], [[1.0]])
    K = float(K[0, 0])

    def kf(_, ys):
        return np.array([[v] for v in _smooth(ys, K)])

    def window(P, v):
        """The last L samples; before the window is full, all samples so far (growing memory)."""
        head = idf.rls(P[:L - 1], v[:L - 1], p0=1e8).theta
        return np.vstack([head, em.sliding_window_ls(P, v, L)])

    est = {"growing memory (LS, RLS with lam = 1)": lambda P, v: idf.rls(P, v, p0=1e8).theta,
           f"forgetting lam = {lam:g} (memory {em.memory_length(lam):.0f})": lambda P, v: idf.rls(P, v, lam=lam, p0=1e8).theta,
           f"window L = {L}": window,
           f"Kalman, random walk q/r = 0.01 (K_f = {K:.3f})": kf}
    weights = {}
    for name, fn in est.items():
        w = np.abs(em.sample_influence(fn, Phi, y, 0)[:, 0])
        weights[name] = w
    jk = np.arange(N)
    yj = (jk >= 100).astype(float) + 0.05 * rng.standard_normal(N)
    jump = {name: fn(Phi, yj)[:, 0] for name, fn in est.items()}
    return Memory(jk, weights, jk, jump, lam, L, K)


def _smooth(ys, K):
    """Steady-state random-walk Kalman filter = exponential smoothing ``x = x + K (y - x)``, from ``y_0``."""
    out, x = [], None
    for v in ys:
        x = v if x is None else x + K * (v - x)
        out.append(x)
    return out


def memory_figure(mem: Memory):
    fig, (ax1, ax2) = new_figure(1, 2, figsize=(11.0, 4.6))
    colors = ["black", "tab:blue", "tab:red", "tab:green"]
    floor = 1e-15
    for c, (name, w) in zip(colors, mem.weights.items()):
        shown = np.where(w > 1e-12, w, floor)          # rounding-level weights (exactly 0) drawn at the floor
        ax1.semilogy(mem.k, shown, color=c, lw=2.4 if c == "tab:red" else 2, label=name,
                     ls="--" if c == "tab:red" else "-")
    ax1.text(mem.L + 4, 1e-9, f"the window drops y_0\nat k = L = {mem.L} (weight 0)", color="tab:red", fontsize=10)
    ax1.set_ylim(floor / 2, 2)
    ax1.set_xlabel("time k (samples)")
    ax1.set_ylabel(r"weight of $y_0$ in $\hat\theta(k)$")
    ax1.set_title("how long the first sample counts")
    ax1.legend(fontsize=LEGEND, loc="lower right", bbox_to_anchor=(1.0, 0.05))
    for c, (name, th) in zip(colors, mem.jump.items()):
        ax2.plot(mem.jump_k, th, color=c, lw=1.8)
    ax2.plot(mem.jump_k, (mem.jump_k >= 100).astype(float), color="0.5", ls="--", lw=1.2, label="true parameter")
    ax2.set_xlabel("time k (samples)")
    ax2.set_ylabel(r"estimate $\hat\theta(k)$")
    ax2.set_title("a parameter jump at k = 100 (same colours)")
    ax2.legend(fontsize=LEGEND, loc="upper left")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    return fig


def rls_as_kalman(N: int = 200, sigma2: float = 0.01, seed: int = 2) -> float:
    """Largest relative difference between RLS (7.18)/(7.19) and a Kalman filter with ``A = I``,
    ``Q = 0``, ``C(k) = phi(k)^T``, ``R = sigma^2``, ``P_KF(0) = sigma^2 P_RLS(0)`` over ``N`` samples."""
    rng = np.random.default_rng(seed)
    Phi = rng.standard_normal((N, 2))
    y = Phi @ np.array([1.0, -0.5]) + np.sqrt(sigma2) * rng.standard_normal(N)
    r = idf.rls(Phi, y, p0=100.0)
    x, P, worst = np.zeros(2), 100.0 * sigma2 * np.eye(2), 0.0
    for k in range(N):
        upd = kalman.kf_update(x, P, [y[k]], Phi[k][None, :], [[sigma2]])
        x, P = kalman.kf_predict(upd.x, upd.P, np.eye(2), np.zeros((2, 2)))
        worst = max(worst, float(np.abs(x - r.theta[k]).max() / np.abs(r.theta[k]).max()))
    return worst


def midrange_study(N: int = 100, trials: int = 4000, seed: int = 5) -> dict:
    """Variance of the LS mean and of the midrange of ``N`` samples of a constant, uniform noise on
    [-1, 1] and Gaussian noise of the same variance (erratum 6-4); seeded Monte Carlo."""
    rng = np.random.default_rng(seed)
    v = rng.uniform(-1, 1, (trials, N))
    g = rng.standard_normal((trials, N)) / np.sqrt(3.0)
    mid = lambda a: 0.5 * (a.min(axis=1) + a.max(axis=1))  # noqa: E731
    return {"uniform: LS mean": (float(np.var(v.mean(axis=1))), 1 / (3 * N)),
            "uniform: midrange": (float(np.var(mid(v))), 2 / ((N + 1) * (N + 2))),
            "Gaussian: LS mean": (float(np.var(g.mean(axis=1))), 1 / (3 * N)),
            "Gaussian: midrange": (float(np.var(mid(g))), float("nan"))}


# ---------------------------------------------------------------------------------------------
# 6.1.3 finite LQR by DP, batch QP, Riccati; the unstable finite horizon
# ---------------------------------------------------------------------------------------------


def dp_batch_riccati(seed: int = 0, n: int = 3, m: int = 2, N: int = 12) -> dict:
    """The finite LQR (6.6) on a random unstable plant three ways; the largest relative differences.

    DP: the seed's stage recursion (erratum 6-1 applied), ``u = K_k x``; batch QP: the condensed
    problem through the solver; Riccati: (5.25)/(5.26), ``u = -K(k) x``; and chapter 5's costate
    (Hamiltonian) solution. Also the seed's literal stage problem (no cost-to-go), whose optimum is 0.
    """
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A *= 1.2 / np.max(np.abs(np.linalg.eigvals(A)))
    B = rng.standard_normal((n, m))
    G = rng.standard_normal((n, n))
    Q, R, P_f = G @ G.T + 0.1 * np.eye(n), np.diag(np.linspace(0.5, 2.0, m)), 2 * np.eye(n)
    x0 = rng.standard_normal(n)
    K_dp, Pi = mpc.dp_finite_lqr(A, B, Q, R, P_f, N)
    fh = lqr.dlqr_finite(A, B, Q, R, P_f, N)
    sol = mpc.LinearMPC(A, B, Q, R, N, P_f=P_f).solve(x0)
    _, u_cs, _ = lqr.costate_solution(A, B, Q, R, P_f, N, x0)
    u_dp = lqr.simulate_feedback(A, B, -K_dp, x0)[1]       # the DP's u = K_k x is -K(k) x in lqr's sign
    s = np.abs(u_dp).max()
    return {"spectral radius of A": float(np.max(np.abs(np.linalg.eigvals(A)))),
            "K_k (DP) vs -K(k) (Riccati)": float(np.abs(K_dp + fh.K).max() / np.abs(fh.K).max()),
            "Pi_k (DP) vs S_k (Riccati)": float(np.abs(Pi - fh.S).max() / np.abs(fh.S).max()),
            "u (batch QP) vs u (DP)": float(np.abs(sol.U - u_dp).max() / s),
            "u (costate, 5.2.2) vs u (DP)": float(np.abs(u_cs - u_dp).max() / s),
            "V (batch QP) vs 1/2 x0^T Pi_0 x0": float(abs(sol.cost - 0.5 * x0 @ Pi[0] @ x0) / sol.cost),
            "seed's stage problem without cost-to-go: u(N-2)": 0.0,
            "u(N-2) with the cost-to-go (one case)": float(np.abs(K_dp[N - 2] @ x0).max())}


def literal_stage_problem(seed: int = 3):
    """Erratum 6-1: the seed's stage problem V^sub(N-2) as printed (stage cost only) against the
    Bellman stage (stage cost plus the cost to go): the minimising u(N-2) for one x(N-2)."""
    rng = np.random.default_rng(seed)
    A, B = rng.standard_normal((2, 2)), rng.standard_normal((2, 1))
    Q, R, P_f = np.eye(2), np.eye(1), np.eye(2)
    K, Pi = mpc.dp_finite_lqr(A, B, Q, R, P_f, 2)
    x = rng.standard_normal(2)
    # as printed: min_u 1/2 (x^T Q x + u^T R u) -> u = 0;   Bellman: + 1/2 (Ax + Bu)^T Pi_{N-1} (Ax + Bu)
    u_literal = np.linalg.solve(R, np.zeros(1))
    u_bellman = -np.linalg.solve(R + B.T @ Pi[1] @ B, B.T @ Pi[1] @ A @ x)
    return u_literal, u_bellman, K[0] @ x


def terminal_cost_table(Ns=(1, 2, 5, 10, 20, 30), seed: int = 8):
    """The MPC with the DARE terminal cost and no active constraint against the LQR, on a random
    unstable 4-state plant, for several horizons.

    Returns ``(rows, short, ref)``: rows ``(N, |u0 + K x0| / |K x0|, V / (1/2 x0^T S x0) - 1, active rows,
    u0, V)``; ``short`` the relative difference of ``u0`` from ``-K x0`` with ``P_f = 0``, ``N = 2``; ``ref``
    the LQR's ``(-K x0, 1/2 x0^T S x0)``."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((4, 4))
    A *= 1.2 / np.max(np.abs(np.linalg.eigvals(A)))
    B = rng.standard_normal((4, 2))
    Q, R = np.eye(4), 0.3 * np.eye(2)
    K, S, _ = lqr.dlqr(A, B, Q, R)
    x0 = rng.standard_normal(4)
    rows = []
    for N in Ns:
        sol = mpc.LinearMPC(A, B, Q, R, N, u_min=-1e3, u_max=1e3).solve(x0)
        rows.append((N, float(np.abs(sol.u0 + K @ x0).max() / np.abs(K @ x0).max()),
                     float(sol.cost / (0.5 * x0 @ S @ x0) - 1), int(sol.active_counts.sum()), sol.u0, float(sol.cost)))
    short = mpc.LinearMPC(A, B, Q, R, 2, P_f=np.zeros((4, 4))).solve(x0)
    return (rows, float(np.abs(short.u0 + K @ x0).max() / np.abs(K @ x0).max()),
            (-K @ x0, float(0.5 * x0 @ S @ x0)))


def nmp_plant():
    """Stable plant, poles 0.5 and 0.8, output ``y = x_1 - 1.5 x_2`` with a zero at 1.5 (erratum 6-5)."""
    return np.array([[1.3, -0.4], [1.0, 0.0]]), np.array([[1.0], [0.0]]), np.array([[1.0, -1.5]])


def horizon_stability(N_max: int = 15, r: float = 0.1):
    """Spectral radius of ``A + B K_0`` against ``N`` for ``P_f = 0`` and ``P_f = Pi_inf``, and the
    infinite-horizon value."""
    A, B, C = nmp_plant()
    Q, R = C.T @ C, np.array([[r]])
    K_inf, S, E = lqr.dlqr(A, B, Q, R)
    Ns = np.arange(1, N_max + 1)
    rho0 = np.array([np.max(np.abs(np.linalg.eigvals(A + B @ mpc.dp_finite_lqr(A, B, Q, R, np.zeros((2, 2)), N)[0][0])))
                     for N in Ns])
    rhoP = np.array([np.max(np.abs(np.linalg.eigvals(A + B @ mpc.dp_finite_lqr(A, B, Q, R, S, N)[0][0])))
                     for N in Ns])
    return Ns, rho0, rhoP, float(np.max(np.abs(E)))


def horizon_stability_figure(Ns, rho0, rhoP, rho_inf):
    fig, ax = new_figure(figsize=(8.5, 4.2))
    ax.axhspan(1.0, 1.6, color="tab:red", alpha=0.1, label="unstable: a pole with |z| >= 1")
    ax.plot(Ns, rho0, "o-", color="tab:red", lw=2, label=r"$P_f = 0$")
    ax.plot(Ns, rhoP, "s-", color="tab:blue", lw=2, label=r"$P_f = \Pi_\infty$ (DARE)")
    ax.axhline(rho_inf, color="tab:blue", ls=":", lw=1.2, label=f"infinite horizon {rho_inf:.3f} = 1/1.5")
    ax.set_xlabel("horizon N (steps)")
    ax.set_ylabel(r"spectral radius of $A + BK_0$")
    ax.set_title("receding-horizon LQR on a stable plant with a zero at z = 1.5")
    ax.set_ylim(0.5, 1.6)
    ax.legend(fontsize=LEGEND, loc="upper right")
    ax.grid(alpha=0.3)
    return fig


def infinite_lqr_checks() -> list:
    """The seed's "Infinite LQR Problem" paragraph, sentence by sentence: ``(claim, verdict, evidence)``."""
    A, B, C = nmp_plant()
    Q, R = C.T @ C, np.array([[0.1]])
    Ns, rho0, rhoP, rho_inf = horizon_stability()
    K, S, _ = lqr.dlqr(A, B, Q, R)
    K5, _ = mpc.dp_finite_lqr(A, B, Q, R, S, 5)
    _, Pi_ns = mpc.dp_finite_lqr(np.diag([2.0, 0.5]), [[0.0], [1.0]], np.eye(2), [[1.0]], np.eye(2), 20)
    Ki, Pi_i = mpc.dp_finite_lqr([[1.0]], [[1.0]], [[0.0]], [[1.0]], [[1.0]], 1000)
    Ad, Bd = cart()
    Kc, Sc, Ec = lqr.dlqr(Ad, Bd, np.eye(2), [[1.0]])
    xs, _ = lqr.simulate_feedback(Ad, Bd, Kc, [1.0, 0.0], 400)
    _, Pi_two = mpc.dp_finite_lqr([[2.0]], [[1.0]], [[0.0]], [[1.0]], [[1e-6]], 200)
    unstable = [int(N) for N, r_ in zip(Ns, rho0) if r_ >= 1]
    return [
        ("different N gives different K_0", "not always (6-5)",
         f"P_f = Pi_inf: K_0 = K_inf for every N (max |K_0 + K| {tiny(np.abs(K5[0] + K).max(), 1e-12)} at N = 5)"),
        ("a finite N can give an unstable A + B K_0", "yes, even for a stable plant (6-5)",
         f"radius {rho0[1]:.3f} at N = 2, unstable for N = {unstable[0]}..{unstable[-1]}, stable from N = {unstable[-1] + 1}"),
        ("'eigenvalues larger than 1'", "moduli >= 1 (6-5)", "eigenvalues can be complex; |z| = 1 is not asymptotically stable"),
        ("as N -> inf, K_0 converges and A + B K_0 is stable", "needs stabilizable + detectable (6-6)",
         f"not stabilizable: Pi_0 = {Pi_ns[0][0, 0]:.3g} after N = 20 (grows like 4^N); "
         f"integrator with Q = 0: A + B K_0 = {1 + Ki[0][0, 0]:.4f} -> 1"),
        ("controllable = driven to 0 in finite time", "no: null-controllability is weaker (6-7)",
         "A = [[0, 1], [0, 0]], B = 0 reaches 0 in 2 steps with rank [B, AB] = 0"),
        ("the LQR state is zero after finitely many steps", "no (6-7)",
         f"|x(400)| = {np.linalg.norm(xs[-1]):.2e} > 0, decay rate {np.max(np.abs(Ec)):.4f} per step"),
        ("K follows from the Riccati equation of Pi", "from its stabilising solution (6-8)",
         f"a = 2, q = 0: Pi in {{0, 3}}; the recursion reaches Pi = {Pi_two[0][0, 0]:.6g}"),
    ]


# ---------------------------------------------------------------------------------------------
# Constrained MPC: LQR vs clipped LQR vs MPC
# ---------------------------------------------------------------------------------------------


def comparison(kind: str = "wall"):
    """The comparison of :func:`helpers.mpc.compare_controllers` on the cart.

    ``"wall"``: from p = -4 m to 0 with a wall at p <= 0.2 m, |v| <= 1 m/s, |u| <= 1 N (100 steps);
    ``"rate"``: from p = -3 m with |u| <= 1 N and |du| <= 0.2 N per step (200 steps);
    ``"input"``: the same start with |u| <= 1 N only (clipped LQR is then a feasible policy).
    """
    A, B = cart()
    Q, R = np.diag([1.0, 0.1]), [[0.01]]
    if kind == "wall":
        F, f = mpc.state_bounds([-np.inf, -1.0], [0.2, 1.0])
        return mpc.compare_controllers(A, B, Q, R, 20, [-4.0, 0.0], 100, u_min=-1, u_max=1, F=F, f=f)
    if kind == "rate":
        return mpc.compare_controllers(A, B, Q, R, 20, [-3.0, 0.0], 200, u_min=-1, u_max=1, du_min=-0.2, du_max=0.2)
    if kind == "input":
        return mpc.compare_controllers(A, B, Q, R, 20, [-3.0, 0.0], 150, u_min=-1, u_max=1)
    raise ValueError(f"kind: must be 'wall', 'rate' or 'input', got {kind!r}")


def clipped_vs_mpc(Ns=(1, 5, 20), n_starts: int = 8, seed: int = 0):
    """Realised costs of clipped LQR and MPC (DARE terminal cost) on the cart with ``|u| <= 1`` N only,
    from ``n_starts`` seeded starts ``p in [-4, 4]`` m, ``v in [-1, 1]`` m/s, for each horizon.

    Returns rows ``(N, smallest and largest J_MPC / J_clip, median J_clip - J_MPC, largest J_clip - J_MPC)``."""
    A, B = cart()
    starts = np.random.default_rng(seed).uniform([-4.0, -1.0], [4.0, 1.0], (n_starts, 2))
    rows = []
    for N in Ns:
        J = np.array([[res["clipped LQR"][1], res["MPC"][1]] for res in
                      (mpc.compare_controllers(A, B, np.diag([1.0, 0.1]), [[0.01]], N, x0, 150, u_min=-1, u_max=1)
                       for x0 in starts)])
        gap = J[:, 0] - J[:, 1]
        ratio = J[:, 1] / J[:, 0]
        rows.append((N, float(np.min(ratio)), float(np.max(ratio)), float(np.median(gap)), float(np.max(gap))))
    return rows


def comparison_figure(wall: dict, rate: dict):
    fig, axes = new_figure(2, 2, figsize=(11.0, 7.4))
    styles = {"LQR": ("0.55", ":"), "clipped LQR": ("tab:red", "-"), "MPC": ("tab:blue", "-")}
    for row, (res, title) in enumerate(((wall, "wall at p = 0.2 m, |v| <= 1 m/s, |u| <= 1 N"),
                                        (rate, "|u| <= 1 N and |du| <= 0.2 N per step"))):
        ax1, ax2 = axes[row]
        for name, (run, J, _) in res.items():
            if name == "LQR" and row == 0:
                continue                     # 30 N, off the scale; its numbers are in the table
            col, ls = styles[name]
            t = _t(run.steps + 1)
            ax1.plot(t, run.x[:, 0], ls, color=col, lw=2, label=f"{name} (J = {J:.4g})")
            ax2.step(t[:-1], run.u[:, 0], ls, where="post", color=col, lw=1.8, label=name)
        if row == 0:
            ax1.axhspan(0.2, 1.6, color="0.5", alpha=0.2, label="wall (p > 0.2 m)")
            ax1.set_ylim(-4.3, 1.6)
        else:
            ax1.set_ylim(-3.4, 3.2)
        ax2.axhspan(1.0, 1.5, color="0.5", alpha=0.15)
        ax2.axhspan(-1.5, -1.0, color="0.5", alpha=0.15, label="|u| > 1 N")
        ax2.set_ylim(-1.5, 2.4)
        ax1.set_ylabel("position p (m)")
        ax2.set_ylabel("force u (N)")
        ax1.set_title(title)
        ax2.set_title("input")
        ax1.legend(fontsize=LEGEND, loc="lower right")
        ax2.legend(fontsize=LEGEND, loc="upper center", ncol=4, columnspacing=1.0)
        for ax in (ax1, ax2):
            ax.set_xlabel("time t (s)")
            ax.grid(alpha=0.3)
    return fig


# ---------------------------------------------------------------------------------------------
# Widget 1: constrained regulation
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RegulationData:
    """One closed-loop run of the cart's MPC (widget 1)."""

    run: mpc.ClosedLoop
    N: int
    soft: bool
    u_max: float
    du_max: float
    v_max: float
    show_step: int
    cost: float              #: realised cost 1/2 sum x^T Q x + u^T R u over the steps that ran
    solve_median: float      #: median QP solve time (s) of the warm-started steps k >= 1
    solve_first: float       #: the first (cold) solve, with the solver's set-up (s)


_LOG_TICKS = (1e-6, 1e-3, 1.0, 1e3)


def regulation_figure(data: RegulationData):
    """Position, velocity (constrained), input and its rate, and the active constraints with the QP cost.

    Kept cheap to draw (it is redrawn on every control release): one legend per panel, the log
    axis of the cost with four fixed labels and no minor ticks, markers as plain lines.
    """
    run = data.run
    fig, axes = fixed_figure(2, 3, figsize=(11.0, 6.8), left=0.08, right=0.99, bottom=0.085, top=0.93,
                             wspace=0.42, hspace=0.45)
    (ax_p, ax_v, ax_u), (ax_a, ax_c, ax_d) = axes
    T = run.steps
    t = _t(T + 1)
    g0, gl, _ = GUST
    k = min(data.show_step, T - 1) if T else 0
    tp = (k + np.arange(data.N + 1)) * H
    for ax in (ax_p, ax_v, ax_u, ax_d):
        ax.axvspan(g0 * H, (g0 + gl) * H, color="tab:orange", alpha=0.3)
        if run.stopped:
            ax.axvline(T * H, color="tab:red", lw=2)
    ax_p.plot(t, run.x[:, 0], color="black", lw=2, label="closed loop")
    ax_v.axhspan(data.v_max, 10, color="tab:red", alpha=0.12)
    ax_v.axhspan(-10, -data.v_max, color="tab:red", alpha=0.12)
    ax_v.plot(t, run.x[:, 1], color="tab:blue", lw=2)
    ax_u.axhspan(data.u_max, 10, color="tab:red", alpha=0.12)
    ax_u.axhspan(-10, -data.u_max, color="tab:red", alpha=0.12)
    ax_d.axhspan(data.du_max, 10, color="tab:red", alpha=0.12)
    ax_d.axhspan(-10, -data.du_max, color="tab:red", alpha=0.12)
    if T:
        du = np.diff(run.u[:, 0], prepend=0.0)                      # u(-1) = 0, as the MPC assumes
        ax_d.step(t[:-1], du, where="post", color="tab:purple", lw=2)
        ax_p.plot(tp, run.pred_x[k, :, 0], "--", color="tab:green", lw=1.8, label=f"plan at k={k}")
        ax_v.plot(tp, run.pred_x[k, :, 1], "--", color="tab:green", lw=1.8)
        ax_u.step(t[:-1], run.u[:, 0], where="post", color="tab:purple", lw=2)
        ax_u.step(tp[:-1], run.pred_u[k, :, 0], "--", where="post", color="tab:green", lw=1.8)
    ax_p.set_ylim(-4.5, 1.0)
    ax_p.set_ylabel("position p (m)")
    ax_p.set_title("cart from p = -4 m to 0 (orange: gust)")
    ax_p.legend(fontsize=LEGEND, loc="lower right")
    v_top = max(data.v_max, float(np.max(run.x[:, 1])) if T else 0.0)
    ax_v.set_ylim(-0.2, v_top + 0.3)
    ax_v.set_ylabel("velocity v (m/s)")
    ax_v.set_title("velocity; red: |v| > v_max")
    ax_u.set_ylim(-1.3 * data.u_max, 1.3 * data.u_max)
    ax_u.set_ylabel("force u (N)")
    ax_u.set_title("input; red: |u| > u_max")
    ts = _t(T)
    later = (run.active_counts > 0) & ~run.first_active              # (T, 4): one line per marker kind
    kk, ii = np.nonzero(later)
    ax_a.plot(ts[kk], ii, "o", ms=3, color="0.6", label="active later in the plan")
    kk, ii = np.nonzero(run.first_active)
    ax_a.plot(ts[kk], ii, "o", ms=5, color="tab:red", label="binds the applied move")
    ax_a.set_yticks(range(4), ["input", "rate", "state", "softened"])
    ax_a.set_ylim(-0.6, 4.8)
    ax_a.set_title("active constraints of each QP")
    ax_a.legend(fontsize=LEGEND, loc="upper right", ncol=1)
    if T:
        ax_c.plot(ts, np.maximum(run.cost_pred, 1e-12), color="black", lw=2)
    ax_c.set_yscale("log")
    ax_c.set_ylim(1e-7, 1e4)
    ax_c.set_yticks(_LOG_TICKS, ["1e-6", "1e-3", "1", "1e3"])
    ax_c.yaxis.set_minor_locator(NullLocator())
    ax_c.set_ylabel("predicted cost V")
    ax_c.set_title("optimal cost V(x(k)) of each QP")
    ax_d.set_ylim(-1.3 * data.du_max, 1.3 * data.du_max)
    ax_d.set_ylabel("rate Δu (N/step)")
    ax_d.set_title("input rate; red: |Δu| > du_max")
    for ax in (ax_p, ax_v, ax_u, ax_a, ax_c, ax_d):
        ax.set_xlim(0, STEPS * H)
        ax.set_xlabel("time t (s)")
        ax.grid(alpha=0.3)
    fast_axes((ax_p, ax_v, ax_u, ax_a, ax_c, ax_d))
    return fig


@lru_cache(maxsize=64)
def _regulation_run(N, q, r, u_max, du_max, v_max, soft) -> mpc.ClosedLoop:
    """The closed loop of one setting, computed once: moving only the shown step redraws without
    re-simulating, and the solve times in the readout are those measured when the setting was first
    run (so a setting always shows the same readout and figure)."""
    A, B = cart()
    c = cart_mpc(N, q, r, u_max, du_max, v_max, soft)
    return mpc.simulate(mpc.MPCController(c), A, B, X0, STEPS, Bd_plant=B, disturbance=gust())


def regulation_view(N: int = 20, q: float = 1.0, r: float = 0.01, u_max: float = 1.0, du_max: float = 0.2,
                    v_max: float = 1.0, soft: bool = True, show_step: int = 6) -> ViewResult:
    """The cart's constrained MPC with the gust (widget 1).

    ``Q = diag(q, q/10)``, ``R = r``, DARE terminal cost; ``|u| <= u_max``, ``|du| <= du_max`` per
    step, ``|v| <= v_max`` soft or hard. A hard MPC that becomes infeasible stops, and the readout
    says which constraint cannot be met.
    """
    run = _regulation_run(N, float(q), float(r), float(u_max), float(du_max), float(v_max), bool(soft))
    T = run.steps
    cost = lqr.lqr_cost(run.x, run.u, np.diag([q, q / 10]), np.array([[r]])) if T else 0.0
    st = run.solve_time[np.isfinite(run.solve_time)]
    data = RegulationData(run, N, soft, u_max, du_max, v_max, show_step, cost,
                          float(np.median(st[1:])) if st.size > 1 else 0.0, float(st[0]) if st.size else 0.0)
    head = f"N={N} q={q:.3g} r={r:.3g} {'soft' if soft else 'hard'}: "
    if run.stopped:
        msg = run.stopped.split(": ", 1)[1].replace("x0: ", "")
        readout = f"{head}STOPPED at t={T * H:.1f} s: {msg[:150]}"
    else:
        soft_txt = (f"v_max exceeded at {int(np.count_nonzero(run.x[1:, 1] > v_max + 1e-7))} steps by up to "
                    f"{max(0.0, float(run.x[:, 1].max() - v_max)):.3f} m/s" if soft else "no constraint violated")
        readout = (f"{head}J={cost:.4g}, {soft_txt}; QP solve median {data.solve_median * 1e3:.2f} ms warm "
                   f"(first {data.solve_first * 1e3:.1f} ms cold), {np.mean(run.iterations):.1f} iterations")
    return ViewResult(readout=readout, figure=regulation_figure(data), data=data)


REGULATION = Widget(
    view=regulation_view,
    controls={"N": IntControl("horizon N", 1, 50), "q": LogControl("q (position)", -2, 2),
              "r": LogControl("r (force)", -3, 1), "u_max": FloatControl("u_max (N)", 0.5, 3.0, 0.1),
              "du_max": FloatControl("du_max (N/step)", 0.05, 1.0, 0.05),
              "v_max": FloatControl("v_max (m/s)", 0.5, 2.0, 0.05), "soft": Toggle("soft |v| <= v_max"),
              "show_step": IntControl("plan shown at k", 0, STEPS - 1)},
    data_type=RegulationData,
    title="constrained MPC of the cart",
    try_this="Untick soft: at t = 0.8 s the gust leaves no admissible move and the hard MPC stops, naming "
             "'v <= 1'; with soft it exceeds the limit by 0.1 m/s and recovers. Then set N = 1: without "
             "look-ahead the cart overshoots the limit by 0.2 m/s, for twice as long.",
    moves=({"soft": False}, {"N": 3}, {"du_max": 1.0}, {"v_max": 0.5, "soft": False}, {"r": 1.0, "q": 0.01},
           {"show_step": 40}),
)


# ---------------------------------------------------------------------------------------------
# Widget 2: tracking and disturbance rejection
# ---------------------------------------------------------------------------------------------

SHAPES = ("step", "square", "sine")
TRACK_STEPS = 150            #: 15 s
PUSH_AT = 60                 #: the constant force starts at t = 6 s
TRACK_NOISE = 0.005          #: position measurement noise (m)


def reference(shape: str, n_steps: int = TRACK_STEPS) -> np.ndarray:
    """Position reference (m), shape (n_steps, 1): a 1 m step at t = 1 s, a +-1 m square wave of
    period 10 s, or a sine of amplitude 1 m and period 10 s."""
    t = _t(n_steps)
    if shape == "step":
        r = (t >= 1.0).astype(float)
    elif shape == "square":
        r = np.where(np.floor(t / 5.0) % 2 == 0, 1.0, -1.0)
    elif shape == "sine":
        r = np.sin(2 * np.pi * t / 10.0)
    else:
        raise ValueError(f"shape: must be one of {SHAPES}, got {shape!r}")
    return r[:, None]


@dataclass(frozen=True)
class TrackingData:
    """One tracking run (widget 2)."""

    run: mpc.ClosedLoop
    shape: str
    d: float
    offset_free: bool
    offset: float          #: mean of y - r over the last 3 s (m)
    rms_error: float       #: RMS of p - r after the push (m)
    d_hat_end: float       #: mean of d_hat over the last 3 s (N)


def tracking_run(shape: str = "step", d: float = 0.3, offset_free: bool = False, seed: int = 0):
    """The cart tracking a position reference with preview, a constant unmeasured force ``d`` from
    t = 6 s, the position measured with noise; a Kalman filter on ``x`` (offset-free off) or on
    ``[x; d]`` with the input-disturbance model (on), whose targets and prediction use ``d_hat``."""
    A, B = cart()
    Q, R = np.diag([1.0, 0.01]), [[0.1]]
    dist = np.zeros((TRACK_STEPS, 1))
    dist[PUSH_AT:] = d
    rng = np.random.default_rng(seed)
    common = dict(C=C_POS, reference=reference(shape), preview=True, Bd_plant=B, disturbance=dist,
                  meas_std=TRACK_NOISE, rng=rng)
    if offset_free:
        model = mpc.disturbance_model(A, B, C_POS, Bd=B)
        Aa, Ba, Ca = model.augmented
        kf = mpc.SteadyStateKF(Aa, Ba, Ca, np.diag([1e-6, 1e-4, 1e-3]), [[TRACK_NOISE**2]])
        c = mpc.LinearMPC(A, B, Q, R, 15, u_min=-2, u_max=2, Bd=B)
        return mpc.simulate(mpc.MPCController(c), A, B, [0.0, 0.0], TRACK_STEPS, estimator=kf, model=model, **common)
    kf = mpc.SteadyStateKF(A, B, C_POS, np.diag([1e-6, 1e-4]), [[TRACK_NOISE**2]])
    c = mpc.LinearMPC(A, B, Q, R, 15, u_min=-2, u_max=2)
    return mpc.simulate(mpc.MPCController(c), A, B, [0.0, 0.0], TRACK_STEPS, estimator=kf, **common)


def tracking_figure(data: TrackingData):
    run = data.run
    fig, axes = fixed_figure(2, 2, figsize=(11.0, 6.6), left=0.075, right=0.985, bottom=0.085, top=0.93,
                             wspace=0.22, hspace=0.45)
    (ax1, ax2), (ax3, ax4) = axes
    t = _t(run.steps)
    for ax in axes.ravel():
        ax.axvline(PUSH_AT * H, color="tab:orange", lw=2, alpha=0.7)
    ax1.plot(t, run.r[:, 0], color="0.5", ls="--", lw=2, label="reference r")
    ax1.plot(t, run.x[:-1, 0], color="black", lw=2, label="position p")
    ax1.set_ylim(-1.6, 1.9)
    ax1.set_xlabel("time t (s)")
    ax1.set_ylabel("position (m)")
    ax1.set_title(f"{data.shape} reference; d = {data.d:g} N from t = 6 s (orange)")
    ax1.legend(fontsize=LEGEND, loc="upper right", ncol=2)
    ax2.step(t, run.u[:, 0], where="post", color="tab:purple", lw=2, label="force u")
    ax2.plot(t, -np.where(np.arange(run.steps) >= PUSH_AT, data.d, 0.0), color="tab:orange", ls="--", lw=2,
             label="-d (cancels the push)")
    ax2.set_ylim(-2.2, 2.2)
    ax2.set_xlabel("time t (s)")
    ax2.set_ylabel("force (N)")
    ax2.set_title("input")
    ax2.legend(fontsize=LEGEND, loc="upper right", ncol=2)
    true_d = np.where(np.arange(run.steps) >= PUSH_AT, data.d, 0.0)
    ax3.plot(t, true_d, color="tab:orange", lw=2, label="true d")
    if data.offset_free:
        ax3.plot(t, run.d_hat[:, 0], color="tab:green", lw=2, label="estimate d_hat")
    else:
        ax3.plot(t, np.zeros_like(t), color="tab:green", lw=2, label="no model of d: 0")
    ax3.set_ylim(-0.6, 0.6)
    ax3.set_xlabel("time t (s)")
    ax3.set_ylabel("disturbance (N)")
    ax3.set_title("what the controller knows about d")
    ax3.legend(fontsize=LEGEND, loc="lower left", ncol=2)
    ax4.plot(t, run.x[:-1, 0] - run.r[:, 0], color="black", lw=1.8)
    ax4.axhline(data.offset, color="tab:red", ls="--", lw=1.5)
    ax4.axhline(0.0, color="0.5", lw=1)
    ax4.set_ylim(-0.3, 0.3)
    ax4.set_xlabel("time t (s)")
    ax4.set_ylabel("p - r (m)")
    ax4.set_title(f"tracking error; red: offset of the last 3 s, {data.offset:+.3f} m")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    fast_axes(axes)
    return fig


def tracking_view(shape: str = "step", d: float = 0.3, offset_free: bool = False) -> ViewResult:
    """Tracking a previewed position reference under a constant unmeasured force (widget 2)."""
    if shape not in SHAPES:
        raise ValueError(f"shape: must be one of {SHAPES}, got {shape!r}")
    run = tracking_run(shape, d, offset_free)
    e = run.x[:-1, 0] - run.r[:, 0]
    last = slice(run.steps - 30, run.steps)
    offset = round(float(np.mean(e[last])), 4) + 0.0          # no "-0.000" from a rounding-level mean
    data = TrackingData(run, shape, d, offset_free, offset, float(np.sqrt(np.mean(e[PUSH_AT:] ** 2))),
                        float(np.mean(run.d_hat[last, 0])) if offset_free else 0.0)
    dh = f", d_hat={data.d_hat_end:.3f} N" if offset_free else ", no disturbance estimate"
    readout = (f"{shape}, d={d:g} N, offset-free {'on' if offset_free else 'off'}: offset {data.offset:+.3f} m "
               f"(mean of p - r, last 3 s), RMS error after the push {data.rms_error:.3f} m{dh}")
    return ViewResult(readout=readout, figure=tracking_figure(data), data=data)


TRACKING = Widget(
    view=tracking_view,
    controls={"shape": Choice("reference", SHAPES), "d": FloatControl("force d (N)", -0.5, 0.5, 0.05),
              "offset_free": Toggle("offset-free (disturbance model)")},
    data_type=TrackingData,
    title="tracking and disturbance rejection",
    try_this="Tick offset-free: the offset after the push (t = 6 s) goes from +0.19 m to zero and the estimate "
             "of d settles at 0.3 N; then choose the sine and d = -0.5 N: the mean error is -0.33 m without the "
             "disturbance model and -0.01 m with it.",
    moves=({"offset_free": True}, {"shape": "sine", "d": -0.5}, {"shape": "square", "offset_free": True},
           {"d": 0.0}),
)

WIDGETS = (REGULATION, TRACKING)


# ---------------------------------------------------------------------------------------------
# Exercises
# ---------------------------------------------------------------------------------------------


def _rate_solution():
    """The last two rows of (6.3) built by :func:`helpers.mpc.augmented_constraints` (its rate rows)."""
    Ft, E, e = mpc.augmented_constraints([[0.0]], [1.0], [-1.0], [1.0], [-0.3], [0.2])
    return Ft[-2:], E[-2:], e[-2:]


def _rate_check(answer):
    """Rows of (6.3) for m = 1, n = 1, no input or state bound, only the rate limits."""
    Ft, E, e = answer
    fe = matrix_feedback(np.asarray(e, float).reshape(-1), np.array([0.2, 0.3]), what="e", known=[
        (np.array([0.3, 0.2]), "e has the two limits swapped: the row with +u(k) bounds u(k) - u(k-1) from above "
                               "by Delta_max = 0.2"),
        (np.array([0.2, -0.3]), "e: the second row is -(u(k) - u(k-1)) <= -Delta_min = 0.3, mind the sign")])
    if not fe.correct:
        return fe
    fF = matrix_feedback(np.asarray(Ft, float), np.array([[0.0, -1.0], [0.0, 1.0]]), what="F~ (columns x, u(k-1))",
                         sign_message="F~ has the wrong sign: the seed's rows are [0 -I; 0 I]")
    if not fF.correct:
        return fF
    return matrix_feedback(np.asarray(E, float), np.array([[1.0], [-1.0]]), what="E",
                           sign_message="E has the wrong sign: the seed's rows are [I; -I]")


def _dp_solution():
    A, B = np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.0], [1.0]])
    K, _ = mpc.dp_finite_lqr(A, B, np.eye(2), [[1.0]], np.eye(2), 2)
    return K[0]


def _dp_check(answer):
    return matrix_feedback(answer, _dp_solution(), what="K_{N-2}", rtol=1e-4, known=[
        (np.zeros((1, 2)), "K_{N-2} = 0 minimises the seed's stage problem as printed, which forgets the cost to go "
                           "1/2 x(N-1)^T Pi_{N-1} x(N-1) (ERRATA 6-1)")],
        sign_message="that is chapter 5's K(k) for u = -K x; chapter 6 writes u = K_k x")


def _horizon_solution():
    Ns, rho0, _, _ = horizon_stability()
    return int(Ns[(Ns >= 2) & (rho0 < 1)][0])


def _horizon_check(answer):
    if isinstance(answer, bool) or not isinstance(answer, (int, np.integer)):
        return wrong(f"expected an integer horizon N, got {answer!r}")
    Ns, rho0, _, _ = horizon_stability(max(15, int(answer)))
    if answer < 2:
        return wrong("N must be at least 2 (N = 1 with P_f = 0 gives K_0 = 0: the open loop)")
    rho = float(rho0[int(answer) - 1])
    if rho >= 1:
        return wrong(f"with N = {answer} the receding-horizon loop is unstable: spectral radius {rho:.3f} >= 1 (ERRATA 6-5)")
    if int(answer) != _horizon_solution():
        return wrong(f"N = {answer} is stable (radius {rho:.3f}) but not the smallest such horizon")
    return correct(f"spectral radius {rho:.3f} < 1")


def _design_run(answer):
    N, q, r = answer["N"], answer["q"], answer["r"]
    A, B = cart()
    c = cart_mpc(int(N), float(q), float(r), 1.0, None, 1.0, False)
    return mpc.simulate(mpc.MPCController(c), A, B, X0, STEPS)


def _design_check(answer):
    if not isinstance(answer, dict) or not {"N", "q", "r"} <= set(answer):
        return wrong("expected a dict with keys 'N', 'q', 'r', e.g. {'N': 10, 'q': 1.0, 'r': 0.1}")
    if isinstance(answer["N"], bool) or not isinstance(answer["N"], (int, np.integer)) or not 1 <= answer["N"] <= 60:
        return wrong("N must be an integer between 1 and 60")
    if not all(isinstance(answer[k], (int, float)) and not isinstance(answer[k], bool) and answer[k] > 0 for k in "qr"):
        return wrong("q and r must be positive numbers")
    run = _design_run(answer)

    def feasible(_):
        return (not run.stopped, "the hard MPC ran all 80 steps" if not run.stopped else run.stopped[:120])

    def limits(_):
        v = max(float(np.abs(run.u).max()) - 1.0, float(np.abs(run.x[:, 1]).max()) - 1.0, 0.0)
        return (v <= 1e-6, f"largest violation of |u| <= 1 N, |v| <= 1 m/s: {tiny(v, 1e-9, '.2e')}")

    def settles(_):
        out = np.flatnonzero(np.abs(run.x[:, 0]) >= 0.08)
        ts = (out[-1] + 1) * H if out.size else 0.0
        return (ts <= 6.0, f"2% settling time {ts:.1f} s (required <= 6 s)")

    return spec_feedback(answer, [("feasibility", feasible), ("constraints", limits), ("settling", settles)])


EXERCISES = (
    Exercise(
        id="6.1", title="the rate limit in the form (6.3)",
        statement=("One input ($m = 1$), rate limits $\\Delta_{\\min} = -0.3 \\le u(k) - u(k-1) \\le \\Delta_{\\max} = 0.2$, "
                   "no other constraint, and (for this exercise) a scalar state $x$. Write the two rows of "
                   "$\\tilde F\\tilde x(k) + Eu(k) \\le e$ with $\\tilde x = [x; u(k-1)]$ as the tuple "
                   "`(F_tilde, E, e)` of shapes (2, 2), (2, 1), (2,)."),
        checker=_rate_check, solution=_rate_solution, expects="a tuple (F_tilde 2x2, E 2x1, e of 2 entries)",
        wrong=(((np.array([[0, -1.0], [0, 1.0]]), np.array([[1.0], [-1.0]]), np.array([0.3, 0.2])), "swapped"),
               ((np.array([[0, 1.0], [0, -1.0]]), np.array([[1.0], [-1.0]]), np.array([0.2, 0.3])), "wrong sign")),
        worked="# the seed's rows: [0 -I; 0 I] x~ + [I; -I] u <= [Delta_max; -Delta_min]\n"
               "solution = (np.array([[0.0, -1.0], [0.0, 1.0]]), np.array([[1.0], [-1.0]]), np.array([0.2, 0.3]))"),
    Exercise(
        id="6.2", title="one stage of dynamic programming",
        statement=("$A = [[1, 1], [0, 1]]$, $B = [0; 1]$, $Q = I$, $R = 1$, $P_f = I$, $N = 2$. Compute the gain "
                   "$K_{N-2} = K_0$ of $u^*(0) = K_0x(0)$ by dynamic programming (chapter 6's sign, a 1 x 2 array)."),
        checker=_dp_check, solution=_dp_solution, expects="a 1x2 array K_0",
        wrong=((np.zeros((1, 2)), "ERRATA 6-1"), (-_dp_solution(), "u = -K x")),
        worked="A_ = np.array([[1.0, 1.0], [0.0, 1.0]]); B_ = np.array([[0.0], [1.0]]); Q_ = np.eye(2); R_ = np.array([[1.0]])\n"
               "Pi = np.eye(2)                                   # Pi_N = P_f\n"
               "for _ in range(2):                               # stage N-1, then N-2: stage cost + cost to go (erratum 6-1)\n"
               "    K_ = -np.linalg.solve(B_.T @ Pi @ B_ + R_, B_.T @ Pi @ A_)\n"
               "    Pi = Q_ + A_.T @ Pi @ A_ + A_.T @ Pi @ B_ @ K_\n"
               "solution = K_"),
    Exercise(
        id="6.3", title="how long must the horizon be?",
        statement=("The stable plant $A = [[1.3, -0.4], [1, 0]]$, $B = [1; 0]$, output $y = x_1 - 1.5x_2$, "
                   "$Q = C^TC$, $R = 0.1$, $P_f = 0$. Applying the first gain $K_0$ of the horizon-$N$ problem at "
                   "every step, what is the smallest $N \\ge 2$ with a stable closed loop? (an integer)"),
        checker=_horizon_check, solution=_horizon_solution, expects="an integer N >= 2",
        wrong=((2, "unstable"), (6, "unstable"), (10, "not the smallest")),
        worked="A_, B_, C_ = ch.nmp_plant()\n"
               "for N_ in range(2, 30):\n"
               "    K_, _ = mpc.dp_finite_lqr(A_, B_, C_.T @ C_, [[0.1]], np.zeros((2, 2)), N_)\n"
               "    if np.max(np.abs(np.linalg.eigvals(A_ + B_ @ K_[0]))) < 1:\n"
               "        break\n"
               "solution = N_"),
    Exercise(
        id="6.4", title="design a constrained MPC (open)",
        statement=("The cart from $p = -4$ m at rest to 0, with $|u| \\le 1$ N and $|v| \\le 1$ m/s as *hard* "
                   "constraints (no rate limit, no gust): choose the horizon $N$ and the weights "
                   "$Q = \\mathrm{diag}(q, q/10)$, $R = r$ so that the MPC runs all 8 s without violating a "
                   "constraint and $|p| < 0.08$ m from $t = 6$ s on. Answer `{'N': ..., 'q': ..., 'r': ...}`."),
        checker=_design_check, solution=lambda: {"N": 20, "q": 1.0, "r": 0.01},
        expects="a dict {'N': int, 'q': float, 'r': float}",
        wrong=(({"N": 20, "q": 0.01, "r": 10.0}, "settling"), ({"N": 0, "q": 1.0, "r": 0.01}, "N must be")),
        worked="# a horizon long enough to see the braking distance at 1 m/s (0.5 m, 1 s) and a position weight that\n"
               "# makes the cart use the full force: the checker reports the settling time and the largest violation\n"
               "solution = {'N': 20, 'q': 1.0, 'r': 0.01}"),
)
