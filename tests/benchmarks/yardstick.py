"""The yardstick: a fixed workload like a widget callback's, timed in the same run as what it measures.

Absolute budgets (a widget callback within 150 ms, a notebook under nbval within 20 s, a widget's
first draw within 500 ms) are true of one machine only. They are stated once, here, for the
**reference machine**: the one on which this yardstick takes :data:`REFERENCE` seconds. A time
``t`` measured beside yardstick samples of median ``y`` is *normalised* to that machine as
``t * REFERENCE / y``, and the verdict compares the normalised time with the budget, i.e.
``t / y <= budget / REFERENCE``. On a machine three times slower (or three times as loaded)
``t`` and ``y`` both grow about threefold and the verdict stays.

The workload has the three parts a widget callback spends its time on, each fixed and
deterministic, and independent of ``helpers`` (so that it does not drift with the code it
measures):

1. **pure Python**: a loop of :data:`PY_LOOP` integer additions and attribute-free function calls;
2. **small NumPy calls**: :data:`NP_CALLS` rounds of 3 x 3 and 50-element array operations (a
   product, a solve, a reduction, slicing and stacking), the per-call overhead that dominates
   the helpers' views;
3. **one matplotlib Agg draw**: a fixed two-panel figure (two 400-point lines per panel, labels,
   title, grid, legend) drawn and written to PNG in memory.

The reference time was measured with ``python -m benchmarks.yardstick`` on the machine of the
budgets (2 vCPU AMD EPYC, Python 3.11, numpy 2.4, matplotlib 3.10: the machine of
``tests/benchmarks/RESULTS.md`` where issues 3-8 set them), as the lower quartile of 200 samples
taken while the machine was shared (the quiet samples: those that ran with a core to themselves).
"""

from __future__ import annotations

import io
import statistics
import time

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: Yardstick seconds on the reference machine (the machine every absolute budget is stated for).
REFERENCE = 0.060

#: The absolute budgets, on the reference machine (seconds).
BUDGETS = {
    "widget callback": 0.150,      # issues 3-6: each widget callback, rendering included
    "widget first draw": 0.500,    # a widget appearing (a fresh figure; fonts, ticks and layout built)
    "notebook under nbval": 20.0,  # issue 8: one notebook under nbval, pytest and kernel start included
    "make test": 300.0,            # issue 21: the quick tier, warm, with all fourteen notebooks
}

PY_LOOP = 200_000
NP_CALLS = 800
_RNG = np.random.default_rng(2021)
_A = _RNG.standard_normal((3, 3)) + 3 * np.eye(3)
_B = _RNG.standard_normal((3, 2))
_V = _RNG.standard_normal(50)
_T = np.linspace(0.0, 10.0, 400)
_CURVES = (np.sin(_T), np.cos(1.3 * _T) * np.exp(-0.1 * _T), np.sin(0.7 * _T) ** 2, 0.5 * np.tanh(_T - 5))


def _python_part() -> int:
    def step(s, i):
        return s + (i & 7)

    s = 0
    for i in range(PY_LOOP):
        s = step(s, i)
    return s


def _numpy_part() -> float:
    acc = 0.0
    A, B, v = _A, _B, _V
    for _ in range(NP_CALLS):
        X = np.linalg.solve(A, B)
        M = A @ X
        w = v[1:] - v[:-1]
        acc += float(M.sum()) + float(np.abs(w).max())
        v = np.concatenate([v[1:], v[:1]])
    return acc


def _draw_part() -> int:
    fig = Figure(figsize=(9.0, 3.5), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    for k, ax in enumerate(axes):
        ax.plot(_T, _CURVES[2 * k], label="first")
        ax.plot(_T, _CURVES[2 * k + 1], "--", label="second")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("value (1)")
        ax.set_title(f"panel {k + 1}")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right")
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.tell()


PARTS = (("pure Python", _python_part), ("small NumPy calls", _numpy_part), ("Agg draw to PNG", _draw_part))


def run_once() -> float:
    """Seconds of one yardstick run (the three parts in order)."""
    t0 = time.perf_counter()
    for _, part in PARTS:
        part()
    return time.perf_counter() - t0


def warm_up() -> None:
    """Imports, font cache and first-draw caches, before any sample is taken."""
    for _ in range(2):
        run_once()


class Yardstick:
    """Yardstick samples taken during a run; :meth:`sample` interleaves them with measurements.

    ``quick=True`` (the smoke run, whose timings mean nothing) times the workload once and
    repeats that value for every later sample, so that the harness runs without the cost.
    """

    def __init__(self, quick: bool = False) -> None:
        self.samples: list[float] = []
        self.quick = quick
        run_once() if quick else warm_up()

    def sample(self, k: int = 1) -> list[float]:
        """Take ``k`` samples now; return them (they are also kept for the run's summary)."""
        if self.quick and self.samples:
            out = [self.samples[0]] * k
        else:
            out = [run_once() for _ in range(k)]
        self.samples += out
        return out

    @property
    def median(self) -> float:
        return statistics.median(self.samples)


def normalised(t: float, y: float) -> float:
    """``t`` measured beside yardstick median ``y``, as seconds on the reference machine."""
    return t * REFERENCE / y


def parts_times(repeat: int = 5) -> dict[str, float]:
    """Median seconds of each part (for the results: what the yardstick is made of on this machine)."""
    out = {}
    for name, part in PARTS:
        ts = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            part()
            ts.append(time.perf_counter() - t0)
        out[name] = statistics.median(ts)
    return out


def judge(name: str, t: float, y: float) -> str:
    """One line: ``t`` seconds measured on a machine whose yardstick median is ``y``, normalised
    to the reference machine and compared with ``BUDGETS[name]``."""
    tn, budget = normalised(t, y), BUDGETS[name]
    return (f"{name}: {t:.0f} s here; yardstick {y * 1e3:.0f} ms here, {REFERENCE * 1e3:.0f} ms on the reference "
            f"machine (x{y / REFERENCE:.1f}); normalised {tn:.0f} s against the budget {budget:.0f} s: "
            + ("met" if tn <= budget else "MISSED"))


if __name__ == "__main__":   # PYTHONPATH=tests python -m benchmarks.yardstick [samples]
    import sys

    if sys.argv[1:2] == ["--median"]:          # make test: the median of k samples, in seconds
        ys = Yardstick()
        ys.sample(int(sys.argv[2]))
        print(f"{ys.median:.4f}")
        sys.exit(0)
    if sys.argv[1:2] == ["--judge"]:           # make test: --judge NAME SECONDS YARDSTICK_SECONDS
        print(judge(sys.argv[2], float(sys.argv[3]), float(sys.argv[4])))
        sys.exit(0)
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 50
    warm_up()
    ts = sorted(run_once() for _ in range(n))
    q = statistics.quantiles(ts, n=4)
    print(f"{n} samples: min {ts[0] * 1e3:.1f} ms, lower quartile {q[0] * 1e3:.1f} ms, "
          f"median {q[1] * 1e3:.1f} ms, upper quartile {q[2] * 1e3:.1f} ms; parts (median of 5): "
          + ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in parts_times().items()))
