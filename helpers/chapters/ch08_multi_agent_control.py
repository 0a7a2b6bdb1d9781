"""Presentation of chapter 8, *Multi-agent control* (``notebooks/08_multi_agent_control.ipynb``).

The seed leaves the chapter empty; the algorithms are in :mod:`helpers.graphs` and
:mod:`helpers.consensus`.  This module holds the scenarios, the figure builders, the two
widgets (consensus on a graph; formation with a time slider) and the exercises.
"""

from __future__ import annotations

from dataclasses import replace as _dc_replace

import functools
from dataclasses import dataclass

import numpy as np

from .. import consensus as cs
from .. import exercises as ex
from .. import graphs as gr
from ..plotting import fast_axes, fixed_figure, new_figure
from ..widgets import Choice, FloatControl, IntControl, LogControl, Refused, ViewResult, Widget

#: Colours of the agents (cycled).
COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
          "tab:pink", "tab:gray", "tab:olive", "tab:cyan")


def small(value: float, floor: float = 1e-10) -> str:
    """``value`` with two significant digits, or ``"< floor"`` at rounding level (machine-dependent digits)."""
    return f"< {floor:.0e}" if abs(value) < floor else f"{value:.1e}"


def initial_states(n: int, seed: int = 0) -> np.ndarray:
    """The seeded initial values of the consensus runs: uniform on ``[0, 10]``."""
    return np.random.default_rng(seed).uniform(0.0, 10.0, n)


# ----------------------------------------------------------------------------------------
# Drawing graphs
# ----------------------------------------------------------------------------------------


def draw_graph(ax, A, positions, *, values=None, directed: bool = False, node_size: float = 90,
               labels: bool = False, cmap: str = "viridis", vmin=None, vmax=None, colors=None,
               edge_width: float = 1.0, label_size: float = 10):
    """Edges (arrows j -> i for ``a_ij > 0`` on a digraph: the direction information flows)
    and nodes, coloured by ``values`` (through ``cmap``) or given ``colors``.  One ``LineCollection``
    for the edges."""
    from matplotlib.collections import LineCollection

    A = np.asarray(A, float)
    pos = np.asarray(positions, float)
    if directed:
        i, j = np.nonzero(A)
        for a, b in zip(j, i):
            ax.annotate("", xy=pos[b], xytext=pos[a],
                        arrowprops=dict(arrowstyle="-|>", color="0.45", lw=1.2, shrinkA=7, shrinkB=7))
    else:
        i, j = np.nonzero(np.triu(A, 1))
        ax.add_collection(LineCollection(np.stack([pos[i], pos[j]], axis=1), colors="0.6" if edge_width <= 1.0 else "0.35",
                                         lw=edge_width, zorder=1))
    colour = (dict(c=list(colors)) if colors is not None else dict(c="tab:blue") if values is None
              else dict(c=values, cmap=cmap, vmin=vmin, vmax=vmax))
    sc = ax.scatter(pos[:, 0], pos[:, 1], s=node_size, edgecolors="k", linewidths=0.6, zorder=3, **colour)
    if labels:
        for k, p in enumerate(pos):
            ax.text(p[0], p[1], str(k), ha="center", va="center", fontsize=label_size, color="w", zorder=4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_axis_off()              # no ticks or spines to lay out and draw (the title stays)
    return sc


def _light(*axes):
    """Static figures: no minor ticks on log axes, at most 6 major ticks (each tick label costs a
    layout measurement in every draw, and constrained layout draws twice)."""
    from matplotlib.ticker import LogLocator, NullLocator

    for ax in axes:
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() == "log":
                axis.set_major_locator(LogLocator(numticks=6))
                axis.set_minor_locator(NullLocator())


def family_gallery_figure(n: int = 12, seed: int = 1):
    """The six standard families on ``n`` nodes with ``lam_2`` and ``lam_max`` in the titles."""
    fig, axes = new_figure(2, 3, figsize=(11.5, 7.0))
    rng = np.random.default_rng(seed)
    for ax, name in zip(axes.ravel(), gr.FAMILIES):
        g = gr.standard_graph(name, n, rng=rng if name == "random" else None)
        draw_graph(ax, g.A, g.positions)
        lam = gr.laplacian_spectrum(g.A)
        ax.set_title(f"{g.name}: $\\lambda_2$={lam[1]:.3g}, $\\lambda_{{max}}$={lam[-1]:.3g}")
    fig.suptitle(f"Standard graphs on n = {n} nodes (random geometric: seed {seed}, radius "
                 f"{gr.connectivity_radius(n):.2f})")
    return fig


def spectra_figure(ns=tuple(range(3, 41))):
    """``lam_2`` against ``n``: computed eigenvalues (markers) on the closed forms (lines)."""
    fig, ax = new_figure(figsize=(8.5, 4.8))
    ns = np.asarray(ns)
    for name, color in zip(("path", "cycle", "star", "complete", "grid"), COLORS):
        num = [gr.algebraic_connectivity(gr.standard_graph(name, int(k)).A) for k in ns[::3]]
        cf = [gr.closed_form_spectrum(name, int(k))[1] for k in ns]
        ax.semilogy(ns, cf, "-", color=color, lw=1.5, label=f"{name}: closed form")
        ax.semilogy(ns[::3], num, "o", color=color, ms=5, mfc="none")
    ax.plot([], [], "ko", mfc="none", label="computed (eigvalsh)")
    ax.set_xlabel("number of agents n")
    ax.set_ylabel(r"algebraic connectivity $\lambda_2$")
    ax.set_title(r"$\lambda_2$: path $2(1-\cos\frac{\pi}{n})$, cycle $2(1-\cos\frac{2\pi}{n})$, star 1, "
                 r"complete $n$; grid = longer side's path")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=10)
    ax.grid(alpha=0.3)
    _light(ax)
    return fig


def family_table(n: int) -> list[tuple[str, float, float, float, float]]:
    """``(family, lam_2, closed-form lam_2, lam_max, closed-form lam_max)`` of the five families
    with closed forms, on ``n`` nodes."""
    rows = []
    for name in ("path", "cycle", "star", "complete", "grid"):
        g = gr.standard_graph(name, n)
        lam, cf = gr.laplacian_spectrum(g.A), gr.closed_form_spectrum(name, n)
        rows.append((g.name, float(lam[1]), float(cf[1]), float(lam[-1]), float(cf[-1])))
    return rows


