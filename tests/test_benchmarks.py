"""The benchmark code itself must not rot: ``make bench QUICK=1`` runs and produces the table.

Only that it runs and what it prints are checked here, never the timings (those are
measured by ``make bench`` and reported in tests/benchmarks/RESULTS.md); plus the rules that
turn timings into verdicts (yardstick normalisation, the two-term scaling fit), on made-up
numbers.

The smoke run times a one-cell notebook of its own instead of a chapter notebook: every
chapter notebook already runs under nbval in ``make test``, and running one a second time here
cost about as much as the rest of this test.
"""

import os
import subprocess
import sys
from pathlib import Path

import nbformat
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from benchmarks import longruns, scaling, yardstick  # noqa: E402
from benchmarks.common import Case, Stat  # noqa: E402


def test_quick_benchmark_runs_and_writes_the_table(tmp_path):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("print(1 + 1)", outputs=[
        nbformat.v4.new_output("stream", name="stdout", text="2\n")], execution_count=1)]
    tiny = tmp_path / "tiny.ipynb"
    nbformat.write(nb, tiny)
    out = tmp_path / "RESULTS.md"
    env = {**os.environ, "PYTHONPATH": str(ROOT / "tests")}
    proc = subprocess.run([sys.executable, "-m", "benchmarks", "--quick", "--out", str(out), "--notebook", str(tiny)],
                          cwd=ROOT, capture_output=True, text=True, timeout=900, env=env)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    text = out.read_text()
    assert ("| case | ours (min / median) | reference (min / median) | ratio | "
            "normalised median (yardstick beside it) | target | verdict |") in text
    for needle in ("KF step", "UKF step, 3-state", "UKF step, n=10", "vibration FIS surface", "DARE", "CARE",
                   "finite-horizon LQR", "RLS update per sample", "callback at defaults", "first draw",
                   "tiny.ipynb under nbval", "## Yardstick", "## Scaling", "- BLAS:", "- machine:",
                   "(ref. machine)", "## Long runs (issue 20)"):
        assert needle in text, needle
    from helpers.manifest import all_widgets

    from benchmarks.widgets import QUICK_WIDGETS

    timed = [f"{c.notebook}.{w.name} callback at defaults" for c, w in all_widgets()]
    assert all(t in text for t in timed[:QUICK_WIDGETS]) and not any(t in text for t in timed[QUICK_WIDGETS:])
    assert "targets met" in proc.stdout
    assert "long runs met the target.**" in text and "MISSED |" not in text.split("## Long runs")[1]
    # every bench_<topic>.py module is wired in and ran
    for p in sorted((ROOT / "tests" / "benchmarks").glob("bench_*.py")):
        assert f"running benchmarks.{p.stem}.cases" in proc.stdout, p.stem
    # every case with an absolute budget carries the yardstick it is judged by
    for line in text.splitlines():
        if "(ref. machine)" in line and line.startswith("| "):
            assert line.split(" | ")[4] != "-", line


def test_absolute_verdict_is_the_same_on_machines_three_times_apart():
    budget = yardstick.BUDGETS["widget callback"]
    for factor in (1.0, 3.0, 1 / 3):       # the machine (or its load) scales both times alike
        y = yardstick.REFERENCE * factor
        fast = Case("g", "fast", Stat([0.9 * budget * factor]), target=("seconds<=", budget), yardstick=y)
        slow = Case("g", "slow", Stat([1.1 * budget * factor]), target=("seconds<=", budget), yardstick=y)
        assert (fast.verdict, slow.verdict) == ("met", "MISSED"), factor
        assert fast.normalised == pytest.approx(0.9 * budget)
    with pytest.raises(ValueError, match="yardstick"):
        Case("g", "bare", Stat([0.1]), target=("seconds<=", budget)).verdict


