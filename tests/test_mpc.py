"""Chapter 6.1.1: the MPC constraint forms (6.1)-(6.3) equal the elementwise limits they encode."""

import numpy as np
import pytest

from helpers import mpc


def _random_case(rng, n=3, m=2, r=4):
    F = rng.standard_normal((r, n))
    f = rng.uniform(0.5, 2.0, r)
    u_min, u_max = -rng.uniform(0.5, 1.5, m), rng.uniform(0.5, 1.5, m)
    du_min, du_max = -rng.uniform(0.1, 0.5, m), rng.uniform(0.1, 0.5, m)
    return F, f, u_min, u_max, du_min, du_max


@pytest.mark.seed_eq("6.1")
def test_input_bounds_equal_elementwise_limits():
    rng = np.random.default_rng(61)
    u_min, u_max = np.array([-1.0, 0.0]), np.array([2.0, 0.5])
    G, h = mpc.input_bounds(u_min, u_max)
    np.testing.assert_array_equal(G, [[-1, 0], [0, -1], [1, 0], [0, 1]])
    for u in rng.uniform(-3, 3, size=(2000, 2)):
        assert mpc.satisfies(G, u, h) == bool(np.all((u_min <= u) & (u <= u_max)))


@pytest.mark.seed_eq("6.2", "6.3")
def test_augmented_form_encodes_all_three_kinds_of_constraint():
    """2000 random (x, u(k-1), u(k)) per case: (6.3) holds exactly when (6.1), (6.2) and the
    seed's rate limits hold, checked one by one."""
    rng = np.random.default_rng(63)
    for _ in range(5):
        F, f, u_min, u_max, du_min, du_max = _random_case(rng)
        Ft, E, e = mpc.augmented_constraints(F, f, u_min, u_max, du_min, du_max)
        n, m = F.shape[1], u_min.size
        assert Ft.shape == (2 * m + F.shape[0] + 2 * m, n + m) and E.shape == (Ft.shape[0], m)
        agree = 0
        for _ in range(2000):
            x, u_prev, u = rng.uniform(-2, 2, n), rng.uniform(-1.5, 1.5, m), rng.uniform(-1.5, 1.5, m)
            lhs = Ft @ np.concatenate([x, u_prev]) + E @ u
            combined = bool(np.all(lhs <= e))
            direct = (np.all((u_min <= u) & (u <= u_max)) and np.all(F @ x <= f)
                      and np.all((du_min <= u - u_prev) & (u - u_prev <= du_max)))
            assert combined == bool(direct)
            agree += combined
        assert 0 < agree < 2000  # both outcomes occurred, so the check is not vacuous


def test_without_rate_limits_and_bad_input():
    F, f = np.eye(2), np.ones(2)
    Ft, E, e = mpc.augmented_constraints(F, f, [-1.0], [1.0])
    assert Ft.shape == (4, 3) and E.shape == (4, 1) and e.shape == (4,)
    with pytest.raises(ValueError, match="u_max: must be >= u_min"):
        mpc.input_bounds([1.0], [0.0])
    with pytest.raises(ValueError, match="du_min, du_max: give both"):
        mpc.augmented_constraints(F, f, [-1.0], [1.0], du_min=[-0.1])
    with pytest.raises(ValueError, match="f: must have 2 entries"):
        mpc.augmented_constraints(F, [1.0], [-1.0], [1.0])
