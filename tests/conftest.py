"""Project-wide pytest set-up: the seed-equation map plugin and shared fixtures.

Seed map
--------
A test that numerically checks seed equations says so with
``@pytest.mark.seed_eq("A.1", "A.2")``.  With ``--seedmap-json=FILE`` the labels of the
marked tests that *passed* are written to FILE at the end of the session, and the
summary line ``N of 137 seed equations checked`` is printed in the terminal summary.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from helpers.seedmap import summary, validate_labels  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

_checked: set[str] = set()
_claimed: set[str] = set()


def pytest_addoption(parser):
    parser.addoption("--seedmap-json", default=None,
                     help="write the seed equations checked by passing tests to this JSON file")


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "seed_eq(*labels): the test numerically checks the named seed equations")


def _labels(item) -> tuple[str, ...]:
    labels = []
    for mark in item.iter_markers(name="seed_eq"):
        labels.extend(mark.args)
    return tuple(labels)


def pytest_collection_modifyitems(config, items):
    # A typo in a marker label is a test-suite bug: fail at collection, not silently.
    for item in items:
        labels = _labels(item)
        if labels:
            try:
                validate_labels(labels)
            except ValueError as exc:
                raise pytest.UsageError(f"{item.nodeid}: seed_eq marker: {exc}") from None
            _claimed.update(labels)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if report.when == "call" and report.passed and not hasattr(report, "wasxfail"):
        _checked.update(_labels(item))


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    if _claimed:
        terminalreporter.write_sep("-", "seed map")
        terminalreporter.write_line(summary(_checked))


def pytest_sessionfinish(session, exitstatus):
    path = session.config.getoption("--seedmap-json")
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(
            {"checked": sorted(_checked), "claimed": sorted(_claimed)}, indent=1))


@pytest.fixture
def rng(request):
    """A fresh, explicitly seeded generator per test (seed 20261213 unless parametrized)."""
    seed = getattr(request, "param", 20261213)
    return np.random.default_rng(seed)


@pytest.fixture(scope="session")
def seed_text():
    """The seed's full text, or skip when the shared seed is not beside the project."""
    candidates = []
    if os.environ.get("SEED_TEXT"):
        candidates.append(Path(os.environ["SEED_TEXT"]))
    candidates += sorted((ROOT.parent / "shared" / "seed").glob("*.txt"))
    for path in candidates:
        if path.is_file():
            return path.read_text(encoding="utf-8")
    pytest.skip("seed text not found (set SEED_TEXT=path/to/seed.txt to enable)")