def test_two_term_fit_finds_the_asymptotic_exponent_under_a_fixed_cost():
    sizes = np.array([2, 4, 8, 16, 32, 64, 128, 256], float)
    times = 200e-6 + 2e-9 * sizes ** 3          # the fixed cost dominates up to n ~ 46
    fit = scaling.fit_two_term(sizes, times)
    assert fit["p"] == pytest.approx(3.0, abs=0.02)
    assert fit["c"] == pytest.approx(200e-6, rel=0.05)
    assert scaling._status(fit, 3.0) == "matches"
    # a plain slope over the largest half is below 3 here: the verdict the two-term fit replaces
    sl = scaling.fit_slice(len(sizes))
    assert scaling.fit_exponent(sizes[sl], times[sl]) < 2.9
    # where the asymptotic term is still small at the largest size, no verdict is guessed
    flat = 1e-3 + 1e-9 * sizes ** 2
    assert scaling._status(scaling.fit_two_term(sizes, flat), 2.0) == "inconclusive"


def test_a_long_run_that_hands_back_an_indefinite_matrix_silently_is_missed():
    bad = np.stack([np.eye(2), np.diag([1.0, -1.0])])
    assert longruns._row("P", "p", 2, None, [], 0.0, stack=bad)["verdict"] == "MISSED"
    assert longruns._row("P", "p", 2, None, ["P: ... at step 1"], 0.0, stack=bad)["verdict"] == "met"
    assert longruns._row("P", "p", 2, "P: refused at step 1", [], 0.0)["verdict"] == "met"
    inf = np.stack([np.eye(2), np.full((2, 2), np.inf)])
    assert longruns._row("P", "p", 2, None, [], 0.0, stack=inf)["verdict"] == "MISSED"
    assert longruns._row("P", "p", 2, None, [], 0.0, min_eig=-1e-3)["verdict"] == "MISSED"


def test_make_test_judge_line_normalises_by_the_yardstick():
    # 600 s beside a yardstick 5x the reference's -> 120 s on the reference machine: within 300 s
    line = yardstick.judge("make test", 600.0, 5 * yardstick.REFERENCE)
    assert line.startswith("make test: 600 s here;") and "(x5.0)" in line and "normalised 120 s" in line
    assert line.endswith(": met")
    assert yardstick.judge("make test", 2000.0, yardstick.REFERENCE).endswith(": MISSED")


def _results(path, rows, machine="x86_64, test CPU"):
    head = ["# Benchmark results", "", "## Machine", "", f"- machine: {machine}", "- conditions: made up", "",
            "## Yardstick", "", "- this run: 3 yardstick samples", "", "## Cases", "",
            "| case | ours (min / median) | reference (min / median) | ratio | "
            "normalised median (yardstick beside it) | target | verdict |", "|---|---|---|---|---|---|---|"]
    path.write_text("\n".join(head + [f"| {n} (note {k}) | 1 us / 1 us | {ref}: 1 us / 1 us | {r} | - | ratio <= 1 | {v} |"
                                      for k, (n, ref, r, v) in enumerate(rows)]) + "\n\n## Scaling\n\n| x | y |\n")


def test_compare_lists_the_cases_whose_verdicts_differ(tmp_path):
    from benchmarks import compare

    a, b = tmp_path / "a.md", tmp_path / "b.md"
    _results(a, [("KF step", "filterpy", "0.9", "met"), ("DARE", "scipy", "0.5", "report"),
                 ("MPC overhead", "raw", "0.8", "met"), ("only in a", "x", "0.1", "met")])
    _results(b, [("KF step", "filterpy", "1.1", "MISSED"), ("DARE", "scipy", "0.6", "report"),
                 ("MPC overhead", "raw", "0.9", "met")], machine="x86_64, other CPU")
    lines, n = compare.compare(a, b)
    text = "\n".join(lines)
    assert n == 1 and "judged cases in both: 2; same verdict: 1; different: 1" in text
    assert "**KF step** (filterpy), target ratio <= 1: A met (ratio 0.9" in text and "B MISSED (ratio 1.1" in text
    assert "judged in one file only (1): only in a" in text and "other CPU; made up" in text
    assert compare.main([str(a), str(a)]) == 0 and compare.main([str(a), str(b), "--markdown"]) == 1
