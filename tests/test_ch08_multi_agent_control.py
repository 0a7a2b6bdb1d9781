"""Chapter 8 presentation: the two widgets headlessly, their views' verdicts, the figure builders
and the exercises."""

import ipywidgets
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure

from helpers import consensus as cs
from helpers import graphs as gr
from helpers.chapters import ch08_multi_agent_control as ch


def _controls(w):
    return {c.description: c for c in w.children if isinstance(c, ipywidgets.ValueWidget)}


# ---------------------------------------------------------------- consensus widget

def test_consensus_default_view_converges_below_the_delay_margin():
    r = ch.CONSENSUS.render()
    d = r.data
    assert d.graph == "cycle" and d.n == 10 and d.mode == "continuous"
    assert d.lam2 == pytest.approx(2 * (1 - np.cos(2 * np.pi / 10)))
    assert d.tau_star == pytest.approx(np.pi / 8)
    assert d.verdict == "converges to the average"
    assert r.readout.startswith("cycle, n=10: lam2=0.382, lam_max=4; continuous, tau=0.3 s (tau*=0.393 s)")
    assert np.allclose(d.x[-1], ch.initial_states(10).mean(), atol=1e-2)


@pytest.mark.parametrize("params, verdict", [
    ({"tau": 0.4}, "diverges"),
    ({"tau": 0.0}, "converges to the average"),
    ({"mode": "discrete", "eps": 0.3}, "converges to the average"),
    ({"mode": "discrete", "eps": 0.5}, "oscillates"),          # eps = 2 / lam_max exactly
    ({"mode": "discrete", "eps": 0.55}, "diverges"),
])
def test_consensus_verdicts_on_both_sides_of_the_margins(params, verdict):
    assert ch.CONSENSUS.render(**params).data.verdict == verdict


def test_consensus_delay_verdict_matches_the_simulated_growth():
    for tau, grows in ((0.36, False), (0.43, True)):
        d = ch.CONSENSUS.render(tau=tau).data
        dis = cs.disagreement(d.x)
        assert (ch.envelope_rate(d.t, dis) > 0) == grows
        assert (d.rate > 0) == grows


def test_consensus_disconnected_random_graph_is_reported():
    r = ch.CONSENSUS.render(topology="random", n=8, seed=0)
    assert r.data.components > 1
    assert "disconnected" in r.readout and "own average" in r.data.verdict


def test_consensus_widget_headless():
    w = ch.CONSENSUS.widget()
    c = _controls(w)
    c["delay τ (s)"].value = 0.4
    assert "diverges" in w.result.readout
    c["time"].value = "discrete"
    c["step ε (discrete)"].value = 0.3
    assert w.result.readout.endswith("converges to the average")
    c["topology"].value = "star"
    assert w.result.data.graph == "star" and w.result.data.lam_max == pytest.approx(10.0)


# ---------------------------------------------------------------- formation widget

def test_formation_default_is_safe_and_low_damping_collides():
    good = ch.FORMATION.render()
    assert good.data.dmin > ch.SAFETY and "no collision" in good.readout
    assert good.data.error < 1e-3                                   # in formation at t = 30 s
    bad = ch.FORMATION.render(kv=0.2)
    assert bad.data.dmin < ch.SAFETY and "COLLISION" in bad.readout
    assert bad.data.zeta < good.data.zeta


def test_formation_time_slider_only_redraws_the_cached_run():
    a = ch.FORMATION.render(t=5.0)
    b = ch.FORMATION.render(t=20.0)
    assert a.data.run is b.data.run
    assert a.data.t == pytest.approx(5.0) and b.data.t == pytest.approx(20.0)
    assert a.data.error > b.data.error


def test_formation_widget_headless():
    w = ch.FORMATION.widget()
    c = _controls(w)
    c["agents"].value = "single"
    assert "single integrator" in w.result.readout
    c["time t (s)"].value = 2.0
    assert w.result.data.t == pytest.approx(2.0)
    c["shape"].value = "circle"
    assert w.result.data.shape == "circle"