def bisect_step_threshold(A, hi: float = 10.0, iters: int = 60) -> float:
    """The largest constant step with consensus, found by bisection on the spectral radius of
    ``I - eps L - 1 w^T`` computed from the matrix (independent of the ``2 / lam_max`` formula)."""
    n = np.asarray(A).shape[0]
    L = gr.laplacian(A)
    J = np.outer(np.ones(n), gr.left_perron_vector(A))

    def ok(eps):
        return np.max(np.abs(np.linalg.eigvals(np.eye(n) - eps * L - J))) < 1

    lo = 1e-9
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return 0.5 * (lo + hi)


def measured_rate(t, d, start: float = 0.5) -> float:
    """Least-squares slope of ``log d`` over the part of the run after ``start * t[-1]``."""
    t, d = np.asarray(t, float), np.asarray(d, float)
    k = t >= start * t[-1]
    return float(np.polyfit(t[k], np.log(d[k]), 1)[0])


def envelope_rate(t, d) -> float:
    """Growth rate of the envelope of an oscillating ``d``: the slope between the maxima of the
    third and the last quarter of the run."""
    t, d = np.asarray(t, float), np.asarray(d, float)
    q = t.size // 4
    i1 = 2 * q + int(np.argmax(d[2 * q:3 * q]))
    i2 = 3 * q + int(np.argmax(d[3 * q:]))
    return float(np.log(d[i2] / d[i1]) / (t[i2] - t[i1]))


# ----------------------------------------------------------------------------------------
# Static scenarios of the notebook
# ----------------------------------------------------------------------------------------


def continuous_figure(A, positions, x0, T: float, *, title: str):
    """Graph, states and disagreement with the ``exp(-lam_2 t)`` bound."""
    tr = cs.consensus_continuous(A, x0, T, 301)
    d = cs.disagreement(tr.x)
    bound = cs.decay_bound(A, x0, tr.t)
    fig, (a0, a1, a2) = new_figure(1, 3, figsize=(11.0, 4.0), width_ratios=(1, 1.4, 1.4))
    draw_graph(a0, A, positions, values=x0, vmin=0, vmax=10)
    a0.set_title("graph, nodes coloured by x(0)")
    from matplotlib import colormaps

    colours = colormaps["viridis"](np.clip(np.asarray(x0) / 10, 0, 1))      # the nodes' colours
    for k in range(tr.x.shape[1]):
        a1.plot(tr.t, tr.x[:, k], color=colours[k], lw=1.4)
    a1.axhline(x0.mean(), color="k", ls="--", lw=1, label=f"average of x(0) = {x0.mean():.3f}")
    a1.set_xlabel("time t (s)")
    a1.set_ylabel("agent state $x_i$")
    a1.set_title(r"$\dot x = -Lx$")
    a1.legend(loc="upper right")
    a2.semilogy(tr.t, d, lw=2, label=r"$\|x(t) - \bar x\,\mathbf{1}\|$")
    a2.semilogy(tr.t, bound, "k--", lw=1.2, label=r"bound $e^{-\lambda_2 t}\|x(0)-\bar x\mathbf{1}\|$")
    a2.set_xlabel("time t (s)")
    a2.set_ylabel("disagreement")
    a2.set_title(f"$\\lambda_2$ = {gr.algebraic_connectivity(A):.4g} 1/s")
    a2.legend(loc="lower left")
    fig.suptitle(title)
    _light(a2)
    return fig


def directed_example():
    """A weighted digraph on 5 agents with one root set {0, 1} (a strongly connected pair that
    feeds a chain): the consensus value is set by the left eigenvector, zero off the roots."""
    edges = [(0, 1), (1, 0), (2, 1), (3, 2), (4, 3), (4, 0)]
    w = [2.0, 1.0, 1.0, 1.0, 1.0, 0.5]
    A = gr.from_edges(5, edges, w, directed=True)
    pos = np.array([[-1.0, 0.6], [-1.0, -0.6], [0.0, -0.6], [1.0, -0.6], [1.0, 0.6]])
    return A, pos


def directed_figure(A, positions, x0, T: float = 12.0):
    """Digraph with arrows (information flow) and the states converging to ``w^T x(0)``."""
    tr = cs.consensus_continuous(A, x0, T, 241)
    w = gr.left_perron_vector(A)
    fig, (a0, a1) = new_figure(1, 2, figsize=(11, 4.0), width_ratios=(1, 1.6))
    draw_graph(a0, A, positions, directed=True, labels=True, node_size=260,
               colors=[COLORS[k] for k in range(len(x0))])                 # the colours of the agents' lines
    a0.set_title("arrow j → i: agent i receives $x_j$")
    for k in range(tr.x.shape[1]):
        a1.plot(tr.t, tr.x[:, k], color=COLORS[k], lw=1.5, label=f"agent {k}")
    a1.axhline(w @ x0, color="k", ls="--", lw=1.2, label=f"$w^Tx(0)$ = {w @ x0:.4f}")
    a1.axhline(x0.mean(), color="0.5", ls=":", lw=1.2, label=f"plain average {x0.mean():.4f}")
    a1.set_xlabel("time t (s)")
    a1.set_ylabel("agent state $x_i$")
    a1.set_title("directed consensus: the limit is the left-eigenvector average")
    a1.legend(loc="center left", bbox_to_anchor=(1.01, 0.5))
    return fig


