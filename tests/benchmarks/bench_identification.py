"""Benchmark for chapter 7 (not collected by pytest).

    .venv/bin/python tests/benchmarks/bench_identification.py

1. RLS with n = 20 parameters over 10^5 samples: cost per sample, against re-solving the
   batch LS problem (7.12) when a sample arrives (the cost of one batch solve on k rows,
   for several k) -- the ratio is the speed-up of recursion.
2. Scaling of the RLS cost per sample in n (O(n^2) flops; Python overhead dominates for small n).
3. Widget callbacks (compute + figure construction, no rendering): must stay <= 150 ms.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from helpers import adaptive as ad  # noqa: E402
from helpers import identification as idf  # noqa: E402
from timing import best_of  # noqa: E402


def main():
    rng = np.random.default_rng(0)
    n, N = 20, 100_000
    Phi = rng.standard_normal((N, n))
    y = Phi @ rng.standard_normal(n) + 0.1 * rng.standard_normal(N)

    t_rls = best_of(lambda: idf.rls(Phi, y, store_P=False), repeat=1)
    per_sample = t_rls / N
    print(f"1. RLS, n = {n}, N = {N}: total {t_rls:.2f} s, {1e6 * per_sample:.1f} us per sample")
    print(f"   {'k rows':>8} {'one batch solve':>16} {'ratio batch / RLS step':>24}")
    for k in (1_000, 10_000, 100_000):
        t_b = best_of(lambda: idf.ls_estimate(Phi[:k], y[:k]), repeat=5)
        print(f"   {k:8d} {1e3 * t_b:13.3f} ms {t_b / per_sample:24.0f}")
    print("   re-solving at every sample would cost sum_k of the above: O(N^2 n^2) against RLS's O(N n^2).")

    print("\n2. RLS cost per sample against n (N = 20000)")
    print(f"   {'n':>4} {'us/sample':>10} {'ratio to n=5':>13}")
    base = None
    for nn in (5, 10, 20, 40, 80):
        P2 = rng.standard_normal((20_000, nn))
        y2 = P2 @ np.ones(nn)
        t = best_of(lambda: idf.rls(P2, y2, store_P=False), repeat=1) / 20_000
        base = base or t
        print(f"   {nn:4d} {1e6 * t:10.1f} {t / base:13.2f}")

    print("\n3. widget callbacks (best of 3): compute + figure construction, and with PNG rendering")
    cases = {
        "forgetting_view(0.95)": lambda: idf.forgetting_view(0.95),
        "forgetting_view(0.80)": lambda: idf.forgetting_view(0.8),
        "projection_view(1.0, 0.1)": lambda: idf.projection_view(1.0, 0.1),
        "mras_view(1, 1)": lambda: ad.mras_view(1.0, 1.0),
        "mras_view(100, 1)": lambda: ad.mras_view(100.0, 1.0),
        "mras_view(20, 2)": lambda: ad.mras_view(20.0, 2.0),
        "mras_view(100, 3)": lambda: ad.mras_view(100.0, 3.0),
        "mras_view(5, 3)": lambda: ad.mras_view(5.0, 3.0),
    }
    import io

    def rendered(fn):
        def run():
            fn().figure.savefig(io.BytesIO(), format="png")
        return run

    print(f"   {'view':28} {'compute ms':>10} {'+ render ms':>12} {'budget':>7}")
    worst = 0.0
    for name, fn in cases.items():
        t, t_r = best_of(fn), best_of(rendered(fn))
        worst = max(worst, t_r)
        print(f"   {name:28} {1e3 * t:10.1f} {1e3 * t_r:12.1f} {'ok' if t_r <= 0.150 else 'OVER':>7}")
    print(f"   worst (with rendering) {1e3 * worst:.1f} ms of 150 ms")


if __name__ == "__main__":
    main()
