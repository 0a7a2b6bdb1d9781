"""Determinism of every notebook's text outputs, checked in the nbval run (issue 20).

nbval runs with ``--nbval-lax``: only the cells marked ``# NBVAL_CHECK_OUTPUT`` are compared with
their committed outputs, exactly. This plugin (``-p tests.nbval_outputs``, as ``make test`` and
``make nbtest`` load it) compares the text outputs of **every other cell** too: what the cell prints
(stdout/stderr), its displayed values' ``text/plain`` and any error, after the sanitizers of
``tests/nbval_sanitize.cfg`` (memory addresses, figure sizes, widget ids, round-off <= 1e-10).
Images and widget state are not text and are not compared (the pixel tests cover figures).

The committed notebook is the first execution (``make notebooks``), the nbval run the second, so a
cell whose text changes between two executions -- an unseeded random draw, a timing, set or dict
order, a memory address -- fails here, naming the cell and the first differing line.

Two executions on the *same* machine must agree exactly. On another machine (CI) the BLAS kernels
and SIMD paths differ and may move the last printed digit, so by default a printed number may
differ from the committed one by one unit in its last printed digit (``0.1235`` vs ``0.1234``,
``1.7e+16`` vs ``1.8e+16``), and a printed float of magnitude <= 1e-10 equals ``ROUNDOFF`` (``0.0``
on one machine is ``3e-17`` on another); every other character must agree. ``NB_OUTPUTS=exact`` turns the
tolerance off (``make determinism``: the check of issue 20, on the machine that executed the
notebooks). A cell marked ``# NBVAL_IGNORE_OUTPUT`` (alone on its line, as nbval requires) is not compared;
the few that need it -- round-off studies whose every digit depends on the BLAS -- say why in the
comment lines below the marker.

A cell that displays a widget is not compared: the widget's readout is printed into its Output
widget, which the committed notebook replaces by a placeholder line (``tests/nbtools.py``) and
nbval sees as the cell's own stream; the readouts are unit-tested headlessly (``tests/test_widgets.py`` and the chapter tests).

The terminal summary gives ``text outputs: N cells compared ...: I identical, R within last-digit
round-off, F differ; W widget cells not compared``, and how many figures were drawn to PNG and how many
shown as their text line only (the quick tier of ``make test`` draws none).
"""

from __future__ import annotations

import copy
import os
import re

import pytest

try:                                            # nbval is a runtime dependency; guard for clarity
    from nbval.plugin import IPyNbCell, coalesce_streams, find_comment_markers
except ImportError:                             # pragma: no cover - nbval is always installed
    IPyNbCell = None

#: As ``tests/nbtools.py`` commits a widget cell: its output replaced by this line.
WIDGET_MIME = "application/vnd.jupyter.widget-view+json"
WIDGET_PLACEHOLDER = "[interactive widget: run this cell in JupyterLab to use the sliders]"

#: A printed number: optional sign, digits with an optional fraction, optional exponent.
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")

_counts = {"widget": 0, "compared": 0, "identical": 0, "roundoff": 0, "differ": 0, "png": 0, "figure_text": 0}


def _count_figures(outputs) -> None:
    """Figures drawn to PNG, and figures shown as their text line only (the quick tier's kernels draw none:
    ``NB_IPYTHONDIR`` in the Makefile); the summary prints both, so a profile that did not load shows."""
    for out in outputs:
        data = out.get("data", {})
        if "image/png" in data:
            _counts["png"] += 1
        elif str(data.get("text/plain", "")).startswith("<Figure size"):
            _counts["figure_text"] += 1


def _exact() -> bool:
    return os.environ.get("NB_OUTPUTS", "").strip().lower() == "exact"


def text_outputs(outputs, sanitize) -> list[str]:
    """The comparable text of a cell's outputs: one string per output, sanitized."""
    texts = []
    for out in coalesce_streams(copy.deepcopy(list(outputs or []))):
        kind = out.get("output_type")
        if kind == "stream":
            texts.append(f"[{out.get('name')}]\n" + sanitize(out.get("text", "")))
        elif kind in ("execute_result", "display_data"):
            data = out.get("data", {})
            if "text/plain" in data and WIDGET_MIME not in data:
                texts.append("[value]\n" + sanitize(data["text/plain"]))
        elif kind == "error":
            texts.append(f"[error]\n{out.get('ename')}: " + sanitize(out.get("evalue", "")))
    return texts


