"""Chapter 9 presentation: the two widgets headlessly, the scenarios behind the notebook's claims."""

import ipywidgets
import numpy as np
import pytest

from helpers import kalman as km
from helpers import nonlinear_estimation as ne
from helpers.chapters import ch09_parameter_and_state_estimation as ch
from helpers.widgets import finite_readout


def _controls(w):
    return {c.description: c for c in w.children if isinstance(c, ipywidgets.ValueWidget)}


def test_comparison_widget_defaults_and_the_try_this_lesson():
    """Defaults (EKF, 20 deg): the EKF is outside the per-step 95 % interval at most steps; the UKF and PF
    (the other two settings of try_this) leave at most 3 of 40 outside."""
    w = ch.COMPARISON.widget()
    r = w.result
    assert isinstance(r.data, ch.ComparisonData)
    assert r.readout.startswith("range-bearing, bearing noise 20 deg, EKF: ")
    assert r.data.n_outside >= 25
    c = _controls(w)
    c["filter"].value = "PF"
    assert w.result.readout.startswith("range-bearing, bearing noise 20 deg, PF (3000 particles, systematic")
    assert w.result.data.n_outside <= 3 and np.mean(w.result.data.nees) < 8
    c["filter"].value = "UKF"
    assert w.result.data.n_outside <= 3
    c["bearing noise (deg)"].value = 1.0
    assert "bearing noise 1 deg, UKF" in w.result.readout
    assert finite_readout(w.result.readout)


def test_comparison_view_all_filters_and_measurements_give_finite_readouts():
    for meas in ne.MEASUREMENTS:
        for f in ch.FILTERS:
            r = ch.COMPARISON.render(measurement=meas, filter=f, n_particles=300, sigma_b_deg=5.0)
            assert finite_readout(r.readout), r.readout
            assert r.data.x.shape == (ch.TRACK_STEPS, 4)


def test_collapsed_particle_cloud_gives_a_huge_but_finite_nees():
    """1 deg bearing, 100 particles, a vague prior: the cloud collapses at the first steps; the NEES is
    capped (1e9) instead of garbage from a singular solve."""
    r = ch.COMPARISON.render(filter="PF", sigma_b_deg=1.0, n_particles=100)
    assert finite_readout(r.readout)
    assert np.all(np.isfinite(r.data.nees)) and r.data.nees.max() > 100
    P = np.zeros((1, 2, 2))
    assert ch.robust_nees(np.array([[1.0, 0.0]]), P)[0] == 1e9


def test_comparison_view_bad_arguments():
    with pytest.raises(ValueError, match="filter: must be one of"):
        ch.comparison_view(filter="KF")
    with pytest.raises(ValueError, match="n_particles: must be one of"):
        ch.comparison_view(n_particles=7)
    with pytest.raises(ValueError, match="measurement: must be one of"):
        ch.comparison_view(measurement="range")


def test_one_step_widget_defaults_and_the_try_this_lesson():
    """Step 44: exact posterior 42 % at x < 0; with 30 particles the resampled share swings over seeds
    (seeds 0-2: 60 %, 20 %, 47 %), with 10000 it is within 3 points of 42 %."""
    w = ch.ONE_STEP.widget()
    r = w.result
    assert isinstance(r.data, ch.OneStepData)
    assert r.readout.startswith("k=44, N=1000, systematic: ESS ")
    assert round(100 * r.data.exact_share_negative) == 42
    c = _controls(w)
    c["particles"].value = 30
    shares = []
    for seed in (0, 1, 2):
        c["seed"].value = seed
        shares.append(w.result.data.share_negative)
        assert w.result.data.ess < 12
    assert max(shares) - min(shares) > 0.3
    c["particles"].value = 10000
    assert abs(w.result.data.share_negative - r.data.exact_share_negative) < 0.03
    assert "k=44, N=10000" in w.result.readout


def test_one_step_view_bad_arguments_and_every_method():
    with pytest.raises(ValueError, match="step: must be in"):
        ch.one_step_view(step=0)
    with pytest.raises(ValueError, match="n_particles: must be one of"):
        ch.one_step_view(n_particles=12)
    for m in ne.RESAMPLING_METHODS:
        r = ch.ONE_STEP.render(method=m, n_particles=100)
        assert r.data.resampled.size == 100 and finite_readout(r.readout)


def test_widget_corners_give_no_exception_and_finite_readouts():
    """Every control at its ends and every option (the generic corner test does the same from the manifest)."""
    for W in ch.WIDGETS:
        for name, control in W.controls.items():
            for value in control.corners():
                if W is ch.ONE_STEP and name == "n_particles" and value == 100000:
                    continue                          # covered by the moves test of the benchmark; slow here
                r = W.render(**{name: value})
                assert finite_readout(r.readout), (W.name, name, value, r.readout)


def test_observer_study_kalman_gain_has_least_trace():
    s = ch.observer_study()
    assert np.all(s.trace >= s.trace_kf * (1 - 1e-9))
    assert s.trace[0] > 4 * s.trace_kf and s.trace[-1] > 100 * s.trace_kf


