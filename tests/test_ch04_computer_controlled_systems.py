"""Tests of the chapter-4 presentation module: the scenario, the two widgets (headless), the claims of
their try-this lines and of the notebook text, the figure builders and the tables."""

from __future__ import annotations

import math

import ipywidgets
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure

from helpers import sampled_data as sd
from helpers.chapters import ch04_computer_controlled_systems as ch
from helpers.widgets import Refused, finite_readout


def controls(w):
    return {c.description: c for c in w.children if isinstance(c, ipywidgets.ValueWidget)}


def test_continuous_design_is_the_specified_pid():
    """The ideal PID (K = 2.4, Ti = 2.4, Td = 1.4/2.4) places s^3 + 2.4 s^2 + 2.4 s + 1 on the motor;
    with the filter N = 10 the loop has PM 63.6 deg at 1.62 rad/s and four stable poles."""
    p = ch.PID_MOTOR
    ideal = np.polyadd(np.polymul([1, 1, 0], [1, 0]), p.K * np.array([p.Td, 1, 1 / p.Ti]))
    np.testing.assert_allclose(ideal, [1, 2.4, 2.4, 1], atol=2e-3)
    cd = ch.continuous_design()
    assert cd.margins.phase_margin == pytest.approx(63.6, abs=0.05)
    assert cd.omega_c == pytest.approx(1.617, abs=1e-3)
    assert (cd.poles.real < 0).all() and cd.poles.size == 4


def test_sampling_widget_defaults_and_moves():
    w = ch.SAMPLING.widget()
    r = w.result
    assert r.readout.startswith("h=0.3 s, PID by tustin: PM 50.5 deg")
    assert "stable, overshoot 6 %" in r.readout and finite_readout(r.readout)
    c = controls(w)
    c["h (s)"].value = 1.0
    assert w.result.readout.startswith("h=1 s, PID by tustin") and w.result.readout.endswith("UNSTABLE")
    c["controller"].value = "pole placement"
    assert "pole placement" in w.result.readout and w.result.data.stable
    plt.close("all")


def test_sampling_try_this_claims():
    """'PM falls from 51 deg to 0, unstable at h = 1.0 s (Tustin); euler unstable at 0.3 s; pole
    placement stable at every h' -- over the whole slider range."""
    assert ch.SAMPLING.render(h=0.3).data.margins.phase_margin == pytest.approx(50.5, abs=0.5)
    d1 = ch.SAMPLING.render(h=1.0).data
    assert abs(d1.margins.phase_margin) < 1 and not d1.stable
    assert ch.SAMPLING.render(h=0.99).data.stable
    assert not ch.SAMPLING.render(h=0.3, method="euler").data.stable
    lo, hi = ch.SAMPLING.controls["h"].corners()
    for h in np.logspace(math.log10(lo), math.log10(hi), 12):
        assert ch.SAMPLING.render(h=float(h), controller="pole placement").data.stable


def test_direct_design_places_the_mapped_continuous_poles():
    cd = ch.continuous_design()
    for h in (0.05, 0.3, 1.2):
        b, a = ch.motor_pulse_tf(h)
        got = np.sort_complex(sd.closed_loop_poles(b, a, ch.design(h, "pole placement")))
        np.testing.assert_allclose(got, np.sort_complex(sd.pole_map(cd.poles, h)), atol=1e-7)


def test_prewarp_beyond_nyquist_is_refused_and_bad_arguments_raise():
    with pytest.raises(Refused, match="h: pre-warping at omega_c"):
        ch.design(2.5, "PID, emulated", "prewarp")
    with pytest.raises(ValueError, match="controller: must be one of"):
        ch.design(0.3, "lqr")
    with pytest.raises(ValueError, match="method: must be one of"):
        ch.sampling_view(method="bilinear")
    with pytest.raises(ValueError, match="h: must be > 0"):
        ch.sampling_view(h=0.0)
    with pytest.raises(ValueError, match="anti_windup: must be one of"):
        ch.windup_view(anti_windup="clamp")
    with pytest.raises(ValueError, match="u_max: must be > 0"):
        ch.windup_view(u_max=0.0)


def test_windup_widget_and_try_this_claims():
    """'back-calculation 5 % against 33 % without anti-windup; Tt = 10 s: 25 %, Tt = 0.3 s: 2 %; none: the
    integral runs away to 2.1'; Tt is shown in every mode, and changes the view at the defaults."""
    w = ch.WINDUP.widget()
    d1 = w.result.data
    assert w.result.readout.startswith("|u| <= 0.4, anti-windup back-calculation, Tt = 1.18 s: overshoot 4.8 %")
    assert "no anti-windup 32.6 %" in w.result.readout
    controls(w)["anti-windup"].value = "none"
    d0 = w.result.data
    assert "Tt = 1.18 s unused (only back-calculation tracks)" in w.result.readout
    assert round(d0.overshoot) == 33 and round(d1.overshoot) == 5 and round(d1.overshoot_unprotected) == 33
    assert round(np.max(d0.limited.I), 1) == 2.1 and np.max(d0.limited.I) > 2.0 > np.max(d1.limited.I)
    assert round(ch.WINDUP.render(Tt=10.0).data.overshoot) == 25
    assert round(ch.WINDUP.render(Tt=0.3).data.overshoot) == 2
    assert np.max(np.abs(d1.limited.u)) <= 0.4 + 1e-12
    assert d0.overshoot_linear == pytest.approx(6.2, abs=0.05)
    plt.close("all")



