"""Chapter 5's presentation: the surface and LQR widgets headlessly, the figures."""

import ipywidgets
import numpy as np
import pytest
from matplotlib.figure import Figure

from helpers import lqr
from helpers.chapters import ch05_optimal_control as ch
from helpers.widgets import finite_readout


# ---------------------------------------------------------------- widgets

def _controls(w):
    return {c.description: c for c in w.children if isinstance(c, ipywidgets.ValueWidget)}


@pytest.mark.parametrize("factory", [ch.DLQR.widget, ch.CLQR.widget])
def test_lqr_widgets_recompute_and_every_control_matters(factory):
    w = factory()
    c = _controls(w)
    assert set(c) == {"q1/r", "q2/q1"}
    assert all(isinstance(ch, ipywidgets.FloatLogSlider) and ch.continuous_update is False for ch in c.values())
    r0 = w.result.readout
    assert r0.startswith("q1/r=10 q2/q1=0.1: K=[") and finite_readout(r0)
    for key in ("peak |u|", " N,", "settling", "int x1^2", "m^2 s", "int u^2", "N^2 s", "cheap-control limit"):
        assert key in r0
    peak0, K0 = w.result.data.peak_u, w.result.data.K.copy()
    c["q1/r"].value = 1e5
    assert w.result.readout.startswith("q1/r=1e+05 q2/q1=0.1:") and w.result.data.peak_u > 5 * peak0
    c["q1/r"].value = 10.0
    c["q2/q1"].value = 1.0
    assert w.result.readout != r0 and not np.allclose(w.result.data.K, K0)
    assert isinstance(w.result.figure, Figure)
    assert "poles" in w.result.figure.axes[2].get_title()


def test_lqr_gain_depends_on_the_two_ratios_only():
    Ad, Bd = lqr.c2d(ch.A_DI, ch.B_DI, ch.H_WIDGET)
    K1 = lqr.dlqr(Ad, Bd, np.diag([1.0, 0.1]), [[0.1]])[0]
    K2 = lqr.dlqr(Ad, Bd, np.diag([10.0, 1.0]), [[1.0]])[0]
    np.testing.assert_allclose(K1, K2, rtol=1e-10)
    np.testing.assert_allclose(ch.dlqr_view(10.0, 0.1).data.K, K2, rtol=1e-10)
    np.testing.assert_allclose(ch.clqr_view(10.0, 0.1).data.K, lqr.lqr(ch.A_DI, ch.B_DI, np.diag([10.0, 1.0]), [[1.0]])[0],
                               rtol=1e-10)


def test_widget_readout_measures_agree_with_simulation():
    d = ch.dlqr_view(2.0, 0.25)
    Ad, Bd = lqr.c2d(ch.A_DI, ch.B_DI, ch.H_WIDGET)
    assert d.data.stability < 1
    # infinite-horizon sums from Lyapunov equations = the long simulation (40 s, decayed to < 1e-6)
    np.testing.assert_allclose(d.data.int_x1, ch.H_WIDGET * np.sum(d.data.x[:, 0] ** 2), rtol=1e-6)
    np.testing.assert_allclose(d.data.int_u, ch.H_WIDGET * np.sum(d.data.u[:, 0] ** 2), rtol=1e-6)
    assert d.data.peak_u == pytest.approx(np.abs(d.data.u).max())
    band = np.abs(d.data.x[:, 0]) > ch.SETTLE_BAND
    k = int(round(d.data.settling / ch.H_WIDGET))
    assert band[k - 1] and not band[k:].any()
    c = ch.clqr_view(2.0, 0.25)
    assert c.data.stability < 0
    t = c.data.t
    np.testing.assert_allclose(c.data.int_x1, np.trapezoid(c.data.x[:, 0] ** 2, t), rtol=1e-3)
    np.testing.assert_allclose(c.data.int_u, np.trapezoid(c.data.u[:, 0] ** 2, t), rtol=1e-3)


@pytest.mark.parametrize("sigma", [0.1, 0.0025, 1e-4, 0.0])
def test_cheap_control_limit_is_where_the_poles_go(sigma):
    Ad, Bd = lqr.c2d(ch.A_DI, ch.B_DI, ch.H_WIDGET)
    E = np.sort(np.abs(lqr.dlqr(Ad, Bd, np.diag([1e10, sigma * 1e10]), [[1.0]])[2]))
    lim = ch.cheap_control_limit(sigma, discrete=True)
    if sigma > 0:
        E = np.sort_complex(lqr.dlqr(Ad, Bd, np.diag([1e10, sigma * 1e10]), [[1.0]])[2])
        np.testing.assert_allclose(np.sort(E.real), np.sort(lim), atol=2e-2)
    else:
        assert lim[1] == -1.0 and E[1] > 0.95          # the sampling zero on the unit circle
    if sigma > 0:
        rho = 100.0 / sigma**2             # fast pole -sqrt(sigma rho) ten times the slow one
        Ec = lqr.lqr(ch.A_DI, ch.B_DI, np.diag([rho, sigma * rho]), [[1.0]])[2]
        slow = Ec[np.argmax(Ec.real)].real
        assert slow == pytest.approx(ch.cheap_control_limit(sigma, discrete=False)[1], rel=2e-2)


