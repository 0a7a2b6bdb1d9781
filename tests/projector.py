"""Projector checks for figures (the teaching standard of CONTRIBUTING.md), shared by the chapter tests.

``text_too_small(fig)`` lists the visible texts smaller than 10 pt *at display size*: a figure wider
than ``DISPLAY_PX`` pixels is shrunk to that width by the notebook (JupyterLab's output area on a
1280-pixel projector, sidebar collapsed, is about 1100 pixels wide), and its text with it.
``legends_over_data(fig)`` lists the legends that cover a drawn point or line segment of their axes.
``cut_off(fig)`` lists what is drawn partly outside the figure: a title, tick label or legend cut at
its edge (a widget's figure is shown at its own size, with fixed margins, not trimmed to its content);
``legends_outside_axes(fig)`` the legends that reach past their own axes.
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.text import Text

DISPLAY_PX = 1100.0
MIN_PT = 10.0


def _renderer(fig):
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def display_scale(fig) -> float:
    """The factor by which the notebook shrinks ``fig`` (1 if it fits)."""
    return min(1.0, DISPLAY_PX / (fig.get_figwidth() * fig.dpi))


def text_too_small(fig, min_pt: float = MIN_PT) -> list[tuple[float, str]]:
    """``[(size at display, text), ...]`` of the visible, non-empty texts below ``min_pt``."""
    r = _renderer(fig)
    scale = display_scale(fig)
    small = set()
    for t in fig.findobj(Text):
        if not t.get_visible() or not t.get_text().strip():
            continue
        bb = t.get_window_extent(r)
        if bb.x1 < 0 or bb.y1 < 0 or bb.x0 > fig.bbox.width or bb.y0 > fig.bbox.height:
            continue                                   # clipped away (e.g. ticks outside the view)
        size = t.get_fontsize() * scale
        if size < min_pt - 1e-9:
            small.add((round(size, 1), t.get_text()[:40]))
    return sorted(small)


def legends_over_data(fig, margin: float = 2.0) -> list[str]:
    """Labels of the lines (densified between their points) and markers drawn under a legend box.

    Reference lines spanning the axes (``axvline``/``axhline``, drawn in axes coordinates along one
    direction) are not data and may pass under a legend."""
    r = _renderer(fig)
    hits = []
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is None or not leg.get_visible():
            continue
        lb = leg.get_window_extent(r)
        axb = ax.get_window_extent(r)

        def inside(d):
            d = d[np.isfinite(d).all(axis=1)]
            in_ax = (d[:, 0] >= axb.x0) & (d[:, 0] <= axb.x1) & (d[:, 1] >= axb.y0) & (d[:, 1] <= axb.y1)
            in_leg = ((d[:, 0] > lb.x0 + margin) & (d[:, 0] < lb.x1 - margin) & (d[:, 1] > lb.y0 + margin)
                      & (d[:, 1] < lb.y1 - margin))
            return bool(np.any(in_ax & in_leg))

        for line in ax.get_lines():
            if not line.get_visible() or line.get_transform() != ax.transData:
                continue
            xy = np.asarray(line.get_xydata(), float)
            if xy.size == 0:
                continue
            if len(xy) > 1 and line.get_linestyle() not in ("None", "", " "):
                xy = np.concatenate([np.linspace(xy[i], xy[i + 1], 20) for i in range(len(xy) - 1)])
            if inside(line.get_transform().transform(xy)):
                hits.append(f"{ax.get_title()[:30]!r}: {line.get_label()[:30]}")
        for coll in ax.collections:
            offsets = np.asarray(coll.get_offsets(), float)
            if offsets.size and inside(coll.get_offset_transform().transform(offsets)):
                hits.append(f"{ax.get_title()[:30]!r}: {coll.get_label()[:30]}")
    return hits


def _sides_past(bb, box, tol: float) -> str:
    """``"right (by 12 px), top (by 3 px)"``: the sides where ``bb`` reaches more than ``tol`` pixels past ``box``."""
    over = {"left": box.x0 - bb.x0, "right": bb.x1 - box.x1, "bottom": box.y0 - bb.y0, "top": bb.y1 - box.y1}
    return ", ".join(f"{side} (by {px:.0f} px)" for side, px in over.items() if px > tol)


def cut_off(fig, tol: float = 1.0) -> list[str]:
    """``["axes 'title': right (by 12 px)", ...]``: each axes (its title, labels, tick labels, legend and
    unclipped texts, as matplotlib's tight bounding box counts them), figure text and figure legend
    that reaches more than ``tol`` pixels past an edge of the figure."""
    r = _renderer(fig)
    found = []

    def check(name, bb):
        sides = _sides_past(bb, fig.bbox, tol)
        if sides:
            found.append(f"{name}: {sides}")

    for i, ax in enumerate(fig.axes):
        if ax.get_visible():
            check(f"axes {ax.get_title()[:40] or i!r}", ax.get_tightbbox(r))
    for t in fig.texts:
        if t.get_visible() and t.get_text().strip():
            check(f"figure text {t.get_text()[:40]!r}", t.get_window_extent(r))
    for leg in fig.legends:
        if leg.get_visible():
            check("figure legend", leg.get_window_extent(r))
    return found


def legends_outside_axes(fig, tol: float = 1.0) -> list[str]:
    """Legends placed inside their axes (a ``loc``, no ``bbox_to_anchor``) that reach more than ``tol``
    pixels past the axes box, over the tick labels or the next panel: too many columns for the panel.
    A legend anchored outside on purpose (``bbox_to_anchor``) is not listed."""
    r = _renderer(fig)
    found = []
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is None or not leg.get_visible() or leg._bbox_to_anchor is not None:   # no public getter
            continue
        sides = _sides_past(leg.get_window_extent(r), ax.get_window_extent(r), tol)
        if sides:
            found.append(f"legend of {ax.get_title()[:40]!r}: {sides}")
    return found


def projector_problems(figs: dict, limit: int | None = None) -> dict:
    """``{name: (text too small, legends over data)}`` for the figures of ``figs`` that fail either
    check (``limit`` keeps the first entries of each small-text list); empty when all are readable."""
    problems = {}
    for name, fig in figs.items():
        small, over = text_too_small(fig), legends_over_data(fig)
        if small or over:
            problems[name] = (small[:limit] if limit else small, over)
    return problems


def one_move(control, value):
    """The value one user action away from ``value``: the next grid value of a slider (what the
    browser's ArrowRight gives; one step down at the top end), the next option of a menu, a
    flipped check box."""
    from helpers.widgets import Choice, FloatControl, IntControl, LogControl, Toggle

    if isinstance(control, (IntControl, FloatControl)):
        up = value + control.step
        return up if up <= control.high + 1e-12 else value - control.step
    if isinstance(control, LogControl):
        up = value * 10**control.step
        return up if up <= 10**control.high_exp * (1 + 1e-12) else value / 10**control.step
    if isinstance(control, Choice):
        options = list(control.corners())
        return options[(options.index(value) + 1) % len(options)]
    if isinstance(control, Toggle):
        return not value
    raise TypeError(f"unknown control type {type(control).__name__}")


def dead_controls(W) -> list[str]:
    """Controls of widget ``W`` that change nothing at the defaults: moving one of them alone by one
    user action (:func:`one_move`) or to any end of its domain (every option of a menu) leaves the
    readout and the figure's pixels as they are. A refused setting counts as a change (the readout
    says why)."""
    import matplotlib.pyplot as plt

    def pixels(fig):
        canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
        canvas.draw()
        return np.asarray(canvas.buffer_rgba()).copy()

    base = W.render()
    base_px = None
    dead = []
    defaults = W.defaults()
    for name, control in W.controls.items():
        changed = False
        for value in [one_move(control, defaults[name]), *control.corners()]:
            if value == defaults[name]:
                continue
            r = W.render(**{name: value})
            if r.readout != base.readout:
                changed = True
            else:
                base_px = pixels(base.figure) if base_px is None else base_px
                px = pixels(r.figure)
                changed = px.shape != base_px.shape or bool(np.any(px != base_px))
            plt.close(r.figure)
            if changed:
                break
        if not changed:
            dead.append(name)
    plt.close(base.figure)
    return dead
