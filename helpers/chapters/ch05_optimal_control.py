"""Presentation of chapter 5 (``notebooks/05_optimal_control.ipynb``): the quadratic-surface and
Lagrange figures, the LQR response, Riccati, Nyquist, tracking and H-infinity figures, the three
widgets and the exercises. The algorithms are in :mod:`helpers.optimization` and :mod:`helpers.lqr`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize
from matplotlib.ticker import MaxNLocator

from ..exercises import Exercise, as_answer_array, matrix_feedback, spec_feedback
from ..lqr import (c2d, care, clqr_gain, dare, dlqr, gain_interval, lqg_input_loop, lqr, phase_margin, sigma_max_response,
                   simulate_feedback, simulate_integral, simulate_tracking, tracking_cost, tracking_finite)
from ..numdiff import hessian
from ..optimization import (QP, CriticalPoint, classify_hessian, critical_point, gradients_at, grid_2d, kkt_active_set,
                            lagrange_data, lagrange_quadratic, quadratic_cost, trial_and_error)
from ..plotting import fast_axes, fixed_figure, new_figure
from ..validation import as_matrix, as_vector, check_int, check_scalar
from ..widgets import FloatControl, LogControl, ViewResult, Widget


#: Fixed window of the quadratic-surface figure: u in [-U_WINDOW, U_WINDOW]^2 and L in
#: [-L_WINDOW, L_WINDOW], so that moving S slides the surface across a fixed frame.
U_WINDOW, L_WINDOW = 3.0, 30.0

#: Contour levels of L (symmetric, roughly logarithmic, so shallow and steep bowls both show rings).
SURFACE_LEVELS = np.array([-30, -20, -12, -6, -3, -1, 0, 1, 3, 6, 12, 20, 30], dtype=float)


def surface_figure(Q, S, *, num: int = 31):
    """Contours (left) and 3-D surface (right) of (5.3) for a 2 x 2 ``Q``, with the critical point.

    The window is fixed (``u`` in ``[-3, 3]^2``, ``L`` in ``[-30, 30]``, fixed contour levels and
    colours), so a change of ``S`` moves the picture instead of relabelling the axes; the part of the
    surface outside the ``L`` window is cut away.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib as mpl

    Q = as_matrix("Q", Q, shape=(2, 2))
    S = as_vector("S", S, size=2)
    num = check_int("num", num, low=5)
    cp = critical_point(Q, S)
    U1, U2 = grid_2d((0.0, 0.0), U_WINDOW, num)
    Lg = quadratic_cost(np.stack([U1, U2], axis=-1), Q, S)
    fig, (ax, ax3) = fixed_figure(1, 2, figsize=(11.0, 4.8), left=0.07, right=0.97, bottom=0.12, top=0.88,
                                  wspace=0.15, projections=(None, "3d"))
    # blues below 0, reds above, none of them near white; the level L = 0 is drawn in black
    half = (len(SURFACE_LEVELS) - 1) // 2
    base = mpl.colormaps["RdBu_r"]
    cmap = mpl.colors.ListedColormap([base(v) for v in np.concatenate([np.linspace(0.0, 0.32, half),
                                                                       np.linspace(0.68, 1.0, half)])])
    norm = mpl.colors.BoundaryNorm(SURFACE_LEVELS, cmap.N)
    nonzero = SURFACE_LEVELS[SURFACE_LEVELS != 0]
    ax.contour(U1, U2, Lg, levels=nonzero, colors=[cmap(norm(v - 1e-9 * np.sign(v))) for v in nonzero],
               linewidths=1.5)
    ax.contour(U1, U2, Lg, levels=[0.0], colors="black", linewidths=1.5, linestyles="--")
    cb = fig.colorbar(mpl.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.85,
                      ticks=SURFACE_LEVELS[::2])
    cb.set_label("L(u) (dashed: L = 0)")
    inside = cp.u_star is not None and np.all(np.abs(cp.u_star) <= U_WINDOW)
    if inside:
        ax.plot(*cp.u_star, "k*", ms=16)
    where = ("u* outside the window" if cp.u_star is not None and not inside
             else "no unique u*" if cp.u_star is None else "star: u*")
    ax.set_xlim(-U_WINDOW, U_WINDOW)
    ax.set_ylim(-U_WINDOW, U_WINDOW)
    ax.set_xlabel("$u_1$")
    ax.set_ylabel("$u_2$")
    ax.set_aspect("equal")
    eig = cp.eigenvalues
    ax.set_title(f"eig($Q_s$) = ({eig[0]:.2f}, {eig[1]:.2f}): {cp.verdict}; {where}")
    # every second grid line: 225 facets instead of 900 (the 3-D sort is most of the redraw)
    Lc = np.where(np.abs(Lg) <= L_WINDOW, Lg, np.nan)
    ax3.plot_surface(U1, U2, Lc, cmap=base, norm=mpl.colors.Normalize(-L_WINDOW, L_WINDOW), alpha=0.85,
                     linewidth=0, rstride=2, cstride=2)
    if inside and abs(cp.L_star) <= L_WINDOW:
        ax3.scatter([cp.u_star[0]], [cp.u_star[1]], [cp.L_star], color="black", s=60, depthshade=False)
    ax3.set_xlim(-U_WINDOW, U_WINDOW)
    ax3.set_ylim(-U_WINDOW, U_WINDOW)
    ax3.set_zlim(-L_WINDOW, L_WINDOW)
    ax3.set_xlabel("$u_1$")
    ax3.set_ylabel("$u_2$")
    ax3.set_zlabel("L(u)")
    ax3.set_title(r"surface $L = \frac{1}{2}u^TQu + Su$  (5.3)")
    for axis in (ax.xaxis, ax.yaxis, ax3.xaxis, ax3.yaxis, ax3.zaxis):  # fewer ticks: faster redraw
        axis.set_major_locator(MaxNLocator(5))
    return fig


