"""Figure construction without pyplot's global state.

Every figure builder in :mod:`helpers` returns a ``matplotlib.figure.Figure`` made by
:func:`new_figure`, so widgets can redraw without leaking figures or depending on the
current pyplot figure, and tests can inspect axes, labels and data directly.
"""

from __future__ import annotations

from matplotlib.figure import Figure

#: Font sizes chosen to stay readable on a classroom projector.
STYLE = {"font.size": 11, "axes.titlesize": 12, "axes.labelsize": 11, "legend.fontsize": 9}


def new_figure(nrows: int = 1, ncols: int = 1, *, figsize=(8.0, 4.5), **subplot_kw):
    """A constrained-layout ``Figure`` and its axes (``fig, ax`` or ``fig, axes``).

    Parameters
    ----------
    nrows, ncols : int
        Grid of subplots.
    figsize : (float, float)
        Size in inches.
    **subplot_kw
        Passed to ``Figure.subplots`` (e.g. ``sharex=True``).
    """
    import matplotlib as mpl

    with mpl.rc_context(STYLE):
        fig = Figure(figsize=figsize, layout="constrained", dpi=100)
        axes = fig.subplots(nrows, ncols, **subplot_kw)
    return fig, axes
