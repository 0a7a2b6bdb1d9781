"""Presentation of Appendix A (``notebooks/A_matrix_algebra.ipynb``): figures, the identity widget
and the exercises. The identities themselves are in :mod:`helpers.matrix_algebra`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from . import side_by_side  # noqa: F401  (the notebook prints its checks with ch.side_by_side)
from .. import numdiff
from ..exercises import Exercise, as_answer_array, matrix_feedback, scalar_feedback, wrong
from ..matrix_algebra import (N_MAX, SECTIONS, IdentityResult, definiteness, form_on_unit_circle, kron, random_matrix,
                              identity_table, sym_antisym, vec)
from ..plotting import fast_axes, fixed_figure, new_figure
from ..widgets import Choice, IntControl, LogControl, ViewResult, Widget


def definiteness_figure(matrices: dict):
    """Plot ``x^T Q x`` on the unit circle for named 2 x 2 matrices, with eigenvalue bands.

    Parameters
    ----------
    matrices : dict
        ``{label: Q}``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not matrices:
        raise ValueError("matrices: must contain at least one 2 x 2 matrix")
    fig, axes = new_figure(1, len(matrices), figsize=(5.0 * len(matrices), 4.2), squeeze=False)
    for ax, (label, Q) in zip(axes[0], matrices.items()):
        t, values = form_on_unit_circle(Q)
        Qs, _ = sym_antisym(Q)
        lam = np.linalg.eigvals(np.asarray(Q, dtype=float))
        lam_s = np.linalg.eigvalsh(Qs)
        ax.plot(np.degrees(t), values, color="black", lw=2, label=r"$x^T Q x$, $\|x\| = 1$")
        ax.axhspan(lam_s[0], lam_s[-1], color="tab:green", alpha=0.15, label=r"eig. range of $Q_s$")
        for k, l in enumerate(np.real_if_close(lam)):
            ax.axhline(np.real(l), color="tab:red", ls="--", lw=1.2, label="eigenvalues of $Q$" if k == 0 else None)
        ax.axhline(0.0, color="gray", lw=0.8)
        ax.set_xlabel("direction angle of x (degrees)")
        ax.set_ylabel(r"$x^T Q x$")
        ax.set_title(f"{label}:\n{definiteness(Q)}", fontsize=11)
        ax.set_xticks([0, 90, 180, 270, 360])
    # one legend for all panels, below them: inside a panel it would cover the curve
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize=10, frameon=False)
    return fig


_SECTION_COLORS = {"A.1": "tab:blue", "A.2": "tab:orange", "A.3": "tab:green", "A.4": "tab:purple"}


_FLOOR = 1e-18  # exact zeros are drawn at this level on the log axis


def identity_figure(results, *, title: str = ""):
    """Horizontal bar chart of the residuals (log scale) with each identity's tolerance.

    A bar must end left of its black tolerance mark; a failing identity is drawn red.
    Residuals that are exactly zero are labelled "exact".

    Returns
    -------
    matplotlib.figure.Figure
    """
    results = list(results)
    if not results:
        raise ValueError("results: must contain at least one IdentityResult")
    # 11 inches at 100 dpi = the 1100-pixel display width: shown at full size, so 10 pt stays 10 pt;
    # 0.3 inch per row for 10-pt statements; margins in inches (the legend in one row below the axis label)
    height = max(0.3 * len(results) + 1.7, 3.4)
    fig, ax = fixed_figure(figsize=(11.0, height), left=0.5, right=0.98, bottom=0.95 / height,
                           top=1 - 0.4 / height)
    y = np.arange(len(results))[::-1]
    res = np.array([r.residual for r in results])
    evaluable = np.isfinite(res)      # inf/nan: a factor was numerically singular (drawn to the right edge)
    shown = np.where(evaluable, np.log10(np.maximum(np.where(evaluable, res, 1.0), _FLOOR)), 0.0)
    shown = np.minimum(shown, 0.0)
    colors = [_SECTION_COLORS.get(r.section, "gray") if r.ok else "red" for r in results]
    lo = np.log10(_FLOOR)
    ax.barh(y, shown - lo, left=lo, color=colors, height=0.7)
    for yi, r in zip(y, res):
        if r == 0.0:
            ax.text(lo + 0.15, yi, "exact", va="center", fontsize=10, color="dimgray")
        elif not np.isfinite(r):
            ax.text(lo + 0.15, yi, "not evaluable (singular)", va="center", fontsize=10, color="white")
    ax.scatter(np.log10([r.tol for r in results]), y, marker="|", s=140, color="black", zorder=3)
    ax.axvline(np.log10(np.finfo(float).eps), color="gray", ls=":", lw=1)
    # the statements are plain texts beside the ticks, not tick labels: the axis would measure
    # all 35 of them on every draw to place its label (half the redraw time of the widget)
    ax.set_yticks(y)
    ax.tick_params(axis="y", labelleft=False)
    for yi, r in zip(y, results):
        ax.text(-0.016, yi, f"{r.section}  {r.statement}", transform=ax.get_yaxis_transform(), ha="right",
                va="center", fontsize=10)
    ax.set_ylim(-0.7, len(results) - 0.3)
    ax.set_xlim(lo, 0)
    ax.set_xlabel("log10(relative residual)")
    handles = [Patch(color=c, label=f"section {s}") for s, c in _SECTION_COLORS.items()]
    handles += [Patch(color="red", label="fails"),
                Line2D([], [], color="black", marker="|", ls="", markersize=12, label="tolerance"),
                Line2D([], [], color="gray", ls=":", label="machine epsilon")]
    # below the axis, not over the bars and tolerance marks
    fig.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, 0.02 / height), ncols=len(handles),
               fontsize=10, frameon=False, handlelength=1.5, columnspacing=1.2)
    ax.grid(axis="x", alpha=0.3)
    if title:
        ax.set_title(title)
    fast_axes(ax)
    return fig


