"""Presentation of chapter 6: the views and widgets headlessly, the scenarios behind the notebook's
claims, and the exercises."""

import ipywidgets
import numpy as np
import pytest

from helpers import mpc
from helpers.chapters import ch06_model_predictive_control as ch
from helpers.exercises import evaluate


def _controls(w):
    return {c.description: c for c in w.children if isinstance(c, ipywidgets.ValueWidget)}


def test_regulation_widget_soft_default_and_hard_stops_naming_the_constraint():
    w = ch.REGULATION.widget()
    assert w.result.readout.startswith("N=20 q=1 r=0.01 soft: J=")
    assert "v_max exceeded at 6 steps by up to 0.100 m/s" in w.result.readout
    _controls(w)["soft |v| <= v_max"].value = False
    assert "hard: STOPPED at t=0.8 s" in w.result.readout and "'v <= 1' cannot be met" in w.result.readout
    assert w.result.data.run.steps == 8


def test_regulation_short_horizon_overshoots_the_speed_limit_longer():
    d20, d1 = ch.regulation_view().data, ch.regulation_view(N=1).data
    over = lambda d: (np.count_nonzero(d.run.x[:, 1] > 1 + 1e-7), d.run.x[:, 1].max())  # noqa: E731
    assert over(d20)[0] == 6 and over(d20)[1] == pytest.approx(1.1, abs=1e-3)
    assert over(d1)[0] == 12 and over(d1)[1] == pytest.approx(1.2, abs=1e-3)


def test_regulation_records_what_the_figure_shows():
    d = ch.regulation_view(show_step=40).data
    run = d.run
    assert run.steps == ch.STEPS and run.stopped == ""
    assert run.first_active[:, mpc.KINDS.index("slack")].any()       # the gust is softened
    assert np.all(np.diff(run.cost_pred[10:60]) < 0)                  # V(x(k)) falls along the run
    assert d.solve_median > 0 and d.solve_first > 0


def test_tracking_widget_offset_goes_away_with_the_disturbance_model():
    w = ch.TRACKING.widget()
    assert "offset-free off: offset +0.192 m" in w.result.readout
    _controls(w)["offset-free (disturbance model)"].value = True
    data = w.result.data
    assert abs(data.offset) < 2e-3 and data.d_hat_end == pytest.approx(0.3, abs=0.03)
    assert "offset-free on" in w.result.readout


@pytest.mark.parametrize("shape", ch.SHAPES)
def test_reference_shapes(shape):
    r = ch.reference(shape)
    assert r.shape == (ch.TRACK_STEPS, 1) and np.abs(r).max() == pytest.approx(1.0, abs=1e-3)
    with pytest.raises(ValueError, match="shape: must be one of"):
        ch.reference("ramp")


def test_constraint_forms_hold_on_the_receding_run():
    c, run = ch.receding_run()
    out = ch.constraint_forms_check(c, run)
    assert [v[0] for v in out.values()] == [2, 2, 6]
    assert all(v[1] <= 1e-9 and v[2] > 0 for v in out.values())
    np.testing.assert_allclose(run.pred_u[:, 0], run.u)


def test_notebook_scenarios():
    nr = ch.noisy_run()
    assert nr.max_v_est < 1.02 and nr.rms_p < 0.02
    mem = ch.memory_study()
    w_window = list(mem.weights.values())[2]
    assert w_window[19] == pytest.approx(1 / 20) and np.all(w_window[20:] < 1e-12)
    assert ch.rls_as_kalman() < 1e-10
    mid = ch.midrange_study()
    assert mid["uniform: LS mean"][0] / mid["uniform: midrange"][0] > 10
    diffs = ch.dp_batch_riccati()
    assert all(v < 1e-10 for k, v in diffs.items() if " vs " in k)
    Ns, rho0, rhoP, rho_inf = ch.horizon_stability()
    assert list(Ns[(rho0 >= 1)]) == [2, 3, 4, 5, 6] and np.all(rhoP < 1)
    assert len(ch.infinite_lqr_checks()) == 7
    rows, short, (u_lqr, V_lqr) = ch.terminal_cost_table()
    assert all(du < 1e-9 and abs(dV) < 1e-9 for _, du, dV, _, _, _ in rows) and short > 0.1
    assert all(np.allclose(u0, u_lqr, rtol=1e-9) and V == pytest.approx(V_lqr, rel=1e-9) for *_, u0, V in rows)
    u_lit, u_bell, u_dp = ch.literal_stage_problem()
    assert u_lit[0] == 0 and u_bell[0] == pytest.approx(u_dp[0])


def test_comparison_scenarios():
    wall = ch.comparison("wall")
    assert wall["clipped LQR"][2]["state"] > 1 and wall["MPC"][2]["state"] < 1e-9
    with pytest.raises(ValueError, match="kind: must be"):
        ch.comparison("walls")


def test_figures_build():
    c, run = ch.receding_run()
    figs = [ch.receding_horizon_figure(run), ch.noisy_figure(ch.noisy_run()), ch.memory_figure(ch.memory_study()),
            ch.horizon_stability_figure(*ch.horizon_stability()),
            ch.comparison_figure(ch.comparison("wall"), ch.comparison("rate"))]
    for fig in figs:
        for ax in fig.axes:
            assert ax.get_xlabel() and ax.get_title()


def test_exercises():
    assert len(ch.EXERCISES) == 4
    for ex in ch.EXERCISES:
        assert evaluate(ex.id, ex.solution()).correct, ex.id
        assert evaluate(ex.id, ...).status == "not attempted"
        for answer, fragment in ex.wrong:
            fb = evaluate(ex.id, answer)
            assert not fb.correct and fragment in fb.message, (ex.id, fb.message)
        assert not evaluate(ex.id, "text").correct


def _notebook_figures():
    """Every figure the notebook draws, built as its cells build them."""
    _, run = ch.receding_run()
    wall, rate = ch.comparison("wall"), ch.comparison("rate")
    return {"receding": ch.receding_horizon_figure(run), "noisy": ch.noisy_figure(ch.noisy_run()),
            "memory": ch.memory_figure(ch.memory_study()),
            "horizon": ch.horizon_stability_figure(*ch.horizon_stability()),
            "comparison": ch.comparison_figure(wall, rate),
            **{f"widget {W.name}": W.static() for W in ch.WIDGETS}}


def test_figures_are_readable_on_a_projector():
    """Every figure of the notebook: text >= 10 pt at display size, no legend over the data."""
    from projector import legends_over_data, text_too_small

    for name, fig in _notebook_figures().items():
        assert not text_too_small(fig), (name, text_too_small(fig))
        assert not legends_over_data(fig), (name, legends_over_data(fig))
