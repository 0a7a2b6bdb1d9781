"""The comparison rule of the notebook-output determinism check (tests/nbval_outputs.py, issue 20)."""

import nbformat
import pytest

import nbtools
import nbval_outputs as no


def test_the_plugin_knows_how_nbtools_commits_a_widget_cell():
    assert no.WIDGET_PLACEHOLDER == nbtools.WIDGET_PLACEHOLDER
    assert no.WIDGET_MIME == nbtools.WIDGET_MIME


@pytest.mark.parametrize("token, unit", [("0.125", 1e-3), ("14", 1.0), ("1.7e+16", 1e15), ("2.5e-3", 1e-4),
                                         ("-3.", 1.0), (".5", 0.1)])
def test_unit_of_the_last_printed_digit(token, unit):
    assert no._unit(token) == pytest.approx(unit)


@pytest.mark.parametrize("a, b, verdict", [
    ("K = 0.6180", "K = 0.6180", True),
    ("K = 0.6181", "K = 0.6180", "roundoff"),            # last digit flipped: another BLAS
    ("cond 1.8e+16", "cond 1.7e+16", "roundoff"),
    ("K = 0.6182", "K = 0.6180", False),                 # two units: a real change
    ("FFT 27.5 us", "FFT 14.8 us", False),               # a timing
    ("K = 0.6180 (stable)", "K = 0.6180 (unstable)", False),
    ("3 of 4", "3 of 5", "roundoff"),                    # integers too: one unit
    ("3 of 4 met", "3 of 4", False),
    ("|J - V| = 0.0", "|J - V| = ROUNDOFF", "roundoff"),    # exact cancellation on one BLAS only
    ("err 0.00e+00 ok", "err ROUNDOFF ok", "roundoff"),
    ("0 failures", "ROUNDOFF failures", False),             # an integer count is not a float
    ("err 2.0e-03", "err ROUNDOFF", False),
])
def test_same_text_allows_one_unit_in_the_last_printed_digit_only(a, b, verdict):
    assert no.same_text(a, b, tolerant=True) == verdict
    assert no.same_text(a, b, tolerant=False) == (verdict is True)


def test_text_outputs_keep_prints_values_and_errors_and_drop_images_and_widgets():
    outs = [nbformat.v4.new_output("stream", name="stdout", text="a 1\n"),
            nbformat.v4.new_output("stream", name="stdout", text="b 0x7f3a\n"),
            nbformat.v4.new_output("display_data", data={"image/png": "iVBOR", "text/plain": "<Figure size 640x480 with 1 Axes>"}),
            nbformat.v4.new_output("display_data", data={no.WIDGET_MIME: {"model_id": "x"}, "text/plain": "interactive(...)"}),
            nbformat.v4.new_output("error", ename="ValueError", evalue="A: must be square", traceback=[])]
    texts = no.text_outputs(outs, sanitize=lambda s: s.replace("0x7f3a", "ADDR"))
    assert texts == ["[stdout]\na 1\nb ADDR\n", "[value]\n<Figure size 640x480 with 1 Axes>",
                     "[error]\nValueError: A: must be square"]
    assert outs[0].text == "a 1\n"                       # the committed outputs are not modified