@dataclass(frozen=True)
class IdentityData:
    """What the identity widget shows: one result per statement of the chosen section(s)."""

    n: int
    seed: int
    section: str
    results: tuple[IdentityResult, ...]
    cond: float = 10.0       #: condition number of the random matrices

    @property
    def n_ok(self) -> int:
        return sum(r.ok for r in self.results)


def identity_view(n: int = 4, seed: int = 0, section: str = "all", cond: float = 10.0) -> ViewResult:
    """Every identity of the chosen section on random ``n x n`` matrices, with its residual.

    Parameters
    ----------
    n, seed : int
        As in :func:`helpers.matrix_algebra.identity_table`.
    section : {"all", "A.1", "A.2", "A.3", "A.4"}
        Which statements to show.
    cond : float
        Condition number of the random matrices (1 ... 1e8; the tolerances are set for 10).

    Returns
    -------
    ViewResult
        ``data`` is an :class:`IdentityData`; ``readout`` is one line: parameters, how many
        identities hold and the worst residual relative to its tolerance.
    """
    if section != "all" and section not in SECTIONS:
        raise ValueError(f"section: must be 'all' or one of {SECTIONS}, got {section!r}")
    results = tuple(identity_table(n, seed, sections=SECTIONS if section == "all" else (section,), cond=cond))
    data = IdentityData(n, seed, section, results, float(cond))
    worst = max(results, key=lambda r: r.residual / r.tol if np.isfinite(r.residual) else np.inf)
    failed = [r.key for r in results if not r.ok]
    readout = (f"n={n} seed={seed} section={section}: {data.n_ok}/{len(results)} identities hold at "
               f"cond={cond:.3g} (cond*eps = {cond * np.finfo(float).eps:.1e}); "
               + (f"worst residual/tolerance {worst.residual / worst.tol:.1e} ({worst.key})"
                  if np.isfinite(worst.residual / worst.tol) else
                  f"worst: {worst.key} cannot be evaluated (singular in double precision)")
               + (f"; fail: {', '.join(failed)}" if failed else ""))
    where = "Appendix A" if section == "all" else f"Section {section}"
    fig = identity_figure(results, title=f"{where}: random {n}x{n} matrices, cond {cond:.3g}, seed {seed}")
    return ViewResult(readout=readout, figure=fig, data=data)


IDENTITY = Widget(
    view=identity_view,
    controls={"n": IntControl("n", 2, N_MAX), "seed": IntControl("seed", 0, 99),
              "section": Choice("section", ("all",) + SECTIONS), "cond": LogControl("condition number", 0, 8)},
    data_type=IdentityData,
    title="every identity on random matrices",
    try_this="Raise the condition number from 10 to 1e6: the identities that invert a matrix M or take its determinant "
             "grow like cond(M)*eps, which is up to cond^2 for M = AB or A(x)B, and five of them cross their 1e-10 mark "
             "((AB)^-1 = B^-1 A^-1: 2.4e-8), while transposes, traces and Kronecker products stay at rounding level; "
             "at cond 10, n and the seed never make a bar fail.",
    moves=({"n": 7, "seed": 42}, {"section": "A.2"}, {"n": 2, "section": "A.4"}, {"cond": 1e6}),
)

