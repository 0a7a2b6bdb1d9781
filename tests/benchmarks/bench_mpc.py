"""Chapter 6 benchmarks: one closed-loop MPC step against cvxpy, our overhead against the raw
solver call, OSQP against DAQP, and the scaling of the step time with the horizon N.

The problem is :func:`helpers.mpc.two_mass_problem` (nx = 4, nu = 2, input, rate and state
bounds, DARE terminal cost).  "One step" is timed over a recorded closed loop of ``STEPS``
states, so that every side solves the same sequence of QPs (and a warm-started solver sees the
same history); times are per step.
"""

from __future__ import annotations

import numpy as np

from benchmarks.common import Case, Stat, measure, measure_pair
from benchmarks.scaling import fit_exponent, fit_slice
from helpers import mpc

STEPS = 40


def _recorded_run(c: mpc.LinearMPC, x0, steps):
    """States and previous inputs of our closed loop (the QP sequence every side solves)."""
    run = mpc.simulate(mpc.MPCController(c), c.A, c.B, x0, steps)
    u_prev = np.vstack([np.zeros(c.m), run.u[:-1]])
    return run.x[:-1], u_prev


def _cvxpy_problem(c: mpc.LinearMPC):
    """The same MPC as a cvxpy Parameter problem (compiled once, DPP), solved by DAQP in cvxpy."""
    import cvxpy as cp

    n, m, N = c.n, c.m, c.N
    x0, up = cp.Parameter(n), cp.Parameter(m)
    X, U = cp.Variable((N + 1, n)), cp.Variable((N, m))
    cons, cost = [X[0] == x0], 0
    for k in range(N):
        cons += [X[k + 1] == c.A @ X[k] + c.B @ U[k], U[k] <= c.u_max, U[k] >= c.u_min,
                 U[k] - (up if k == 0 else U[k - 1]) <= c.du_max, U[k] - (up if k == 0 else U[k - 1]) >= c.du_min,
                 c.F @ X[k + 1] <= c.f]
        cost += 0.5 * cp.quad_form(X[k], c.Q) + 0.5 * cp.quad_form(U[k], c.R)
    cost += 0.5 * cp.quad_form(X[N], c.P_f)
    return cp.Problem(cp.Minimize(cost), cons), x0, up, U


def step_cases(quick=False):
    """Ours vs cvxpy (target >= 10x faster), our overhead vs the raw solver (target <= 1), OSQP vs DAQP."""
    import cvxpy as cp

    N = 20
    steps = 5 if quick else STEPS
    rep = 1 if quick else 9
    c, x0 = mpc.two_mass_problem(N)
    xs, ups = _recorded_run(c, x0, steps)
    prob, px0, pup, U = _cvxpy_problem(c)

    def ours():
        for x, u in zip(xs, ups):
            c.solve(x, u)

    def theirs():
        for x, u in zip(xs, ups):
            px0.value, pup.value = x, u
            prob.solve(solver=cp.DAQP, primal_tol=1e-9)

    theirs()                                   # compile once (DPP) before timing
    a, b = measure_pair(ours, theirs, repeat=rep, scale=1.0 / steps)
    out = [Case("06 MPC", f"closed-loop MPC step, nx=4 nu=2 N={N}, input+rate+state bounds", a, b,
                "cvxpy Parameter problem (DPP, compiled once), DAQP", ("ratio<=", 0.1), unit="s/step",
                note=f"{steps} recorded steps, same solver and primal tolerance 1e-9; cvxpy's DAQP call is cold")]

    # overhead, paired inside each step: our step's wall time minus the raw solver call it makes
    # (DAQP update + solve, timed by helpers.qp around exactly that), summed over the recorded steps
    import time

    def paired():
        over = raw = 0.0
        for x, u in zip(xs, ups):
            t0 = time.perf_counter()
            sol = c.solve(x, u)
            total = time.perf_counter() - t0
            over += total - sol.solve_time
            raw += sol.solve_time
        return over, raw

    paired()
    pairs = [paired() for _ in range(1 if quick else 31)]   # 31 x 40 steps: ~0.2 s; a steadier median under load
    overhead = Stat([o for o, _ in pairs], 1.0 / steps)
    solver = Stat([r for _, r in pairs], 1.0 / steps)
    out.append(Case("06 MPC", f"our overhead per step (validation, QP data, result), N={N}", overhead, solver,
                    "the raw DAQP update + solve inside the same steps", ("ratio<=", 1.0), unit="s/step",
                    note="paired: each step's wall time minus its solver call"))

    o, _ = mpc.two_mass_problem(N, backend="osqp")

    def osqp_steps():
        for x, u in zip(xs, ups):
            o._solver._solve(*o.qp_data(x, u))

    ours()
    a2, b2 = measure_pair(ours, osqp_steps, repeat=rep, scale=1.0 / steps)
    out.append(Case("06 MPC", f"MPC step with DAQP vs OSQP, N={N}", a2, b2, "OSQP 1.1.3 (eps 1e-3), warm", None,
                    unit="s/step", note="the solver choice of environment.txt"))
    return out


def scaling_case(quick=False):
    """Median warm step time for N = 10..200; exponent fitted over the upper half of the sizes.

    Expected 2: with ``H`` factorised once, a warm step updates the linear term and the bounds
    (``O(n_z^2)`` and ``O(rows * n_z)`` with ``n_z = N m`` variables and ``rows ~ N``) and makes
    one or two active-set iterations of ``O(n_z^2)`` each.
    """
    sizes = [10, 20] if quick else [10, 20, 40, 80, 120, 160, 200]
    steps = 4 if quick else 20
    times = []
    for N in sizes:
        c, x0 = mpc.two_mass_problem(N)
        xs, ups = _recorded_run(c, x0, steps)

        def run():
            for x, u in zip(xs, ups):
                c.solve(x, u)

        times.append(measure(run, repeat=1 if quick else 5, scale=1.0 / steps))
    med = [t.median for t in times]
    fit = fit_slice(len(sizes))
    p = fit_exponent(sizes[fit], med[fit])
    table = ", ".join(f"N={n}: {t * 1e3:.3g} ms" for n, t in zip(sizes, med))
    return [Case("06 MPC", f"closed-loop MPC step scaling in N (fitted exponent {p:.2f}, expected 2)", times[-1],
                 None, "", None, unit="s/step",
                 note=f"exponent over N={sizes[fit][0]}..{sizes[-1]}; {table}")]


def cases(quick: bool = False) -> list[Case]:
    return step_cases(quick) + scaling_case(quick)
