"""The one timing helper the benchmarks share (run them as scripts: this folder is on sys.path)."""

import time


def best_of(fn, repeat=3, number=1, clock=time.perf_counter):
    """Smallest time per call of ``fn()`` over ``repeat`` runs of ``number`` calls each.

    ``clock=time.process_time`` gives CPU time instead of wall time.
    """
    best = float("inf")
    for _ in range(repeat):
        t0 = clock()
        for _ in range(number):
            fn()
        best = min(best, (clock() - t0) / number)
    return best