def lagrange_figure(Q, R, B, c, *, half_width: float = 2.5, num: int = 121):
    """Figs. 5.1/5.2 for the scalar case of (5.12) (n = m = 1, the plane w = (x, u)).

    Contours of ``L(x, u)``, the constraint line ``x + B u + c = 0``, the optimum and the
    two gradients ``L_w`` and ``f_w`` drawn from it: they are parallel, ``L_w = -lambda f_w``.
    """
    Q, R, B, c = lagrange_data(Q, R, B, c)
    if Q.shape != (1, 1) or R.shape != (1, 1):
        raise ValueError(f"Q: the figure is for scalar x and u (n = m = 1), got Q {Q.shape}, R {R.shape}")
    sol = lagrange_quadratic(Q, R, B, c)
    X, U = grid_2d((sol.x[0], sol.u[0]), half_width, num)
    Lg = 0.5 * Q[0, 0] * X**2 + 0.5 * R[0, 0] * U**2
    fig, ax = new_figure(figsize=(6.4, 5.6))
    cs = ax.contour(X, U, Lg, levels=12, cmap="Blues")
    ax.clabel(cs, fontsize=10, fmt="%.2g")
    uu = np.linspace(U.min(), U.max(), 50)
    ax.plot(-B[0, 0] * uu - c[0], uu, "r-", lw=2, label="constraint $f = x + Bu + c = 0$")
    ax.contour(X, U, Lg, levels=[sol.L_star], colors="red", linestyles="--")
    L_w, f_w = gradients_at(sol.x, sol.u, Q, R, B)
    scale = 0.8 / max(np.linalg.norm(L_w), 1e-12)
    ax.annotate("", xy=(sol.x[0] + scale * L_w[0], sol.u[0] + scale * L_w[1]), xytext=(sol.x[0], sol.u[0]),
                arrowprops=dict(arrowstyle="->", color="tab:green", lw=2.5))
    fs = 0.8 / np.linalg.norm(f_w[0])
    ax.annotate("", xy=(sol.x[0] + fs * f_w[0, 0], sol.u[0] + fs * f_w[0, 1]), xytext=(sol.x[0], sol.u[0]),
                arrowprops=dict(arrowstyle="->", color="tab:purple", lw=2.5))
    ax.plot([], [], color="tab:green", lw=2.5, label=r"$\nabla L$ (scaled)")
    ax.plot([], [], color="tab:purple", lw=2.5, label=r"$\nabla f$ (scaled)")
    ax.plot(sol.x[0], sol.u[0], "ro", ms=9, label=f"optimum, $\\lambda$ = {sol.lam[0]:.3g}")
    ax.set_xlim(X.min(), X.max())
    ax.set_ylim(U.min(), U.max())
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("u")
    ax.set_title("Figs. 5.1/5.2: the constraint is tangent to a contour,\nso the gradients are parallel")
    ax.legend(loc="lower left", fontsize=10)
    return fig


def surface_view(q11: float = 2.0, q12: float = 0.5, q22: float = 1.0, s1: float = -1.0,
                 s2: float = 0.5) -> ViewResult:
    """Pure view of the quadratic-surface widget: ``Q = [[q11, q12], [q12, q22]]``, ``S = [s1, s2]``.

    Readout: the parameters, the eigenvalues of ``Q_s = L_uu`` (whose signs decide the verdict, in
    any dimension; the determinant rule is erratum 5-1), the verdict and ``u*``.
    """
    Q = np.array([[q11, q12], [q12, q22]], dtype=float)
    S = np.array([s1, s2], dtype=float)
    cp = critical_point(Q, S)
    where = ("u* = (%.3g, %.3g)" % tuple(cp.u_star + 0.0)) if cp.u_star is not None else "no unique u*"
    readout = (f"q11={q11:.3g} q12={q12:.3g} q22={q22:.3g} s=({s1:.3g}, {s2:.3g}): "
               f"eig(Q_s) = ({cp.eigenvalues[0]:.3g}, {cp.eigenvalues[1]:.3g}) -> {cp.verdict}, {where}")
    return ViewResult(readout, surface_figure(Q, S), cp)


SURFACE = Widget(
    view=surface_view,
    controls={"q11": FloatControl("q11", -3.0, 3.0, 0.1), "q12": FloatControl("q12 = q21", -3.0, 3.0, 0.1),
              "q22": FloatControl("q22", -3.0, 3.0, 0.1), "s1": FloatControl("s1", -3.0, 3.0, 0.1),
              "s2": FloatControl("s2", -3.0, 3.0, 0.1)},
    data_type=CriticalPoint,
    title="quadratic surface",
    try_this="Move s1: the bowl slides through the fixed window while eig(Q_s) = (0.79, 2.21) and the verdict stay; "
             "raise q12 to 2.5: one eigenvalue turns negative (-1.05) and the bowl becomes a saddle.",
    moves=({"q12": 2.5}, {"s1": 2.0}, {"q12": 1.5}, {"q11": 0.5, "s1": 2.0}, {"q22": 3.0, "s2": -1.5}),
)


