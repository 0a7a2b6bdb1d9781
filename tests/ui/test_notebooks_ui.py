"""Every notebook in notebooks/, in a real browser: run all cells in JupyterLab, then move every
control of every widget and require its readout line and its plot to change (for controls
after the first, a changed plot alone is accepted: not every parameter is in the readout).

Parametrized over ``notebooks/*.ipynb`` at collection time: a new notebook is covered
without editing this file.  Screenshots: ``artifacts/ui/<notebook>-widget<k>.png``.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from ui_driver import (NOTEBOOK_DIR, WIDGET_SELECTOR, cell_problems, count_controls, exercise_widget,
                       open_in_lab, page_widget_failures, run_all_cells, shutdown_kernel)

NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
# Generous ceilings: by the project's rules a notebook executes in < 90 s; a cold first kernel
# (fresh .venv: byte-compiling, matplotlib's font cache) adds to the first one.
RUN_TIMEOUT_S = float(os.environ.get("UI_RUN_TIMEOUT", "300"))
KERNEL_TIMEOUT_S = 120


@pytest.mark.parametrize("notebook", [p.name for p in NOTEBOOKS], ids=[p.stem for p in NOTEBOOKS])
def test_notebook_in_jupyterlab(notebook, lab_server, page, artifacts):
    stem = Path(notebook).stem
    try:
        open_in_lab(page, lab_server, notebook, KERNEL_TIMEOUT_S)
        t0 = time.monotonic()
        report = run_all_cells(page, RUN_TIMEOUT_S)
        t_run = time.monotonic() - t0

        problems = cell_problems(report)
        problems += [f"page shows {text!r}" for text in page_widget_failures(page)]
        assert not problems, f"{notebook}:\n" + "\n".join(problems)

        widgets = page.locator(f".jp-Notebook {WIDGET_SELECTOR}")
        checks = []
        for k in range(widgets.count()):
            widget = widgets.nth(k)
            n = count_controls(widget)
            for i in range(n):
                checks.append(exercise_widget(
                    page, widget, f"{stem} widget {k + 1} control {i + 1}", index=i, figure_only=i > 0,
                    screenshot=artifacts / f"{stem}-widget{k + 1}.png" if i == n - 1 else None))
        problems = [f"page shows {text!r}" for text in page_widget_failures(page)]
        assert not problems, f"{notebook} after moving the widgets:\n" + "\n".join(problems)
    finally:
        shutdown_kernel(page)
    print(f"\n{notebook}: ran in {t_run:.1f} s, {len(checks)} widget(s): "
          + "; ".join(f"{c.control} -> {c.readout_after!r} ({c.seconds:.1f} s)" for c in checks))