@pytest.mark.parametrize("W", ch.WIDGETS, ids=lambda W: W.name)
def test_widget_corners_give_finite_readouts(W):
    for name, control in W.controls.items():
        for value in control.corners():
            r = W.render(**{name: value})
            assert r.refused or finite_readout(r.readout), (name, value, r.readout)
    for move in W.moves:
        assert finite_readout(W.render(**move).readout)


def test_step_metrics():
    t = np.linspace(0, 10, 1001)
    y = 1 - np.exp(-t)
    os_, ts = ch.step_metrics(t, y)
    assert os_ == 0 and ts == pytest.approx(-math.log(0.02), abs=0.011)
    assert ch.step_metrics(t, np.sin(t))[1] is None


FIGURES = [ch.loop_diagram_figure, ch.timing_figure, ch.pole_map_figure, ch.sampling_zeros_figure, ch.ringing_figure,
           ch.delay_figure, ch.aliasing_figure, ch.phase_margin_figure, ch.emulation_bode_figure, ch.bumpless_figure,
           ch.quantization_figure]


@pytest.mark.parametrize("builder", FIGURES, ids=lambda f: f.__name__)
def test_static_figures_are_labelled_and_make_no_pyplot_figure(builder):
    fig = builder()
    assert isinstance(fig, Figure) and plt.get_fignums() == []
    for ax in fig.axes:
        if ax.axison:
            assert ax.get_xlabel() and ax.get_ylabel() and ax.get_title(), builder.__name__
        else:
            assert ax.get_title()


def test_tables_back_the_notebook_text():
    rows = {r.method: r.h_unstable for r in ch.stability_boundaries()}
    assert rows["euler"] == pytest.approx(2 * ch.PID_MOTOR.Td / ch.PID_MOTOR.N, abs=1e-3)
    assert rows["zoh"] == pytest.approx(0.306, abs=1e-3) and rows["tustin"] == pytest.approx(1.0, abs=1e-3)
    delay = ch.computing_delay_table()
    assert delay[0].spectral_radius < 1 < delay[-1].spectral_radius
    pre = ch.prefilter_table()
    assert [r.alias_amplitude for r in pre] == sorted((r.alias_amplitude for r in pre), reverse=True)
    assert [r.phase_margin for r in pre] == sorted((r.phase_margin for r in pre), reverse=True)
    table = {(r.h, r.design): r for r in ch.design_table()}
    assert not table[(0.6, "PID zoh")].stable and table[(0.6, "pole placement")].overshoot == pytest.approx(2.9, abs=0.1)
    assert table[(0.1, "deadbeat")].max_u > 100
    ad = ch.derivative_pole_table()
    assert all(0 <= r[1] < 1 for r in ad) and ad[-1][2] < -1 and ad[-1][3] < 0


def test_alias_run_oscillates_at_the_alias_frequency_without_prefilter():
    """No prefilter: the motor angle oscillates at 0.5 rad/s with the amplitude the table predicts."""
    runs = ch.alias_runs()
    t, y = runs[0].t, runs[0].y
    tail = t > 20
    amp = 0.5 * np.ptp(y[tail])
    assert amp == pytest.approx(ch.prefilter_table()[0].alias_amplitude, rel=0.05)
    assert 0.5 * np.ptp(runs[1].y[tail]) < 0.1 * amp


def test_delay_zero_crossing_formula():
    for ah in (0.1, 1.0, 3.0):
        f = ch.delay_zero_crossing(ah)
        num, _ = sd.c2d_tf([1.0], [1.0, 1.0], ah, tau=f * ah)
        assert np.roots(num)[0].real == pytest.approx(-1.0, abs=1e-9)
        assert 0.5 < f < 1


def test_noise_floor_prediction():
    measured, predicted = ch.noise_floor()
    assert measured == pytest.approx(predicted, rel=0.1)


def test_quantization_and_bumpless_scenarios():
    between, on = ch.quantization_runs()
    assert between.period == 5 and on.period == 1
    br = ch.bumpless_runs()
    k = int(round(br.switch / 0.1))
    assert abs(br.tracking.u[k] - br.tracking.u[k - 1]) < 0.01 < 1.0 < br.naive.u[k] - br.naive.u[k - 1]


def test_figures_are_readable_on_a_projector():
    """Every figure of the notebook (as called there): text >= 10 pt at display size, no legend over data."""
    from projector import projector_problems

    figs = {"loop": ch.loop_diagram_figure(), "timing": ch.timing_figure(h=0.5, tau=0.25),
            "poles": ch.pole_map_figure(h=0.3), "zeros": ch.sampling_zeros_figure(),
            "ringing": ch.ringing_figure(h=0.5), "delay": ch.delay_figure(), "aliasing": ch.aliasing_figure(),
            "phase margin": ch.phase_margin_figure(), "emulation": ch.emulation_bode_figure(h=0.3),
            "bumpless": ch.bumpless_figure(ch.bumpless_runs()),
            "quantization": ch.quantization_figure(ch.quantization_runs()),
            **{f"widget {W.name}": W.static() for W in ch.WIDGETS}}
    problems = projector_problems(figs, limit=4)
    plt.close("all")
    assert not problems, problems
