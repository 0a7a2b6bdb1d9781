"""Chapter 7's presentation: the forgetting, projection and MRAS widgets, headlessly."""

import ipywidgets
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from helpers.chapters import ch07_adaptive_control as ch
from helpers.widgets import ViewResult


def _controls(w):
    return {c.description: c for c in w.children if isinstance(c, ipywidgets.ValueWidget)}


def test_mras_widget():
    plt.close("all")
    w = ch.MRAS.widget()
    c = _controls(w)
    assert set(c) == {"adaptation gain", "command amplitude"}
    assert all(ctrl.continuous_update is False for ctrl in c.values())
    assert isinstance(w.result, ViewResult)
    assert w.result.readout.startswith("gamma=1 amplitude=1: final parameter error 1.06")
    c["adaptation gain"].value = 100.0
    assert "RAN AWAY" in w.result.readout and "final parameter error inf" in w.result.readout
    c["adaptation gain"].value = 20.0
    assert w.result.data.final_error < 1e-3
    c["command amplitude"].value = 2.0
    assert w.result.data.final_error > 10
    assert "\n" not in w.result.readout
    assert plt.get_fignums() == []


def test_mras_try_this_is_true_at_its_settings():
    """Every number of the try_this line is what the view computes."""
    t = ch.MRAS.try_this
    assert f"{ch.mras_view().data.final_error:.3g}" == "1.06" and "still 1.06" in t
    assert f"{ch.mras_view(20.0).data.final_error:.2g}" == "1.3e-05" and "1.3e-05" in t
    assert "RAN AWAY" in ch.mras_view(100.0).readout and "at 100 they run away" in t
    e2, e80 = ch.mras_view(20.0, 2.0).data.final_error, ch.mras_view(80.0, 1.0).data.final_error
    assert f"{e2:.0f}" == "93" == f"{e80:.0f}" and "the error is 93, as for gain 80" in t


def test_forgetting_widget_defaults_and_slider():
    w = ch.FORGETTING.widget()
    c = _controls(w)
    assert set(c) == {"lambda", "noise sigma"}
    assert (c["lambda"].min, c["lambda"].max, c["lambda"].value) == (0.8, 1.0, 1.0)
    assert c["noise sigma"].value == 0.5
    assert all(ctrl.continuous_update is False for ctrl in c.values())
    assert isinstance(w.result, ViewResult) and isinstance(w.result.figure, Figure)
    assert w.result.readout.startswith("lambda=1.000 sigma=0.5: RMS tracking error 0.575, final parameter error ")
    assert "memory ~1/(1-lambda) = inf" in w.result.readout
    c["lambda"].value = 0.9
    r = w.result
    assert r.readout.startswith("lambda=0.900") and "memory ~1/(1-lambda) = 10 samples" in r.readout
    assert "\n" not in r.readout
    # plain LS cannot follow the step in theta_2: its final error is larger than with forgetting
    assert ch.forgetting_view(1.0).data.final_error > r.data.final_error
    axes = r.figure.axes
    assert len(axes) == 3 and axes[1].get_yscale() == "log"
    assert "innovation" in axes[2].get_ylabel() and "sample" in axes[2].get_xlabel()


def _rms_on_the_slider(sigma):
    ctrl = ch.FORGETTING.controls["lam"]
    lams = np.round(np.arange(ctrl.low, ctrl.high + 1e-9, ctrl.step), 3)
    return lams, np.array([ch.forgetting_view(lam, sigma).data.rms_error for lam in lams])


def test_forgetting_try_this_interior_optimum_at_the_default_noise():
    """The lesson of the widget: at the default sigma the RMS tracking error has its minimum strictly
    inside the slider's range of lambda (below both ends, which the try_this quotes), and with less
    noise the best lambda moves down, to the slider's end at sigma = 0.1."""
    t = ch.FORGETTING.try_this
    sigma = ch.forgetting_view.__defaults__[1]
    lams, rms = _rms_on_the_slider(sigma)
    best = int(np.argmin(rms))
    assert 0 < best < lams.size - 1 and rms[best] < 0.85 * min(rms[0], rms[-1])
    assert f"RMS tracking error {rms[-1]:.3f})" in t and f"noisy ({rms[0]:.3f})" in t
    best_at = {s: float(lams[np.argmin(rms if s == sigma else _rms_on_the_slider(s)[1])]) for s in (0.1, 0.3, sigma, 1.0)}
    assert best_at[0.1] == lams[0] < best_at[0.3] < best_at[sigma] < best_at[1.0] < 1.0
    assert "noise sigma to 0.1: the best lambda moves down to the slider's end, 0.8" in t and lams[0] == 0.8