def step_size_figure(A, x0, *, title: str):
    """``rho(eps)`` with the three step-size marks, and runs at ``eps*``, ``0.95 eps_max``, ``1.03 eps_max``."""
    s = cs.step_sizes(A)
    eps = np.linspace(0.002, 1.25 * s.eps_max, 400)
    lam = gr.laplacian_spectrum(A)[1:]
    rho = np.max(np.abs(1.0 - np.outer(eps, lam)), axis=1)       # = cs.convergence_factor, vectorised
    fig, (a0, a1) = new_figure(1, 2, figsize=(11.0, 4.3))
    a0.plot(eps, rho, lw=2, color="k")
    a0.axhline(1.0, color="0.5", lw=0.8)
    for x, lab, c in ((s.eps_stochastic, r"$1/\Delta$ (P $\geq$ 0)", "tab:green"),
                      (s.eps_best, r"$\varepsilon^*=2/(\lambda_2+\lambda_n)$", "tab:blue"),
                      (s.eps_max, r"$2/\lambda_{max}$", "tab:red")):
        a0.axvline(x, color=c, ls="--", lw=1.3, label=f"{lab} = {x:.4f}")
    a0.set_ylim(max(0.0, rho.min() - 0.15), 1.6)
    a0.set_xlabel(r"step size $\varepsilon$")
    a0.set_ylabel(r"convergence factor $\rho(\varepsilon)$")
    a0.set_title(r"$\rho = \max_{i\geq2}|1-\varepsilon\lambda_i|$")
    a0.legend(loc="upper left", fontsize=10)
    runs = ((s.eps_best, "tab:blue"), (0.95 * s.eps_max, "tab:orange"), (1.03 * s.eps_max, "tab:red"))
    N = 60
    for e, c in runs:
        tr = cs.consensus_discrete(A, x0, e, N)
        a1.semilogy(tr.t, cs.disagreement(tr.x), "o-", ms=2.5, color=c,
                    label=f"$\\varepsilon$ = {e:.4f}: $\\rho$ = {cs.convergence_factor(A, e):.4f}")
    a1.set_xlabel("step k")
    a1.set_ylabel(r"disagreement $\|x(k)-\bar x\mathbf{1}\|$")
    a1.set_title(r"$x(k+1) = (I-\varepsilon L)\,x(k)$")
    a1.legend(loc="lower left", fontsize=10)
    fig.suptitle(title)
    _light(a1)
    return fig


def switching_figure(As, x0, dwell: float, T: float):
    """The graphs of a switching sequence, the states and the disagreement against ``rho^k``."""
    n = len(x0)
    pos = gr.standard_graph("path", n).positions
    tr = cs.consensus_switching(As, x0, dwell, T)
    rho = cs.switching_contraction(As, dwell)
    period = dwell * len(As)
    fig = new_figure(figsize=(11.0, 5.0))[0]
    fig.clear()
    gs = fig.add_gridspec(len(As), 3, width_ratios=(1.15, 1.3, 1.3))
    for k, A in enumerate(As):
        ax = fig.add_subplot(gs[k, 0])
        draw_graph(ax, A, pos, labels=True, node_size=420, edge_width=3.0, label_size=12)
        ax.margins(0.12, 0.3)                      # room for the end nodes' discs
        ax.set_title(f"graph {k + 1} (held {dwell:g} s)", fontsize=12)
    a1 = fig.add_subplot(gs[:, 1])
    for k in range(n):
        a1.plot(tr.t, tr.x[:, k], color=COLORS[k % len(COLORS)], lw=1.2)
    a1.axhline(x0.mean(), color="k", ls="--", lw=1, label="average of x(0)")
    a1.set_xlabel("time t (s)")
    a1.set_ylabel("agent state $x_i$")
    a1.set_title("switching every %g s" % dwell)
    a1.legend(loc="upper right")
    a2 = fig.add_subplot(gs[:, 2])
    d = cs.disagreement(tr.x)
    kper = np.arange(0, T / period + 1e-9)
    a2.semilogy(tr.t, d, lw=1.8, label="disagreement")
    a2.semilogy(kper * period, d[0] * rho ** kper, "ks--", ms=4, lw=1,
                label=f"$\\rho^k$, $\\rho$ = {rho:.4f} per period")
    a2.set_xlabel("time t (s)")
    a2.set_ylabel(r"$\|x-\bar x\mathbf{1}\|$")
    a2.set_title("union connected: the disagreement dies")
    a2.legend(loc="lower left")
    fig.set_layout_engine("constrained")
    _light(a2)
    return fig


@dataclass(frozen=True)
class DelayRun:
    """One delayed-consensus run: ``tau`` as a multiple ``factor`` of ``tau*``, the trajectory, the
    Lambert-W rate and the measured envelope rate of the disagreement."""

    factor: float
    tau: float
    t: np.ndarray
    x: np.ndarray
    rate: float
    measured: float


def delay_runs(A, x0, factors=(0.5, 0.95, 1.05), T: float = 30.0) -> list[DelayRun]:
    """Delayed consensus at ``factor * tau*`` for each factor (``tau* = pi / (2 lam_max)``)."""
    tau_star = cs.delay_margin(A)
    out = []
    for f in factors:
        tr = cs.consensus_delayed(A, x0, f * tau_star, T)
        rate = float(np.max(cs.delay_mode_rates(A, f * tau_star).real))
        out.append(DelayRun(f, f * tau_star, tr.t, tr.x, rate, envelope_rate(tr.t, cs.disagreement(tr.x))))
    return out


def delay_figure(runs, tau_star: float, mean: float):
    """Delayed consensus below and above ``tau* = pi / (2 lam_max)``, with the Lambert-W rates."""
    fig, axes = new_figure(1, 2, figsize=(11.0, 4.3))
    colors = ("tab:blue", "tab:orange", "tab:red", "tab:green")
    for run, c in zip(runs, colors):
        d = cs.disagreement(run.x)
        f = run.factor
        axes[0].plot(run.t, run.x[:, 0], color=c, lw=1.2, label=f"$\\tau$ = {f:g} $\\tau^*$")
        axes[1].semilogy(run.t, d, color=c, lw=1.2, label=f"$\\tau$ = {f:g}$\\tau^*$: rate {run.rate:+.3f} 1/s")
        q = d.size // 4                      # the predicted rate through the last quarter's peak
        kq = d.size - q + int(np.argmax(d[-q:]))
        axes[1].semilogy(run.t, d[kq] * np.exp(run.rate * (run.t - run.t[kq])), color=c, ls="--", lw=0.9)
    axes[0].axhline(mean, color="k", ls=":", lw=1)
    axes[0].set_xlabel("time t (s)")
    axes[0].set_ylabel("state of agent 0")
    axes[0].set_title(f"$\\dot x(t) = -Lx(t-\\tau)$, $\\tau^* = \\pi/(2\\lambda_{{max}})$ = {tau_star:.4f} s")
    axes[0].legend(loc="lower right")
    axes[1].set_xlabel("time t (s)")
    axes[1].set_ylabel("disagreement")
    axes[1].set_title(r"dashed: rate $\max\,\mathrm{Re}\,s$, $s = W_0(-\lambda\tau)/\tau$")
    axes[1].legend(loc="lower left", fontsize=10)
    _light(*axes)
    return fig


