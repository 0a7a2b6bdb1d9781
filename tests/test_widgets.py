"""The widget pattern, exercised headlessly: set slider values, assert on .result and the readout."""

import ipywidgets
import matplotlib.pyplot as plt
import pytest
from matplotlib.figure import Figure

from helpers import matrix_algebra as ma
from helpers import widgets


def _controls(w):
    return {c.description: c for c in w.children if isinstance(c, ipywidgets.ValueWidget)}


def test_identity_widget_defaults_and_domains():
    w = ma.identity_widget()
    c = _controls(w)
    assert set(c) == {"n", "seed", "section"}
    assert list(c["section"].options) == ["all", "A.1", "A.2", "A.3", "A.4"]
    assert (c["n"].min, c["n"].max, c["n"].value) == (2, ma.N_MAX, 4)
    assert (c["seed"].min, c["seed"].max) == (0, 99)
    assert c["n"].continuous_update is False and c["seed"].continuous_update is False
    result = w.result
    assert isinstance(result, widgets.ViewResult) and isinstance(result.figure, Figure)
    assert result.readout.startswith("n=4 seed=0 section=all: 35/35 identities hold")


def test_moving_a_slider_recomputes(capsys):
    w = ma.identity_widget()
    capsys.readouterr()
    _controls(w)["n"].value = 7
    _controls(w)["seed"].value = 42
    result = w.result
    assert result.readout.startswith("n=7 seed=42 section=all: ")
    assert all(r.ok for r in result.data)
    assert len(result.data) == len(ma.IDENTITIES)
    _controls(w)["section"].value = "A.2"
    assert [r.section for r in w.result.data] == ["A.2", "A.2"]
    assert w.result.readout.startswith("n=7 seed=42 section=A.2: 2/2 identities hold")
    # the callback printed each readout line
    printed = capsys.readouterr().out.splitlines()
    assert any(line.startswith("n=7 seed=42 section=all: ") for line in printed)
    assert any(line.startswith("n=7 seed=42 section=A.2: ") for line in printed)


def test_view_is_pure_and_figure_labelled():
    a, b = ma.identity_view(3, 5), ma.identity_view(3, 5)
    assert a.readout == b.readout
    ax = a.figure.axes[0]
    assert "residual" in ax.get_xlabel()
    assert len(ax.get_yticks()) == len(ma.IDENTITIES)
    statements = [t.get_text() for t in ax.texts if t.get_text() != "exact"]
    assert statements == [f"{i.section}  {i.statement}" for i in ma.IDENTITIES]
    assert "3x3" in ax.get_title()


def test_no_pyplot_figures_are_created():
    plt.close("all")
    ma.identity_view(2, 0)
    assert plt.get_fignums() == []


def test_sliders_refuse_defaults_outside_domain_and_continuous_update():
    with pytest.raises(ValueError, match="outside"):
        widgets.int_slider("n", 2, 8, 9)
    with pytest.raises(ValueError, match="outside"):
        widgets.float_slider("lam", 0.5, 1.0, 0.1, 0.01)
    with pytest.raises(ValueError, match="outside"):
        widgets.log_slider("Q", -3, 3, 1e4)
    with pytest.raises(ValueError, match="is not one of"):
        widgets.dropdown("section", ["a", "b"], "c")
    with pytest.raises(ValueError, match="section: must be 'all'"):
        ma.identity_view(3, 0, section="A.9")
    assert widgets.log_slider("Q", -3, 3, 1.0).continuous_update is False
    assert widgets.float_slider("lam", 0.5, 1.0, 0.9, 0.01).continuous_update is False
    bad = ipywidgets.IntSlider(value=1, min=0, max=2, continuous_update=True)
    with pytest.raises(ValueError, match="continuous_update=False"):
        widgets.interactive_view(ma.identity_view, n=bad)


def test_callback_exceptions_leave_no_result():
    # interactive.update() swallows exceptions, which is why tests assert on .result.
    def broken(n):
        raise RuntimeError("boom")

    w = widgets.interactive_view(broken, n=widgets.int_slider("n", 2, 8, 4))
    assert w.result is None
