"""Figure construction without pyplot's global state, and fast redraws for widgets.

Every figure builder in :mod:`helpers` returns a ``matplotlib.figure.Figure`` made by
:func:`new_figure` (or :func:`fixed_figure`), so widgets can redraw without leaking
figures or depending on the current pyplot figure, and tests can inspect axes, labels and
data directly.

Widgets redraw on every slider release, and building a figure from nothing costs more
than drawing it: new axes create their tick objects again, and a new canvas starts with
empty text-metrics caches.  A widget therefore runs its view inside :func:`reusing` with
its own :class:`FigurePool`: :func:`new_figure` then hands back the figure it made on the
previous redraw, with every artist removed and every axes restored to its state when it
was created, and the builder draws into it as if it were new.  Outside :func:`reusing`
nothing is pooled.  ``tests/test_plotting.py`` checks, for every widget, that a pooled
redraw after other slider values is pixel-identical to a fresh figure.
"""

from __future__ import annotations

import contextlib
import contextvars
import io
from collections import OrderedDict

import matplotlib as mpl
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import AutoLocator, MaxNLocator
from PIL import Image

#: Font sizes chosen to stay readable on a classroom projector.
STYLE = {"font.size": 11, "axes.titlesize": 12, "axes.labelsize": 11, "legend.fontsize": 10}

#: rcParams in force while a widget figure is rendered: unhinted glyphs rasterize about 25%
#: faster on text-heavy figures and look the same at these sizes (see ``render_png``).
WIDGET_RC = {"text.hinting": "no_hinting"}

_POOL: contextvars.ContextVar["FigurePool | None"] = contextvars.ContextVar("figure_pool", default=None)