WIDGETS = (IDENTITY,)


@dataclass(frozen=True)
class StepStudy:
    """Error of the central-difference estimate of d/dt A(t)^-1 against two formulas, per step."""

    steps: np.ndarray
    right: np.ndarray      # against -A^-1 dA/dt A^-1 (the seed's, correct)
    wrong: np.ndarray      # against -A^-2 dA/dt (tempting, wrong)


def inverse_derivative_step_study(seed: int = 3, n: int = 4, num: int = 45) -> StepStudy:
    """The finite-difference step study of A.4: ``A(t) = A0 + t A1`` with random ``A0``, ``A1``."""
    rng = np.random.default_rng(seed)
    A0, A1 = random_matrix(rng, n), rng.standard_normal((n, n)) / 4
    Ainv = np.linalg.inv(A0)
    steps = np.logspace(-12, -1, num)

    def estimate(h):
        return numdiff.time_derivative(lambda t: np.linalg.inv(A0 + t * A1), 0.0, h=h)

    return StepStudy(steps, numdiff.step_study(estimate, -Ainv @ A1 @ Ainv, steps),
                     numdiff.step_study(estimate, -Ainv @ Ainv @ A1, steps))


def step_study_figure(study: StepStudy):
    """Relative error against the step h for the right and the wrong formula, with the rounding slope."""
    fig, ax = new_figure(figsize=(8.0, 4.5))
    ax.loglog(study.steps, study.right, "o-", ms=3, label=r"vs. $-A^{-1}\dot A A^{-1}$ (seed, correct)")
    ax.loglog(study.steps, study.wrong, "s-", ms=3, label=r"vs. $-A^{-2}\dot A$ (wrong)")
    ax.loglog(study.steps, 0.5 * np.finfo(float).eps / study.steps, "k:", lw=1, label=r"$\propto \varepsilon/h$ (rounding)")
    ax.axvline(numdiff.H_FIRST, color="gray", ls="--", lw=1, label="default step")
    ax.set_xlabel("finite-difference step h")
    ax.set_ylabel("relative error")
    ax.set_title(r"Checking $\frac{d}{dt}A^{-1}$ by central differences")
    ax.legend(fontsize=10, loc="lower left")      # below the curves, which start at 1e-4 on the left
    return fig


# --- exercises -----------------------------------------------------------------------------------

_EX_A = np.array([[2.0, 1.0], [0.0, 3.0]])                                   # m = 2, |A| = 6
_EX_B = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 5.0]])        # p = 3, |B| = 5
_EX_Q = np.array([[1.0, 4.0], [0.0, 1.0]])                                   # eigenvalues 1, 1; Q_s indefinite
_EX_RNG = np.random.default_rng(11)
_EX_M = [np.round(_EX_RNG.standard_normal(shape), 1) for shape in ((2, 3), (3, 2), (2, 2))]
_EX_A0 = np.array([[2.0, 1.0], [0.0, 1.0]])
_EX_A1 = np.array([[0.0, 1.0], [1.0, 0.0]])


def _kron_det_solution():
    return float(np.linalg.det(_EX_A) ** 3 * np.linalg.det(_EX_B) ** 2)


def _stacking_solution():
    A, B, C = _EX_M
    return kron(C.T, A)


def _stacking_check(answer):
    arr = as_answer_array(answer)
    if arr.size == 24 and arr.squeeze().ndim == 1:
        return wrong("that is the vector s(C^T (x) A): the s(.) around the Kronecker product in the seed is a typo "
                     "(a vector times s(B) is undefined); M is the 4 x 6 matrix itself, see ERRATA A-1")
    return matrix_feedback(
        arr, _stacking_solution(), rtol=1e-9, what="M",
        known=[(kron(_EX_M[0], _EX_M[2].T), "that is A (x) C^T: the factors are in the order of the other "
                                            "Kronecker convention; with [a_ij B] it is C^T (x) A"),
               (kron(_EX_M[2], _EX_M[0]), "C is not transposed: s(ABC) = (C^T (x) A) s(B)")])