def gains_figure(K, *, title: str = "time-varying gains K(k) of (5.26)", K_inf=None, dt: float | None = None,
                 ylabel: str = "gain entry"):
    """Plot every entry of a stack of gains ``K[k]`` against ``k`` (or ``t = k dt``), with ``K_inf``."""
    K = np.asarray(K, float)
    N, m, n = K.shape
    t = np.arange(N) if dt is None else np.arange(N) * dt
    fig, ax = new_figure(figsize=(8.0, 4.2))
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]
    for i in range(m):
        for j in range(n):
            c = colors[(i * n + j) % len(colors)]
            ax.plot(t, K[:, i, j], color=c, lw=2, label=f"$K_{{{i + 1}{j + 1}}}$")
            if K_inf is not None:
                ax.axhline(np.asarray(K_inf)[i, j], color=c, ls=":", lw=1.2)
    ax.set_xlabel("time step k" if dt is None else "time t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title + ("  (dotted: $K_\\infty$)" if K_inf is not None else ""))
    ax.legend(loc="best", ncol=2)
    ax.grid(alpha=0.3)
    return fig


#: Plant of the LQR widgets: a double integrator (position in m, velocity in m/s, force in N
#: on 1 kg), sampled at H_WIDGET s for the discrete widget.
A_DI = np.array([[0.0, 1.0], [0.0, 0.0]])


B_DI = np.array([[0.0], [1.0]])


H_WIDGET = 0.1


X0_WIDGET = np.array([1.0, 0.0])

#: Horizon (s) over which the LQR widgets measure the settling time; the figures show the first T s.
T_MEASURE = 40.0

#: The band of the settling time: |x1| <= SETTLE_BAND m (2 % of x1(0) = 1 m) from then on.
SETTLE_BAND = 0.02


def lqr_weights(q1_over_r: float, q2_over_q1: float):
    """``Q = diag(q1, q2)``, ``R = r`` with ``r = 1``: the gain depends on ``Q/R`` only, so the two
    ratios ``q1/r`` and ``q2/q1`` are the LQR's two degrees of freedom for this plant."""
    q1 = check_scalar("q1_over_r", q1_over_r, low=0.0, low_open=True)
    sigma = check_scalar("q2_over_q1", q2_over_q1, low=0.0)
    return np.diag([q1, q1 * sigma]), np.array([[1.0]])


def cheap_control_limit(q2_over_q1: float, *, discrete: bool, h: float = H_WIDGET) -> np.ndarray:
    """Where the closed-loop poles of the LQR on the (sampled) double integrator go as ``q1/r -> inf``
    with ``q2/q1 = sigma`` fixed (the stable roots of the symmetric root locus at ``r = 0``).

    Continuous: ``s^4 - (q2/r) s^2 + q1/r = 0``; one pole runs off to ``-inf`` (like
    ``-sqrt(q2/r)``), the other stops at ``-1/sqrt(sigma)``; returned as ``[-inf, -1/sqrt(sigma)]``
    (``[-inf, -inf]`` for ``sigma = 0``: a Butterworth pair at 135 degrees).  Discrete (ZOH, step
    ``h``): ``q1 |b1(z)|^2 + q2 |b2(z)|^2 = 0`` with ``b1 = h^2/2 (z + 1)``, ``b2 = h (z - 1)`` gives
    ``z = (c - 1)/(c + 1)``, ``c = (2/h) sqrt(sigma)``, and the other pole goes to the origin.  For
    ``sigma = 0`` that pole goes to ``z = -1``, the sampling zero on the unit circle; both reach the
    origin only for ``sigma = h^2/4``.
    """
    sigma = check_scalar("q2_over_q1", q2_over_q1, low=0.0)
    if not discrete:
        return np.array([-np.inf, -np.inf if sigma == 0 else -1.0 / np.sqrt(sigma)])
    c = 2.0 / h * np.sqrt(sigma)
    return np.array([0.0, (c - 1.0) / (c + 1.0)])


def _settling_time(t, x1, band: float = SETTLE_BAND) -> float:
    """The last time with ``|x1| > band`` (``inf`` if it is still outside at the end)."""
    out = np.nonzero(np.abs(x1) > band)[0]
    if out.size == 0:
        return 0.0
    return float(t[out[-1] + 1]) if out[-1] + 1 < t.size else float("inf")


@dataclass(frozen=True)
class LQRData:
    """What an LQR widget shows: gain, Riccati solution (for ``r = 1``), closed-loop poles, the
    cheap-control limit of the poles, the response on the plotting window and its measures."""

    K: np.ndarray
    S: np.ndarray
    poles: np.ndarray
    limit: np.ndarray             # cheap_control_limit(q2/q1)
    stability: float              # spectral radius (discrete) or largest real part (continuous)
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    peak_u: float                 # N, over T_MEASURE
    settling: float               # s, |x1| <= SETTLE_BAND from then on (inf: not within T_MEASURE)
    int_x1: float                 # integral of x1^2 dt, m^2 s (sampled: h sum x1(k)^2), infinite horizon
    int_u: float                  # integral of u^2 dt, N^2 s (exact for the ZOH staircase), infinite horizon


def _readout(prefix, d: LQRData, discrete: bool) -> str:
    p = np.sort_complex(d.poles)
    if np.all(np.abs(p.imag) < 1e-9):
        poles = ", ".join(f"{v.real:.3g}" for v in p)
    else:
        poles = f"{p[0].real:.3g} ± {abs(p[0].imag):.3g}j"
    settle = f"{d.settling:.2f} s" if np.isfinite(d.settling) else f"> {T_MEASURE:g} s"
    lim = (f"z -> 0, {d.limit[1]:.3g}" if discrete else
           ("s -> -∞, -∞" if np.isinf(d.limit[1]) else f"s -> -∞, {d.limit[1]:.3g}"))
    return (f"{prefix}: K=[{d.K[0, 0]:.3g}, {d.K[0, 1]:.3g}], poles {poles}; peak |u| {d.peak_u:.3g} N, "
            f"settling {settle}, int x1^2 {d.int_x1:.3g} m^2 s, int u^2 {d.int_u:.3g} N^2 s; "
            f"cheap-control limit {lim}")


def dlqr_view(q1_over_r: float = 10.0, q2_over_q1: float = 0.1, T: float = 8.0) -> ViewResult:
    """Pure view of the discrete LQR widget on the sampled double integrator (h = 0.1 s).

    ``Q = diag(q1, q2)``, ``R = r``: ``K`` depends only on ``q1/r`` and ``q2/q1``.  Infinite-horizon
    gain, response from ``x(0) = (1 m, 0)``.  Readout: ``K``, the poles, peak ``|u|`` (N), the 2 %
    settling time (s), ``h sum x1^2`` (m^2 s), ``h sum u^2`` (N^2 s) and where the poles go as
    ``q1/r -> inf`` (:func:`cheap_control_limit`).
    """
    Ad, Bd = c2d(A_DI, B_DI, H_WIDGET)
    Q, R = lqr_weights(q1_over_r, q2_over_q1)
    K, S, poles = dlqr(Ad, Bd, Q, R)
    N = int(round(T_MEASURE / H_WIDGET))
    x, u = simulate_feedback(Ad, Bd, K, X0_WIDGET, N)
    t = np.arange(N + 1) * H_WIDGET
    Acl = Ad - Bd @ K
    P1 = scipy.linalg.solve_discrete_lyapunov(Acl.T, np.diag([1.0, 0.0]))
    Pu = scipy.linalg.solve_discrete_lyapunov(Acl.T, K.T @ K)
    d = LQRData(K, S, poles, cheap_control_limit(q2_over_q1, discrete=True), float(np.max(np.abs(poles))),
                t, x, u, float(np.abs(u).max()), _settling_time(t, x[:, 0]),
                float(H_WIDGET * X0_WIDGET @ P1 @ X0_WIDGET), float(H_WIDGET * X0_WIDGET @ Pu @ X0_WIDGET))
    readout = _readout(f"q1/r={q1_over_r:.3g} q2/q1={q2_over_q1:.3g}", d, discrete=True)
    fig = dlqr_figure(d, T=T, title=f"discrete LQR, double integrator sampled at h = {H_WIDGET} s")
    return ViewResult(readout, fig, d)


def clqr_view(q1_over_r: float = 10.0, q2_over_q1: float = 0.1, T: float = 8.0) -> ViewResult:
    """Pure view of the continuous LQR widget on the double integrator.

    The response ``x(t) = e^{(A - B K) t} x(0)`` is evaluated exactly on a grid (step 0.02 s).
    Readout as in :func:`dlqr_view`, with the integrals from Lyapunov equations (exact).
    """
    Q, R = lqr_weights(q1_over_r, q2_over_q1)
    K, S, poles = lqr(A_DI, B_DI, Q, R)
    t = np.linspace(0, T_MEASURE, int(round(T_MEASURE / 0.02)) + 1)
    Acl = A_DI - B_DI @ K
    step = scipy.linalg.expm(Acl * (t[1] - t[0]))
    x = np.empty((t.size, 2))
    x[0] = X0_WIDGET
    for k in range(1, t.size):
        x[k] = step @ x[k - 1]
    u = -x @ K.T
    P1 = scipy.linalg.solve_continuous_lyapunov(Acl.T, -np.diag([1.0, 0.0]))
    Pu = scipy.linalg.solve_continuous_lyapunov(Acl.T, -(K.T @ K))
    d = LQRData(K, S, poles, cheap_control_limit(q2_over_q1, discrete=False), float(np.max(poles.real)),
                t, x, u, float(np.abs(u).max()), _settling_time(t, x[:, 0]),
                float(X0_WIDGET @ P1 @ X0_WIDGET), float(X0_WIDGET @ Pu @ X0_WIDGET))
    readout = _readout(f"q1/r={q1_over_r:.3g} q2/q1={q2_over_q1:.3g}", d, discrete=False)
    fig = clqr_figure(d, T=T, title="continuous LQR, double integrator")
    return ViewResult(readout, fig, d)


def _response_figure(d: LQRData, *, T: float, discrete: bool, title: str):
    fig, axes = fixed_figure(1, 3, figsize=(11.5, 3.9), left=0.07, right=0.985, bottom=0.14, top=0.8, wspace=0.36)
    show = d.t <= T + 1e-9
    ax = axes[0]
    ax.axhspan(-SETTLE_BAND, SETTLE_BAND, color="tab:green", alpha=0.25, lw=0)
    ax.plot(d.t[show], d.x[show, 0], lw=2, color="tab:blue")
    if np.isfinite(d.settling) and d.settling <= T:
        ax.axvline(d.settling, color="tab:green", ls="--", lw=1.5)
    ax.set_xlim(0, T)
    ax.set_ylim(-0.6, 1.1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("position $x_1$ (m)")
    ax.set_title("position; band ±2 cm, dashed: settled")
    ax.grid(alpha=0.3)
    ax = axes[1]
    n_u = len(d.u)
    if discrete:
        tu = d.t[:n_u][show[:n_u]]
        ax.step(tu, d.u[:n_u][show[:n_u], 0], where="post", color="tab:red", lw=2)
    else:
        ax.plot(d.t[show], d.u[show, 0], color="tab:red", lw=2)
    ax.set_xlim(0, T)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("force u (N)")
    ax.set_title(f"control, peak |u| = {d.peak_u:.3g} N")
    ax.grid(alpha=0.3)
    ax = axes[2]
    if discrete:
        th = np.linspace(0, 2 * np.pi, 200)
        ax.plot(np.cos(th), np.sin(th), "k--", lw=1)
        ax.plot([-1.0], [0.0], "ko", mfc="none", ms=9, mew=1.5)
        ax.plot(d.limit.real, np.zeros(2), "s", color="tab:purple", mfc="none", ms=10, mew=2)
        ax.set_xlim(-1.2, 1.2)
        ax.set_ylim(-1.2, 1.2)
        ax.set_aspect("equal")
        ax.set_xlabel("Re z")
        ax.set_ylabel("Im z")
        ax.set_title("poles (x), limit as q1/r → ∞ (□),\nsampling zero −1 (○), unit circle")
    else:
        ax.axvline(0, color="k", ls="--", lw=1)
        span = max(1.0, 1.2 * float(np.max(np.abs(d.poles))))
        fin = d.limit[np.isfinite(d.limit)]
        if fin.size and abs(fin[0]) <= span:
            ax.plot(fin.real, np.zeros(fin.size), "s", color="tab:purple", mfc="none", ms=10, mew=2)
        ax.set_xlim(-span, 0.2 * span)
        ax.set_ylim(-span, span)
        ax.set_xlabel("Re s (1/s)")
        ax.set_ylabel("Im s (rad/s)")
        ax.set_title("poles (x), finite limit as\nq1/r → ∞ (□), imaginary axis")
    ax.plot(d.poles.real, d.poles.imag, "rx", ms=12, mew=2.5)
    ax.grid(alpha=0.3)
    fast_axes(axes)
    fig.suptitle(title, y=0.99)
    return fig


def dlqr_figure(d: LQRData, *, T: float = 8.0, title: str):
    """Position with the settling band, control (a staircase), and poles with the unit circle, the
    sampling zero and the cheap-control limit."""
    return _response_figure(d, T=T, discrete=True, title=title)


def clqr_figure(d: LQRData, *, T: float = 8.0, title: str):
    """Position with the settling band, control, and poles with the imaginary axis."""
    return _response_figure(d, T=T, discrete=False, title=title)


_LQR_CONTROLS = {"q1_over_r": LogControl("q1/r", -2, 6), "q2_over_q1": LogControl("q2/q1", -4, 1)}

DLQR = Widget(
    view=dlqr_view, controls=_LQR_CONTROLS, data_type=LQRData,
    title="discrete LQR weights",
    try_this="Raise q1/r from 10 to 1e5 (cheap control): peak |u| grows from 2.76 to 27 N, yet only one pole goes to the "
             "origin, the other stops at z = 0.727 (□), a limit set by q2/q1; lower q2/q1 and that limit moves left "
             "(0 at 0.0025 = h²/4, -0.667 at 1e-4, -1 as q2 -> 0).",
    moves=({"q1_over_r": 1e5}, {"q1_over_r": 1e5, "q2_over_q1": 10 ** -2.6}, {"q1_over_r": 1e5, "q2_over_q1": 1e-4},
           {"q1_over_r": 0.01}),
)

CLQR = Widget(
    view=clqr_view, controls=_LQR_CONTROLS, data_type=LQRData,
    title="continuous LQR weights",
    try_this="Raise q1/r from 10 to 1e5: peak |u| grows 100-fold (3.16 to 316 N) and one pole runs off to -100 1/s, "
             "but the other stops at -1/sqrt(q2/q1) = -3.16 1/s (□), so the settling time only falls from 3.18 to "
             "1.26 s; lower q2/q1 to 1e-4 as well: 0.34 s.",
    moves=({"q1_over_r": 1e5}, {"q1_over_r": 1e5, "q2_over_q1": 1e-4}, {"q1_over_r": 0.01}),
)

WIDGETS = (SURFACE, DLQR, CLQR)


# --- figures and scenarios of the notebook -------------------------------------------------------

def riccati_figure(t, S_t, S_c, K_c, B, R):
    """(5.30) integrated backward: entries of S(t) and of K(t) = R^-1 B^T S(t), with the CARE values."""
    fig, axes = new_figure(1, 2, figsize=(11.0, 4.0))
    for (i, j), col in zip([(0, 0), (0, 1), (1, 1)], ["tab:blue", "tab:orange", "tab:green"]):
        axes[0].plot(t, S_t[:, i, j], color=col, lw=2, label=f"$S_{{{i+1}{j+1}}}(t)$")
        axes[0].axhline(S_c[i, j], color=col, ls=":", lw=1.2)
    K_t = clqr_gain(B, R, S_t)
    for j, col in enumerate(["tab:red", "tab:purple"]):
        axes[1].plot(t, K_t[:, 0, j], color=col, lw=2, label=f"$K_{{1{j+1}}}(t)$")
        axes[1].axhline(K_c[0, j], color=col, ls=":", lw=1.2)
    axes[0].set(xlabel="time t (s)", ylabel="entry of S(t)", title="(5.30) integrated backward from S(T) = 0 (dotted: CARE)")
    axes[1].set(xlabel="time t (s)", ylabel="gain entry", title="K(t) = R$^{-1}$B$^T$S(t) (5.31)")
    for ax in axes:
        ax.legend()
        ax.grid(alpha=0.3)
    return fig


def nyquist_figure(G_c, G_d):
    """Nyquist curves of the continuous and the discrete LQR loop ``G_K = K (sI - A)^{-1} B`` with the
    unit disc around -1 (which Kalman's inequality keeps the continuous curve out of)."""
    fig, axes = new_figure(1, 2, figsize=(11.0, 5.4))
    circ = np.exp(1j * np.linspace(0, 2 * np.pi, 300))
    for ax, Gw, title, lab in ((axes[0], G_c, "continuous LQR (mass-spring-damper)", r"$G_K(j\omega)$"),
                               (axes[1], G_d, "discrete LQR, x(k+1) = 2x(k) + u(k)", r"$G_K(e^{j\omega h})$")):
        ax.plot(Gw.real, Gw.imag, "b-", lw=2, label=lab + r", $\omega \geq 0$")
        ax.plot(Gw.real, -Gw.imag, "b--", lw=1, label=r"$\omega < 0$")
        ax.fill(-1 + circ.real, circ.imag, color="tab:red", alpha=0.15, label="unit disc around -1")
        ax.plot([-1], [0], "r+", ms=14, mew=2)
        ax.set(xlabel="Re $G_K$", ylabel="Im $G_K$", title=title, xlim=(-3, 2), ylim=(-2.5, 2.5))
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels + [], loc="outside lower center", ncol=3, fontsize=10)
    return fig


@dataclass(frozen=True)
class ConstantReference:
    """Feedforward (with and without an input disturbance) and integral action, constant reference."""

    r: float
    d: float
    y_feedforward: np.ndarray            # no disturbance
    y_feedforward_d: np.ndarray          # with the disturbance
    y_integral: np.ndarray               # integral action, with the disturbance


def constant_reference_runs(A, B, C, K, Nbar, K_x, K_q, *, r: float = 0.5, d: float = 0.8, N: int = 150):
    """Simulate ``u = -K x + Nbar r (+ d)`` and the integral-action loop for ``N`` steps from rest."""
    xf = np.zeros((N + 1, A.shape[0]))
    xf0 = np.zeros((N + 1, A.shape[0]))
    for k in range(N):
        xf[k + 1] = A @ xf[k] + B @ (-K @ xf[k] + Nbar @ [r] + [d])
        xf0[k + 1] = A @ xf0[k] + B @ (-K @ xf0[k] + Nbar @ [r])
    _, _, yi = simulate_integral(A, B, C, K_x, K_q, r=[r], d=[d], x0=np.zeros(A.shape[0]), n_steps=N)
    return ConstantReference(r, d, xf0[:, 0], xf[:, 0], yi[:, 0])


def tracking_figure(run: ConstantReference, k_ref, r_t, y_track, *, h: float = 0.1):
    """Left: constant reference (feedforward with/without disturbance, integral action). Right: the
    finite-horizon tracker on a time-varying reference."""
    fig, axes = new_figure(1, 2, figsize=(11.0, 4.4))
    tt = np.arange(len(run.y_integral)) * h
    axes[0].plot(tt, run.y_feedforward, lw=2, label="feedforward, d = 0")
    axes[0].plot(tt, run.y_feedforward_d, lw=2, label=f"feedforward, d = {run.d} N")
    axes[0].plot(tt, run.y_integral, lw=2, label=f"integral action, d = {run.d} N")
    axes[0].axhline(run.r, color="k", ls=":", label="reference")
    axes[0].set(xlabel="time (s)", ylabel="position p (m)", title="constant reference", ylim=(0, 0.8))
    axes[0].legend(fontsize=10, loc="lower right")
    axes[1].plot(k_ref * h, r_t, "k:", lw=2, label="reference r(k)")
    axes[1].plot(k_ref * h, y_track, lw=2, label="finite-horizon tracker")
    axes[1].set(xlabel="time (s)", ylabel="position p (m)", title="time-varying reference, backward recursion",
                ylim=(-0.65, 1.05))
    axes[1].legend(fontsize=10, loc="upper left", ncol=2)
    for ax in axes:
        ax.grid(alpha=0.3)
    return fig


@dataclass(frozen=True)
class PreviewRun:
    """A step of the reference at ``t_step``: the finite-horizon tracker (which knows the whole
    future reference) against the causal servo ``u = -K_inf x + N_bar r(k)``."""

    t: np.ndarray
    r: np.ndarray
    t_step: float
    y_preview: np.ndarray
    u_preview: np.ndarray
    y_causal: np.ndarray
    u_causal: np.ndarray


def preview_runs(A, B, C, K_inf, Nbar, *, Qy: float = 100.0, R: float = 0.1, Py: float = 100.0,
                 step: float = 0.3, k_step: int = 60, N: int = 120, h: float = 0.1) -> PreviewRun:
    """Both loops from rest on ``r(k) = step`` for ``k >= k_step`` (0 before); ``Qy``, ``Py`` are the
    tracking weights on ``C x - r`` at each step and at the final step (the notebook's ``Q_y``, ``P_y``)."""
    k = np.arange(N + 1)
    r = step * (k >= k_step).astype(float)
    Ktr, Kv, v = tracking_finite(A, B, C, [[Qy]], [[R]], [[Py]], r[:, None])
    xp, up = simulate_tracking(A, B, Ktr, Kv, v, np.zeros(A.shape[0]))
    xc = np.zeros((N + 1, A.shape[0]))
    uc = np.zeros((N, B.shape[1]))
    for i in range(N):
        uc[i] = -K_inf @ xc[i] + Nbar @ [r[i]]
        xc[i + 1] = A @ xc[i] + B @ uc[i]
    return PreviewRun(k * h, r, k_step * h, xp @ np.asarray(C, float)[0], up[:, 0], xc @ np.asarray(C, float)[0],
                      uc[:, 0])


def preview_figure(run: PreviewRun, *, window=(3.0, 9.0)):
    """Output and force around the step: the tracker moves before the reference does."""
    fig, axes = new_figure(1, 2, figsize=(11.0, 4.2))
    sel = (run.t >= window[0]) & (run.t <= window[1])
    for ax in axes:
        ax.axvspan(window[0], run.t_step, color="0.85", lw=0)
        ax.axvline(run.t_step, color="k", lw=1)
        ax.grid(alpha=0.3)
        ax.set_xlim(*window)
    axes[0].plot(run.t[sel], run.r[sel], "k:", lw=2, label="reference r(k)")
    axes[0].plot(run.t[sel], run.y_preview[sel], lw=2, color="tab:blue", label="finite-horizon tracker (preview)")
    axes[0].plot(run.t[sel], run.y_causal[sel], lw=2, color="tab:orange", label=r"causal $-K_\infty x + \bar N r(k)$")
    axes[0].set(xlabel="time (s)", ylabel="position p (m)", title="grey: before the step, r = 0", ylim=(-0.05, 0.52))   # legend above
    axes[0].legend(fontsize=10, loc="upper left")
    tu = run.t[:-1]
    su = (tu >= window[0]) & (tu <= window[1])
    axes[1].step(tu[su], run.u_preview[su], where="post", lw=2, color="tab:blue", label="tracker")
    axes[1].step(tu[su], run.u_causal[su], where="post", lw=2, color="tab:orange", label="causal")
    axes[1].set(xlabel="time (s)", ylabel="force u (N)", title="the tracker pushes before the step")
    axes[1].legend(fontsize=10, loc="upper right")
    return fig


@dataclass(frozen=True)
class DoyleRow:
    """Margins of LQR and of LQG for one weight ``q = sigma`` of Doyle's (1978) example."""

    q: float
    K: np.ndarray
    L: np.ndarray
    gain_lqr: tuple
    pm_lqr: float
    gain_lqg: tuple
    pm_lqg: float


#: Doyle (1978), "Guaranteed margins for LQG regulators": x' = [[1, 1], [0, 1]] x + [0; 1] u + [1; 1] w,
#: y = [1, 0] x + v; Q = q [1; 1][1, 1], R = 1, W = sigma [1; 1][1, 1], V = 1.
DOYLE_A = np.array([[1.0, 1.0], [0.0, 1.0]])
DOYLE_B = np.array([[0.0], [1.0]])
DOYLE_C = np.array([[1.0, 0.0]])


def doyle_example(q: float) -> DoyleRow:
    """LQR and LQG gain intervals and phase margins of Doyle's example with ``q = sigma``."""
    q = check_scalar("q", q, low=0.0, low_open=True)
    one = np.ones((2, 1))
    K, _, _ = lqr(DOYLE_A, DOYLE_B, q * one @ one.T, np.eye(1))
    P = care(DOYLE_A.T, DOYLE_C.T, q * one @ one.T, np.eye(1))
    L = P @ DOYLE_C.T
    loop = lqg_input_loop(DOYLE_A, DOYLE_B, DOYLE_C, K, L)
    return DoyleRow(q, K, L, gain_interval(DOYLE_A, DOYLE_B, K, discrete=False),
                    phase_margin(DOYLE_A, DOYLE_B, K), gain_interval(*loop, discrete=False), phase_margin(*loop))


def augmented_cost_forms(A, B, Q, R, S_N, x, u, lam):
    """Erratum 5-5: the augmented cost ``J'`` of 5.2.2 by its definition, rewritten with the
    Hamiltonians with the sum from ``k = 1`` (correct) and from ``k = 0`` (the seed's).

    ``x (N+1, n)``, ``u (N, m)``, ``lam (N+1, n)`` (``lam[0]`` plays the seed's undefined ``lambda_0``).
    Returns ``(J_definition, J_sum_from_1, J_sum_from_0, H^0 - lambda_0^T x(0))``.
    """
    A, B = np.asarray(A, float), np.asarray(B, float)
    N = len(u)
    phi = 0.5 * x[N] @ S_N @ x[N]

    def Lk(k):
        return 0.5 * (x[k] @ Q @ x[k] + u[k] @ R @ u[k])

    def H(k):
        return Lk(k) + lam[k + 1] @ (A @ x[k] + B @ u[k])

    J_def = phi + sum(Lk(k) + lam[k + 1] @ (A @ x[k] + B @ u[k] - x[k + 1]) for k in range(N))
    from1 = phi - lam[N] @ x[N] + H(0) + sum(H(k) - lam[k] @ x[k] for k in range(1, N))
    from0 = phi - lam[N] @ x[N] + H(0) + sum(H(k) - lam[k] @ x[k] for k in range(0, N))
    return float(J_def), float(from1), float(from0), float(H(0) - lam[0] @ x[0])


def tracking_perturbation_check(A, B, C, Qy, R, Py, r, u, x0, delta: float = 0.01):
    """The tracker's input sequence is the minimiser of :func:`~helpers.lqr.tracking_cost`: changing any
    single ``u(k)`` by ``+-delta`` raises the cost.  Returns ``(J at u, smallest increase, largest
    increase)`` over all ``k`` and both signs (open-loop replay of the input sequence)."""
    A, B = np.asarray(A, float), np.asarray(B, float)
    u = np.asarray(u, float)

    def cost(useq):
        x = np.empty((len(useq) + 1, A.shape[0]))
        x[0] = x0
        for k in range(len(useq)):
            x[k + 1] = A @ x[k] + B @ useq[k]
        return tracking_cost(x, useq, C, Qy, R, Py, r)

    J0 = cost(u)
    inc = []
    for k in range(len(u)):
        for sgn in (1.0, -1.0):
            up = u.copy()
            up[k] += sgn * delta
            inc.append(cost(up) - J0)
    return J0, float(min(inc)), float(max(inc))


# --- 5.1: conditions of the KKT theorem and of the second-order test ----------------------------

@dataclass(frozen=True)
class NoMultipliers:
    """``minimise u1 s.t. u2 - u1^3 <= 0, -u2 <= 0``: the minimiser ``(0, 0)`` has no KKT multipliers."""

    u_star: np.ndarray
    grad_L: np.ndarray
    grad_g: np.ndarray            # rows: gradients of the two active constraints at u*
    rank_active: int              # rank of grad_g (LICQ needs 2)
    best_beta: np.ndarray         # argmin over beta >= 0 of |grad_L + grad_g^T beta|
    residual: float               # that minimum: 0 would mean KKT holds
    feasible_u1_min: float        # smallest u1 over a fine grid of feasible points


def kkt_without_constraint_qualification(num: int = 401) -> NoMultipliers:
    """The classic failure of the KKT conditions without a constraint qualification.

    The feasible set ``0 <= u2 <= u1^3`` forces ``u1 >= 0``, so ``u* = (0, 0)`` minimises ``u1``.
    Both constraints are active there with gradients ``(0, 1)`` and ``(0, -1)`` (linearly dependent:
    LICQ fails), and ``(1, 0) + beta_1 (0, 1) + beta_2 (0, -1) = 0`` has no solution: the best
    ``beta >= 0`` (non-negative least squares) leaves a residual 1.
    """
    num = check_int("num", num, low=3)
    u_star = np.zeros(2)
    grad_L = np.array([1.0, 0.0])
    grad_g = np.array([[-3 * u_star[0] ** 2, 1.0], [0.0, -1.0]])
    beta, res = scipy.optimize.nnls(grad_g.T, -grad_L)
    u1, u2 = np.meshgrid(np.linspace(-1, 1, num), np.linspace(-1, 1, num))
    feas = (u2 - u1**3 <= 0) & (-u2 <= 0)
    return NoMultipliers(u_star, grad_L, grad_g, int(np.linalg.matrix_rank(grad_g)), beta, float(res),
                         float(u1[feas].min()))


def nonconvex_kkt_points():
    """``minimise L(u) = -u^2`` on ``-1 <= u <= 1`` (``g = (u - 1, -u - 1)``): every KKT point.

    Active set ``()``: ``u = 0``, ``beta = (0, 0)``; ``(0,)``: ``u = 1``, ``beta_1 = 2``; ``(1,)``: ``u = -1``,
    ``beta_2 = 2`` (both constraints cannot be active at once).  All three satisfy (5.18)-(5.22), but
    ``u = 0`` is the global *maximum*: without convexity KKT is not sufficient.

    Returns a list of ``(active set, u, beta, L(u))``.
    """
    rows = []
    for W, u in (((), 0.0), ((0,), 1.0), ((1,), -1.0)):
        grad = -2.0 * u
        beta = np.zeros(2)
        if W == (0,):
            beta[0] = -grad            # grad + beta_1 * 1 = 0
        elif W == (1,):
            beta[1] = grad             # grad + beta_2 * (-1) = 0
        rows.append((W, u, beta, -u * u))
    return rows


def second_order_examples(eps: float = 0.1):
    """(5.2) only implies ``L_uu >= 0``: two functions with the same singular Hessian ``diag(0, 2)`` at 0.

    ``u1^4 + u2^2`` has a strict minimum at 0; ``u1^3 + u2^2`` has none (it is negative at ``(-eps, 0)``).
    Returns ``[(name, Hessian eigenvalues at 0, L(eps, 0), L(-eps, 0))]`` with a finite-difference Hessian.
    """
    out = []
    for name, f in (("u1^4 + u2^2", lambda u: u[0] ** 4 + u[1] ** 2), ("u1^3 + u2^2", lambda u: u[0] ** 3 + u[1] ** 2)):
        Hs = hessian(f, np.zeros(2))
        eig = np.linalg.eigvalsh(0.5 * (Hs + Hs.T))
        out.append((name, np.round(eig, 6) + 0.0, classify_hessian(np.round(Hs, 6)), float(f(np.array([eps, 0.0]))),
                    float(f(np.array([-eps, 0.0])))))
    return out


def hinf_figure(A, B1, C1, gains: dict, gamma: float, omega=None):
    """Worst-case gain sigma_max(T_zw(j omega)) from w to z = [C1 x; u] for each named gain, with gamma."""
    omega = np.logspace(-2, 2, 800) if omega is None else omega
    fig, ax = new_figure(figsize=(8.0, 4.2))
    for (name, K), style in zip(gains.items(), ({"ls": "--", "color": "k", "lw": 1.5}, {"lw": 2}, {"lw": 2})):
        _, sigma = sigma_max_response(A - B1 @ K, B1, np.vstack([C1, K]), omega=omega)
        ax.loglog(omega, sigma, label=name, **style)
    ax.axhline(gamma, color="tab:red", ls=":", label=fr"$\gamma_{{opt}}$ = {gamma:.3f}")
    ax.set(xlabel="frequency (rad/s)", ylabel=r"$\sigma_{max}(T_{zw}(j\omega))$ (z per unit w)",
           title="worst-case gain from disturbance w to z")
    ax.legend(fontsize=10, loc="lower left")
    ax.grid(alpha=0.3, which="both")
    return fig


# --- exercises -----------------------------------------------------------------------------------

_EX_A = np.array([[1.0, 0.1], [0.0, 1.0]])          # double integrator sampled at 0.1 s (position, velocity)
_EX_B = np.array([[0.005], [0.1]])
_EX_QP = dict(H=2 * np.eye(2), h=[-4.0, -2.0], G=[[1.0, 1.0], [0.0, 1.0]], g=[2.0, 5.0])


def _dare_solution():
    return dare(_EX_A, _EX_B, np.eye(2), np.array([[1.0]]))


def _care_gain_solution():
    return lqr(A_DI, B_DI, np.eye(2), np.array([[1.0]]))[0]


def _qp_solution():
    return kkt_active_set(QP.make(**_EX_QP)).u


def _settling_spec():
    def ratios(a):
        w = np.asarray(as_answer_array(a), dtype=float).ravel()
        if w.size == 3:
            raise ValueError("answer: K depends on Q/R only, so three weights are one too many; give the two "
                             f"ratios (q1/r, q2/q1), e.g. {w[0] / w[2]:.3g}, {w[1] / w[0]:.3g} for your {w.tolist()}")
        if w.size != 2 or not np.all(w > 0):
            raise ValueError(f"answer: expected two positive ratios (q1/r, q2/q1), got {w.tolist()}")
        return w

    def measure(a):
        rho, sigma = ratios(a)
        d = clqr_view(float(rho), float(sigma)).data
        return d.settling, d.peak_u

    return [("the force limit |u| <= 1 N",
             lambda a: (measure(a)[1] <= 1.0 + 1e-9, f"peak |u| = {measure(a)[1]:.3g} N")),
            ("the settling time <= 4 s",
             lambda a: (measure(a)[0] <= 4.0, f"2 % settling time {measure(a)[0]:.3g} s"))]


EXERCISES = (
    Exercise(
        id="5.1", title="the discrete algebraic Riccati equation",
        statement="For the double integrator sampled at h = 0.1 s, A = [[1, 0.1], [0, 1]], B = [[0.005], [0.1]], with "
                  "Q = I and R = 1, compute the stabilizing solution S of the DARE (the limit of the recursion (5.25)).",
        checker=lambda a: matrix_feedback(
            a, _dare_solution(), rtol=1e-5, what="S", symmetric=True,
            known=[(np.zeros((2, 2)), "S = 0 solves the seed's (5.27), which lacks '+ Q'; the DARE is "
                                      "S = A^T S A - A^T S B (B^T S B + R)^-1 B^T S A + Q (see ERRATA 5-3)")]),
        solution=_dare_solution, expects="a symmetric 2 x 2 matrix",
        wrong=((np.zeros((2, 2)), "ERRATA 5-3"), ([[17.8, 10.0], [9.0, 17.9]], "not symmetric"), (np.eye(2), "not right")),
        worked="A_, B_ = np.array([[1.0, 0.1], [0.0, 1.0]]), np.array([[0.005], [0.1]])\n"
               "solution = lqr.dlqr_finite(A_, B_, np.eye(2), [[1.0]], np.zeros((2, 2)), 2000).S[0]   # (5.25) from S_N = 0\n"
               "print(np.round(solution, 4).tolist(), ' DARE residual < 1e-9:',\n"
               "      lqr.dare_residual(solution, A_, B_, np.eye(2), [[1.0]]) < 1e-9)"),
    Exercise(
        id="5.2", title="continuous LQR gain of the double integrator",
        statement="For ẋ₁ = x₂, ẋ₂ = u with Q = I and R = 1, give the LQR gain K of u = −K x (5.31). "
                  "(There is a closed form: solve the CARE by hand for the 2 × 2 S.)",
        checker=lambda a: matrix_feedback(
            a, _care_gain_solution(), rtol=1e-4, what="K", transpose_ok=False,
            sign_message="the sign convention is the other one: with u = -K x the gain is positive here; "
                         "you gave the K of u = +K x (the seed's 6.1.3 uses u = K x)",
            known=[([[1.0, 1.0]], "that is the gain for R = 1 with S = I; S solves the CARE, whose (2, 2) entry is "
                                  "sqrt(3), not 1")]),
        solution=_care_gain_solution, expects="a 1 x 2 gain matrix",
        wrong=(([[-1.0, -np.sqrt(3)]], "sign convention"), ([[1.0], [np.sqrt(3)]], "transposed"),
               ([[1.0, 1.0]], "sqrt(3)")),
        worked="# CARE: A^T S + S A - S B R^-1 B^T S + Q = 0 gives s12 = 1, s22 = sqrt(2 s12 + 1) = sqrt(3)\n"
               "solution = np.array([[1.0, np.sqrt(3.0)]])      # K = R^-1 B^T S = [s12, s22]\n"
               "print(np.round(lqr.lqr([[0, 1], [0, 0]], [[0], [1]], np.eye(2), [[1.0]])[0], 6).tolist())"),
    Exercise(
        id="5.3", title="KKT conditions of a small QP",
        statement="Minimize ½uᵀ(2I)u + [−4, −2]u subject to u₁ + u₂ ≤ 2 and u₂ ≤ 5. Give the minimizer u "
                  "(find the active set that satisfies all of (5.18)–(5.22)).",
        checker=lambda a: matrix_feedback(
            a, _qp_solution(), rtol=1e-6, what="u",
            known=[(trial_and_error(QP.make(**_EX_QP))[0],
                    "that is the seed's 'trial and error' recipe with every constraint active; its multiplier of "
                    "u2 <= 5 is negative, so (5.22) rejects it (see ERRATA 5-2)"),
                   ([2.0, 1.0], "that is the unconstrained minimum: it violates u1 + u2 <= 2")]),
        solution=_qp_solution, expects="a vector [u1, u2]",
        wrong=(([-3.0, 5.0], "ERRATA 5-2"), ([2.0, 1.0], "unconstrained"), ("1.5, 0.5", "expected numbers")),
        worked="qp_ = opt.QP.make(2 * np.eye(2), [-4.0, -2.0], G=[[1.0, 1.0], [0.0, 1.0]], g=[2.0, 5.0])\n"
               "best_ = opt.kkt_active_set(qp_)           # enumerate the active sets, keep the KKT point\n"
               "solution = best_.u\n"
               "print('active set', best_.active, ' beta =', np.round(best_.beta, 6).tolist())"),
    Exercise(
        id="5.4", title="choose Q and R for a specification",
        statement="For the continuous double integrator of the LQR widget, from x(0) = (1 m, 0), choose "
                  "Q = diag(q1, q2) and R = r so that the position settles (|x₁| ≤ 0.02 m from then on) within "
                  "4 s while the force never exceeds 1 N. K depends on Q/R only, so answer the two ratios "
                  "(q1/r, q2/q1). Hint: u(0) = −K x(0).",
        checker=lambda a: spec_feedback(a, _settling_spec()),
        solution=lambda: (1.0, 0.5), expects="two positive ratios (q1/r, q2/q1)",
        wrong=(((10.0, 0.1), "force limit"), ((1.0, 0.3), "settling time"), ((1.0, 0.5, 1.0), "ratios")),
        worked="# CARE of the double integrator: K = [sqrt(q1/r), sqrt(q2/r + 2 sqrt(q1/r))], so u(0) = -K_11 = -sqrt(q1/r):\n"
               "# q1/r = 1 keeps |u| <= 1 N; then q2/q1 sets the damping zeta = K_12 / 2\n"
               "for q2_q1 in (1.0, 0.5, 0.3):\n"
               "    d = ch.clqr_view(1.0, q2_q1).data\n"
               "    print(f'q2/q1 = {q2_q1}: peak |u| {d.peak_u:.3g} N, settling {d.settling:.2f} s')\n"
               "solution = (1.0, 0.5)"),
)
