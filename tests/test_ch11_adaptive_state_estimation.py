"""Tests of the chapter-11 presentation module: views, widgets headlessly, scenario studies, figures."""

from __future__ import annotations

import ipywidgets
import numpy as np
import pytest
from matplotlib.figure import Figure

from helpers import kalman as km
from helpers.chapters import ch11_adaptive_state_estimation as ch


def _controls(w):
    return {c.description: c for c in w.children if isinstance(c, ipywidgets.ValueWidget)}


def test_manoeuvre_widget_moves_recompute_and_the_default_shows_the_lesson():
    w = ch.MANOEUVRE.widget()
    assert w.result.readout.startswith("IMM, turn 3 deg/s: RMSE ")
    imm = w.result.data.metrics
    _controls(w)["filter"].value = "KF (q straight)"
    kf = w.result.data.metrics
    assert w.result.readout.startswith("KF (q straight), turn 3 deg/s")
    assert kf.peak_turn > 50 and imm.peak_turn < 20                     # "~100 m" vs small
    _controls(w)["filter"].value = "KF (q turn)"
    assert w.result.data.metrics.rmse_straight > imm.rmse_straight      # noisy on the straight legs
    d = ch.MANOEUVRE.render().data
    k0, k1 = d.turn
    assert d.signal[k0 + 5:k1].mean() > 0.7 and d.signal[20:k0].mean() < 0.35   # P(turn) rises only in the turn
    above = np.flatnonzero(d.signal[10:] > 0.5) + 10           # "above 0.5 only from 4 s into the turn to ~20 s after"
    assert above.min() >= k0 and above.max() <= k1 + 25


def test_qr_widget_readout_and_the_lesson_of_try_this():
    w = ch.QR_ESTIMATION.widget()
    assert w.result.readout.startswith("Mehra (all data up to t")
    res = {m: ch.QR_ESTIMATION.render(method=m).data for m in ch.METHODS}
    assert abs(res["Mehra"].q_hat[-1] / ch.Q_TRUE - 1) < 0.3 and abs(res["Mehra"].r_hat[-1] / ch.R_TRUE - 1) < 0.2
    assert res["covariance matching"].q_hat[-1] > 100 * ch.Q_TRUE       # "far too high"
    sh = res["Sage-Husa"]
    assert sh.q_hat[-1] < ch.Q_TRUE / 10 and sh.r_hat[-1] > 10 * ch.R_TRUE   # "drifts off"
    for m in ch.METHODS:                                                  # "R (Q known): all three find r"
        d = ch.QR_ESTIMATION.render(method=m, estimate="R (Q known)").data
        assert abs(d.r_hat[-1] / ch.R_TRUE - 1) < 0.15, m
    _controls(w)["method"].value = "Sage-Husa"
    assert "lam = 0.9950" in w.result.readout


@pytest.mark.parametrize("widget", ch.WIDGETS, ids=lambda w: w.name)
def test_widget_moves_give_finite_readouts_and_figures(widget):
    for move in widget.moves:
        r = widget.render(**move)
        assert isinstance(r.figure, Figure) and not r.refused
        assert "nan" not in r.readout.lower() and "inf" not in r.readout.lower()


def test_symptom_table_shows_necessary_not_sufficient():
    rows = ch.symptom_rows()
    by = {r.label: r for r in rows}
    good, matched = by["correct"], by["Q 10x too large, R to match NIS"]
    assert good.nis_band[0] <= good.nis <= good.nis_band[1] and good.white.verdict == "white"
    assert matched.nis_band[0] <= matched.nis <= matched.nis_band[1]     # NIS test passed ...
    assert matched.white.verdict == "not white"                          # ... whiteness is not
    assert matched.nees < matched.nees_band[0]                           # underconfident
    assert ch.expected_nis(10 * ch.Q_TRUE, matched.r) == pytest.approx(1.0, abs=1e-9)
    assert by["Q 100x too small"].nis > 3 and by["R 10x too small"].nis > 3
    assert "Q 100x too small" in ch.symptoms_text(rows)


def test_expected_nis_is_one_for_the_correct_filter():
    assert ch.expected_nis(ch.Q_TRUE, ch.R_TRUE) == pytest.approx(1.0, rel=1e-10)


def test_benchmark_ranks_the_filters_as_the_text_says():
    bm = ch.benchmark(n_runs=20, seed=3)
    m = bm.metrics
    assert m["IMM"].rmse < min(m["KF (q straight)"].rmse, m["KF (q turn)"].rmse, m["adaptive Q"].rmse)
    assert m["KF (q straight)"].peak_turn > 5 * m["IMM"].peak_turn
    assert m["KF (q turn)"].rmse_straight > m["IMM"].rmse_straight > m["KF (q straight)"].rmse_straight
    assert "steps in band" in ch.benchmark_text(bm)


def test_single_kf_batch_path_equals_kalman_filter():
    sc = ch.turn_scenario(3.0, 2, seed=4)
    batch = ch.run_filter("KF (q turn)", sc)
    m = ch._cv2(ch.Q_TURN)
    for b in range(2):
        kf = km.kalman_filter(sc.ys[b], sc.truth[0], ch.P0_TRACK, m["A"], m["C"], m["Q"], m["R"], G=m["G"])
        np.testing.assert_allclose(batch.x[b], kf.x, rtol=1e-12, atol=1e-9)


def test_band_rule_study_and_pd_demo():
    band = ch.band_rule_study(seed=0)
    assert band.nis_fixed > 3 * band.nis_band[1] and band.nis_band[0] <= band.nis_adapted <= band.nis_band[1]
    demo = ch.sage_husa_pd_demo(N=1000, n_runs=2)
    assert demo.raw_first_R_negative == 0 and demo.raw_first_P_indefinite >= 0
    assert demo.safe_min_eig > 0 and demo.safe_max_asym < 1e-14


def test_run_filter_refuses_unknown_names():
    with pytest.raises(ValueError, match="name: must be one of"):
        ch.run_filter("UKF", ch.turn_scenario())
    with pytest.raises(ValueError, match="method: must be one of"):
        ch.qr_estimates(method="ALS")
    with pytest.raises(ValueError, match="filter: must be one of"):
        ch.manoeuvre_view(filter="UKF")


def test_static_figures_build_and_are_readable_on_a_projector():
    """Static figures and the widgets' default views: labelled axes, text >= 10 pt at display size, no legend
    over the data."""
    from projector import projector_problems

    sc = ch.turn_scenario()
    figs = {"symptom": ch.manoeuvre_symptom_figure(sc), "mode probability": ch.mode_probability_figure(sc),
            "NIS rules": ch.nis_rules_figure(sc, ch.band_rule_study()), "Labbe": ch.labbe_figure(ch.labbe_imm_run())}
    for fig in figs.values():
        assert isinstance(fig, Figure) and all(ax.get_xlabel() and ax.get_ylabel() for ax in fig.axes[:2])
    problems = projector_problems({**figs, **{f"widget {W.name}": W.static() for W in ch.WIDGETS}})
    assert not problems, problems