def _unit(token: str) -> float:
    """One unit of the last printed digit of a number token (``"0.125"`` -> 0.001)."""
    mantissa, _, exponent = token.lower().partition("e")
    decimals = len(mantissa.split(".", 1)[1]) if "." in mantissa else 0
    return 10.0 ** (int(exponent or 0) - decimals)


def _roundoff(text: str) -> str:
    """Write every printed float of magnitude <= 1e-10 (``0.0`` included) as ``ROUNDOFF``, as the
    sanitizer does for the nonzero ones: one BLAS cancels exactly where another leaves 1e-17."""
    def sub(m):
        tok = m.group(0)
        return "ROUNDOFF" if any(c in tok for c in ".eE") and abs(float(tok)) <= 1e-10 else tok
    return NUMBER.sub(sub, text)


def same_text(a: str, b: str, tolerant: bool) -> bool | str:
    """``True`` if identical, ``"roundoff"`` if only numbers differ by a last-digit unit, else False."""
    if a == b:
        return True
    if not tolerant:
        return False
    a, b = _roundoff(a), _roundoff(b)
    if a == b:
        return "roundoff"
    if NUMBER.sub("#", a) != NUMBER.sub("#", b):
        return False
    for x, y in zip(NUMBER.findall(a), NUMBER.findall(b)):
        if x != y and abs(float(x) - float(y)) > 1.000001 * max(_unit(x), _unit(y)):
            return False
    return "roundoff"


def first_difference(a: str, b: str) -> str:
    la, lb = a.splitlines(), b.splitlines()
    for i, (x, y) in enumerate(zip(la, lb)):
        if x != y:
            return f"line {i + 1}:\n  committed: {y!r}\n  this run:  {x!r}"
    return f"the committed output has {len(lb)} lines, this run {len(la)}"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if IPyNbCell is None or not isinstance(item, IPyNbCell) or call.when != "call" or not report.passed:
        return
    if item.test_outputs is None:
        return
    _count_figures(item.test_outputs)
    if item.options.get("check"):                                 # compared by nbval itself
        return
    if dict(find_comment_markers(item.cell.source)).get("check") is False or item.cell.execution_count is None:
        return
    if (any(WIDGET_MIME in out.get("data", {}) for out in item.test_outputs)
            or any(out.get("data", {}).get("text/plain") == WIDGET_PLACEHOLDER for out in item.cell.outputs)):
        # A widget's printed readout goes to its Output widget: committed in the widget state, but
        # seen by nbval as the cell's own stream. Widget readouts are tested headlessly instead.
        _counts["widget"] += 1
        return
    ran, committed = text_outputs(item.test_outputs, item.sanitize), text_outputs(item.cell.outputs, item.sanitize)
    _counts["compared"] += 1
    verdicts = [same_text(x, y, not _exact()) for x, y in zip(ran, committed)]
    if len(ran) == len(committed) and all(verdicts):
        _counts["identical" if all(v is True for v in verdicts) else "roundoff"] += 1
        return
    _counts["differ"] += 1
    if len(ran) != len(committed):
        why = f"the committed cell has {len(committed)} text outputs, this run {len(ran)}"
    else:
        k = verdicts.index(False)
        why = first_difference(ran[k], committed[k])
    report.outcome = "failed"
    report.longrepr = (f"{item.name}: its text output differs from the committed one ("
                       f"{'exact' if _exact() else 'last-digit round-off allowed'}), {why}\n"
                       "Re-execution must reproduce every printed line: seed every random draw, print "
                       "no timings or addresses (see tests/nbval_outputs.py).")


def pytest_terminal_summary(terminalreporter):
    if _counts["compared"]:
        c = _counts
        terminalreporter.write_sep("-", "notebook text outputs")
        terminalreporter.write_line(
            f"text outputs: {c['compared']} cells compared with the committed ones "
            f"({'exact' if _exact() else 'last printed digit may differ'}): {c['identical']} identical, "
            f"{c['roundoff']} within last-digit round-off, {c['differ']} differ; "
            f"{c['widget']} widget cells not compared (their readouts are unit-tested)")
        terminalreporter.write_line(
            f"figures: {c['png']} drawn to PNG, {c['figure_text']} shown as their text line only (not drawn)")