def _form_minimum_solution():
    return float(np.linalg.eigvalsh(sym_antisym(_EX_Q)[0])[0])


def _inverse_derivative_solution():
    Ainv = np.linalg.inv(_EX_A0)
    return -Ainv @ _EX_A1 @ Ainv


EXERCISES = (
    Exercise(
        id="A.1", title="determinant of a Kronecker product",
        statement="With $A$ = [[2, 1], [0, 3]] ($2\\times2$) and $B$ = [[1, 2, 0], [0, 1, 0], [1, 0, 5]] ($3\\times3$), "
                  "compute $|A\\otimes B|$ without forming the $6\\times6$ matrix.",
        checker=lambda a: scalar_feedback(
            a, _kron_det_solution(), rtol=1e-9, what="|A (x) B|",
            known=[(6.0**2 * 5.0**3, "the exponents are crossed (|A|^m |B|^p): for A m x m and B p x p, "
                                     "|A (x) B| = |A|^p |B|^m; see ERRATA A-2"),
                   (30.0, "that is |A| |B|; the determinant of a Kronecker product raises each factor to the "
                          "size of the other")]),
        solution=_kron_det_solution, expects="a number",
        worked="A_, B_ = np.array([[2.0, 1.0], [0.0, 3.0]]), np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 5.0]])\n"
               "m, p = 2, 3                        # A is m x m, B is p x p\n"
               "solution = np.linalg.det(A_) ** p * np.linalg.det(B_) ** m     # |A|^p |B|^m = 6^3 5^2\n"
               "print(f'{solution:.6g} = det of the 6 x 6 matrix: {np.linalg.det(ma.kron(A_, B_)):.6g}')",
        wrong=((4500.0, "ERRATA A-2"), (30.0, "size of the other"), ("5400", "expected numbers"))),
    Exercise(
        id="A.2", title="the stacking identity",
        statement="With the matrices `ex_A, ex_B, ex_C = ch.EXERCISE_MATRICES` ($2\\times3$, $3\\times2$, "
                  "$2\\times2$), find the matrix $M$ with $s(ABC) = M\\,s(B)$ in the seed's conventions "
                  "($s$ stacks columns, $A\\otimes B = [a_{ij}B]$).",
        checker=_stacking_check,
        solution=_stacking_solution, expects="a 4 x 6 matrix",
        worked="ex_A, ex_B, ex_C = ch.EXERCISE_MATRICES\n"
               "solution = ma.kron(ex_C.T, ex_A)                 # s(ABC) = (C^T (x) A) s(B)\n"
               "print(ch.side_by_side([(\"s(ABC) vs (C^T (x) A) s(B)\", ma.vec(ex_A @ ex_B @ ex_C), solution @ ma.vec(ex_B), "
               "1e-10)], digits=4))",
        wrong=((kron(_EX_M[0], _EX_M[2].T), "other Kronecker convention"),
               (vec(kron(_EX_M[2].T, _EX_M[0])), "ERRATA A-1"),
               (kron(_EX_M[2], _EX_M[0]), "not transposed"))),
    Exercise(
        id="A.3", title="is the quadratic form positive?",
        statement="$Q$ = [[1, 4], [0, 1]] has both eigenvalues equal to 1. Compute the smallest value of "
                  "$x^TQx$ over unit vectors $x$.",
        checker=lambda a: scalar_feedback(
            a, _form_minimum_solution(), rtol=1e-6, what="the minimum",
            known=[(1.0, "1 is the smallest eigenvalue of Q, but Q is not symmetric: x^T Q x only sees "
                         "Q_s = (Q + Q^T)/2; see ERRATA A-5")]),
        solution=_form_minimum_solution, expects="a number",
        worked="Q_ = np.array([[1.0, 4.0], [0.0, 1.0]])\n"
               "Qs_, _ = ma.sym_antisym(Q_)                      # x^T Q x = x^T Q_s x\n"
               "solution = np.linalg.eigvalsh(Qs_)[0]           # the minimum over unit x is lambda_min(Q_s)\n"
               "print('Q_s =', Qs_.tolist(), ' lambda_min(Q_s) =', round(float(solution), 6))",
        wrong=((1.0, "ERRATA A-5"), (3.0, "not right"))),
    Exercise(
        id="A.4", title="derivative of an inverse",
        statement="For $A(t) = A_0 + tA_1$ with $A_0$ = [[2, 1], [0, 1]] and $A_1$ = [[0, 1], [1, 0]], compute "
                  "$\\frac{d}{dt}A(t)^{-1}$ at $t = 0$ (check it with `numdiff.time_derivative`).",
        checker=lambda a: matrix_feedback(
            a, _inverse_derivative_solution(), rtol=1e-6, what="dA^-1/dt",
            known=[(-np.linalg.inv(_EX_A0) @ np.linalg.inv(_EX_A0) @ _EX_A1,
                    "that is -A^-2 dA/dt: matrices do not commute; the derivative is -A^-1 (dA/dt) A^-1"),
                   (np.linalg.inv(_EX_A0) @ _EX_A1 @ np.linalg.inv(_EX_A0), "the sign")],
            sign_message="the sign is wrong: d/dt A^-1 = -A^-1 (dA/dt) A^-1"),
        solution=_inverse_derivative_solution, expects="a 2 x 2 matrix",
        worked="A0_, A1_ = np.array([[2.0, 1.0], [0.0, 1.0]]), np.array([[0.0, 1.0], [1.0, 0.0]])\n"
               "Ainv_ = np.linalg.inv(A0_)\n"
               "solution = -Ainv_ @ A1_ @ Ainv_\n"
               "fd = numdiff.time_derivative(lambda t: np.linalg.inv(A0_ + t * A1_), 0.0)\n"
               "print(ch.side_by_side([(\"d/dt A^-1 by finite differences vs -A^-1 A1 A^-1\", fd, solution, 1e-6)], digits=4))",
        wrong=((-np.linalg.inv(_EX_A0) @ np.linalg.inv(_EX_A0) @ _EX_A1, "do not commute"),
               (np.linalg.inv(_EX_A0) @ _EX_A1 @ np.linalg.inv(_EX_A0), "sign"),
               ([[1.0, 2.0]], "shape"))),
)