def leader_figure(A, g, x0, v: float = 0.5, T: float = 40.0):
    """A ramp leader followed with and without velocity feed-forward; the predicted lag."""
    n = A.shape[0]
    lead = cs.leader_ramp(0.0, v)
    lag = cs.ramp_lag(A, g, v)[:, 0]
    fig, axes = new_figure(1, 2, figsize=(11.0, 4.2), sharey=True)
    for ax, ff in zip(axes, (False, True)):
        run = cs.leader_tracking(A, g, x0, lead, T, 401, feedforward=ff)
        e = run.p[:, :, 0] - run.leader
        for k in range(n):
            ax.plot(run.t, e[:, k], color=COLORS[k], lw=1.4, label=f"agent {k}" + (" (pinned)" if g[k] > 0 else ""))
        if not ff:
            for k in range(n):
                ax.axhline(lag[k], color=COLORS[k], ls=":", lw=1)
        ax.set_xlabel("time t (s)")
        ax.set_title("with feed-forward of $\\dot p_L$: the error dies" if ff else
                     f"no feed-forward: lag $-H^{{-1}}\\mathbf{{1}}v$ (dotted), v = {v:g}")
    axes[0].set_ylabel("tracking error $x_i - p_L$")
    axes[1].legend(loc="lower right", fontsize=10)
    return fig


def linear_agents_figure(A_sys, B, Ag, rc, cs_values, X0, T: float = 10.0):
    """Disagreement of Riccati-coupled linear agents for several coupling gains, and the
    spectral abscissa of the slowest mode against ``c``."""
    lam = gr.laplacian_spectrum(Ag)
    fig, (a0, a1) = new_figure(1, 2, figsize=(11.0, 4.3))
    colors = ("tab:red", "tab:orange", "tab:blue", "tab:green")
    for c, col in zip(cs_values, colors):
        tr = cs.linear_agents(Ag, A_sys, B, rc.K, c, X0, T, 201)
        xbar = cs.agreement_trajectory(Ag, A_sys, X0, tr.t)
        dev = np.linalg.norm(tr.x - xbar[:, None, :], axis=(1, 2))
        a0.semilogy(tr.t, dev, color=col, lw=1.6, label=f"c = {c:.3f} ($c/c^*$ = {c / rc.c_exact:.2f})")
    a0.set_xlabel("time t (s)")
    a0.set_ylabel(r"$\|x_i - e^{At}\bar x(0)\|$ (all agents)")
    a0.set_title("disagreement of the linear agents")
    a0.legend(loc="lower left", fontsize=10)
    cgrid = np.linspace(0.0, 2.5 * rc.c_sufficient, 300)
    BK = B @ rc.K                                                  # cs.disagreement_abscissa, vectorised over c
    M = A_sys[None, None] - (cgrid[:, None] * lam[None, 1:])[..., None, None] * BK[None, None]
    ab = np.linalg.eigvals(M).real.max(axis=(1, 2))
    a1.plot(cgrid, ab, "k", lw=2)
    a1.axhline(0, color="0.5", lw=0.8)
    a1.axvline(rc.c_exact, color="tab:red", ls="--", label=f"exact $\\sigma_{{low}}/\\lambda_2$ = {rc.c_exact:.4f}")
    a1.axvline(rc.c_sufficient, color="tab:blue", ls="--", label=f"sufficient $1/(2\\lambda_2)$ = {rc.c_sufficient:.4f}")
    a1.set_xlabel("coupling gain c")
    a1.set_ylabel(r"$\max_{i\geq2}\,\mathrm{Re}\,\mathrm{eig}(A - c\lambda_i BK)$")
    a1.set_title("slowest disagreement mode")
    a1.legend(loc="upper right", fontsize=10)
    _light(a0)
    return fig


def formation_static_figure(runs, titles, *, suptitle: str):
    """Planar trajectories of several formation runs side by side (start o, end filled)."""
    fig, axes = new_figure(1, len(runs), figsize=(min(4.6, 11.0 / len(runs)) * len(runs), 4.6), squeeze=False)
    for ax, run, title in zip(axes[0], runs, titles):
        n = run.p.shape[1]
        for k in range(n):
            ax.plot(run.p[:, k, 0], run.p[:, k, 1], color=COLORS[k % 10], lw=1.2)
            ax.plot(*run.p[0, k], "o", mfc="none", color=COLORS[k % 10], ms=7)
            ax.plot(*run.p[-1, k], "o", color=COLORS[k % 10], ms=8)
        if run.leader is not None:
            ax.plot(run.leader[:, 0], run.leader[:, 1], "k--", lw=1)
            ax.plot(*run.leader[-1], "k*", ms=13)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"{title}\nmin distance {run.dmin.min():.2f} m")
        ax.grid(alpha=0.3)
    fig.suptitle(suptitle)
    return fig


# ----------------------------------------------------------------------------------------
# Widget 1: consensus on a graph
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ConsensusData:
    """What the consensus widget shows."""

    graph: str
    n: int
    mode: str
    lam2: float
    lam_max: float
    tau_star: float
    eps_max: float
    verdict: str
    rate: float            # continuous: max Re s (1/s); discrete: convergence factor rho
    t: np.ndarray
    x: np.ndarray
    components: int


#: The widget's simulation horizons.
N_STEPS = 120
#: A diverging run is drawn until its disagreement has grown this many times (then it is off any scale).
GROWTH_SHOWN = 30.0


def _horizon(lam2: float) -> float:
    return float(np.clip(5.0 / max(lam2, 1e-9), 5.0, 40.0))


