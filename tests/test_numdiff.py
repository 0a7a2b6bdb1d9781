"""Central finite differences: the independent oracle for every derivative identity."""

import numpy as np
import pytest

from helpers import numdiff


@pytest.mark.seed_eq("A.3")
def test_gradient_is_the_column_gradient_form():
    # s(x) = x1^2 x2 + 3 x2  =>  grad s = [2 x1 x2, x1^2 + 3] (column form, eq. (A.3))
    s = lambda x: x[0] ** 2 * x[1] + 3 * x[1]  # noqa: E731
    x = np.array([1.5, -2.0])
    g = numdiff.gradient(s, x)
    assert g.shape == (2,)
    np.testing.assert_allclose(g, [2 * 1.5 * -2.0, 1.5**2 + 3], rtol=1e-9)
    # ds = (grad s)^T dx to first order
    dx = np.array([1e-6, -2e-6])
    assert s(x + dx) - s(x) == pytest.approx(g @ dx, rel=1e-5)


def test_jacobian_shape_and_values():
    f = lambda x: np.array([x[0] * x[1], np.sin(x[0]), x[1] ** 3])  # noqa: E731
    x = np.array([0.3, 2.0])
    J = numdiff.jacobian(f, x)
    assert J.shape == (3, 2)
    np.testing.assert_allclose(J, [[2.0, 0.3], [np.cos(0.3), 0.0], [0.0, 12.0]], rtol=1e-8, atol=1e-9)


def test_hessian_symmetric_and_exact_on_quadratic():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((4, 4))
    H = numdiff.hessian(lambda x: x @ A @ x, rng.standard_normal(4))
    np.testing.assert_array_equal(H, H.T)
    np.testing.assert_allclose(H, A + A.T, atol=1e-6)


def test_time_derivative_of_matrix_function():
    F = lambda t: np.array([[np.sin(t), t**2], [1.0, np.exp(t)]])  # noqa: E731
    np.testing.assert_allclose(numdiff.time_derivative(F, 0.5),
                               [[np.cos(0.5), 1.0], [0.0, np.exp(0.5)]], rtol=1e-8, atol=1e-10)


def test_error_is_second_order_in_h():
    f, x = (lambda x: np.exp(x[0])), np.array([0.0])
    e1 = abs(numdiff.gradient(f, x, h=1e-2)[0] - 1)
    e2 = abs(numdiff.gradient(f, x, h=5e-3)[0] - 1)
    assert e1 / e2 == pytest.approx(4.0, rel=0.01)


@pytest.mark.parametrize("h", [0.0, -1e-3, np.nan])
def test_bad_step(h):
    with pytest.raises(ValueError, match="h: must"):
        numdiff.gradient(lambda x: x @ x, np.ones(2), h=h)


def test_bad_point():
    with pytest.raises(ValueError, match="x: must be finite"):
        numdiff.jacobian(lambda x: x, [1.0, np.inf])
