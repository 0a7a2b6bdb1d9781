"""Widget callback latency: compute plus rendering the figure to PNG, as the notebook does it.

For every widget of :func:`helpers.manifest.all_widgets`, :func:`helpers.widgets.redraw`
(exactly what the ``interactive`` callback runs, minus sending the PNG to the browser) is
timed, and judged against the budgets of :mod:`benchmarks.yardstick` on the time normalised
by the yardstick timed in the same phase:

* **first draw** (the widget appearing): the first call of the widget's view in this process,
  into a fresh figure (one sample per widget; a yardstick sample before each);
  budget ``BUDGETS["widget first draw"]``;
* **callback at defaults**, with a warm figure pool: the sliders alternate between the
  defaults and the first move of the catalog, so that every timed redraw really has new data,
  and the calls *at the defaults* are the ones timed (15 per widget).  The widgets take turns
  (round robin) and every round starts with a yardstick sample, so that a burst of load spreads
  over all widgets and the yardstick alike; budget ``BUDGETS["widget callback"]``.
"""

from __future__ import annotations

import statistics
import time

from benchmarks.common import Case, Stat
from benchmarks.yardstick import BUDGETS, Yardstick
from helpers import plotting, widgets
from helpers.manifest import all_widgets

TARGET = BUDGETS["widget callback"]
#: The smoke run (``--quick``) times only the first widgets of the manifest: it checks that the timing
#: code runs; every widget is rendered many times by the unit tests, and timed by the full run.
QUICK_WIDGETS = 3
FIRST_TARGET = BUDGETS["widget first draw"]


def widget_cases(quick=False, yardstick: Yardstick | None = None):
    """Two cases per widget (first draw, callback at defaults), each with its phase's yardstick."""
    ys = yardstick or Yardstick(quick=quick)
    repeat = 1 if quick else 15
    runs, first_y = [], []
    for chapter, spec in (all_widgets()[:QUICK_WIDGETS] if quick else all_widgets()):
        first_y += ys.sample()
        pool = plotting.FigurePool()
        t0 = time.perf_counter()
        widgets.redraw(spec, pool)
        runs.append((chapter, spec, pool, time.perf_counter() - t0, []))
    first_y += ys.sample()
    callback_y = []
    for _ in range(repeat):
        callback_y += ys.sample()
        for _chapter, spec, pool, _first, samples in runs:
            if quick:       # the smoke run: one redraw, at the first move (new data), timed
                t0 = time.perf_counter()
                widgets.redraw(spec, pool, **spec.moves[0])
                samples.append(time.perf_counter() - t0)
                continue
            widgets.redraw(spec, pool, **spec.moves[0])
            t0 = time.perf_counter()
            widgets.redraw(spec, pool)
            samples.append(time.perf_counter() - t0)
    callback_y += ys.sample()
    y_first, y_callback = statistics.median(first_y), statistics.median(callback_y)
    out = []
    for chapter, spec, _pool, first, samples in runs:
        label = f"{chapter.notebook}.{spec.name}"
        out.append(Case("widgets", f"{label} first draw", Stat([first]), target=("seconds<=", FIRST_TARGET),
                        note="one sample: the view's first call, a fresh figure", yardstick=y_first))
        out.append(Case("widgets", f"{label} callback at defaults", Stat(samples), target=("seconds<=", TARGET),
                        note=f"{len(samples)} samples, warm figure" + (" (quick: at the first move)" if quick else ""),
                        yardstick=y_callback))
    return out
