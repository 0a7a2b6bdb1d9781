"""Chapter 10's presentation: the Q/R and alpha/beta/kappa widgets, headlessly, and the tracking scenario."""

import ipywidgets
import numpy as np

from helpers import kalman as km
from helpers import unscented as ut
from helpers.chapters import ch10_state_estimation as ch


def test_nees_band_false_alarm_rate():
    """A correctly tuned filter must fall outside the 95% band of its time-averaged NEES about
    5% of the time.  The errors are correlated in time, so the chi-square band of N independent
    values (``chi2_band``) is too narrow: it flags about a third of the runs.  Binomial
    tolerances over 300 seeded runs: 5% +- 3 sd = [1.2%, 8.8%]; chi2_band above 20%.
    """
    runs = [ch.tracking_run(0.01, 1.0, 0.01, 1.0, seed) for seed in range(300)]
    ne = np.array([r.nees[10:].mean() for r in runs])
    lo, hi = runs[0].nees_band
    naive = km.chi2_band(2, ch.QR_STEPS - 10)
    rate = np.mean((ne < lo) | (ne > hi))
    naive_rate = np.mean((ne < naive[0]) | (ne > naive[1]))
    assert 0.012 <= rate <= 0.088, rate
    assert naive_rate > 0.2, naive_rate
    assert abs(ne.mean() - 2.0) < 3 * ne.std() / np.sqrt(len(ne))     # the mean NEES is n


# ----------------------------------------------------------------------------------------
# Q/R widget
# ----------------------------------------------------------------------------------------


def _controls(w):
    return {c.description: c for c in w.children if isinstance(c, ipywidgets.ValueWidget)}


def test_qr_widget_defaults_consistent_and_log_sliders():
    w = ch.QR.widget()
    c = _controls(w)
    assert set(c) == {"filter q/r", "filter r", "true q", "true r", "seed"}
    assert all(isinstance(c[k], ipywidgets.FloatLogSlider) for k in ("filter q/r", "filter r", "true q", "true r"))
    assert all(ctrl.continuous_update is False for ctrl in c.values())
    r = w.result
    assert r.readout.startswith("filter q/r=0.01 r=1 (q=0.01), true q=0.01 r=1: K=[0.36, 0.08]; RMSE position")
    assert r.readout.endswith("-> consistent") and "\n" not in r.readout
    titles = [ax.get_title() for ax in r.figure.axes]
    assert any("innovation" in t for t in titles) and any("q/r only" in t for t in titles)


