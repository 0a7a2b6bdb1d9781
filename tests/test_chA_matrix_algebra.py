"""Appendix A's presentation module: its figures on a projector, and the side-by-side check tables."""

import numpy as np
import pytest

from helpers.chapters import chA_matrix_algebra as ch
from helpers.chapters import side_by_side


def test_figures_are_readable_on_a_projector():
    """Every figure of the notebook (as called there, and the widget's other views): text >= 10 pt at
    display size, no legend over data."""
    from projector import projector_problems

    figs = {"definiteness": ch.definiteness_figure({"symmetric Q = [[2, 1], [1, 1]]": np.array([[2.0, 1.0], [1.0, 1.0]]),
                                                    "Q = [[1, 4], [0, 1]]": np.array([[1.0, 4.0], [0.0, 1.0]])}),
            "step study": ch.step_study_figure(ch.inverse_derivative_step_study(seed=3)),
            "identities": ch.IDENTITY.static(),
            "identities A.2": ch.IDENTITY.view(section="A.2").figure,
            "identities, cond 1e8": ch.IDENTITY.view(n=7, cond=1e8).figure}
    problems = projector_problems(figs)
    assert not problems, problems


def test_identity_legend_is_below_the_bars():
    fig = ch.IDENTITY.view().figure
    fig.canvas.draw()
    (leg,) = fig.legends
    ax = fig.axes[0]
    assert leg.get_window_extent().y1 < ax.get_window_extent().y0


def test_side_by_side_prints_values_bounds_and_verdicts():
    text = side_by_side([("exact", np.arange(6.0), np.arange(6.0), 0),
                         ("round-off", 1.0 + 3e-16, 1.0, 1e-12),
                         ("relative", 1e6 * (1 + 1e-13), 1e6, 1e-10, True),
                         ("wrong", 2.488, 0.0, 1e-12),
                         ("complex", np.exp(1j * np.arange(3)), np.exp(1j * np.arange(3)), 1e-12)], digits=4)
    lines = text.splitlines()
    assert lines[0].split() == ["quantity", "computed", "reference", "max", "|difference|", "verdict"]
    assert "[0, 1, ..., 5] (6 values)" in lines[1] and "[0.5403" not in lines[5] and lines[1].endswith("agree")
    assert "< 1e-12" in lines[2] and "3e-16" not in lines[2] and lines[2].endswith("agree")
    assert "rel. < 1e-10" in lines[3]
    assert "2.49 (> 1e-12)" in lines[4] and lines[4].endswith("differ")
    assert "0.5403+0.8415j" in lines[5]
    # round-off zeros print as 0, never as -0 or as raw digits
    assert side_by_side([("z", np.array([-0.0, 1e-17, 1.0]), np.zeros(3) + [0, 0, 1], 1e-12)]).splitlines()[1].count("[0, 0, 1]") == 2
    with pytest.raises(ValueError, match="shape"):
        side_by_side([("bad", np.zeros(2), np.zeros(3), 1e-12)])


def test_kron_eigenvector_rank_sees_a_defective_factor():
    A = np.array([[2.0, 1.0], [0.0, 3.0]])
    B = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 5.0]])      # eigenvalue 1 twice, one eigenvector
    assert np.linalg.matrix_rank(B - np.eye(3)) == 2
    assert ch.kron_eigenvector_rank(A, B) == (4, 6)
    assert ch.kron_eigenvector_rank(A, np.diag([1.0, 2.0, 5.0])) == (6, 6)
    with pytest.raises(ValueError, match="square"):
        ch.kron_eigenvector_rank(A, np.ones((2, 3)))


def test_residual_growth_shows_the_kappa_squared_rows():
    text = ch.residual_growth(conds=(1e4, 1e6))
    rows = {line.split("  ")[0]: line for line in text.splitlines()[1:]}
    growth = {k: float(v.split()[-1]) for k, v in rows.items()}
    inv = next(v for k, v in growth.items() if k.startswith("(AB)^-1"))
    det_t = next(v for k, v in growth.items() if k.startswith("|A| = |A^T|"))
    assert inv > 1e3 > det_t                      # kappa^2 for (AB)^-1, far less for a single matrix
    with pytest.raises(ValueError, match="keys"):
        ch.residual_growth(keys=("nope",))
    with pytest.raises(ValueError, match="conds"):
        ch.residual_growth(conds=(1e4,))
