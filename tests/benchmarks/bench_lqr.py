"""Benchmark: finite-horizon LQR recursion (5.25)/(5.26) and the LQR widget callbacks.

Run:  .venv/bin/python tests/benchmarks/bench_lqr.py

1. n = 50, m = 5, N = 1000 with helpers.lqr.dlqr_finite (NumPy, only the loop over k in
   Python) against helpers.lqr.dlqr_finite_loops, a plain-Python implementation of the same
   equations (loops over matrix elements). The plain version takes ~seconds per step at
   n = 50, so it is timed on N_LOOP steps and compared per step.
2. Each widget view (compute + figure + PNG rendering) against the 150 ms budget.
"""

import io
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from helpers import lqr, optimization  # noqa: E402
from timing import best_of  # noqa: E402


def main():
    rng = np.random.default_rng(0)
    n, m, N, N_LOOP = 50, 5, 1000, 2
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    B = rng.standard_normal((n, m))
    Q, R, S_N = np.eye(n), np.eye(m), np.eye(n)
    t_vec = best_of(lambda: lqr.dlqr_finite(A, B, Q, R, S_N, N))
    t_loop = best_of(lambda: lqr.dlqr_finite_loops(A, B, Q, R, S_N, N_LOOP), repeat=1)
    per_vec, per_loop = t_vec / N, t_loop / N_LOOP
    print(f"finite-horizon LQR, n={n} m={m}")
    print(f"{'implementation':28} {'steps':>6} {'total (s)':>10} {'per step (ms)':>14}")
    print(f"{'dlqr_finite (NumPy)':28} {N:6d} {t_vec:10.3f} {1e3 * per_vec:14.3f}")
    print(f"{'dlqr_finite_loops (Python)':28} {N_LOOP:6d} {t_loop:10.3f} {1e3 * per_loop:14.3f}")
    print(f"speed-up per step: {per_loop / per_vec:.0f}x")
    print()
    print(f"{'widget view (incl. PNG render)':34} {'wall (ms)':>10} {'CPU (ms)':>9}  budget 150 ms")

    def render(view, *args):
        res = view(*args)
        res.figure.savefig(io.BytesIO(), format="png")

    for name, view, args in (("lqr.dlqr_view", lqr.dlqr_view, (1.0, 0.1, 0.1)),
                             ("lqr.clqr_view", lqr.clqr_view, (1.0, 0.1, 0.1)),
                             ("optimization.surface_view", optimization.surface_view, ())):
        render(view, *args)  # warm-up (imports, font cache)
        t = best_of(lambda: render(view, *args), repeat=5)
        c = best_of(lambda: render(view, *args), repeat=5, clock=time.process_time)
        print(f"{name:34} {1e3 * t:10.1f} {1e3 * c:9.1f}  {'ok' if t <= 0.150 else 'OVER'}")
    print("(best of 5; CPU time counts all threads of this process. On a loaded 2-core machine wall time")
    print(" varies by 2x between runs; OPENBLAS_NUM_THREADS=1 removes BLAS thread contention.)")


if __name__ == "__main__":
    main()