def test_formation_single_integrator_ignores_kv():
    a = ch.FORMATION.render(model="single", kv=0.2)
    b = ch.FORMATION.render(model="single", kv=5.0)
    assert np.allclose(a.data.run.p, b.data.run.p)


# ---------------------------------------------------------------- static figures and helpers

def test_static_figures_are_figures_without_pyplot():
    A_d, pos = ch.directed_example()
    figs = [ch.family_gallery_figure(8), ch.spectra_figure(range(3, 12)),
            ch.continuous_figure(gr.cycle_graph(6), gr.standard_graph("cycle", 6).positions,
                                 ch.initial_states(6), 5.0, title="t"),
            ch.directed_figure(A_d, pos, np.arange(5.0), 5.0),
            ch.step_size_figure(gr.star_graph(6), ch.initial_states(6), title="t"),
            ch.switching_figure([gr.from_edges(4, [(0, 1), (2, 3)]), gr.from_edges(4, [(1, 2)])],
                                np.arange(4.0), 0.5, 5.0),
            ch.delay_figure(ch.delay_runs(gr.cycle_graph(6), ch.initial_states(6), T=8.0), 0.5, 5.0),
            ch.leader_figure(gr.path_graph(3), np.array([1.0, 0, 0]), np.zeros(3), T=5.0)]
    assert all(isinstance(f, Figure) for f in figs)
    assert plt.get_fignums() == []


def test_bisection_helper_and_family_table():
    A = gr.star_graph(6)
    assert ch.bisect_step_threshold(A) == pytest.approx(2 / 6, rel=1e-9)
    for name, l2, c2, lm, cm in ch.family_table(9):
        assert l2 == pytest.approx(c2, abs=1e-12) and lm == pytest.approx(cm, abs=1e-12)


def test_directed_example_has_two_roots():
    A_d, _ = ch.directed_example()
    assert gr.roots(A_d).tolist() == [0, 1]
    assert np.allclose(gr.left_perron_vector(A_d), [1 / 3, 2 / 3, 0, 0, 0])


# ---------------------------------------------------------------- exercises

@pytest.mark.parametrize("exercise", ch.EXERCISES, ids=lambda e: e.id)
def test_exercise_solution_wrong_answers_and_stub(exercise):
    assert exercise.evaluate(exercise.solution()).correct
    for answer, fragment in exercise.wrong:
        fb = exercise.evaluate(answer)
        assert not fb.correct and fragment in fb.message, (answer, fb.message)
    assert exercise.evaluate(...).status == "not attempted"
    assert not exercise.evaluate("abc").correct


