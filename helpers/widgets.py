"""The widget pattern shared by every notebook.

A widget is three layers:

1. a **pure view** ``view(**params) -> ViewResult``: computes, builds a
   ``matplotlib.figure.Figure`` and a one-line ``readout``; testable without Jupyter;
2. :func:`interactive_view`, which wraps the view in ``ipywidgets.interactive``: the
   callback prints the readout, shows the figure as a PNG and returns the ``ViewResult``.
   It runs the view inside :func:`helpers.plotting.reusing`, so each redraw draws into the
   figure of the previous one (see :mod:`helpers.plotting`), and renders it with
   :func:`helpers.plotting.render_png` (one draw; no tight-bbox pass);
3. slider factories (:func:`int_slider`, :func:`float_slider`, :func:`log_slider`) that
   always set ``continuous_update=False`` and bound the range to the valid domain.

Tests set ``w.children[i].value`` headlessly and assert on ``w.result`` -- never only on
the absence of an exception, because ``interactive.update()`` catches exceptions and
shows them in its output area.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import ipywidgets
from IPython.display import Image, display
from matplotlib.figure import Figure

from .plotting import FigurePool, render_png, reusing

_LAYOUT = {"width": "480px"}
#: With more controls than this, :func:`interactive_view` wraps them in columns.
WRAP_AFTER = 6
_STYLE = {"description_width": "140px"}


@dataclass
class ViewResult:
    """What a widget view returns: the one-line readout, the figure and the data behind it."""

    readout: str
    figure: Figure
    data: Any = None


def int_slider(description: str, low: int, high: int, value: int, step: int = 1) -> ipywidgets.IntSlider:
    """An ``IntSlider`` on ``[low, high]`` with ``continuous_update=False``."""
    if not low <= value <= high:
        raise ValueError(f"value: {description} default {value} is outside [{low}, {high}]")
    return ipywidgets.IntSlider(value=value, min=low, max=high, step=step, description=description,
                                continuous_update=False, layout=_LAYOUT, style=_STYLE)


def float_slider(description: str, low: float, high: float, value: float, step: float,
                 readout_format: str = ".3g") -> ipywidgets.FloatSlider:
    """A ``FloatSlider`` on ``[low, high]`` with ``continuous_update=False``."""
    if not low <= value <= high:
        raise ValueError(f"value: {description} default {value} is outside [{low}, {high}]")
    return ipywidgets.FloatSlider(value=value, min=low, max=high, step=step, description=description,
                                  readout_format=readout_format, continuous_update=False,
                                  layout=_LAYOUT, style=_STYLE)


def log_slider(description: str, low_exp: float, high_exp: float, value: float,
               step: float = 0.1) -> ipywidgets.FloatLogSlider:
    """A ``FloatLogSlider`` on ``[10**low_exp, 10**high_exp]`` with ``continuous_update=False``.

    Use it for variances and weights (Q, R), which span decades and must stay positive.
    """
    if not 10**low_exp <= value <= 10**high_exp:
        raise ValueError(f"value: {description} default {value} is outside "
                         f"[1e{low_exp:g}, 1e{high_exp:g}]")
    return ipywidgets.FloatLogSlider(value=value, base=10, min=low_exp, max=high_exp, step=step,
                                     description=description, readout_format=".2e",
                                     continuous_update=False, layout=_LAYOUT, style=_STYLE)


def interactive_view(view: Callable[..., ViewResult], **controls) -> ipywidgets.interactive:
    """Wrap a pure view in ``ipywidgets.interactive``.

    The callback prints ``result.readout`` (one line), displays ``result.figure`` and
    returns the :class:`ViewResult`, which ``interactive`` keeps as ``.result``.  Every
    control must have ``continuous_update=False`` where it has that trait, so a slider
    recomputes once on release rather than on every pixel of a drag.
    """
    for name, control in controls.items():
        if getattr(control, "continuous_update", False):
            raise ValueError(f"controls: {name} must have continuous_update=False")

    pool = FigurePool()

    def callback(**params):
        result, png = redraw(view, pool, **params)
        print(result.readout)
        display(Image(data=png, format="png"))
        return result

    callback.__name__ = getattr(view, "__name__", "view")
    callback.__doc__ = view.__doc__
    w = ipywidgets.interactive(callback, **controls)
    if len(controls) > WRAP_AFTER:
        # many controls: two columns of sliders on a wide screen, the figure below at full width
        w.layout = ipywidgets.Layout(display="flex", flex_flow="row wrap", align_items="flex-start")
        w.children[-1].layout.width = "100%"
    return w


def redraw(view: Callable[..., ViewResult], pool: FigurePool, **params) -> tuple[ViewResult, bytes]:
    """What one widget callback computes: the view, run with ``pool``'s figures, and its PNG.

    The benchmarks time exactly this (``benchmarks/widgets.py``).
    """
    with reusing(pool):
        result = view(**params)
    if not isinstance(result, ViewResult):
        raise TypeError(f"view: must return ViewResult, got {type(result).__name__}")
    return result, render_png(result.figure)


def dropdown(description: str, options, value) -> ipywidgets.Dropdown:
    """A ``Dropdown`` over a fixed list of valid choices (a discrete parameter domain)."""
    options = list(options)
    if value not in options:
        raise ValueError(f"value: {description} default {value!r} is not one of {options}")
    return ipywidgets.Dropdown(options=options, value=value, description=description,
                               layout=_LAYOUT, style=_STYLE)
