"""Chapter 12's presentation: the figures and the membership-function widget, headlessly."""

import warnings

import ipywidgets
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from helpers import fuzzy_control as fz
from helpers.chapters import ch12_fuzzy_control as ch
from helpers.widgets import ViewResult


# ---------------------------------------------------------------- figures

def test_figures_are_labelled_and_pyplot_free():
    plt.close("all")
    figs = [ch.mf_gallery_figure(), ch.vibration_mf_figure()]
    t, x = fz.measured_torque()
    f, P1 = fz.amplitude_spectrum(x)
    figs.append(ch.signal_figure(t, x, f, P1, fz.dominant_oscillation(x)))
    figs.append(ch.surface_figure({"a": fz.scratch_surface(5, 5)}))
    for fig in figs:
        assert isinstance(fig, Figure)
        for ax in fig.axes:
            if ax.get_label() != "<colorbar>":
                assert ax.get_xlabel() and ax.get_title() or ax.get_ylabel()
    assert plt.get_fignums() == []


# ---------------------------------------------------------------- widget

def _controls(w):
    return {c.description: c for c in w.children if isinstance(c, ipywidgets.ValueWidget)}


def test_widget_defaults_and_redraw(capsys):
    w = ch.VIBRATION.widget()
    c = _controls(w)
    assert all(getattr(ctrl, "continuous_update", False) is False for ctrl in c.values())
    assert c["defuzz method"].options == ("centroid", "bisector", "mom", "som", "lom")
    res = w.result
    assert isinstance(res, ViewResult)
    assert res.readout.startswith("f=0.200 Hz, amp=5.00, centroid: likelihood = 0.721")
    c["defuzz method"].value = "mom"
    assert w.result.readout.startswith("f=0.200 Hz, amp=5.00, mom: likelihood = 0.784")
    c["frequency (Hz)"].value = 0.12
    assert "[0.30 0.70 0.00]" in w.result.readout
    c["freq fine_b"].value = 0.3           # b > c = 0.25: refused with a message
    assert w.result.readout.startswith("refused: torque_frequency fine: params: trapmf needs a <= b <= c <= d")
    c["freq fine_b"].value = 0.15
    assert w.result.readout.startswith("f=0.120 Hz")


def test_view_pure_and_warning_free():
    plt.close("all")
    a, b = ch.vibration_view(), ch.vibration_view()
    assert a.readout == b.readout
    assert plt.get_fignums() == []
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ch.vibration_view(frequency=0.35, amplitude=9.0)


# ---------------------------------------------------------------- the issue-23 lessons

def test_vibration_widget_shows_firing_strengths_and_clipped_sets():
    """The widget's try_this: at (0.2 Hz, 5) rules 1 and 7 fire at 0.99; at 0.12 Hz rule 1 drops to 0.70
    (its set clipped there), rule 5 fires at 0.30 and the likelihood is 0.697. The clipped sets' max is the aggregate."""
    import numpy as np
    d = ch.VIBRATION.render().data
    assert d.strengths.shape == (7,) and d.sets.shape == (7, d.y.size)
    assert np.allclose(d.strengths[[0, 6]], 0.99, atol=0.005) and np.all(d.strengths[1:6] < 1e-3)
    np.testing.assert_allclose(d.sets.max(axis=0), d.aggregate, atol=1e-12)
    r = ch.VIBRATION.render(frequency=0.12)
    s = r.data.strengths
    assert np.isclose(s[0], 0.70, atol=1e-9) and np.isclose(s[4], 0.30, atol=1e-9)
    assert np.isclose(r.data.sets[0].max(), 0.70, atol=1e-9)
    assert "likelihood = 0.697" in r.readout
    titles = [ax.get_title() for ax in r.figure.axes]
    assert "rule firing strengths" in titles and any(t.startswith("clipped rule outputs") for t in titles)
    labels = [t.get_text() for t in r.figure.axes[2].texts]
    assert "r7: amp fine -> likely" in labels and "0.70" in labels
    plt.close("all")