def consensus_view(topology: str = "cycle", n: int = 10, mode: str = "continuous", eps: float = 0.3,
                   tau: float = 0.3, seed: int = 0) -> ViewResult:
    """Consensus on one of the standard graphs: continuous time (with delay ``tau``) or discrete
    steps of size ``eps``; the graph, the states and the disagreement with its predicted rate.

    Verdicts: ``converges to the average`` / ``oscillates`` (on the stability boundary) /
    ``diverges``; a disconnected random graph gives ``disconnected`` (each component reaches its
    own average).
    """
    if topology not in gr.FAMILIES:
        raise ValueError(f"topology: must be one of {gr.FAMILIES}, got {topology!r}")
    if mode not in ("continuous", "discrete"):
        raise ValueError(f"mode: must be 'continuous' or 'discrete', got {mode!r}")
    if topology == "cycle" and n < 3:
        raise Refused("n: a cycle needs at least 3 agents")
    g = gr.standard_graph(topology, n, rng=np.random.default_rng(seed))
    A = g.A
    x0 = initial_states(n, seed)
    lam = gr.laplacian_spectrum(A)
    lam2, lmax = float(lam[1]), float(lam[-1])
    comps = gr.components(A)
    connected = len(comps) == 1
    tau_star = float(np.pi / (2 * lmax))
    eps_max = 2.0 / lmax
    T = _horizon(lam2 if connected else 1.0)
    if mode == "continuous" and tau > 0:
        T = max(T, 25.0)               # long enough for a slowly growing delayed mode to show
    if mode == "continuous":
        if tau > 0:
            # h lam_max <= 0.1 keeps the trapezoidal error of the rate near 0.1 %; the verdict
            # itself comes from the exact Lambert-W roots, not from the run
            h = min(0.1 / lmax, T / 400)
            m = max(1, int(round(tau / h)))
            tr = cs.consensus_delayed(A, x0, tau, T, h=tau / m)
        else:
            tr = cs.consensus_continuous(A, x0, T, 401)
        if connected:
            rate = float(np.max(cs.delay_mode_rates(A, tau).real))
            verdict = ("converges to the average" if rate < -1e-6 else
                       "oscillates" if rate <= 1e-6 else "diverges")
        else:
            rate = 0.0
        t = tr.t
    else:
        rho = float(np.max(np.abs(1 - eps * lam[1:]))) if connected else float(np.max(np.abs(1 - eps * lam)))
        N = N_STEPS if rho <= 1 else int(min(N_STEPS, max(5, np.log(1e8) / np.log(rho))))
        tr = cs.consensus_discrete(A, x0, eps, N)
        rate = rho
        if connected:
            verdict = "converges to the average" if rho < 1 - 1e-9 else ("oscillates" if rho <= 1 + 1e-9 else "diverges")
        t = tr.t
    if not connected:
        verdict = (f"disconnected ({len(comps)} components): no consensus, each component "
                   "reaches its own average")
        if mode == "discrete" and rate > 1 + 1e-9:
            verdict = f"disconnected ({len(comps)} components) and diverges"
    xs = tr.x
    stop = ""
    d_run = cs.disagreement(xs)
    grown = np.nonzero(d_run > GROWTH_SHOWN * d_run[0])[0]
    if grown.size:                     # a diverging run is shown until its disagreement has grown 30-fold
        cut = int(grown[0]) + 1
        t, xs = t[:cut], xs[:cut]
        when = f"t={t[-1]:.3g} s" if mode == "continuous" else f"k={int(round(t[-1]))}"
        stop = f"; shown until the disagreement has grown {GROWTH_SHOWN:g}-fold ({when})"
    step = max(1, t.size // 400)
    data = ConsensusData(g.name, n, mode, lam2, lmax, tau_star, eps_max, verdict, rate, t[::step],
                         xs[::step], len(comps))
    par = (f"tau={tau:g} s (tau*={tau_star:.3g} s)" if mode == "continuous"
           else f"eps={eps:g} (2/lam_max={eps_max:.3g}, rho={rate:.3g})")
    # the other mode's parameter is shown too, so that moving it visibly does nothing here
    idle = f"eps={eps:g} unused" if mode == "continuous" else f"tau={tau:g} s unused"
    readout = (f"{g.name}, n={n}: lam2={lam2:.3g}, lam_max={lmax:.3g}; {mode}, {par}, {idle}: {verdict}{stop}")
    return ViewResult(readout=readout, figure=consensus_figure(data, A, g.positions, x0), data=data)


def consensus_figure(data: ConsensusData, A, positions, x0):
    """Graph (nodes coloured by x(0)), states in the same colours with the average, disagreement
    with the predicted rate."""
    from matplotlib import colormaps
    from matplotlib.collections import LineCollection

    fig, (a0, a1, a2) = fixed_figure(1, 3, figsize=(11.0, 4.2), left=0.01, right=0.985, bottom=0.13,
                                     top=0.87, wspace=0.36, width_ratios=(0.8, 1.3, 1.3))
    draw_graph(a0, A, positions, values=x0, vmin=0, vmax=10, node_size=50 if data.n > 15 else 100)
    a0.set_title(f"{data.graph} (colour: x_i(0))\nλ2={data.lam2:.3g}, λmax={data.lam_max:.3g}")
    xs = data.x
    cmap = colormaps["viridis"]
    a1.add_collection(LineCollection(np.stack([np.broadcast_to(data.t[:, None], xs.shape), xs], axis=-1)
                                     .transpose(1, 0, 2), colors=cmap(np.clip(x0 / 10, 0, 1)), lw=1.2))
    a1.set_xlim(data.t[0], data.t[-1])
    a1.axhline(x0.mean(), color="k", ls="--", lw=1.2)
    lo, hi = float(np.min(xs)), float(np.max(xs))
    pad = 0.06 * max(hi - lo, 1.0)
    a1.set_ylim(lo - pad, hi + pad)          # the run's own range (a diverging run is cut, see the view)
    unit = "time t (s)" if data.mode == "continuous" else "step k"
    a1.set_xlabel(unit)
    a1.set_ylabel("agent state $x_i$ (dashed: average)")
    a1.set_title(data.verdict if len(data.verdict) < 30 else data.verdict.split(":")[0].split(" (")[0])
    # log10 on a linear axis: a log axis draws dozens of minor ticks on every redraw
    d = np.log10(np.maximum(cs.disagreement(xs), 1e-14))
    a2.plot(data.t, d, lw=2, color="k")
    if data.components == 1:
        # the predicted asymptotic rate, drawn through the peak of the last quarter of the run
        q = max(2, d.size // 4)
        kq = d.size - q + int(np.argmax(d[-q:]))
        slope = data.rate / np.log(10) if data.mode == "continuous" else np.log10(max(data.rate, 1e-300))
        pred = d[kq] + slope * (data.t - data.t[kq])
        lab = (f"red dashed: rate {data.rate:+.3g} 1/s" if data.mode == "continuous"
               else f"red dashed: ρ^k, ρ = {data.rate:.3g}")
        a2.plot(data.t, np.maximum(pred, -14), "--", color="tab:red", lw=1.5)
    else:
        lab = "no common rate (disconnected)"
    a2.set_ylim(max(-12.5, d.min() - 0.5), max(d.max(), d[0]) + 0.5)
    a2.set_xlim(data.t[0], data.t[-1])
    a2.set_xlabel(unit)
    a2.set_ylabel("log10 disagreement")
    a2.set_title(lab)
    fast_axes((a1, a2))
    return fig


CONSENSUS = Widget(
    view=consensus_view,
    controls={"topology": Choice("topology", gr.FAMILIES), "n": IntControl("agents n", 3, 30),
              "mode": Choice("time", ("continuous", "discrete")),
              "eps": FloatControl("step ε (discrete)", 0.01, 1.0, 0.01),
              "tau": FloatControl("delay τ (s)", 0.0, 1.0, 0.02), "seed": IntControl("seed", 0, 20)},
    data_type=ConsensusData,
    title="consensus on a graph",
    try_this=("Raise the delay τ to 0.5 s, past π/(2λmax) = 0.39 s on the default cycle: the agents oscillate "
              "at about λmax = 4 rad/s with a growing amplitude (rate +0.35 1/s); then switch to discrete time and "
              "push ε to 0.55, past 2/λmax = 0.5: the disagreement grows by ρ = 1.2 per step."),
    moves=({"tau": 0.4}, {"mode": "discrete", "eps": 0.55}, {"topology": "random", "n": 20, "seed": 3},
           {"topology": "star", "n": 30}),
)


# ----------------------------------------------------------------------------------------
# Widget 2: formation with a time slider
# ----------------------------------------------------------------------------------------

#: Formation widget set-up: 6 agents on a cycle graph, every agent sees the leader.
FORMATION_N = 6
FORMATION_T = 30.0
SAFETY = 0.3                 # m: closer than this counts as a collision
LEADERS = ("static", "line", "circle")


def formation_leader(kind: str):
    if kind == "static":
        return cs.leader_static([0.0, 0.0])
    if kind == "line":
        return cs.leader_ramp([0.0, 0.0], [0.3, 0.0])
    if kind == "circle":
        return cs.leader_circle([0.0, 0.0], 3.0, 0.15)
    raise ValueError(f"leader: must be one of {LEADERS}, got {kind!r}")


@functools.lru_cache(maxsize=64)
def formation_run(shape: str, model: str, kp: float, kv: float, leader: str) -> cs.FormationRun:
    """The widget's simulation (cached: the time slider only redraws)."""
    n = FORMATION_N
    r = cs.formation_offsets(shape, n, 1.0)
    start = 2.0 * r + np.array([-4.0, 0.0])
    return cs.simulate_formation(gr.cycle_graph(n), r, start, FORMATION_T, 301, model=model, kp=kp,
                                 kv=kv, g=np.ones(n), leader=formation_leader(leader))


@dataclass(frozen=True)
class FormationData:
    """What the formation widget shows at time ``t``."""

    shape: str
    model: str
    kp: float
    kv: float
    leader: str
    t: float
    k: int
    dmin: float
    t_dmin: float
    error: float
    zeta: float
    run: cs.FormationRun


def formation_view(shape: str = "line", model: str = "double", kp: float = 1.0, kv: float = 1.0,
                   leader: str = "circle", t: float = FORMATION_T) -> ViewResult:
    """Six agents (cycle graph, each also pinned to the leader) form ``shape`` around a moving
    leader; trajectories up to time ``t``, the agents and their slots at ``t``, the distance of
    the closest pair."""
    if shape not in cs.SHAPES:
        raise ValueError(f"shape: must be one of {cs.SHAPES}, got {shape!r}")
    run = formation_run(shape, model, float(kp), float(kv), leader)
    k = int(np.argmin(np.abs(run.t - t)))
    slots = run.leader[k] + run.offsets[k]
    err = float(np.max(np.linalg.norm(run.p[k] - slots, axis=1)))
    kd = int(np.argmin(run.dmin))
    zeta = (cs.double_integrator_damping(gr.cycle_graph(FORMATION_N), kp, kv, np.ones(FORMATION_N))
            if model == "double" else float("inf"))
    data = FormationData(shape, model, kp, kv, leader, float(run.t[k]), k, float(run.dmin[kd]),
                         float(run.t[kd]), err, zeta, run)
    verdict = "COLLISION" if data.dmin < SAFETY else "no collision"
    gains = f"kp={kp:.3g}" + (f", kv={kv:.3g} (zeta_min={zeta:.2f})" if model == "double" else "")
    readout = (f"{shape}, {model} integrator, {gains}, leader {leader}: min distance {data.dmin:.2f} m at "
               f"t={data.t_dmin:.1f} s ({verdict}, safety {SAFETY} m); at t={data.t:.1f} s worst slot error {err:.2f} m")
    return ViewResult(readout=readout, figure=formation_figure(data), data=data)


def formation_figure(data: FormationData):
    """The plane at time ``t`` (trajectories so far, agents, slots, leader, links) and the
    closest-pair distance over time."""
    from matplotlib.collections import LineCollection

    run, k = data.run, data.k
    fig, (a0, a1) = fixed_figure(1, 2, figsize=(11.0, 4.8), left=0.07, right=0.985, bottom=0.11,
                                 top=0.91, wspace=0.24, width_ratios=(1.25, 1))
    n = run.p.shape[1]
    segs = [run.p[: k + 1, i, :] for i in range(n)]
    a0.add_collection(LineCollection(segs, colors=[COLORS[i] for i in range(n)], lw=1.2, alpha=0.8))
    A = gr.cycle_graph(n)
    i, j = np.nonzero(np.triu(A, 1))
    a0.add_collection(LineCollection(np.stack([run.p[k, i], run.p[k, j]], axis=1), colors="0.7", lw=0.8,
                                     linestyles=":"))
    slots = run.leader[k] + run.offsets[k]
    a0.scatter(slots[:, 0], slots[:, 1], s=120, facecolors="none", edgecolors="0.4", linewidths=1.2)
    a0.scatter(run.p[k, :, 0], run.p[k, :, 1], s=70, c=list(COLORS[:n]), edgecolors="k", zorder=3)
    a0.plot(run.leader[: k + 1, 0], run.leader[: k + 1, 1], "k--", lw=1)
    a0.plot(*run.leader[k], "k*", ms=14)
    if run.dmin[k] < SAFETY:           # ring the agents closer than SAFETY to another one
        gap = np.linalg.norm(run.p[k, :, None, :] - run.p[k, None, :, :], axis=-1) + np.diag(np.full(n, np.inf))
        close = np.any(gap < SAFETY, axis=1)
        a0.scatter(run.p[k, close, 0], run.p[k, close, 1], s=260, facecolors="none", edgecolors="red", linewidths=2)
    allp = np.concatenate([run.p.reshape(-1, 2), run.leader])
    lo, hi = allp.min(axis=0) - 0.8, allp.max(axis=0) + 0.8
    # equal scales: widen the shorter data range to the axes box's aspect ratio
    box = a0.get_position()
    ratio = (box.width * fig.get_figwidth()) / (box.height * fig.get_figheight())
    c, half = (lo + hi) / 2, (hi - lo) / 2
    if half[0] / half[1] < ratio:
        half[0] = half[1] * ratio
    else:
        half[1] = half[0] / ratio
    a0.set_xlim(c[0] - half[0], c[0] + half[0])
    a0.set_ylim(c[1] - half[1], c[1] + half[1])
    a0.set_xlabel("x (m)")
    a0.set_ylabel("y (m)")
    a0.set_title(f"t = {data.t:.1f} s: ● agents, ○ slots, ★ leader ({data.model} integrator)")
    a1.plot(run.t, run.dmin, color="k", lw=1.8)
    a1.axhline(SAFETY, color="tab:red", ls="--", lw=1.2)
    a1.axvline(data.t, color="tab:blue", lw=1.2)
    a1.set_ylim(0, max(2.5, float(run.dmin.max()) * 1.1))
    a1.set_xlabel("time t (s)")
    a1.set_ylabel("closest pair distance (m)")
    a1.set_title(f"min {data.dmin:.2f} m at {data.t_dmin:.1f} s (red: safety, blue: t)")
    fast_axes((a0, a1))
    return fig


FORMATION = Widget(
    view=formation_view,
    controls={"shape": Choice("shape", cs.SHAPES), "model": Choice("agents", ("single", "double")),
              "kp": LogControl("position gain kp", -1, 1, 0.1), "kv": LogControl("velocity gain kv", -1, 1, 0.1),
              "leader": Choice("leader motion", LEADERS),
              "t": FloatControl("time t (s)", 0.0, FORMATION_T, 0.5)},
    data_type=FormationData,
    title="formation around a leader, with a time slider",
    try_this=("Drag the velocity gain kv down to 0.2: the double integrators overshoot their slots and the "
              "closest-pair distance (right) dips to 0.01 m at t = 2.4 s, below the 0.3 m safety line; then set "
              "the time slider to 2.5 s: red rings mark the agents closer than 0.3 m to another."),
    moves=({"kv": 0.2}, {"t": 6.0}, {"model": "single"}, {"shape": "wedge", "leader": "line"}),
)

WIDGETS = (CONSENSUS, FORMATION)


# ----------------------------------------------------------------------------------------
# Exercises
# ----------------------------------------------------------------------------------------


def _lam2_path6():
    return float(gr.algebraic_connectivity(gr.path_graph(6)))


def _eps_star5():
    return float(cs.step_sizes(gr.star_graph(5)).eps_max)


def _tau_path4():
    return float(cs.delay_margin(gr.path_graph(4)))


EX_DIGRAPH_EDGES = [(1, 0), (2, 1), (0, 2), (3, 2), (4, 3)]
EX_DIGRAPH_X0 = [4.0, 1.0, 7.0, 2.0, 9.0]


def _digraph_value():
    A = gr.from_edges(5, EX_DIGRAPH_EDGES, directed=True)
    return float(cs.consensus_value(A, EX_DIGRAPH_X0))


EX_SADDLE = (np.array([[0.0, 1.0], [1.0, 0.0]]), np.array([[0.0], [1.0]]))


def _coupling_spec(answer):
    """The open exercise: (K, c) with every disagreement mode of six saddle agents on the cycle
    C_6 decaying at rate >= 0.5 1/s, and |c K| entries <= 20."""
    K = ex.as_answer_array(answer[0]).reshape(1, 2)
    c = float(answer[1])
    A, B = EX_SADDLE
    lam = gr.laplacian_spectrum(gr.cycle_graph(6))[1:]
    ab = cs.disagreement_abscissa(A, B, K, lam, c).max()
    big = float(np.max(np.abs(c * K)))
    return ex.spec_feedback(answer, [
        ("decay rate >= 0.5 1/s (max Re eig(A - c lam_i B K) <= -0.5)",
         lambda _a: (ab <= -0.5, f"slowest mode max Re = {ab:.3f} 1/s")),
        ("gain size |c K_j| <= 20", lambda _a: (big <= 20, f"largest |c K_j| = {big:.3g}")),
    ])


def _coupling_solution():
    A, B = EX_SADDLE
    lam2 = gr.algebraic_connectivity(gr.cycle_graph(6))
    rc = cs.riccati_coupling_threshold(A, B, np.eye(2), np.eye(1), lam2)
    # c = 1/(2 lam2) only guarantees stability; a larger c pushes the slowest mode left
    cgrid = np.linspace(rc.c_sufficient, 6 * rc.c_sufficient, 200)
    lam = gr.laplacian_spectrum(gr.cycle_graph(6))[1:]
    ab = np.array([cs.disagreement_abscissa(A, B, rc.K, lam, c).max() for c in cgrid])
    c = float(cgrid[np.argmax(ab <= -0.6)])
    return (rc.K, c)


EXERCISES = (
    ex.Exercise(
        id="8.1", title="algebraic connectivity of a path",
        statement=("Six agents sit on a line and each talks to its neighbours (the path $P_6$). "
                   "What is the algebraic connectivity $\\lambda_2$ of its Laplacian? (4 significant digits)"),
        checker=lambda a: ex.scalar_feedback(a, _lam2_path6(), rtol=1e-3, known=[
            (1.0, "1 = 2(1 - cos(2π/6)) is the cycle's λ2; the path's is 2(1 - cos(π/n))"),
            (2 * (1 + np.cos(np.pi / 6)), "that is λ_max of the path, 2(1 + cos(π/n)); λ2 is the smallest nonzero one")]),
        solution=_lam2_path6, expects="a float",
        wrong=((1.0, "cycle"), (2 * (1 + np.cos(np.pi / 6)), "λ_max"))),
    ex.Exercise(
        id="8.2", title="the largest constant step on a star",
        statement=("Five agents on a star (hub 0, four leaves) run $x(k+1) = (I - \\varepsilon L)x(k)$. "
                   "Give the supremum of the step sizes $\\varepsilon$ for which they reach consensus from every start."),
        checker=lambda a: ex.scalar_feedback(a, _eps_star5(), rtol=1e-3, known=[
            (0.25, "1/Δ = 1/4 keeps I - εL nonnegative, which is sufficient, not necessary: the exact limit is 2/λ_max"),
            (2.0, "2/λ2 uses the wrong eigenvalue: the mode that flips sign first is λ_max")]),
        solution=_eps_star5, expects="a float",
        wrong=((0.25, "sufficient"), (2.0, "wrong eigenvalue"))),
    ex.Exercise(
        id="8.3", title="delay margin of a path",
        statement=("Four agents on the path $P_4$ run $\\dot x(t) = -Lx(t-\\tau)$. Up to which delay $\\tau^*$ (s) "
                   "do they still reach the average?"),
        checker=lambda a: ex.scalar_feedback(a, _tau_path4(), rtol=1e-3, known=[
            (np.pi / (2 * gr.algebraic_connectivity(gr.path_graph(4))),
             "π/(2 λ2) uses the slowest mode; the first mode to go unstable as τ grows is the fastest, λ_max"),
            (np.pi / gr.lambda_max(gr.path_graph(4)), "π/λ_max is twice the margin: the crossing is at λ τ = π/2")]),
        solution=_tau_path4, expects="a float in seconds",
        wrong=((np.pi / (2 * gr.algebraic_connectivity(gr.path_graph(4))), "slowest"),
               (np.pi / gr.lambda_max(gr.path_graph(4)), "twice"))),
    ex.Exercise(
        id="8.4", title="consensus value on a digraph",
        statement=("Agents 0, 1, 2 listen to each other in a ring (1 listens to 0, 2 to 1, 0 to 2); agent 3 "
                   "listens to 2 and agent 4 to 3. All weights are 1 and $x(0) = (4, 1, 7, 2, 9)$. "
                   "On which value do they agree under $\\dot x = -Lx$?"),
        checker=lambda a: ex.scalar_feedback(a, _digraph_value(), rtol=1e-3, known=[
            (np.mean(EX_DIGRAPH_X0), "the plain average holds only for balanced digraphs; agents 3 and 4 "
                                     "have no say (zero entries of the left eigenvector)")]),
        solution=_digraph_value, expects="a float",
        wrong=((np.mean(EX_DIGRAPH_X0), "plain average"),)),
    ex.Exercise(
        id="8.5", title="design a coupling for linear agents (open)",
        statement=("Six agents $\\dot x_i = Ax_i + Bu_i$ with $A = [[0, 1], [1, 0]]$, $B = [0; 1]$ on the cycle "
                   "$C_6$ use $u_i = -cK\\sum_j a_{ij}(x_i - x_j)$. Give `(K, c)` (K a 1x2 gain) such that every "
                   "disagreement mode decays at least like $e^{-0.5t}$ and every entry of $cK$ is at most 20 "
                   "in size. Hint: start from the Riccati gain of chapter 5 and $c \\geq 1/(2\\lambda_2)$."),
        checker=_coupling_spec,
        solution=_coupling_solution, expects="a tuple (K, c) with K of shape (1, 2) and c a float",
        wrong=(((np.array([[1 + np.sqrt(2), 1 + np.sqrt(2)]]), 0.5), "decay rate"),)),
)


#: Worked solutions (the collapsed cells of the notebook's exercise section).
WORKED = {'8.1': 'solution = 2 * (1 - np.cos(np.pi / 6))      # closed form of the path; = gr.algebraic_connectivity(gr.path_graph(6))\nprint(f"lambda_2 = {solution:.4f}")',
          '8.2': '# worked solution: the star S_5 has Laplacian spectrum {0, 1, 1, 1, 5}; consensus iff eps < 2 / lam_max\nsolution = 2 / gr.lambda_max(gr.star_graph(5))\nprint(f"eps_max = {solution:.4f} (1/Delta = {cs.step_sizes(gr.star_graph(5)).eps_stochastic:.4f} is only sufficient)")',
          '8.3': '# worked solution: tau* = pi / (2 lam_max), lam_max(P_4) = 2 (1 + cos(pi / 4))\nsolution = np.pi / (2 * 2 * (1 + np.cos(np.pi / 4)))\nprint(f"tau* = {solution:.4f} s")',
          '8.4': '# worked solution: the roots are {0, 1, 2} (a balanced ring, so w = 1/3 on each of them, 0 on agents 3 and 4)\nA_ex = gr.from_edges(5, [(1, 0), (2, 1), (0, 2), (3, 2), (4, 3)], directed=True)\nw_ex = gr.left_perron_vector(A_ex)\nsolution = w_ex @ np.array([4.0, 1.0, 7.0, 2.0, 9.0])\nprint("w =", np.round(w_ex, 4), "-> value", round(float(solution), 4))',
          '8.5': '# worked solution: the Riccati gain, then the smallest c on a grid above 1/(2 lambda_2) whose slowest mode is left of -0.6\nA_c6 = gr.cycle_graph(6)\nrc6 = cs.riccati_coupling_threshold(A_sys, B_sys, np.eye(2), np.eye(1), gr.algebraic_connectivity(A_c6))\nlam_c6 = gr.laplacian_spectrum(A_c6)[1:]\ncgrid = np.linspace(rc6.c_sufficient, 6 * rc6.c_sufficient, 200)\nab = np.array([cs.disagreement_abscissa(A_sys, B_sys, rc6.K, lam_c6, c).max() for c in cgrid])\nsolution = (rc6.K, float(cgrid[np.argmax(ab <= -0.6)]))\nprint(f"K = {np.round(rc6.K, 4)}, c = {solution[1]:.4f}; at c = 1/(2 lam2) = {rc6.c_sufficient:.4f} the slowest mode is {ab[0]:+.3f} 1/s")'}
EXERCISES = tuple(_dc_replace(e, worked=WORKED.get(e.id, e.worked)) for e in EXERCISES)
