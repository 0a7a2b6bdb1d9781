"""Chapter 3 presentation: the three widgets headlessly (readouts, refused settings, data), the
tables and figures of the notebook, and the exercises."""

import ipywidgets
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure

from helpers import digital_filters as dfl
from helpers import signals as sg
from helpers.chapters import ch03_digital_signal_processing as ch
from helpers.widgets import finite_readout


def _controls(w):
    return {c.description: c for c in w.children if isinstance(c, ipywidgets.ValueWidget)}


# ---------------------------------------------------------------------------------------
# aliasing
# ---------------------------------------------------------------------------------------


def test_aliasing_widget_default_shows_the_folded_frequency():
    w = ch.ALIASING.widget()
    r = w.result
    assert r.readout.startswith("f = 7 Hz, fs = 10 Hz: above fs/2 = 5 Hz: aliased, the samples are those of 3 Hz")
    assert r.data.f_alias == 3.0 and r.data.aliased
    assert r.data.rec_error < 0.01                   # the sinc reconstruction is the 3 Hz cosine
    c = _controls(w)
    c["sampling fs (Hz)"].value = 20.0
    assert "no aliasing" in w.result.readout and w.result.data.f_alias == 7.0
    assert w.result.data.rec_error < 0.01           # and now the 7 Hz cosine itself
    c["reconstruction"].value = "zoh"
    d = w.result.data
    assert d.zoh_gain == pytest.approx(abs(np.sinc(7 / 20)))
    assert "zero-order hold: 7 Hz with gain 0.810 and delay T/2 = 0.025 s" in w.result.readout


def test_aliasing_view_matches_the_formula_on_random_settings(rng):
    for _ in range(20):
        f, fs = float(rng.uniform(0.5, 30)), float(rng.uniform(2, 40))
        d = ch.aliasing_view(f=f, fs=fs).data
        assert d.f_alias == pytest.approx(sg.alias_frequency(f, fs))
        np.testing.assert_allclose(d.x_n, np.cos(2 * np.pi * d.f_alias * d.t_n), atol=1e-8)


# ---------------------------------------------------------------------------------------
# leakage
# ---------------------------------------------------------------------------------------


def test_leakage_widget_window_reveals_the_weak_tone():
    w = ch.LEAKAGE.widget()
    assert "tone 2 (-50 dB) hidden under the leakage of tone 1 (-21.1 dB near 180 Hz)" in w.result.readout
    assert w.result.readout.startswith("rectangular, N=64 (bin 15.6 Hz), pad x8: tone 1 measured at 103.3 Hz")
    seen = {}
    for name in sg.WINDOWS:
        _controls(w)["window"].value = name
        seen[name] = w.result.data.tone2_visible
        assert f"(window PSL {w.result.data.window_psll_db:.1f} dB)" in w.result.readout
    assert seen == {"boxcar": False, "hann": False, "hamming": False, "blackman": True}
    d = w.result.data
    assert abs(d.peak2[0] - 180.0) < 0.5 * ch.LEAKAGE_FS / 64 and d.peak2[1] == pytest.approx(-50, abs=2)


def test_leakage_zero_padding_does_not_change_the_bins_and_more_samples_resolve():
    a = ch.leakage_analysis(103.0, 180.0, -50.0, 64, "hann", 1).spectrum
    b = ch.leakage_analysis(103.0, 180.0, -50.0, 64, "hann", 16).spectrum
    np.testing.assert_allclose(b.db[::16], a.db, atol=1e-9)
    close = ch.LEAKAGE.render(f2=110.0, a2_db=0.0)
    assert "within one bin (15.6 Hz) of tone 1: not resolvable with N = 64" in close.readout
    far = ch.LEAKAGE.render(f2=110.0, a2_db=0.0, N=1024, window="hann")
    assert "tone 2 visible at 110.0 Hz" in far.readout


# ---------------------------------------------------------------------------------------
# filter design
# ---------------------------------------------------------------------------------------


def test_filter_widget_default_and_fir_linear_phase():
    w = ch.FILTER.widget()
    r = w.result
    assert r.readout.startswith("IIR Butterworth lowpass, order 4, 100 Hz: gain 40 Hz -0.0 dB, 160 Hz -18.3 dB")
    assert "max pole radius 0.795 (stable); upper edge 250 Hz unused (only band-pass/band-stop" in r.readout
    lo, hi = r.data.passband_gd
    assert hi - lo > 2                                # IIR: the delay varies over the pass band
    c = _controls(w)
    c["kind"].value = "fir_window"
    c["order"].value = 40
    r = w.result
    assert "group delay 20.0 samples (constant: linear phase)" in r.readout
    assert r.data.passband_gd == pytest.approx((20.0, 20.0), abs=1e-6)
    assert dfl.is_linear_phase(r.data.design.b)
    c["kind"].value = "cheby1"
    c["order"].value = 4
    assert "IIR Chebyshev I lowpass, order 4" in w.result.readout


