"""Every widget of every built chapter at the corners of its controls (issue 20).

The widgets come from the chapter manifest (:func:`helpers.manifest.all_widgets`), so a new chapter is
covered without editing this file. For every widget the test renders, headlessly and reusing one
figure pool (as the live callback does):

* **every corner**: each control's ``corners()`` (both ends of a slider, every option of a menu,
  both states of a toggle) -- combined in a covering design so that the run stays in seconds:
  render ``j`` sets control ``i`` to ``corners[(j + i) % len(corners)]`` and its mirror sets it to
  ``corners[(j - i - 1) % len]``, so every corner value is rendered at least twice, next to both
  ends of the other controls; plus the defaults;
* a **seeded random sample** of combinations (``Control.sample``): :data:`N_RANDOM_FAST` per widget
  here, :data:`N_RANDOM` per widget in the ``slow`` test (CI runs it).

Each render must give: no exception, no warning of any kind (a warning would be printed into the
notebook), a readout without NaN/inf, a matplotlib Figure, and for a refused combination the
``refused: ...`` readout with a message figure.

At the defaults and every corner setting, nothing may be drawn past the figure's edge
(:func:`projector.cut_off`): a widget's figure is shown at its own size with fixed margins, so a
title that grows with its numbers (``54345 distinct``), or a y label outside a narrow margin, is cut
in the browser; and no legend placed in its axes may reach past them
(:func:`projector.legends_outside_axes`: three columns over the tick labels).
"""

from __future__ import annotations

import warnings

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure

from helpers.manifest import all_widgets
from helpers.plotting import FigurePool, reusing
from helpers.widgets import REFUSED, finite_readout
from projector import cut_off, legends_outside_axes

#: Random combinations per widget in the fast test and in the slow one.
N_RANDOM_FAST = 3
N_RANDOM = 50

#: Readout phrases whose ``inf`` is stated on purpose, not an overflow: ``(widget, phrase, context)``;
#: the phrase is allowed only when the readout also contains ``context``. At lambda = 1 RLS has no
#: forgetting and its memory 1/(1 - lambda) is infinite; a run-away MRAS run says so before "inf".
EXACT_INF = {("forgetting", "1/(1-lambda) = inf", "lambda=1.000"),
             ("mras", "; final parameter error inf", "RAN AWAY"),
             ("mras", "; final parameter error inf", "DIVERGED")}

WIDGETS = all_widgets()
IDS = [f"{c.notebook}:{w.name}" for c, w in WIDGETS]


def corner_settings(widget) -> list[dict]:
    """The covering design of the module docstring: every corner of every control at least twice."""
    corners = {name: c.corners() for name, c in widget.controls.items()}
    width = max((len(v) for v in corners.values()), default=0)
    settings = []
    for j in range(width):
        settings.append({name: vals[(j + i) % len(vals)] for i, (name, vals) in enumerate(corners.items())})
        settings.append({name: vals[(j - i - 1) % len(vals)] for i, (name, vals) in enumerate(corners.items())})
    return settings


def random_settings(widget, n: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    return [{name: c.sample(rng) for name, c in widget.controls.items()} for _ in range(n)]


def check_render(widget, pool, params, fits: bool = False) -> bool:
    """Render ``params``; assert the contract of the module docstring (with ``fits``, also that nothing
    is drawn past the figure's edge or a legend's axes); return whether it was refused."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with reusing(pool):
            result = widget.render(**params)
    where = f"{widget.name}({params})"
    assert isinstance(result.figure, Figure), where
    readout = result.readout
    for name, phrase, context in EXACT_INF:
        if name == widget.name and context in readout:
            readout = readout.replace(phrase, "")
    assert finite_readout(readout), f"{where}: readout {result.readout!r}"
    if result.refused:
        assert result.readout.startswith(REFUSED) and len(result.readout) > len(REFUSED) + 5, where
        assert any(REFUSED in t.get_text() for ax in result.figure.axes for t in ax.texts), where
    if fits:
        found = cut_off(result.figure) + legends_outside_axes(result.figure)
        assert not found, f"{where}: drawn past the figure's edge: {found}"
    return result.refused


def _run(widget, settings, fits: int = 0) -> int:
    """Render the defaults, then ``settings``; the first ``fits`` of those renders are also checked to fit."""
    pool = FigurePool()
    refused = sum(check_render(widget, pool, p, fits=i < fits) for i, p in enumerate([{}] + settings))
    plt.close("all")
    return refused


def test_every_chapter_widget_is_collected():
    assert len(WIDGETS) >= 25 and len(set(IDS)) == len(IDS)


def test_covering_design_reaches_every_corner():
    for _, widget in WIDGETS:
        seen = {name: set() for name in widget.controls}
        for setting in corner_settings(widget):
            for name, value in setting.items():
                seen[name].add(repr(value))
        for name, control in widget.controls.items():
            assert seen[name] == {repr(v) for v in control.corners()}, (widget.name, name)


@pytest.mark.parametrize("widget", [w for _, w in WIDGETS], ids=IDS)
def test_widget_at_every_corner(widget):
    corners = corner_settings(widget)
    settings = corners + random_settings(widget, N_RANDOM_FAST, seed=20)
    refused = _run(widget, settings, fits=1 + len(corners))       # the defaults and the corners fit
    assert refused < len(settings) + 1, f"{widget.name}: every corner setting was refused"


@pytest.mark.slow
@pytest.mark.parametrize("widget", [w for _, w in WIDGETS], ids=IDS)
def test_widget_at_random_combinations(widget):
    _run(widget, random_settings(widget, N_RANDOM, seed=2020))


def test_fit_checks_find_a_cut_title_and_a_legend_past_its_axes():
    from helpers.plotting import fixed_figure

    fig, ax = fixed_figure(1, 1, figsize=(3.0, 2.0), left=0.2, right=0.95, bottom=0.2, top=0.8)
    ax.plot([0, 1], [0, 1], label="a line")
    ax.legend(loc="upper left")
    assert cut_off(fig) == [] and legends_outside_axes(fig) == []
    ax.set_title("a title far too long for a figure three inches wide")
    for k in range(2):
        ax.plot([0, 1], [k, 1], label=f"another line {k}")
    ax.legend(loc="upper left", ncols=3)
    cut, legend = cut_off(fig), legends_outside_axes(fig)
    assert len(cut) == 1 and "left (by" in cut[0] and "right (by" in cut[0], cut
    assert len(legend) == 1 and legend[0].startswith("legend of 'a title far") and "right (by" in legend[0], legend
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), labels=["anchored outside on purpose"])
    assert legends_outside_axes(fig) == []
    plt.close(fig)