def new_figure(nrows: int = 1, ncols: int = 1, *, figsize=(8.0, 4.5), layout="constrained", dpi: int = 100,
               projections=None, **subplot_kw):
    """A ``Figure`` and its axes (``fig, ax`` or ``fig, axes``), constrained layout by default.

    Parameters
    ----------
    nrows, ncols : int
        Grid of subplots.
    figsize : (float, float)
        Size in inches.
    layout : {"constrained", None}
        Layout engine; ``None`` keeps the positions given by ``gridspec_kw`` margins (one
        draw per render instead of a layout pass plus a draw; see :func:`fixed_figure`).
    dpi : int
        Resolution of the figure (and of the PNG a widget shows).
    projections : sequence of str or None, optional
        One projection per subplot in row-major order (e.g. ``(None, "3d")``): the axes are
        then made one by one with ``Figure.add_subplot`` on a grid that takes ``gridspec_kw``,
        and returned as a list.
    **subplot_kw
        Passed to ``Figure.subplots`` (e.g. ``sharex=True``, ``gridspec_kw=...``).
    """
    pool = _POOL.get()
    projections = None if projections is None else tuple(projections)      # hashable pool key
    key = (nrows, ncols, tuple(float(v) for v in figsize), layout, dpi, projections,
           repr(sorted(subplot_kw.items())))
    if pool is not None:
        hit = pool.take(key)
        if hit is not None:
            return hit
    with mpl.rc_context(STYLE):
        fig = Figure(figsize=figsize, layout=layout, dpi=dpi)
        if projections is None:
            axes = fig.subplots(nrows, ncols, **subplot_kw)
        else:
            if len(projections) != nrows * ncols:
                raise ValueError(f"projections: need {nrows * ncols} entries, got {len(projections)}")
            grid = fig.add_gridspec(nrows, ncols, **subplot_kw.pop("gridspec_kw", {}))
            axes = [fig.add_subplot(grid[k // ncols, k % ncols], projection=p, **subplot_kw)
                    for k, p in enumerate(projections)]
    if pool is not None:
        pool.store(key, fig, axes)
    return fig, axes


def fixed_figure(nrows: int = 1, ncols: int = 1, *, figsize, left: float, right: float, bottom: float,
                 top: float, wspace: float | None = None, hspace: float | None = None, dpi: int = 100,
                 **subplot_kw):
    """:func:`new_figure` with fixed margins (figure fractions) and no layout engine.

    Constrained layout measures every text box on each draw (a layout pass before the real
    draw); widget figures, redrawn on every slider release, use fixed margins instead, and
    their panels also stay put while the tick labels change.
    """
    gridspec = {k: v for k, v in dict(left=left, right=right, bottom=bottom, top=top,
                                      wspace=wspace, hspace=hspace).items() if v is not None}
    return new_figure(nrows, ncols, figsize=figsize, layout=None, dpi=dpi, gridspec_kw=gridspec, **subplot_kw)


def fast_axes(axes, nbins: int = 5):
    """Make widget axes cheaper to draw: at most ``nbins`` ticks per axis, fixed title position.

    Call it after the titles are set.  Matplotlib otherwise measures every tick label on
    each draw to place each title; an explicit ``y`` switches that off.  Axes with fixed
    ticks (``set_xticks``) keep them.
    """
    for ax in np.ravel(axes):
        for axis in (ax.xaxis, ax.yaxis):
            if isinstance(axis.get_major_locator(), AutoLocator):
                axis.set_major_locator(MaxNLocator(nbins))
        ax.set_title(ax.get_title(), y=1.01)


class FigurePool:
    """The figures of one widget, reused from one redraw to the next.

    Keys are the arguments of :func:`new_figure`; within one redraw (one :func:`reusing`
    block) each pooled figure is handed out at most once, so a view that builds two figures
    of the same shape gets two figures.  At most ``size`` figures are kept (least recently
    used dropped).
    """

    def __init__(self, size: int = 6):
        self.size = size
        self._figures: OrderedDict = OrderedDict()
        self._taken: set = set()

    def begin(self):
        """Start a redraw: every pooled figure may be handed out again."""
        self._taken = set()

    def take(self, key):
        """The pooled ``(fig, axes)`` for ``key``, reset to its state when created, or ``None``."""
        if key in self._taken or key not in self._figures:
            return None
        self._taken.add(key)
        self._figures.move_to_end(key)
        fig, axes, snapshot = self._figures[key]
        _restore(fig, snapshot)
        return fig, axes

    def store(self, key, fig, axes):
        """Keep a new figure (if ``key`` is not handed out in this redraw already)."""
        if key in self._taken:
            return
        self._taken.add(key)
        FigureCanvasAgg(fig)          # one canvas, hence one renderer and its text caches, per figure
        self._figures[key] = (fig, axes, _snapshot(fig))
        self._figures.move_to_end(key)
        while len(self._figures) > self.size:
            self._figures.popitem(last=False)

    def __len__(self):
        return len(self._figures)


@contextlib.contextmanager
def reusing(pool: FigurePool):
    """Within this block :func:`new_figure` reuses the figures of ``pool``."""
    pool.begin()
    token = _POOL.set(pool)
    try:
        yield pool
    finally:
        _POOL.reset(token)


def render_png(fig: Figure, compress_level: int = 1) -> bytes:
    """The figure as PNG bytes: one Agg draw (plus its layout engine, if any), fast zlib level.

    The inline backend's default (``bbox_inches="tight"``) adds a second draw to measure the
    bounding box, and a new canvas per call starts with cold text caches; widgets show
    figures through this function instead, with :data:`WIDGET_RC`.  ``compress_level`` 1 of 9
    makes the PNG about 10% larger and its encoding several times faster.  The PNG is RGB
    (Pillow, which matplotlib depends on, encodes it).
    """
    if not 0 <= compress_level <= 9:
        raise ValueError(f"compress_level: must be in 0..9, got {compress_level}")
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    with mpl.rc_context(WIDGET_RC):
        canvas.draw()
    # RGB, not RGBA: the figures are opaque, and a quarter less data encodes ~15% faster
    image = Image.frombuffer("RGBA", canvas.get_width_height(physical=True), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
    buf = io.BytesIO()
    image.convert("RGB").save(buf, format="png", compress_level=compress_level)
    return buf.getvalue()


# --- reset of a pooled figure -------------------------------------------------------------

def _axes_state(ax):
    state = {
        "position": ax.get_position(original=True).frozen(),
        "active_position": ax.get_position(original=False).frozen(),
        "anchor": ax.get_anchor(), "aspect": ax.get_aspect(), "adjustable": ax.get_adjustable(),
        "box_aspect": ax.get_box_aspect(), "margins": ax.margins(),
        "axison": getattr(ax, "_axis3don", ax.axison),      # 3-D axes keep their own switch
        "xlim": ax.get_xlim(), "ylim": ax.get_ylim(), "facecolor": ax.get_facecolor(),
        "spines": {k: s.get_visible() for k, s in ax.spines.items()},
        "subplotspec": ax.get_subplotspec(),   # colorbar(use_gridspec=True) replaces it
    }
    for name in ("xaxis", "yaxis"):
        axis = getattr(ax, name)
        state[name] = (axis.get_scale(), axis.get_major_locator(), axis.get_major_formatter(),
                       axis.get_minor_locator(), axis.get_minor_formatter(), axis.get_inverted(),
                       axis.get_label_position(), axis.get_visible())
    return state


def _snapshot(fig):
    return {"axes": [(ax, _axes_state(ax)) for ax in fig.axes], "facecolor": fig.get_facecolor()}


def _restore(fig, snapshot):
    originals = [ax for ax, _ in snapshot["axes"]]
    for ax in list(fig.axes):                      # colorbars, twins, insets made by the builder
        if not any(ax is o for o in originals):
            ax.remove()
    for artist in [*fig.texts, *fig.lines, *fig.patches, *fig.images, *fig.legends]:
        artist.remove()
    for name in ("_suptitle", "_supxlabel", "_supylabel"):
        setattr(fig, name, None)
    fig.set_facecolor(snapshot["facecolor"])
    for ax, s in snapshot["axes"]:
        for artist in [*ax.lines, *ax.collections, *ax.patches, *ax.texts, *ax.images, *ax.tables,
                       *ax.artists, *ax.child_axes]:
            artist.remove()
        ax.containers.clear()
        ax.set_prop_cycle(None)                    # the colour cycle starts again, as on new axes
        if ax.legend_ is not None:
            ax.legend_.remove()
        for loc in ("left", "center", "right"):
            ax.set_title("", loc=loc)
        ax.set_xlabel("")
        ax.set_ylabel("")
        for name in ("xaxis", "yaxis"):
            axis = getattr(ax, name)
            scale, maj_loc, maj_fmt, min_loc, min_fmt, inverted, label_pos, visible = s[name]
            if axis.get_scale() != scale:
                getattr(ax, f"set_{name[0]}scale")(scale)
            axis.set_major_locator(maj_loc)
            axis.set_major_formatter(maj_fmt)
            axis.set_minor_locator(min_loc)
            axis.set_minor_formatter(min_fmt)
            axis.set_inverted(inverted)
            axis.set_label_position(label_pos)
            axis.set_visible(visible)
        ax.grid(False, which="both")
        if s["subplotspec"] is not None:
            ax.set_subplotspec(s["subplotspec"])
        ax.set_position(s["position"], which="original")
        ax.set_position(s["active_position"], which="active")
        ax.set_anchor(s["anchor"])
        ax.set_aspect(s["aspect"], adjustable=s["adjustable"])
        ax.set_box_aspect(s["box_aspect"])
        ax.margins(*s["margins"])
        if s["axison"]:
            ax.set_axis_on()
        else:
            ax.set_axis_off()
        ax.set_facecolor(s["facecolor"])
        for k, visible in s["spines"].items():
            ax.spines[k].set_visible(visible)
        ax.set_xlim(s["xlim"])
        ax.set_ylim(s["ylim"])
    for ax, _ in snapshot["axes"]:      # after all set_*lim: on shared axes these switch autoscale off
        ax.relim()
        ax.set_autoscale_on(True)