def test_lqr_try_this_numbers():
    """The numbers quoted in the widgets' try_this lines."""
    d0, d1 = ch.dlqr_view().data, ch.dlqr_view(1e5).data
    assert round(d0.peak_u, 2) == 2.76 and round(d1.peak_u) == 27
    assert round(float(np.max(np.abs(d1.poles))), 3) == 0.727 and float(np.min(np.abs(d1.poles))) < 0.02
    assert round(ch.cheap_control_limit(1e-4, discrete=True)[1], 3) == -0.667
    c0, c1, c2 = ch.clqr_view().data, ch.clqr_view(1e5).data, ch.clqr_view(1e5, 1e-4).data
    assert (round(c0.peak_u, 2), round(c1.peak_u)) == (3.16, 316)
    assert (round(c0.settling, 2), round(c1.settling, 2), round(c2.settling, 2)) == (3.18, 1.26, 0.34)
    assert round(float(np.max(c1.poles.real)), 2) == -3.16


def test_views_are_pure_and_make_no_pyplot_figures():
    import matplotlib.pyplot as plt

    plt.close("all")
    a, b = ch.dlqr_view(0.5, 0.2), ch.dlqr_view(0.5, 0.2)
    assert a.readout == b.readout
    ch.clqr_view()
    ch.surface_view()
    ch.gains_figure(np.zeros((3, 1, 2)))
    assert plt.get_fignums() == []
    for ax in a.figure.axes:
        assert ax.get_xlabel() and ax.get_ylabel() and ax.get_title()


# ---------------------------------------------------------------- figures and widget

def test_surface_widget_recomputes_and_readout():
    w = ch.SURFACE.widget()
    c = {ch.description: ch for ch in w.children if isinstance(ch, ipywidgets.ValueWidget)}
    assert set(c) == {"q11", "q12 = q21", "q22", "s1", "s2"}
    assert all(ch.continuous_update is False for ch in c.values())
    assert "minimum" in w.result.readout
    c["q11"].value = -2.0
    c["q22"].value = 1.0
    assert "saddle" in w.result.readout
    assert isinstance(w.result.figure, Figure)
    c["q11"].value = 1.0
    c["q12 = q21"].value = 1.0
    assert "singular" in w.result.readout and "no unique u*" in w.result.readout


def test_surface_readout_shows_eigenvalues_and_the_window_is_fixed():
    r = ch.surface_view()
    assert "eig(Q_s) = (0.793, 2.21) -> minimum" in r.readout and "|L_uu|" not in r.readout
    assert "eig(Q_s) = (-1.05, 4.05) -> saddle" in ch.surface_view(q12=2.5).readout
    limits = []
    for s1 in (-1.0, 2.0):
        fig = ch.surface_view(s1=s1).figure
        ax, ax3 = fig.axes[0], next(a for a in fig.axes if a.name == "3d")
        limits.append((ax.get_xlim(), ax.get_ylim(), ax3.get_zlim()))
    assert limits[0] == limits[1] == (((-3.0, 3.0), (-3.0, 3.0), (-30.0, 30.0)))
    # every control moves the readout at the defaults
    base = r.readout.split(": ", 1)[1]
    for kw in ({"q11": 2.5}, {"q12": 0.8}, {"q22": 1.5}, {"s1": 0.0}, {"s2": 0.0}):
        assert ch.surface_view(**kw).readout.split(": ", 1)[1] != base


def test_kkt_condition_examples():
    cq = ch.kkt_without_constraint_qualification(num=101)
    assert cq.rank_active == 1 and cq.residual == pytest.approx(1.0) and cq.feasible_u1_min == 0.0
    rows = ch.nonconvex_kkt_points()
    assert [r[1] for r in rows] == [0.0, 1.0, -1.0] and all(np.all(r[2] >= 0) for r in rows)
    assert max(rows, key=lambda r: r[3])[1] == 0.0        # the KKT point u = 0 is the maximum of -u^2
    (n1, e1, v1, p1, m1), (n2, e2, v2, p2, m2) = ch.second_order_examples(0.1)
    np.testing.assert_allclose(e1, [0.0, 2.0], atol=1e-5)
    np.testing.assert_allclose(e2, [0.0, 2.0], atol=1e-5)
    assert m1 > 0 and m2 < 0


def test_preview_tracker_moves_before_the_step():
    A, B = lqr.c2d(np.array([[0.0, 1.0], [-2.0, -0.5]]), np.array([[0.0], [1.0]]), 0.1)
    C = np.array([[1.0, 0.0]])
    K, _, _ = lqr.dlqr(A, B, np.diag([10.0, 1.0]), [[0.1]])
    Nbar = lqr.feedforward_gain(A, B, C, K, discrete=True)
    run = ch.preview_runs(A, B, C, K, Nbar)
    before = run.t[:-1] < run.t_step - 1e-9
    assert np.all(run.u_causal[before] == 0.0) and np.abs(run.u_preview[before]).max() > 0.1
    assert run.y_preview[int(round(run.t_step / 0.1))] > 0.05
    fig = ch.preview_figure(run)
    assert all(ax.get_xlabel() and ax.get_ylabel() for ax in fig.axes)
    from projector import projector_problems

    assert not projector_problems({"preview": fig})          # legends 10 pt and off the curves


def test_figures_are_labelled():
    fig = ch.lagrange_figure([[1.0]], [[2.0]], [[1.0]], [1.0])
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x" and "parallel" in ax.get_title()
    fig = ch.surface_figure([[1, 0], [0, -1]], [0, 0])
    assert "saddle" in fig.axes[0].get_title()