#: The data of exercise A.2 (three matrices A, B, C).
EXERCISE_MATRICES = tuple(_EX_M)


def kron_eigenvector_rank(A, B, tol: float = 1e-8) -> tuple[int, int]:
    """Rank of the matrix whose columns are the products ``v_i (x) w_j`` of eigenvectors of A and B.

    ``numpy.linalg.eig`` returns one unit eigenvector per eigenvalue; for a defective matrix some of
    them are parallel, so the products span fewer than ``m p`` dimensions.  Returns ``(rank, m p)``;
    the rank is ``m p`` exactly when the products form an eigenbasis of ``A (x) B``.
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or B.ndim != 2 or B.shape[0] != B.shape[1]:
        raise ValueError(f"A, B: must be square matrices, got shapes {A.shape} and {B.shape}")
    _, V = np.linalg.eig(A)
    _, W = np.linalg.eig(B)
    products = np.column_stack([np.kron(V[:, i], W[:, j]) for i in range(V.shape[1]) for j in range(W.shape[1])])
    s = np.linalg.svd(products, compute_uv=False)
    return int(np.sum(s > tol * s[0])), products.shape[1]


def residual_growth(keys=("inverse_product", "det_kron", "det_transpose"), conds=(1e4, 1e6), *, n: int = 4,
                    seed: int = 0) -> str:
    """A table of the residuals of the identities ``keys`` at each condition number of ``conds``.

    The last column is the growth factor from the first to the last condition number: about
    ``(conds[-1] / conds[0])**2`` for an identity that inverts ``AB`` or ``A (x) B``.
    """
    if len(conds) < 2:
        raise ValueError(f"conds: need at least two condition numbers, got {conds}")
    tables = [{r.key: r for r in identity_table(n=n, seed=seed, cond=c)} for c in conds]
    unknown = [k for k in keys if k not in tables[0]]
    if unknown:
        raise ValueError(f"keys: unknown identities {unknown}")
    width = max(len(tables[0][k].statement) for k in keys)
    head = f"{'identity':{width}s}  " + "  ".join(f"{f'cond {c:.0e}':>10s}" for c in conds) + "    growth"
    lines = [head]
    for k in keys:
        res = [t[k].residual for t in tables]
        growth = f"{res[-1] / res[0]:9.1e}" if res[0] > 0 and np.isfinite(res[-1]) else f"{'-':>9s}"
        lines.append(f"{tables[0][k].statement:{width}s}  " + "  ".join(f"{r:10.1e}" for r in res) + "  " + growth)
    return "\n".join(lines)
