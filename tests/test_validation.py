"""Argument checks: every failure is a ValueError naming the argument and the condition."""

import numpy as np
import pytest

from helpers import validation as v


@pytest.mark.parametrize("call, message", [
    (lambda: v.as_matrix("A", [1.0, 2.0]), "A: must be a 2-D matrix"),
    (lambda: v.as_matrix("A", np.ones((2, 3)), square=True), "A: must be square"),
    (lambda: v.as_matrix("B", np.ones((2, 3)), shape=(2, 2)), r"B: must have shape \(2, 2\)"),
    (lambda: v.as_matrix("A", np.zeros((0, 2))), "A: must not be empty"),
    (lambda: v.as_matrix("A", [[np.nan]]), "A: must be finite"),
    (lambda: v.as_vector("x", np.ones((2, 2))), "x: must be a vector"),
    (lambda: v.as_vector("x", [1.0, 2.0], size=3), "x: must have 3 entries"),
    (lambda: v.check_symmetric("Q", [[1.0, 2.0], [0.0, 1.0]]), "Q: must be symmetric"),
    (lambda: v.check_definite("R", [[1.0, 0.0], [0.0, -1.0]]), "R: must be positive definite"),
    (lambda: v.check_definite("Q", [[1.0, 0.0], [0.0, -1.0]], strict=False),
     "Q: must be positive semidefinite"),
    (lambda: v.check_nonsingular("A", [[1.0, 2.0], [2.0, 4.0]]), "A: must be nonsingular"),
    (lambda: v.check_int("n", 2.5), "n: must be an integer"),
    (lambda: v.check_int("n", True), "n: must be an integer"),
    (lambda: v.check_int("n", 0, low=1), "n: must be >= 1"),
    (lambda: v.check_scalar("lam", 0.0, low=0.0, low_open=True), "lam: must be > 0.0"),
    (lambda: v.check_scalar("lam", 1.5, high=1.0), "lam: must be <= 1.0"),
    (lambda: v.check_scalar("lam", float("nan")), "lam: must be finite"),
    (lambda: v.check_scalar("lam", "1"), "lam: must be a real number"),
])
def test_messages(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_accepts_good_input():
    np.testing.assert_array_equal(v.as_vector("x", [[1.0], [2.0]]), [1.0, 2.0])
    assert v.check_definite("P", np.diag([1.0, 0.0]), strict=False).shape == (2, 2)
    assert v.check_int("n", np.int64(3), low=1, high=3) == 3
    assert v.check_scalar("lam", 1.0, low=0.0, high=1.0, low_open=True) == 1.0


def test_cholesky_names_the_matrix_and_says_what_to_do():
    L = v.cholesky("P", [[4.0, 2.0], [2.0, 3.0]])
    np.testing.assert_allclose(L @ L.T, [[4.0, 2.0], [2.0, 3.0]])
    assert L[0, 1] == 0.0  # lower factor
    with pytest.raises(ValueError, match=r"^R: Cholesky factorization failed .*\(smallest eigenvalue -1\); add jitter"):
        v.cholesky("R", [[1.0, 0.0], [0.0, -1.0]], hint="add jitter")