def _notebook_figures():
    """Every figure the notebook draws, built as its cells build them (the same arguments)."""
    A_d, pos_d = ch.directed_example()
    A_c8 = gr.cycle_graph(8)
    x0_8 = ch.initial_states(8, seed=3)
    G1, G2 = gr.from_edges(6, [(0, 1), (2, 3), (4, 5)]), gr.from_edges(6, [(1, 2), (3, 4)])
    A_sys, B_sys = np.array([[0.0, 1.0], [1.0, 0.0]]), np.array([[0.0], [1.0]])
    A_path6 = gr.path_graph(6)
    rc = cs.riccati_coupling_threshold(A_sys, B_sys, np.eye(2), np.eye(1), gr.laplacian_spectrum(A_path6)[1])
    r_line = cs.formation_offsets("line", 6, 1.0)
    kw = dict(g=np.ones(6), leader=cs.leader_circle([0.0, 0.0], 3.0, 0.15))
    runs = [cs.simulate_formation(gr.cycle_graph(6), r_line, 2.0 * r_line + np.array([-4.0, 0.0]), 30.0, 301,
                                  model=m, kp=1.0, kv=kv, **kw) for m, kv in (("single", 1.0), ("double", 2.0),
                                                                               ("double", 0.2))]
    return {
        "gallery": ch.family_gallery_figure(12, seed=1), "spectra": ch.spectra_figure(),
        "continuous": ch.continuous_figure(gr.cycle_graph(10), gr.standard_graph("cycle", 10).positions,
                                           ch.initial_states(10, seed=0), 15.0, title="ten agents on a cycle"),
        "directed": ch.directed_figure(A_d, pos_d, np.array([8.0, 2.0, 5.0, 9.0, 1.0])),
        "step size": ch.step_size_figure(gr.star_graph(8), ch.initial_states(8, seed=2), title="star"),
        "switching": ch.switching_figure([G1, G2], np.array([3.0, -1.0, 4.0, 1.0, -5.0, 9.0]), dwell=0.5, T=30.0),
        "delay": ch.delay_figure(ch.delay_runs(A_c8, x0_8, (0.5, 0.95, 1.05), T=30.0), cs.delay_margin(A_c8),
                                 x0_8.mean()),
        "leader": ch.leader_figure(gr.path_graph(4), np.array([1.0, 0, 0, 0]), np.array([1.0, -1.0, 2.0, -2.0]),
                                   v=0.5, T=60.0),
        "linear agents": ch.linear_agents_figure(A_sys, B_sys, A_path6, rc, (1.2, 1.7, rc.c_sufficient, 3.7),
                                                 np.random.default_rng(7).standard_normal((6, 2))),
        "formation": ch.formation_static_figure(runs, ["a", "b", "c"], suptitle="formations"),
        **{f"widget {W.name}": W.static() for W in ch.WIDGETS},
        "widget consensus, star (delay beyond the margin)": ch.CONSENSUS.render(topology="star").figure,
        "widget consensus, star of 30, discrete": ch.CONSENSUS.render(topology="star", n=30, mode="discrete").figure,
    }


def test_figures_are_readable_on_a_projector():
    """Every figure of the notebook: text >= 10 pt at display size, no legend over the data."""
    from projector import legends_over_data, text_too_small

    for name, fig in _notebook_figures().items():
        assert not text_too_small(fig), (name, text_too_small(fig))
        assert not legends_over_data(fig), (name, legends_over_data(fig))


def test_a_diverging_run_is_drawn_until_its_disagreement_has_grown_30_fold():
    """The busy star view (delay 0.3 s past its margin 0.157 s): cut where the disagreement has grown 30-fold, so
    the state panel keeps a readable scale; a converging run is drawn in full."""
    r = ch.CONSENSUS.render(topology="star")
    d = cs.disagreement(r.data.x)
    assert r.data.verdict == "diverges" and "shown until the disagreement has grown 30-fold (t=3.84 s)" in r.readout
    assert d[-1] / d[0] == pytest.approx(ch.GROWTH_SHOWN, rel=0.15) and np.all(d[:-1] <= ch.GROWTH_SHOWN * d[0])
    lo, hi = r.figure.axes[1].get_ylim()
    assert lo <= r.data.x.min() and hi >= r.data.x.max() and hi - lo < 1.2 * np.ptp(r.data.x)
    assert "shown until" not in ch.CONSENSUS.render().readout
    assert ch.CONSENSUS.render(mode="discrete", eps=0.55).readout.endswith("grown 30-fold (k=34)")


def test_formation_rings_the_agents_closer_than_the_safety_distance():
    fig = ch.FORMATION.render(kv=0.2, t=2.5).figure
    rings = [c for c in fig.axes[0].collections if hasattr(c, "get_sizes") and c.get_sizes().size and c.get_sizes()[0] == 260]
    assert len(rings) == 1 and len(rings[0].get_offsets()) >= 2
    fig = ch.FORMATION.render(kv=0.2, t=30.0).figure
    assert not [c for c in fig.axes[0].collections if hasattr(c, "get_sizes") and c.get_sizes().size and c.get_sizes()[0] == 260]