def test_projection_try_this_is_true():
    t = ch.PROJECTION.try_this
    f = {g: ch.projection_view(g).data.final for g in (1.0, 0.2, 1.9)}
    proj = lambda d: next(v for k, v in d.items() if k.startswith("projection"))  # noqa: E731
    assert f"{proj(f[0.2]):.2g} against {proj(f[1.0]):.2g}" in t
    assert f"ends at {proj(f[1.9]):.2g}" in t


def test_projection_widget_defaults_and_slider():
    w = ch.PROJECTION.widget()
    c = _controls(w)
    assert set(c) == {"gamma", "alpha"}
    assert 0 < c["gamma"].min and c["gamma"].max < 2
    c["gamma"].value = 0.5
    c["alpha"].value = 1.0
    r = w.result
    assert r.readout.startswith("gamma=0.50 alpha=1: final parameter error projection ")
    assert set(r.data.final) == set(r.data.errors) and len(r.data.final) == 4
    assert all(np.isfinite(v) for v in r.data.final.values())
    assert "parameter error" in r.figure.axes[0].get_ylabel()


def test_views_are_pure_and_use_no_pyplot():
    plt.close("all")
    a, b = ch.forgetting_view(0.9), ch.forgetting_view(0.9)
    assert a.readout == b.readout
    assert ch.projection_view(1.0, 0.1).readout == ch.projection_view(1.0, 0.1).readout
    assert plt.get_fignums() == []


def test_str_regressors_are_ill_conditioned_in_closed_loop():
    """Issue 23: eig(Phi^T Phi) over k = 250..399 spans 0.59 to 254 although the square wave is PE of
    order 25; the error left at k = 399 lies along the weakest eigenvector."""
    from helpers import adaptive as ad
    from helpers import identification as idf

    st = ad.str_indirect()
    sr = ch.str_regressors(st, 250, 400)
    np.testing.assert_allclose(sr.eig[[0, -1]], [0.586, 254.2], rtol=2e-3)
    assert idf.pe_order(st.uc, 40) == 25
    assert abs(sr.error_components[0]) > 0.95 * np.linalg.norm(sr.error_components)
    assert sr.corr[0, 1] > 0.98


def test_fir_figure_draws_the_zoh_pulse_response():
    """The continuous transient of Fig. 7.6 passes through the samples and starts at zero (no jump)."""
    ex = ch.fir_experiment()
    t = np.arange(13) * ex.h
    imp = np.r_[0.0, ex.b_true]
    np.testing.assert_allclose(ch.fir_pulse_response(ex.a, ex.h, t), imp, atol=1e-12)
    eps = 1e-9
    assert ch.fir_pulse_response(ex.a, ex.h, eps) < 1e-8
    assert abs(ch.fir_pulse_response(ex.a, ex.h, ex.h + eps) - ch.fir_pulse_response(ex.a, ex.h, ex.h - eps)) < 1e-8
    v = ch.fir_output_noise(ex)
    assert abs(np.corrcoef(v[1:], v[:-1])[0, 1] - ex.a) < 0.05        # coloured: filtered equation error


def test_figures_are_readable_on_a_projector():
    """The change-detection figure and the widgets' default views: text >= 10 pt at display size, no legend
    over the data."""
    from projector import projector_problems

    figs = {"jump": ch.jump_figure(ch.jump_scenario(seed=5, N=600, window=10, alpha=1e-4)),
            **{f"widget {W.name}": W.static() for W in ch.WIDGETS}}
    problems = projector_problems(figs)
    assert not problems, problems
