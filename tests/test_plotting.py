"""Pooled widget figures: a redraw into the previous figure looks exactly like a new figure."""

import matplotlib as mpl
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from helpers import plotting, widgets
from helpers.manifest import all_widgets

WIDGETS = [w for _, w in all_widgets()]


def _pixels(fig):
    """The figure drawn as a widget draws it (under ``WIDGET_RC``), as an RGBA array."""
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    with mpl.rc_context(plotting.WIDGET_RC):
        canvas.draw()
    return np.asarray(canvas.buffer_rgba()).copy()


@pytest.mark.parametrize("spec", WIDGETS, ids=lambda s: s.name)
def test_pooled_redraw_is_pixel_identical_to_a_fresh_figure(spec):
    view = spec
    pool = plotting.FigurePool()
    # defaults, the first and the last move, then the defaults again: each pooled redraw follows other
    # data (every move of every widget is redrawn pooled in tests/test_widget_controls.py and the corners)
    for params in ({}, spec.moves[0], spec.moves[-1], {}):
        pooled, png = widgets.redraw(view, pool, **params)
        assert png.startswith(b"\x89PNG")
        fresh = spec.render(**params)
        assert pooled.readout == fresh.readout
        a, b = _pixels(pooled.figure), _pixels(fresh.figure)
        assert a.shape == b.shape, f"{spec.name}{params}: figure size changed"
        diff = np.count_nonzero(np.any(a != b, axis=-1))
        assert diff == 0, f"{spec.name}{params}: {diff} pixels differ from a fresh figure"
    assert 1 <= len(pool) <= pool.size


def test_pool_hands_out_each_figure_once_per_redraw():
    pool = plotting.FigurePool()
    with plotting.reusing(pool):
        f1, _ = plotting.new_figure(figsize=(3, 2))
        f2, _ = plotting.new_figure(figsize=(3, 2))
    assert f1 is not f2
    with plotting.reusing(pool):
        f3, _ = plotting.new_figure(figsize=(3, 2))
    assert f3 is f1
    # outside reusing() nothing is pooled
    assert plotting.new_figure(figsize=(3, 2))[0] is not f1


def test_pool_removes_builder_additions():
    pool = plotting.FigurePool()
    with plotting.reusing(pool):
        fig, ax = plotting.new_figure(figsize=(4, 3), layout=None)
        im = ax.imshow(np.eye(3))
        fig.colorbar(im, ax=ax)
        ax.twinx().plot([0, 1])
        ax.set_yscale("log")
        ax.invert_xaxis()
        fig.suptitle("x")
        ax.legend(["a"])
    with plotting.reusing(pool):
        fig2, ax2 = plotting.new_figure(figsize=(4, 3), layout=None)
    assert fig2 is fig and ax2 is ax
    assert fig.axes == [ax] and not ax.images and ax.get_legend() is None
    assert ax.get_yscale() == "linear" and not ax.xaxis_inverted() and fig._suptitle is None
    fresh_fig, fresh_ax = plotting.new_figure(figsize=(4, 3), layout=None)
    assert np.allclose(ax.get_position().bounds, fresh_ax.get_position().bounds)


def test_render_png_checks_compress_level():
    fig, _ = plotting.new_figure(figsize=(2, 2))
    assert plotting.render_png(fig).startswith(b"\x89PNG")
    with pytest.raises(ValueError, match="compress_level"):
        plotting.render_png(fig, compress_level=10)
