"""Widget callback latency of any checkout of this project, for before/after comparisons.

    python benchmarks/compare_widgets.py --tree /path/to/checkout --mode inline
    python benchmarks/compare_widgets.py --tree . --mode redraw

``--mode inline`` times what a callback cost before widgets had a figure pool: the view
builds a new figure and the inline backend renders it (``savefig`` PNG with
``bbox_inches="tight"``, its default).  ``--mode redraw`` times
:func:`helpers.widgets.redraw` (the pooled figure and ``render_png``).  The widget list is
this file's ``helpers/widget_catalog.py``; the helpers come from ``--tree``.  The same
protocol as ``benchmarks/widgets.py``: defaults and the first move alternate, the calls at
the defaults are timed, the widgets take turns, median of ``--repeat``.  Run it with the
Python (and matplotlib) whose timing you want.
"""

from __future__ import annotations

import argparse
import importlib.util
import io
import statistics
import sys
import time
from pathlib import Path


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--tree", required=True)
    ap.add_argument("--mode", choices=("inline", "redraw"), required=True)
    ap.add_argument("--repeat", type=int, default=9)
    args = ap.parse_args(argv)
    sys.path.insert(0, str(Path(args.tree).resolve()))
    import matplotlib

    here = Path(__file__).resolve().parents[1] / "helpers" / "widget_catalog.py"
    spec_ = importlib.util.spec_from_file_location("widget_catalog_here", here)
    catalog = importlib.util.module_from_spec(spec_)
    sys.modules[spec_.name] = catalog          # dataclasses look their module up there
    spec_.loader.exec_module(catalog)
    print(f"matplotlib {matplotlib.__version__}, tree {args.tree}, mode {args.mode}")
    runs = []
    for spec in catalog.WIDGETS:
        view = spec.view_function()
        if args.mode == "inline":
            def call(view=view, **p):
                view(**p).figure.savefig(io.BytesIO(), format="png", bbox_inches="tight")
        else:
            from helpers import plotting, widgets

            def call(view=view, pool=plotting.FigurePool(), **p):
                widgets.redraw(view, pool, **p)
        call()
        runs.append((spec, call, []))
    for _ in range(args.repeat):                    # the widgets in turn, as benchmarks/widgets.py
        for spec, call, samples in runs:
            call(**spec.moves[0])
            t0 = time.perf_counter()
            call()
            samples.append(time.perf_counter() - t0)
    for spec, _call, samples in runs:
        print(f"{spec.name:40s} median {1e3 * statistics.median(samples):7.1f} ms   min {1e3 * min(samples):7.1f} ms")

if __name__ == "__main__":
    main()