def test_filter_output_tracks_the_passband_tones():
    """After the causal filter's delay, the output follows the pass-band tones (noise reduced)."""
    d = ch.filter_view(kind="fir_window", order=60, cutoff=100.0).data
    lag = 30
    err = d.y[lag + 60:] - d.ideal[60:-lag]
    assert np.std(err) < 0.5 * np.std(d.x - d.ideal)


def test_filter_upper_edge_is_shown_and_used_only_by_band_filters():
    """The upper edge of a low-pass is shown in the readout (and marked unused); for a band filter it
    is used (no dead control: tests/test_widget_controls.py)."""
    assert "unused" in ch.FILTER.render(btype="lowpass").readout
    r = ch.FILTER.render(btype="bandpass", cutoff=120.0)
    assert "120-250 Hz" in r.readout and "unused" not in r.readout
    assert ch.FILTER.render(btype="bandpass", cutoff=120.0, cutoff2=300.0).readout != r.readout
    plt.close("all")


@pytest.mark.parametrize("params, message", [
    ({"order": 0}, "refused: order: must be >= 1, got 0"),
    ({"cutoff": 500.0}, "refused: cutoff: must be inside (0, fs/2): below the Nyquist frequency 500 Hz, got 500 Hz"),
    ({"btype": "bandpass", "cutoff": 300.0, "cutoff2": 200.0}, "refused: cutoff2: the upper band edge must be above"),
    ({"btype": "bandstop", "cutoff2": 500.0}, "refused: cutoff2: must be inside (0, fs/2)"),
    ({"order": 40}, "refused: order: IIR designs here go up to order 20"),
    ({"kind": "fir_window", "btype": "highpass", "order": 5}, "refused: order: a linear-phase FIR highpass needs an even"),
])
def test_filter_refusals(params, message):
    r = ch.FILTER.render(**params)
    assert r.refused and r.readout.startswith(message), r.readout
    assert isinstance(r.figure, Figure)


def test_widget_moves_and_random_settings_give_finite_one_line_readouts(rng):
    for W in ch.WIDGETS:
        for move in W.moves:
            r = W.render(**move)
            assert finite_readout(r.readout) and "\n" not in r.readout, (W.name, move, r.readout)
        for _ in range(6):
            params = {name: c.sample(rng) for name, c in W.controls.items()}
            r = W.render(**params)
            assert finite_readout(r.readout), (W.name, params, r.readout)
        for name, c in W.controls.items():
            for v in c.corners():
                assert finite_readout(W.render(**{name: v}).readout), (W.name, name, v)


# ---------------------------------------------------------------------------------------
# tables and figures of the notebook
# ---------------------------------------------------------------------------------------


def test_tables_state_what_the_notebook_says():
    table, verdicts = ch.classification_table()
    assert "(!)" not in table                         # every verdict is the expected one
    assert all(len(v) == 5 for v in verdicts.values())
    wt = ch.window_table()
    for name in sg.WINDOWS:
        assert sg.WINDOW_LABELS[name] in wt
    ep = ch.energy_power_table()
    assert "energy" in ep and "power" in ep and "neither" in ep
    pt = ch.periodicity_table()
    assert "cos(n)" in pt and "None" in pt
    assert "13" in pt
    assert "(1.4, -0.45)" in ch.markov_table(N=20_000)
    at = ch.alias_table()
    row = next(line for line in at.splitlines() if line.split()[0] == "130")
    assert row.split()[-2] == "30"                    # 130 Hz at fs = 100 Hz appears at 30 Hz
    assert "ratio" in ch.fft_cost_table()
    for line in ch.sqnr_table().splitlines()[1:]:
        bits, measured, formula = int(line.split()[0]), float(line.split()[2]), float(line.split()[4])
        assert abs(measured - formula) < (0.3 if bits >= 8 else 0.6)     # 4 bits: error not yet uniform


def test_fir_comparison_pm_has_the_smallest_maximum_error_ls_the_smallest_energy():
    designs = ch.fir_comparison()
    f_s = np.linspace(175, 500, 3000)
    att = {k: dfl.measure(d, [(0, 125)], [(175, 500)]).stopband_attenuation_db for k, d in designs.items()}
    energy = {k: np.mean(np.abs(dfl.response(d, f=f_s).H) ** 2) for k, d in designs.items()}
    assert att["Parks-McClellan"] > att["least squares"] and energy["least squares"] < energy["Parks-McClellan"]
    assert all(dfl.is_linear_phase(d.b) for d in designs.values())


