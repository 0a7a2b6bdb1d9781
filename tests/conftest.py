"""Project-wide pytest set-up: the seed-equation map plugin and shared fixtures.

Seed map
--------
A test that numerically checks seed equations says so with
``@pytest.mark.seed_eq("A.1", "A.2")``.  With ``--seedmap-json=FILE`` the labels of the
marked tests that *passed* are written to FILE at the end of the session, and the
summary line ``N of 137 seed equations checked`` is printed in the terminal summary.

Hypothesis
----------
The property-based tests (``tests/test_properties.py``) take their settings from one profile,
registered here: ``"ci"`` (the default, what ``make test FULL=1`` and CI run) is **derandomized** --
the same examples on every run and machine, no example database -- with :data:`HYPOTHESIS_EXAMPLES`
examples per property; ``"quick"`` (``make test``) the same with a quarter of them; ``HYPOTHESIS_PROFILE=explore`` draws fresh random examples (ten times as
many) to hunt for new counterexamples locally.

Slow tests: the two tiers
-------------------------
``make test`` runs the **quick tier**, ``-m "not slow"``: what a contributor runs before each commit,
within minutes. ``make test FULL=1`` (what ``.ci/run`` calls) runs everything. A test is slow when it
is marked ``@pytest.mark.slow`` in its file, or when it is listed here, in :data:`SLOW_TESTS` (the
exhaustive sweeps over every widget and every figure, whose quick-tier share is a sample:
:data:`QUICK_SAMPLE` parameters of each) -- one list, so that the tier policy is read in one place.
A seed equation must stay checked in the quick tier too: a test listed here that carries a
``seed_eq`` marker is an error at collection.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from hypothesis import HealthCheck, settings

matplotlib.use("Agg")

#: Examples per hypothesis property in the CI profile (the figure the closing note of issue 20 gives).
HYPOTHESIS_EXAMPLES = 100
settings.register_profile("ci", max_examples=HYPOTHESIS_EXAMPLES, derandomize=True, database=None,
                          deadline=None, print_blob=True, suppress_health_check=[HealthCheck.too_slow])
#: The quick tier (``make test``) runs a quarter of them, also derandomized; ``make test FULL=1`` all.
settings.register_profile("quick", max_examples=HYPOTHESIS_EXAMPLES // 4, derandomize=True, database=None,
                          deadline=None, print_blob=True, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("explore", max_examples=10 * HYPOTHESIS_EXAMPLES, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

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
    config.addinivalue_line(
        "markers", "slow: a long test (see SLOW_TESTS in tests/conftest.py); make test FULL=1 and CI run it, "
                   "make test (-m 'not slow') skips it")


def _labels(item) -> tuple[str, ...]:
    labels = []
    for mark in item.iter_markers(name="seed_eq"):
        labels.extend(mark.args)
    return tuple(labels)


#: Test functions (by name) in the slow tier: ``{name: why}``. Measured with
#: ``pytest --durations=0 tests`` (seconds of the whole parametrized set, one core, 2026-12-16).
SLOW_TESTS = {
    "test_pooled_redraw_is_pixel_identical_to_a_fresh_figure": "every widget drawn 8 times (122 s)",
    "test_widget_at_random_combinations": "53 settings of every widget (92 s; marked in its file)",
    "test_every_control_changes_readout_or_figure": "every control of every widget moved (32 s)",
    "test_figures_are_readable_on_a_projector": "every figure of a chapter drawn and measured (91 s)",
    "test_quick_benchmark_runs_and_writes_the_table": "the benchmark suite in a subprocess (26 s)",
    "test_forgetting_try_this_interior_optimum_at_the_default_noise": "a sweep of 40 widget views (18 s)",
    "test_covariance_symmetric_psd_over_1e5_steps": "10^5 filter steps per form (12 s)",
    # the next ones: >= 4.5 s each in the quick tier (pytest --durations=60 -m "not slow", one core, the
    # other core busy; 2-core Xeon 2.0 GHz, 2026-12-16): 147 s of its 416 s
    "test_widget_at_every_corner": "every widget at every corner of its sliders, drawn and measured (about 110 s)",
    "test_widget_moves_and_random_settings_give_finite_one_line_readouts": "ch. 3's widgets at random settings (13 s)",
    "test_ml_estimate_of_R_is_within_its_cramer_rao_band_over_seeded_trials": "seeded ML trials (12 s)",
    "test_surface_complement_and_pd_figures_on_a_projector": "ch. 12's surfaces drawn and measured (12 s)",
    "test_figures_build_and_are_readable_on_a_projector": "ch. 9's figures drawn and measured (9 s)",
    "test_nees_band_false_alarm_rate": "Monte Carlo of the NEES band (9 s)",
    "test_static_figures_build_and_are_readable_on_a_projector": "ch. 11's figures drawn and measured (8 s)",
    "test_resampling_variance_ordering_exact_and_monte_carlo": "resampling Monte Carlo (6 s)",
    "test_widget_corners_give_no_exception_and_finite_readouts": "ch. 9's widget corners (6 s)",
    "test_recursive_ml_consistent_and_posterior_els": "long RML/ELS runs (5 s)",
    "test_qr_widget_mistuning_is_visible": "ch. 10's Q/R widget at mistuned settings (5 s)",
    "test_parser_gives_valid_rules_or_positioned_value_errors": "rule-parser fuzzing (5 s)",
    "test_static_figures_build_with_labels": "ch. 3's figures (5 s)",
    "test_joint_ml_of_q_and_r_recovers_both": "joint ML of Q and R (5 s)",
}
#: Parametrized slow tests keep this many parameters (the first, in collection order) in the quick tier.
QUICK_SAMPLE = 2


def _mark_slow_tier(items):
    seen: dict[str, int] = {}
    for item in items:
        name = getattr(item, "originalname", item.name)
        if name not in SLOW_TESTS or item.get_closest_marker("slow"):
            continue
        seen[name] = seen.get(name, 0) + 1
        if not hasattr(item, "callspec") or seen[name] > QUICK_SAMPLE:
            if item.get_closest_marker("seed_eq"):
                raise pytest.UsageError(f"{item.nodeid}: checks seed equations, so it cannot be in the slow "
                                        "tier (SLOW_TESTS in tests/conftest.py): the quick tier must check them too")
            item.add_marker(pytest.mark.slow(reason=SLOW_TESTS[name]))


def pytest_collection_modifyitems(config, items):
    _mark_slow_tier(items)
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
