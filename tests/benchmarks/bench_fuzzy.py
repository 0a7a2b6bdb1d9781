"""Benchmark: the vibration FIS surface (101 x 101) against scikit-fuzzy, and the widget redraw.

Run: .venv/bin/python tests/benchmarks/bench_fuzzy.py

* ours: one vectorized ``gensurf(fis, 101)`` call (10 201 points);
* skfuzzy point by point: ``ControlSystemSimulation`` with one scalar input pair per
  ``compute()``; timed on a seeded random subset of N_POINT grid points and scaled to 10 201
  (per-point cost is constant, so the scaling is linear);
* skfuzzy array mode: the whole grid as arrays in one ``compute()``;
* widget: ``vibration_view`` (membership functions, aggregated set, 31 x 31 surface) plus an
  Agg canvas draw, i.e. the full redraw after a slider release; also the inline-backend path
  (PNG encoding, ``bbox_inches=None`` as the notebook sets for the widget; the default
  ``"tight"`` adds a second layout pass, about +70 ms).
Targets: ratio point-by-point >= 100, ratio array-mode > 1, redraw <= 150 ms.
"""

import io
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402

from helpers import fuzzy as fz  # noqa: E402
from timing import best_of  # noqa: E402
from helpers.fuzzy_inference import gensurf  # noqa: E402
from test_fuzzy_inference import _skfuzzy_vibration  # noqa: E402

N_GRID, N_POINT = 101, 300


def main():
    warnings.simplefilter("ignore", DeprecationWarning)
    # the redraw is timed first, before scikit-fuzzy fills the heap with garbage
    def redraw():
        v = fz.vibration_view(method="centroid", frequency=0.2, amplitude=5.0, fine_b=0.16)
        FigureCanvasAgg(v.figure).draw()
    redraw()                  # warm-up (font cache)
    t_redraw = best_of(redraw, repeat=10)
    # CPU time of this process: excludes the time other processes hold the 2 cores
    t_redraw_cpu = best_of(redraw, repeat=10, clock=time.process_time)

    def redraw_png():  # what the inline backend does, with the notebook's bbox_inches=None
        v = fz.vibration_view(method="centroid", frequency=0.2, amplitude=5.0, fine_b=0.16)
        v.figure.savefig(io.BytesIO(), format="png")
    t_png = best_of(redraw_png, repeat=10)

    fis = fz.vibration_fis()
    F, A = np.meshgrid(np.linspace(0, 0.5, N_GRID), np.linspace(0, 10, N_GRID))
    t_ours = best_of(lambda: gensurf(fis, N_GRID))

    sim = _skfuzzy_vibration(101)
    idx = np.random.default_rng(0).choice(F.size, N_POINT, replace=False)

    def point_by_point():
        for k in idx:
            sim.input["torque_frequency"] = float(F.flat[k])
            sim.input["torque_amplitude"] = float(A.flat[k])
            sim.compute()
    t_point = best_of(point_by_point, repeat=1) * F.size / N_POINT

    sim_arr = _skfuzzy_vibration(101)

    def array_mode():
        sim_arr.input["torque_frequency"] = F.ravel()
        sim_arr.input["torque_amplitude"] = A.ravel()
        sim_arr.compute()
    t_array = best_of(array_mode, repeat=1)

    print(f"vibration FIS surface, {N_GRID}x{N_GRID} = {F.size} points")
    print(f"{'implementation':42s} {'time (s)':>10s} {'ratio':>9s}")
    print(f"{'ours: gensurf (vectorized)':42s} {t_ours:10.4f} {1.0:9.1f}")
    print(f"{'skfuzzy ControlSystemSimulation, per point':42s} {t_point:10.3f} {t_point / t_ours:9.1f}"
          f"   (timed on {N_POINT} points, scaled)")
    print(f"{'skfuzzy ControlSystemSimulation, array':42s} {t_array:10.3f} {t_array / t_ours:9.1f}")
    load = os.getloadavg()[0]
    print(f"widget redraw (view + Agg draw): {1000 * t_redraw:.0f} ms wall, {1000 * t_redraw_cpu:.0f} ms CPU "
          f"(target <= 150 ms; 1-min load average {load:.2f} on {os.cpu_count()} cores)")
    print(f"widget redraw as inline PNG (view + savefig png, bbox_inches=None): {1000 * t_png:.0f} ms wall")
    ok = t_point / t_ours >= 100 and t_array / t_ours > 1 and min(t_redraw, t_redraw_cpu) <= 0.150
    print("targets met" if ok else "TARGETS NOT MET")


if __name__ == "__main__":
    main()