def test_static_figures_build_with_labels():
    d = dfl.iir_design("butter", 8, 20.0, 1000.0)
    figs = [ch.chain_figure(ch.chain_scenario()), ch.kinds_and_channels_figure(ch.color_image()),
            ch.random_signals_figure(ch.random_signals()), ch.elementary_figure(), ch.energy_power_figure(),
            ch.periodicity_figure(), ch.even_odd_figure(ch.even_odd_example()),
            ch.operations_figure(ch.operations_example()),
            ch.response_figure(np.ones(20), [0.0, 1.0], [1.0, -1.0], [2.0], "accumulator"),
            ch.roc_figure(*ch.roc_example()), ch.frequency_response_figure(*ch.resonator(), 1000.0, "resonator"),
            ch.anti_alias_figure(ch.anti_alias_scenario()), ch.reconstruction_figure(), ch.dft_dtft_figure(),
            ch.windows_figure(), ch.zero_padding_figure(), ch.fir_figure(ch.fir_comparison()), ch.iir_figure(),
            ch.zero_phase_figure(ch.zero_phase_scenario()), ch.rounding_figure(dfl.round_coefficients(d, 16), d)]
    for fig in figs:
        assert isinstance(fig, Figure)
        labelled = [ax for ax in fig.axes if ax.axison and ax.get_xlabel()]
        assert labelled and any(ax.get_ylabel() for ax in labelled)
        assert all(ax.get_title() or not ax.axison for ax in fig.axes) or fig._suptitle is not None


def test_scenarios():
    ch_ = ch.chain_scenario()
    assert np.max(np.abs(ch_.quantized.error)) <= ch_.quantized.q / 2
    s = ch.anti_alias_scenario()
    assert sg.alias_frequency(170.0, 200.0) == 30.0 and 20 * np.log10(s.gains[1]) < -50
    zp = ch.zero_phase_scenario()
    mid = slice(100, 500)
    assert np.std(zp.zero_phase[mid] - zp.clean[mid]) < np.std(zp.causal[mid] - zp.clean[mid])
    img = ch.color_image()
    assert img.shape[-1] == 3 and img.ndim == 3       # 3 channels, 2 dimensions


# ---------------------------------------------------------------------------------------
# exercises
# ---------------------------------------------------------------------------------------


def test_exercises_solutions_and_known_wrong_answers():
    assert 3 <= len(ch.EXERCISES) <= 5
    for ex in ch.EXERCISES:
        assert ex.evaluate(ex.solution()).correct, ex.id
        assert ex.evaluate(...).status == "not attempted"
        for answer, fragment in ex.wrong:
            fb = ex.evaluate(answer)
            assert not fb.correct and fragment in fb.message, (ex.id, answer, fb.message)
        for junk in ("text", None, [1, 2, 3], {"a": 1}):
            assert not ex.evaluate(junk).correct


def test_figures_are_readable_on_a_projector():
    """Every figure of the notebook (as called there): text >= 10 pt at display size, no legend over data."""
    from projector import projector_problems

    narrow = dfl.iir_design("butter", 8, 20.0, 1000.0)
    b_res, a_res = ch.resonator(r=0.95, f0=100.0, fs=1000.0)
    figs = {"chain": ch.chain_figure(ch.chain_scenario(bits=4, fs=40.0)),
            "kinds": ch.kinds_and_channels_figure(ch.color_image()),
            "random": ch.random_signals_figure(ch.random_signals(M=400, sigma=0.3, seed=1)),
            "elementary": ch.elementary_figure(), "energy": ch.energy_power_figure(),
            "periodicity": ch.periodicity_figure(), "even/odd": ch.even_odd_figure(ch.even_odd_example()),
            "operations": ch.operations_figure(ch.operations_example(), k=3),
            "response": ch.response_figure(np.ones(25), [0.0, 1.0], [1.0, -1.0], [2.0], "accumulator"),
            "roc": ch.roc_figure(*ch.roc_example()),
            "resonator": ch.frequency_response_figure(b_res, a_res, 1000.0, "two-pole resonator"),
            "anti-alias": ch.anti_alias_figure(ch.anti_alias_scenario()),
            "reconstruction": ch.reconstruction_figure(f=3.0, fs=10.0), "dft": ch.dft_dtft_figure(),
            "windows": ch.windows_figure(N=64), "padding": ch.zero_padding_figure(),
            "fir": ch.fir_figure(ch.fir_comparison()), "iir": ch.iir_figure(fs=1000.0, fc=300.0, order=4),
            "zero phase": ch.zero_phase_figure(ch.zero_phase_scenario()),
            "rounding": ch.rounding_figure(dfl.round_coefficients(narrow, 16), narrow),
            **{f"widget {W.name}": W.static() for W in ch.WIDGETS}}
    problems = projector_problems(figs)
    assert not problems, problems
