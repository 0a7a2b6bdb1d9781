"""Long runs (issue 20): every filter and recursion over 10^5 steps on hard but legal problems.

``make bench`` runs them (``python -m benchmarks --only longruns`` alone); they are not timed
tests.  The target is the project's rule for covariances: **positive semidefinite throughout, or
the documented warning (or refusal) at the first bad step -- never an indefinite or non-finite
matrix handed back silently.**  Each run is checked independently of the helper's own check:

* the returned matrices (every step's where the helper returns them, else the smallest eigenvalue
  it reports) are tested with :func:`helpers.validation.first_indefinite`;
* a :class:`~helpers.validation.DefinitenessWarning` or a ``ValueError`` naming the step counts as
  the documented outcome; the row says which step it named and what the first indefinite step
  found by the independent check is;
* ``MISSED`` when a matrix is indefinite or non-finite and nothing was said.

The problems (all legal: every covariance given is symmetric positive semidefinite):

``stiff``
    constant acceleration, dt = 0.1 s, Q = diag(1e-12, 1e-10, 1e2), R = 1e-10 (the issue's case);
``badly scaled``
    the same model in units 10^4 apart (T = diag(1e-4, 1, 1e4): A' = T A T^-1, C' = C T^-1,
    Q' = T Q T^T), Q = diag(1e-4, 1e-3, 1e-2), R = 1e-2;
``nearly unobservable``
    A = diag(1, 0.999), C = [1, 1e-6] (the second state is seen through 1e-6), Q = diag(1e-4, 1e-2), R = 1.

RLS runs with forgetting on white-noise regressors, on regressors 10^8 apart in scale, on
nearly collinear regressors, and on regressors that stop exciting after 10 % of the samples
(estimator windup: with lambda = 0.98, P grows like lambda^-k and overflows near k = 35 000).
The Riccati recursions run the stiff and badly scaled problems backward over 10^5 steps.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from helpers import identification as ident
from helpers import kalman as km
from helpers import lqr
from helpers import unscented as ut
from helpers.validation import DefinitenessWarning, first_indefinite

STEPS = 100_000
QUICK_STEPS = 300


def _stiff():
    dt = 0.1
    A = np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    return A, np.array([[1.0, 0.0, 0.0]]), np.diag([1e-12, 1e-10, 1e2]), np.array([[1e-10]])


#: The change of units of the badly scaled problems: states 10^4 apart.
SCALE = np.diag([1e-4, 1.0, 1e4])


def _scaled():
    A, C, _, _ = _stiff()
    T, Ti = SCALE, np.linalg.inv(SCALE)
    return T @ A @ Ti, C @ Ti, T @ np.diag([1e-4, 1e-3, 1e-2]) @ T.T, np.array([[1e-2]])


def _nearly_unobservable():
    return np.diag([1.0, 0.999]), np.array([[1.0, 1e-6]]), np.diag([1e-4, 1e-2]), np.array([[1.0]])


PROBLEMS = {"stiff": _stiff, "badly scaled": _scaled, "nearly unobservable": _nearly_unobservable}


def _run(fn):
    """``(result, error message or None, [definiteness warnings], seconds)``."""
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            out, err = fn(), None
        except ValueError as exc:
            out, err = None, str(exc)
    said = [str(w.message) for w in caught if issubclass(w.category, DefinitenessWarning)]
    return out, err, said, time.perf_counter() - t0


def _row(what, problem, steps, err, said, seconds, *, stack=None, min_eig=None):
    """One result row: what ran, the outcome, the independent check, the verdict."""
    bad_step = None
    if stack is not None:
        found = first_indefinite(stack)              # None, or (asymmetric step, asym, indefinite step, eig)
        if found is not None:
            bad_step = found[2] if found[2] is not None else found[0]
        finite = bool(np.isfinite(stack).all())
        check = ("PSD and finite at every step" if bad_step is None and finite
                 else f"first indefinite/non-finite step {bad_step}")
    elif min_eig is not None:
        finite = bool(np.isfinite(min_eig))
        check = (f"smallest eigenvalue seen {min_eig:.2g}" if finite else "non-finite P")
        if not finite or min_eig < 0:
            bad_step = "?"
    else:
        finite, check = True, "-"
    if err is not None:
        outcome, ok = "refused: " + err[:150], True
    elif said:
        outcome, ok = "warned: " + said[0][:150], True
    else:
        outcome = "PSD throughout, nothing said"
        ok = bad_step is None and finite
        if not ok:
            outcome = "indefinite or non-finite, nothing said"
    return {"what": what, "problem": problem, "steps": steps, "outcome": outcome, "check": check,
            "seconds": seconds, "verdict": "met" if ok else "MISSED"}


def kf_rows(steps):
    rows = []
    for name, make in PROBLEMS.items():
        A, C, Q, R = make()
        n = A.shape[0]
        for form in km.RECURSION_FORMS:
            out, err, said, s = _run(lambda: km.covariance_recursion(np.eye(n), A, C, Q, R, steps, form=form))
            rows.append(_row(f"KF covariance, {form}", name, steps, err, said, s,
                             min_eig=None if out is None else out[1]))
    return rows


def ukf_rows(steps, rng):
    rows = []
    for name, make in PROBLEMS.items():
        A, C, Q, R = make()
        n = A.shape[0]
        ys = rng.standard_normal((steps, 1))
        out, err, said, s = _run(lambda: ut.unscented_kalman_filter(
            ys, np.zeros(n), np.eye(n), lambda X: A @ X, lambda X: C @ X, Q, R, augmented=False))
        rows.append(_row("UKF (additive), linear model", name, steps, err, said, s,
                         stack=None if out is None else out[1]))
    return rows


def rls_rows(steps, rng):
    u = rng.standard_normal(steps)
    white = np.column_stack([u, np.roll(u, 1)])
    cases = {"white regressors, lambda 0.99": (white, 0.99),
             "regressors 1e8 apart in scale, lambda 0.99": (white * [1e-4, 1e4], 0.99),
             "nearly collinear regressors, lambda 0.99":
                 (np.column_stack([u, u + 1e-7 * rng.standard_normal(steps)]), 0.99),
             "excitation stops at 10 %, lambda 0.98": (np.where(np.arange(steps)[:, None] < steps // 10,
                                                                white, 0.0), 0.98)}
    rows = []
    for name, (Phi, lam) in cases.items():
        y = Phi @ np.array([1.0, -0.5]) + 0.01 * rng.standard_normal(steps)
        out, err, said, s = _run(lambda: ident.rls(Phi, y, lam=lam))
        rows.append(_row("RLS with forgetting (7.18)-(7.20)", name, steps, err, said, s,
                         stack=None if out is None else out.P))
    return rows


def riccati_rows(steps):
    A, _, _, _ = _stiff()
    B = np.array([[0.0], [0.0], [0.1]])
    T, Ti = SCALE, np.linalg.inv(SCALE)
    cases = {"stiff": (A, B, np.diag([1e-12, 1e-10, 1e2]), np.array([[1e-10]])),
             "badly scaled": (T @ A @ Ti, T @ B, Ti.T @ Ti, np.array([[1.0]])),
             "nearly undetectable": (np.diag([1.0, 0.999]), np.array([[1.0], [1e-6]]), np.diag([1e-12, 1.0]),
                                     np.array([[1.0]]))}
    rows = []
    for name, (A_, B_, Q_, R_) in cases.items():
        n = A_.shape[0]
        out, err, said, s = _run(lambda: lqr.dlqr_finite(A_, B_, Q_, R_, np.zeros((n, n)), steps))
        rows.append(_row("Riccati recursion (5.25)", name, steps, err, said, s,
                         stack=None if out is None else out.S))
    return rows


def run_long(quick: bool = False, seed: int = 20261216) -> list[dict]:
    """Every long run; ``quick`` uses :data:`QUICK_STEPS` steps (a smoke run)."""
    steps = QUICK_STEPS if quick else STEPS
    rng = np.random.default_rng(seed)
    return kf_rows(steps) + ukf_rows(steps, rng) + rls_rows(steps, rng) + riccati_rows(steps)


def longruns_markdown(rows: list[dict]) -> str:
    met = sum(r["verdict"] == "met" for r in rows)
    lines = ["## Long runs (issue 20)", "",
             f"{len(rows)} runs of {rows[0]['steps']:,} steps each (`benchmarks.longruns`, whose docstring defines "
             "the problems). Target: positive semidefinite throughout, or the documented warning or refusal "
             "at the first bad step; `check` is the independent test of the returned matrices.", "",
             "| recursion | problem | outcome | check | s | verdict |", "|---|---|---|---|---|---|"]
    for r in rows:
        outcome = r["outcome"].replace("|", "/")
        lines.append(f"| {r['what']} | {r['problem']} | {outcome} | {r['check']} | {r['seconds']:.1f} | "
                     f"{r['verdict']} |")
    lines += ["", f"**{met} of {len(rows)} long runs met the target.**", ""]
    return "\n".join(lines)