def test_resampling_study_table_is_ordered_and_unbiased():
    s = ch.resampling_study()
    tot = {m: s.exact[m].sum() for m in ne.RESAMPLING_METHODS}
    assert tot["systematic"] <= tot["stratified"] <= tot["multinomial"]
    assert tot["systematic"] <= tot["residual"] <= tot["multinomial"]
    assert max(s.mean_err.values()) < 4


def test_ml_study_and_the_surface_equal_the_kalman_likelihood():
    ys = ch.local_level_data(seed=3, N=60)
    surf = ch.local_level_surface(ys[:, 0], [0.05, 0.2], [0.8, 1.3])
    for i, r in enumerate((0.8, 1.3)):
        for j, q in enumerate((0.05, 0.2)):
            assert surf[i, j] == pytest.approx(ch.local_level_loglik(ys, q, r), rel=1e-10)
    s = ch.ml_study(n_trials=100)
    ratio = s.r_hat.var(ddof=1) / s.crb_r
    assert 0.7 < ratio < 1.5                     # 100 trials: relative SE of a variance ~ 0.14
    assert abs(s.r_hat.mean() - 1.0) < 4 * np.sqrt(s.crb_r / 100)


def test_joint_run_least_squares_biased_ml_and_filters_not():
    j = ch.joint_run()
    assert abs(j.ls[0] - 0.9) > 5 * j.ls_se[0]
    assert np.all(np.abs(j.ml.theta - [0.9, 0.5]) < 0.03)
    for res in (j.ekf, j.ukf):
        sd = np.sqrt(np.diag(res.P[-1]))[1:]
        assert np.all(np.abs(res.x[-1, 1:] - [0.9, 0.5]) < 4 * sd)


def test_joint_band_one_run_leaves_it_often_but_across_runs_it_holds_the_truth_95_percent():
    """The 9.6.3 text: in one run the truth is outside b's 2 sd band at most steps after k = 100 (the error is
    correlated in time), while over 20 seeded runs the band holds the truth in 95-100 % of them."""
    share = ch.band_share(ch.joint_run().ekf)
    assert share[1] < 0.5 < share[0]
    cover = ch.joint_coverage(n_runs=20, steps=(100, 300, 600))
    assert cover.shape == (3, 2) and np.all(cover >= 0.9)


def test_one_update_iekf_fixes_the_precise_case_and_ukf_the_wide_one():
    u1, u20 = ch.one_update(1.0), ch.one_update(20.0)
    nees = lambda u, name: ch.position_nees(*u.gaussians[name], u.x_true)  # noqa: E731
    assert nees(u1, "EKF") > 5.99 > nees(u1, "IEKF")
    assert nees(u20, "EKF") > 5.99 > nees(u20, "UKF")
    assert np.linalg.norm(u20.gaussians["UKF"][0] - u20.exact_mean) < np.linalg.norm(u20.gaussians["EKF"][0]
                                                                                    - u20.exact_mean)


def test_rls_as_kalman_scales_by_sigma2():
    th_rls, P_rls, th_kf, P_kf = ch.rls_as_kalman()
    assert np.allclose(th_rls, th_kf, atol=1e-10) and np.allclose(P_kf, 0.3 * P_rls, atol=1e-12)


def test_figures_build_and_are_readable_on_a_projector():
    """The notebook's figures (some on smaller studies) and the widgets' default views: labelled axes, text
    >= 10 pt at display size, no legend over the data."""
    from projector import projector_problems

    figs = {"bayes grid": ch.bayes_grid_figure(ch.bayes_grid_run()), "observer": ch.observer_figure(ch.observer_study()),
            "one update": ch.one_update_figure(ch.one_update(20.0, n_samples=20000)),
            "resampling": ch.resampling_figure(ch.resampling_study(n_draws=200)),
            "degeneracy": ch.degeneracy_figure(ch.degeneracy_study(200)), "smoother": ch.smoother_figure(ch.smoother_run()),
            "growth": ch.growth_figure(ch.growth_run()), **{f"widget {W.name}": W.static() for W in ch.WIDGETS}}
    for f in figs.values():
        assert f.axes and all(ax.get_ylabel() for ax in f.axes)
    problems = projector_problems(figs)
    assert not problems, problems


def test_first_step_ess_backs_the_handful_of_particles():
    """The claim of 9.3.2: at 1 deg a handful of the 3000 particles carries the weight after the first update."""
    e1, e20 = ch.first_step_ess(1.0), ch.first_step_ess(20.0)
    assert np.median(e1) < 15 < np.median(e20) < 3000 * 0.1 and e1.min() >= 1.0


def test_band_constant_is_chi2_4():
    lo, hi = km.chi2_band(4, 1)
    assert ch.NEES_BAND_1 == (lo, hi) and round(lo, 3) == 0.484 and round(hi, 2) == 11.14
