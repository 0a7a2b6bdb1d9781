"""Run the benchmark suite: ``make bench`` (or ``PYTHONPATH=tests .venv/bin/python -m benchmarks``).

    python -m benchmarks            full run; writes tests/benchmarks/RESULTS.md and tests/benchmarks/scaling.png
    python -m benchmarks --quick    tiny problems, one repeat, one notebook: checks that the code runs
                                    (no browser latency: that needs JupyterLab and Chromium)
    python -m benchmarks --out F    write the markdown to F instead (F = "-": print only)

Everything runs in this one process (the notebooks in pytest subprocesses, as ``make test``
runs them), with the environment ``make`` gives it and nothing changed: no thread-count
variables are set or unset; the BLAS thread pool in use is recorded in the results (the
scaling study alone limits OpenBLAS to one thread while it runs, see ``benchmarks.scaling``).

The yardstick (``benchmarks.yardstick``) is timed first and then again beside everything:
before and after each block of cases, in every round of the widget timings, and before and
after each notebook.  Absolute budgets are judged on the time normalised by it; the ratio
targets need no normalisation (both sides run in the same block, in alternation).
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

from benchmarks import cases, longruns, notebooks, widgets, yardstick
from benchmarks.common import fmt_time, markdown_table

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def chapter_case_modules():
    """Every ``bench_<topic>.py`` beside this file: each defines ``cases(quick) -> list[Case]``."""
    import importlib

    return [importlib.import_module(f"benchmarks.{p.stem}") for p in sorted(HERE.glob("bench_*.py"))]


def machine() -> list[str]:
    """Markdown bullet lines: machine, Python, library versions, BLAS and its thread count."""
    import importlib.metadata as md

    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = []
    for dist in ("numpy", "scipy", "matplotlib", "ipywidgets", "filterpy", "control", "scikit-fuzzy", "cvxpy"):
        try:
            versions.append(f"{dist} {md.version(dist)}")
        except md.PackageNotFoundError:
            versions.append(f"{dist} (not installed)")
    blas = "threadpoolctl not installed"
    try:
        from threadpoolctl import threadpool_info

        blas = "; ".join(f"{p.get('internal_api')} {p.get('version')} ({p.get('threading_layer', '-')}), "
                         f"{p.get('num_threads')} threads" for p in threadpool_info()) or "none loaded"
    except ImportError:
        pass
    env = ", ".join(f"{k}={os.environ.get(k, 'unset')}" for k in
                    ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "MPLBACKEND"))
    try:
        commit = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=ROOT, capture_output=True,
                                text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    return [f"- date (UTC): {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M}; commit {commit}",
            f"- machine: {platform.machine()}, {cpu}, {os.cpu_count()} logical CPUs, {platform.platform()}",
            f"- load average (1, 5, 15 min) at start: " + ", ".join(f"{v:.2f}" for v in os.getloadavg()),
            f"- Python {platform.python_version()}; " + ", ".join(versions),
            f"- BLAS: {blas}",
            f"- environment: {env} (as `make` sets it; nothing else changed)"]


def _timed(label: str, fn):
    """Run ``fn()`` and print its wall and CPU time (this process's) beside the label."""
    print(f"running {label} ...", end=" ", flush=True)
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    print(f"{time.perf_counter() - t0:.1f} s wall, {time.process_time() - c0:.1f} s CPU", flush=True)
    return out


def _block(ys: yardstick.Yardstick, label: str, fn, k: int) -> list:
    """Run one block of cases between ``k`` yardstick samples before and ``k`` after; a case
    that brought no yardstick of its own gets the median of these."""
    def run():
        beside = ys.sample(k)
        rows = fn()
        return rows, beside + ys.sample(k)

    rows, beside = _timed(label, run)
    y = statistics.median(beside)
    for c in rows:
        if c.yardstick is None:
            c.yardstick = y
    return rows


def yardstick_markdown(ys: yardstick.Yardstick, parts: dict, load_end) -> list[str]:
    """The yardstick section: the reference, the budgets, this run's samples."""
    q = statistics.quantiles(ys.samples, n=4) if len(ys.samples) > 1 else [ys.median] * 3
    return ["## Yardstick", "",
            "A fixed workload like a widget callback's (`benchmarks.yardstick`: a pure-Python loop, small NumPy "
            "calls, one Agg draw of a fixed two-panel figure to PNG), timed in this run before and after every "
            "block of cases, in every round of the widget timings and around every notebook. Every absolute "
            "budget is stated for the **reference machine, on which the yardstick takes "
            f"{fmt_time(yardstick.REFERENCE)}**; a time `t` measured beside yardstick samples of median `y` is "
            f"judged as `t x {fmt_time(yardstick.REFERENCE)} / y` (the *normalised* column).", "",
            "| budget (reference machine) | seconds |", "|---|---|",
            *[f"| {k} | {fmt_time(v)} |" for k, v in yardstick.BUDGETS.items()], "",
            f"- this run: {len(ys.samples)} yardstick samples, min {fmt_time(min(ys.samples))}, quartiles "
            f"{fmt_time(q[0])} / {fmt_time(q[1])} / {fmt_time(q[2])}, max {fmt_time(max(ys.samples))} "
            f"(this machine ran at about {q[1] / yardstick.REFERENCE:.1f}x the reference machine's time)",
            "- its parts (median of 5 runs each, at the start): " + ", ".join(f"{k} {fmt_time(v)}" for k, v in parts.items()),
            "- load average (1, 5, 15 min) at the end: " + ", ".join(f"{v:.2f}" for v in load_end), ""]


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes, one repeat: check that the code runs")
    ap.add_argument("--out", help="markdown file to write ('-' = print only); default: tests/benchmarks/RESULTS.md "
                                  "(full) or print only (quick)")
    ap.add_argument("--no-notebooks", action="store_true", help="skip the notebook timings")
    ap.add_argument("--notebook", action="append", metavar="PATH",
                    help="time this notebook instead of the manifest's (repeatable; the unit test passes a "
                         "one-cell notebook, so that no chapter notebook runs twice in `make test`)")
    ap.add_argument("--no-scaling", action="store_true", help="skip the scaling study")
    ap.add_argument("--no-browser", action="store_true",
                    help="skip the widget latency in headless Chromium (benchmarks.browser; never in --quick)")
    ap.add_argument("--no-longruns", action="store_true", help="skip the 10^5-step long runs (benchmarks.longruns)")
    ap.add_argument("--note", help="one line on the conditions of this run, printed under Machine "
                                   "(e.g. how a slower machine was emulated)")
    ap.add_argument("--only", help="comma-separated: run only these blocks (names as printed, e.g. "
                                   "ukf_cases,widget_cases,bench_mpc)")
    args = ap.parse_args(argv)
    out = args.out if args.out is not None else ("-" if args.quick else str(HERE / "RESULTS.md"))
    info = machine()      # before anything runs: the load average is the machine's, not ours
    if args.note:
        info.append(f"- conditions: {args.note}")
    t_start = time.perf_counter()
    ys = yardstick.Yardstick(quick=args.quick)
    parts = yardstick.parts_times(1 if args.quick else 5)
    k = 1 if args.quick else 3
    only = set(args.only.split(",")) if args.only else None

    def wanted(label):
        return only is None or label in only or label.removeprefix("benchmarks.") in only

    rows = []
    for fn in cases.ALL:
        if wanted(fn.__name__):
            rows += _block(ys, fn.__name__, lambda: fn(quick=args.quick), k)
    for module in chapter_case_modules():
        if wanted(module.__name__):
            rows += _block(ys, f"{module.__name__}.cases", lambda: module.cases(quick=args.quick), k)
    if wanted("widget_cases"):
        rows += _timed("widget_cases", lambda: widgets.widget_cases(quick=args.quick, yardstick=ys))
    if not args.no_browser and not args.quick and wanted("browser_cases"):
        from benchmarks import browser      # the browser suite's driver; skipped (with why) without Chromium

        rows += _block(ys, "browser_cases", lambda: browser.browser_cases(quick=False), k)
    if not args.no_notebooks and wanted("notebook_cases"):
        rows += _timed("notebook_cases", lambda: notebooks.notebook_cases(quick=args.quick, notebooks=args.notebook,
                                                                           yardstick=ys))
    scal = None
    if not args.no_scaling and wanted("scaling"):
        from benchmarks import scaling

        scal = _timed("scaling", lambda: scaling.run_scaling(quick=args.quick))
    long_rows = None
    if not args.no_longruns and wanted("longruns"):
        long_rows = _timed("longruns", lambda: longruns.run_long(quick=args.quick))
    ys.sample(k)
    load_end = os.getloadavg()
    elapsed = time.perf_counter() - t_start
    table = markdown_table(rows)
    missed = [c for c in rows if c.verdict == "MISSED"]
    met = sum(c.verdict == "met" for c in rows)
    ysec = yardstick_markdown(ys, parts, load_end)
    print()
    print("\n".join(ysec))
    print(table)
    print()
    if scal is not None:
        print(scaling.scaling_markdown(scal))
    long_md = longruns.longruns_markdown(long_rows) if long_rows else None
    if long_md:
        print(long_md)
    long_missed = [r for r in long_rows or [] if r["verdict"] == "MISSED"]
    print(f"\n{len(rows)} cases, {met} targets met, {len(missed)} missed"
          f"{': ' + '; '.join(c.name for c in missed) if missed else ''} ({elapsed:.0f} s); yardstick median "
          f"{fmt_time(ys.median)} over {len(ys.samples)} samples"
          + (f"; long runs: {len(long_rows) - len(long_missed)} of {len(long_rows)} met" if long_rows else ""))
    if out != "-":
        path = Path(out)
        if not args.quick and scal is not None:
            scaling.scaling_figure(scal).savefig(path.parent / "scaling.png", dpi=100)
        text = ["# Benchmark results", "",
                f"Generated by `make bench{' QUICK=1' if args.quick else ''}` "
                f"(`python -m benchmarks`) in {elapsed:.0f} s; regenerate and commit it with the code it measures.",
                "Times are min / median over repeated runs in one process; ratio = ours / reference on medians "
                "(below 1: ours is faster). A verdict is `met` or `MISSED` against the target the chapter issue "
                "sets, `report` where there is none. A ratio target is judged as measured (both sides in the "
                "same run); an absolute budget on the *normalised* time (see *Yardstick*).", "",
                "## Machine", "", *info, "", *ysec, "## Cases", "", table, "",
                f"**{met} targets met, {len(missed)} missed**"
                + (": " + "; ".join(c.name for c in missed) if missed else "."), "",
                *([scaling.scaling_markdown(scal), ""] if scal is not None else []),
                *([long_md] if long_md else [])]
        path.write_text("\n".join(text))
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