def test_qr_try_this_holds_at_the_defaults():
    """The widget's try_this: at the true q/r, the scale changes NEES/NIS by exactly 1/r and nothing else;
    a wrong q/r raises the RMSE."""
    base, up, down = ch.QR.render(), ch.QR.render(r_filter=10.0), ch.QR.render(r_filter=0.1)
    for other, verdict, factor in ((up, "underconfident", 10.0), (down, "overconfident", 0.1)):
        np.testing.assert_allclose(other.data.gain, base.data.gain, rtol=1e-9)
        np.testing.assert_allclose(other.data.kf.x, base.data.kf.x, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(other.data.rmse, base.data.rmse, rtol=1e-9)
        np.testing.assert_allclose(other.data.nees * factor, base.data.nees, rtol=1e-8)
        np.testing.assert_allclose(other.data.nis * factor, base.data.nis, rtol=1e-8)
        assert other.data.verdict == verdict
    assert base.data.verdict == "consistent"
    for ratio in (1e-3, 0.1):
        assert ch.QR.render(q_over_r=ratio).data.rmse[0] > 1.1 * base.data.rmse[0]


def test_qr_expected_rmse_is_smallest_at_the_true_ratio():
    for q, r in ((0.01, 1.0), (1.0, 0.01)):
        ratios, rmse = ch.expected_rmse_curve(q, r)
        k = int(np.argmin(rmse))
        assert np.isclose(ratios[k], q / r)


def test_qr_widget_mistuning_is_visible():
    w = ch.QR.widget()
    c = _controls(w)
    c["true q"].value = 1.0             # the target manoeuvres, the filter assumes q = 0.01
    assert w.result.readout.endswith("-> overconfident")
    c["true q"].value = 0.01
    c["filter q/r"].value = 1.0         # the filter follows the noisy measurements
    assert w.result.readout.endswith("-> underconfident")
    bad_rmse = w.result.data.rmse[0]
    c["filter q/r"].value = 0.01
    assert w.result.data.rmse[0] < bad_rmse


# ----------------------------------------------------------------------------------------
# alpha / beta / kappa widget
# ----------------------------------------------------------------------------------------


def test_ut_widget_defaults_and_domains():
    w = ch.UT.widget()
    c = _controls(w)
    assert set(c) == {"alpha", "beta", "kappa"}
    assert isinstance(c["alpha"], ipywidgets.FloatLogSlider)
    assert (c["alpha"].min, c["alpha"].max) == (-3, 0)
    assert all(ctrl.continuous_update is False for ctrl in c.values())
    r = w.result
    assert r.readout.startswith("alpha=1 beta=2 kappa=0: lambda=0, w0m=0, w0c=2;") and "\n" not in r.readout
    assert r.data.X.shape == (2, 5)


def test_ut_widget_collapse_near_minus_L_and_invalid_region():
    w = ch.UT.widget()
    c = _controls(w)
    c["alpha"].value = 1e-3
    d = w.result.data
    assert np.isclose(d.lam, -2 + 2e-6) and d.Wm[0] < -9e5
    spread = np.max(np.abs(d.X - d.X[:, :1]) / np.sqrt(np.diag(ut.UT_P))[:, None])
    assert spread < 2e-3                         # the sigma points collapse onto the mean
    c["alpha"].value = 1.0
    c["kappa"].value = -2.5
    r = w.result
    assert r is not None and r.readout.startswith("refused: kappa:") and "L + lambda" in r.readout
    assert r.data is None




def test_ut_negative_weight_gives_a_flagged_indefinite_covariance():
    """-L < kappa < 0 with beta = 0: w0 = -19 and the UT covariance has a negative eigenvalue; the readout
    flags it and no UT ellipse is drawn (it is not silently clamped)."""
    r = ch.UT.render(alpha=1.0, beta=0.0, kappa=-1.9)
    assert np.isclose(r.data.Wm[0], -19.0) and r.data.indefinite
    assert np.isclose(r.data.cov_eigs[0], -6.6e-4, rtol=0.05)
    assert "INDEFINITE" in r.readout
    labels = [line.get_label() for ax in r.figure.axes for line in ax.lines]
    assert "UT 2-sigma" not in labels
    ok = ch.UT.render(alpha=1.0, beta=2.0, kappa=-1.9)
    assert not ok.data.indefinite and "INDEFINITE" not in ok.readout
    assert "UT 2-sigma" in [line.get_label() for ax in ok.figure.axes for line in ax.lines]
    import pytest
    with pytest.raises(ValueError, match="cov: indefinite"):
        ch.ellipse([0, 0], [[1.0, 0.0], [0.0, -1e-3]])


def test_ut_try_this_holds_at_the_defaults():
    base, k1 = ch.UT.render().data, ch.UT.render(kappa=1.0).data
    err = lambda d: float(np.linalg.norm(d.ut.mean - d.exact_mean))
    assert np.isclose(err(base), 1.9e-4, rtol=0.05) and np.isclose(err(k1), 2.6e-6, rtol=0.05)
    assert ch.UT.render(alpha=1e-3).data.Wm[0] < -9e5
    assert ch.UT.render(kappa=-2.0).readout.startswith("refused:")


def test_figures_are_readable_on_a_projector():
    """The notebook's figures (the WLS cloud on fewer trials) and the widgets' default views: text >= 10 pt at
    display size, no legend over the data."""
    from projector import projector_problems

    t = np.arange(8.0)
    H, R = np.column_stack([np.ones(8), t]), np.diag(np.where(t % 2 == 0, 0.5, 2.0) ** 2)   # cell 3 of notebook 10
    errors, P_pred = km.wls_monte_carlo(H, R, np.array([2.0, 0.8]), 3000, np.random.default_rng(1))
    figs = {"wls": ch.wls_error_figure(errors, P_pred), "input": ch.input_figure(ch.input_scenario(seed=2)),
            "pendulum": ch.pendulum_figure(ch.pendulum_study(seed=31, q=0.5, r=0.01, n_steps=400)),
            **{f"widget {W.name}": W.static() for W in ch.WIDGETS}}
    problems = projector_problems(figs)
    assert not problems, problems
