"""The bad-input table, generated from the code (issue 20).

Every public function of the algorithm modules (``helpers/*.py`` except the UI, registry and check
modules in :data:`NOT_ALGORITHMS`) is called with a string ``"abc"`` for every required argument --
what a new user typing into the wrong cell produces. It must raise ``ValueError`` whose message starts
with the name of one of its arguments (``"A: must be numeric ..."``). The test prints
``N of M public functions have bad-input cases``.

:data:`HAND_CASES` holds a hand-written case for the functions where a string is not the natural bad
input (an object, a callable, a label such as ``name``) or is valid input (a rule's text); a function
passes when its string case or its hand-written case does, and every hand-written case must pass.

:data:`KNOWN_GAPS` was a ratchet: it started at 113 functions (432 of 545: 55 that passed the input to
numpy unchecked, 58 that took objects, callables or names, or whose message named an argument the
signature does not have) and is empty now: 545 of 545. A new public function must pass, so the figure
stays M of M (issue 20).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
import warnings

import numpy as np
import pytest

import helpers

#: Modules that hold no algorithm: UI, registries, documentation and the checks themselves.
NOT_ALGORITHMS = {"widgets", "plotting", "manifest", "seedmap", "exercises", "validation", "chapters"}

#: ``module.function`` without a passing case yet (see the module docstring). Do not add to it: issue 20
#: emptied it (M of M); a new public function must pass, by the string case or a :data:`HAND_CASES` entry.
KNOWN_GAPS: set[str] = set()


#: Hand-written bad-input cases (``module.function`` -> a call of ``f`` with a bad argument), for the
#: functions where a string is not the natural bad input (objects, callables, generators, names) or
#: is valid input (a rule text). Checked by the same rule: ``ValueError`` naming an argument of ``f``.
HAND_CASES = {
    "adaptive_estimation.mode_probabilities": lambda f: f("mu", "abc"),   # name: the caller's label
    "classic.check_proper": lambda f: f("G", "abc"),
    "fuzzy_inference.tokenize": lambda f: f(42),                         # any string is tokenized
    "sampled_data.check_poly": lambda f: f("p", "abc"),
    # the natural mistakes with objects and callables (the string case passes for these too)
    "signals.classify_system": lambda f: f(lambda x: x, 0),              # a seed instead of a Generator
    "signals.fold": lambda f: f(np.arange(4.0)),                         # an array instead of a Signal
    "fuzzy_control.simulate_loop": lambda f: f(1.5),                     # a gain instead of a controller
    "fuzzy_sets.check_tnorm": lambda f: f(np.minimum(0.2, 0.3)),         # a value instead of the t-norm
    "numdiff.step_study": lambda f: f(1.0, 0.0, [1e-3]),                 # a number instead of estimate(h)
    "unscented.columnwise": lambda f: f(None),
    "mpc.violation": lambda f: f({"x": np.zeros((2, 1))}, F=[[1.0]], f=[1.0]),
    "graphs.format_components": lambda f: f([[0, 1], [2.5]]),            # a non-integer node
    "state_space.fmt_complex": lambda f: f([1.0, 2.0]),                  # two numbers, not one
    "matrix_algebra.format_table": lambda f: f([]),
    "kalman.consistency_verdict": lambda f: f(1.0, (0.5,)),              # a band needs (lo, hi)
}


def public_functions():
    """``(qualified name, function)`` of every public function defined in an algorithm module."""
    out = []
    for info in pkgutil.iter_modules(helpers.__path__):
        if info.name in NOT_ALGORITHMS:
            continue
        mod = importlib.import_module(f"helpers.{info.name}")
        for name, f in vars(mod).items():
            if not name.startswith("_") and inspect.isfunction(f) and f.__module__ == mod.__name__:
                out.append((f"{info.name}.{name}", f))
    return sorted(out, key=lambda item: item[0])


def required(f):
    return [p for p in inspect.signature(f).parameters.values()
            if p.default is inspect.Parameter.empty and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]


def raises_named(f, call) -> tuple[bool, str]:
    """Run ``call()``: (passes, what happened). It passes when it raises ``ValueError`` whose message
    starts with the name of an argument of ``f`` (or several, comma-separated)."""
    names = list(inspect.signature(f).parameters)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            call()
    except ValueError as exc:
        head = re.split(r"[:(\[]", str(exc), maxsplit=1)[0]
        named = [w.strip() for w in head.split(",")]
        ok = bool(named) and all(re.fullmatch(r"[A-Za-z_]\w*", w) for w in named) and any(w in names for w in named)
        return ok, str(exc)[:100]
    except Exception as exc:                                      # noqa: BLE001 - the table records it
        return False, f"{type(exc).__name__}: {str(exc)[:80]}"
    return False, "no error"


def bad_input_case(f) -> tuple[bool, str]:
    """Call ``f`` with ``"abc"`` for every required argument: (passes, what happened)."""
    params = required(f)
    args = ["abc" for p in params if p.kind is not p.KEYWORD_ONLY]
    kwargs = {p.name: "abc" for p in params if p.kind is p.KEYWORD_ONLY}
    return raises_named(f, lambda: f(*args, **kwargs))


FUNCTIONS = [(q, f) for q, f in public_functions() if required(f)]


def function_case(q, f) -> tuple[bool, str]:
    """The generic string case, or else the hand-written one of :data:`HAND_CASES`."""
    ok, what = bad_input_case(f)
    if not ok and q in HAND_CASES:
        ok, what = raises_named(f, lambda: HAND_CASES[q](f))
    return ok, what


def test_bad_input_table(capsys):
    results = {q: function_case(q, f) for q, f in FUNCTIONS}
    passing = sorted(q for q, (ok, _) in results.items() if ok)
    with capsys.disabled():
        print(f"\n{len(passing)} of {len(results)} public functions have bad-input cases "
              f"({len(KNOWN_GAPS)} known gaps listed in tests/test_bad_input_table.py)")
    new_gaps = {q: what for q, (ok, what) in results.items() if not ok and q not in KNOWN_GAPS}
    assert not new_gaps, f"public functions without a bad-input case naming the argument: {new_gaps}"
    fixed = sorted(q for q in KNOWN_GAPS if results.get(q, (True,))[0])
    assert not fixed, f"remove these from KNOWN_GAPS (they pass now, or no longer exist): {fixed}"


def test_hand_cases_pass():
    """Every hand-written case names a public function and raises ``ValueError`` naming an argument."""
    functions = dict(FUNCTIONS)
    unknown = sorted(set(HAND_CASES) - set(functions))
    assert not unknown, f"HAND_CASES for functions that do not exist (or take no required argument): {unknown}"
    failing = {q: what for q in HAND_CASES
               for ok, what in [raises_named(functions[q], lambda q=q: HAND_CASES[q](functions[q]))] if not ok}
    assert not failing, f"hand-written bad-input cases that do not raise ValueError naming an argument: {failing}"