def test_fuzzy_pd_cut_clipping_caps_u_and_the_gain_dips():
    """Along de = 0 the clipped scaled input caps u at 0.5 Ku = 0.6 V; inside |Ke e| < 1 the local gain equals the
    linear Kp at the origin and dips well below it (it does not flatten); the linear PD's loop has zeta = 0.54."""
    import numpy as np
    pd = fz.fuzzy_pd_fis()
    Kp, Kd = fz.fuzzy_pd_linearization(pd, 2.0, 0.5, 1.2)
    e, u, gain = ch.pd_cut(pd, 2.0, 1.2)
    assert np.isclose(np.max(np.abs(u)), 0.6, atol=1e-9)
    assert np.isclose(gain[e.size // 2], Kp, rtol=0.03)
    inside = np.abs(e) < 0.45
    assert gain[inside].min() < 0.6 * Kp
    assert np.all(np.abs(gain[np.abs(e) > 0.51]) < 1e-9)
    assert np.isclose((1 + Kd) / (2 * np.sqrt(Kp)), 0.54, atol=0.005)
    lin = lambda err, de: Kp * err + Kd * de          # noqa: E731
    over = {name: fz.step_metrics(*fz.simulate_loop(lin, u_max=u_max)[:2])["overshoot_pct"]
            for name, u_max in (("free", 1e9), ("1", 1.0), ("0.6", 0.6))}
    fuzzy = fz.step_metrics(*fz.simulate_loop(fz.fuzzy_pd_controller(pd, 2.0, 0.5, 1.2))[:2])["overshoot_pct"]
    assert over["free"] > over["1"] > over["0.6"] > fuzzy       # 13.4 > 12.2 > 9.5 > 6.2 %
    fig = ch.pd_surface_figure(pd, Kp, 2.0, 1.2, n_grid=21)
    assert len(fig.axes) == 4                     # three panels and a colour bar
    plt.close("all")


# ---------------------------------------------------------------- numbers behind the text (issue 23)

import numpy as np
import pytest

from helpers import fuzzy_inference as fi
from helpers import fuzzy_sets as fs


def test_pd_split_runs_order_the_damping():
    pd = fz.fuzzy_pd_fis()
    kp, kd = fz.fuzzy_pd_linearization(pd, 2.0, 0.5, 1.2)
    runs = ch.pd_split_runs(pd, 2.0, 1.2, kp, kd)
    clipped, fuzzy_e = (fz.step_metrics(t, y)["overshoot_pct"] for t, y, _ in runs.values())
    assert list(runs)[0] == "linear PD, P term clipped at 0.6 V"
    assert clipped == pytest.approx(7.6, abs=0.05) and fuzzy_e == pytest.approx(4.9, abs=0.05)
    # the tabulated error channel against the FIS evaluated at every step
    exact = fz.simulate_loop(lambda e, de: 1.2 * pd.evalfis([float(np.clip(2.0 * e, -1, 1)), 0.0]) + kd * de, T=3.0)
    t, y, _ = fz.simulate_loop(lambda e, de: float(np.interp(np.clip(2.0 * e, -1, 1), *_table(pd)) + kd * de), T=3.0)
    assert np.max(np.abs(y - exact[1])) < 1e-6


def _table(pd):
    z = np.linspace(-1, 1, 2001)
    return z, 1.2 * pd.evalfis(np.column_stack([z, np.zeros_like(z)]))


def test_time_below_and_output_bounds():
    t = np.arange(5.0)
    assert ch.time_below(t, [0.0, 0.6, 0.6, 0.5, 0.6], 0.6) == 3.0
    assert np.isnan(ch.time_below(t, [0.0, 0.1, 0.2, 0.3, 0.4], 0.6))
    b = ch.pd_output_bounds(fz.fuzzy_pd_fis(), 1.2)
    assert b["opposite"] == pytest.approx(0.6) and b["all"] == pytest.approx(b["corner"]) == pytest.approx(1.008)


def test_centroid_sum_equals_trapezoid_when_zero_at_both_ends():
    y = np.linspace(0, 1, 101)
    a, b = ch.centroid_sum_and_trapezoid(y, np.minimum(fs.trimf(y, [0.1, 0.4, 0.9]), 0.7))
    assert a == pytest.approx(b, abs=1e-14)
    a, b = ch.centroid_sum_and_trapezoid(y, fs.gbellmf(y, [0.3, 5, 1.0]))      # nonzero at y = 1
    assert abs(a - b) > 1e-3
    with pytest.raises(ValueError):
        ch.centroid_sum_and_trapezoid(y[:2], y[:2])


def test_seed_spread_and_noise_free_table():
    spread = ch.scratch_seed_spread(8)
    assert set(spread) == {"slip (as printed)", "slip fixed"}
    assert spread["slip fixed"].mean() > spread["slip (as printed)"].mean() + 0.04
    nf = ch.scratch_noise_free()[ch.THIRD_CASE]
    assert [round(nf[k], 3) for k in (("mom", "slip"), ("centroid", "slip"), ("mom", "slip fixed"),
                                      ("centroid", "slip fixed"))] == [0.22, 0.31, 0.295, 0.372]


@pytest.mark.parametrize("rule7, slip", [(False, True), (True, True), (True, False)])
def test_program_fis_is_the_program(rule7, slip):
    """The FIS of rules 1-6 (+ the slip as a rule, + rule 7) has the from-scratch program's surface."""
    gaps = ch.program_fis_gap(11, rule7=rule7, slip=slip)
    assert max(gaps.values()) < 1e-12, gaps
    with pytest.raises(ValueError, match="unknown"):
        ch.program_fis_gap(3, fix=True)


@pytest.mark.slow
def test_program_fis_gensurf_is_fig_12_9():
    """On the notebook's 51-point grid, gensurf of the program's FIS is scratch_surface (both methods)."""
    for m in ("centroid", "mom"):
        Z_prog = fz.scratch_surface(51, 51, method=m)[2]
        assert np.max(np.abs(fi.gensurf(ch.program_fis(defuzz_method=m), 51)[2] - Z_prog)) < 1e-12


def test_surface_gap_causes():
    gaps = ch.surface_gap_causes(51)
    assert list(gaps.values()) == pytest.approx([0.1234, 0.0744, 0.0], abs=5e-4)


def test_surface_complement_and_pd_figures_on_a_projector():
    from projector import projector_problems

    surfaces = {"Fig. 12.9: from-scratch program, centroid": fi.gensurf(ch.program_fis(), 5),
                "Fig. 12.9: from-scratch program, mom (as printed)": fi.gensurf(ch.program_fis(defuzz_method="mom"), 5),
                "Fig. 12.10: gensurf(vd_fis), 7 rules": fi.gensurf(fz.vibration_fis(), 5)}
    pd = fz.fuzzy_pd_fis()
    kp, kd = fz.fuzzy_pd_linearization(pd, 2.0, 0.5, 1.2)
    runs = {"linear PD": fz.simulate_loop(lambda e, de: kp * e + kd * de, T=2.0),
            "linear PD, |u| <= 0.6": fz.simulate_loop(lambda e, de: kp * e + kd * de, u_max=0.6, T=2.0)}
    figs = {"surfaces": ch.surface_figure(surfaces, point=(0.2, 5.0)), "complements": ch.complement_figure(),
            "pd surface": ch.pd_surface_figure(pd, kp, 2.0, 1.2, n_grid=5), "pd comparison": ch.pd_comparison_figure(runs),
            "mf gallery": ch.mf_gallery_figure(), "vibration sets": ch.vibration_mf_figure()}
    t, torque = fz.measured_torque(5.0, 0.2, 2.0, seed=0)
    figs["signal"] = ch.signal_figure(t, torque, *fz.amplitude_spectrum(torque), fz.dominant_oscillation(torque))
    figs.update({f"widget {W.name}": W.static() for W in ch.WIDGETS})
    assert figs["surfaces"].get_figwidth() <= 10.0
    problems = projector_problems(figs)
    assert not problems, problems
