"""Appendix A: operators, identities and their residuals on seeded random matrices."""

import numpy as np
import pytest

from helpers import matrix_algebra as ma

SEEDS = range(5)
SIZES = (2, 5, 8)


def _identity_params():  # a list: pytest deprecates generators here
    for identity in ma.IDENTITIES:
        marks = [pytest.mark.seed_eq(*identity.equations)] if identity.equations else []
        yield pytest.param(identity.key, marks=marks, id=identity.key)


@pytest.mark.parametrize("key", list(_identity_params()))
@pytest.mark.parametrize("n", SIZES)
def test_every_identity_holds(key, n):
    for seed in SEEDS:
        r = ma.check_identity(key, n, seed)
        assert r.ok, f"{key} n={n} seed={seed}: residual {r.residual:.2e} > tol {r.tol:.0e}"


def test_identity_table_is_deterministic_and_independent():
    a = ma.identity_table(4, 7)
    b = ma.identity_table(4, 7)
    assert [r.residual for r in a] == [r.residual for r in b]
    # each identity draws from its own generator, so evaluating one alone gives the same number
    alone = ma.check_identity("inversion_lemma", 4, 7)
    assert alone.residual == next(r for r in a if r.key == "inversion_lemma").residual


def test_table_covers_all_sections_and_seed_labels():
    results = ma.identity_table(3, 0)
    assert {r.section for r in results} == set(ma.SECTIONS)
    assert {e for r in results for e in r.equations} == {"A.1", "A.2", "A.3"}
    assert len({r.key for r in results}) == len(results)


def test_vec_stacks_columns():
    A = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    np.testing.assert_array_equal(ma.vec(A), [1, 3, 5, 2, 4, 6])
    np.testing.assert_array_equal(ma.vec(A), A.T.ravel())
    np.testing.assert_array_equal(ma.unvec(ma.vec(A), A.shape), A)


def test_kron_conventions():
    A = np.array([[1.0, 2.0]])
    B = np.array([[1.0, 10.0]])
    np.testing.assert_array_equal(ma.kron(A, B), [[1, 10, 2, 20]])                 # [a_ij B]
    np.testing.assert_array_equal(ma.kron(A, B, convention="alt"), [[1, 2, 10, 20]])  # [A b_ij]
    rng = np.random.default_rng(1)
    A, B = rng.standard_normal((2, 3)), rng.standard_normal((4, 2))
    assert ma.kron(A, B).shape == (8, 6)
    np.testing.assert_array_equal(ma.kron(A, B, convention="alt"), np.kron(B, A))
    np.testing.assert_array_equal(ma.kron_blocks(A, B), np.kron(A, B))
    np.testing.assert_array_equal(ma.kron_blocks(A, B, convention="alt"), np.kron(B, A))
    assert not np.allclose(ma.kron(A[:, :2], B[:2]), ma.kron(A[:, :2], B[:2], convention="alt"))


@pytest.mark.parametrize("seed", SEEDS)
def test_stacking_identity_and_seed_typo(seed):
    rng = np.random.default_rng(seed)
    A, B, C = rng.standard_normal((2, 3)), rng.standard_normal((3, 4)), rng.standard_normal((4, 5))
    np.testing.assert_allclose(ma.vec(A @ B @ C), ma.kron(C.T, A) @ ma.vec(B), atol=1e-12)
    # ERRATA A-1: the seed's literal s(C^T kron A) s(B) multiplies two column vectors
    # (120 and 12 entries here): it is undefined.
    with pytest.raises(ValueError):
        ma.vec(ma.kron(C.T, A)) @ ma.vec(B)


def test_det_kron_exponents_are_not_interchangeable():
    rng = np.random.default_rng(3)
    A, B = ma.random_matrix(rng, 2, cond=3), ma.random_matrix(rng, 3, cond=3)
    lhs = np.linalg.det(ma.kron(A, B))
    assert np.isclose(lhs, np.linalg.det(A) ** 3 * np.linalg.det(B) ** 2, rtol=1e-12)
    dA, dB = np.linalg.det(A), np.linalg.det(B)
    if not np.isclose(abs(dA), abs(dB)):
        assert not np.isclose(lhs, dA**2 * dB**3, rtol=1e-6)


def test_kron_eigenvalues_are_all_products():
    rng = np.random.default_rng(4)
    A, B = ma.random_matrix(rng, 3), ma.random_matrix(rng, 3)
    lam, mu = np.linalg.eigvals(A), np.linalg.eigvals(B)
    products = np.sort_complex(np.outer(lam, mu).ravel())
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(np.kron(A, B))), products, atol=1e-9)
    assert products.size == 9  # n*p of them, not n (ERRATA A-3)


@pytest.mark.seed_eq("A.2")
def test_split_parts():
    Q = np.array([[1.0, 4.0], [0.0, 3.0]])
    Qs, Qa = ma.sym_antisym(Q)
    np.testing.assert_array_equal(Qs, [[1, 2], [2, 3]])
    np.testing.assert_array_equal(Qa, [[0, 2], [-2, 0]])
    np.testing.assert_array_equal(Qs + Qa, Q)


@pytest.mark.seed_eq("A.1", "A.2")
@pytest.mark.parametrize("seed", SEEDS)
def test_quadratic_form_sees_only_symmetric_part(seed):
    rng = np.random.default_rng(seed)
    Q, x = rng.standard_normal((4, 4)), rng.standard_normal(4)
    Qs, Qa = ma.sym_antisym(Q)
    assert ma.quadratic_form(x, Q) == pytest.approx(ma.quadratic_form(x, Qs), abs=1e-12)
    assert abs(ma.quadratic_form(x, Qa)) < 1e-12


@pytest.mark.parametrize("Q, expected", [
    (np.eye(3), "positive definite"),
    (np.diag([1.0, 0.0]), "positive semidefinite"),
    (-np.eye(2), "negative definite"),
    (np.diag([-1.0, 0.0]), "negative semidefinite"),
    (np.diag([1.0, -1.0]), "indefinite"),
    (np.zeros((2, 2)), "zero"),
    (np.array([[2.0, 3.0], [-3.0, 2.0]]), "positive definite"),  # Q_s = 2 I
])
def test_definiteness(Q, expected):
    assert ma.definiteness(Q) == expected


def test_nonsymmetric_counterexample():
    ce = ma.nonsymmetric_counterexample()
    np.testing.assert_allclose(ce["eigenvalues"], [1.0, 1.0])
    assert ce["form"] == -2.0
    assert ce["class"] == "indefinite"
    assert ce["eigenvalues_Qs"].min() < 0


def test_definiteness_matches_rayleigh_quotient_sampling():
    rng = np.random.default_rng(11)
    for _ in range(50):
        Q = ma.random_spd(rng, 3)
        X = rng.standard_normal((3, 500))
        assert np.all(np.einsum("ij,ij->j", X, Q @ X) > 0)
        assert ma.definiteness(Q) == "positive definite"
        assert ma.definiteness(-Q) == "negative definite"


def test_weighted_norm():
    S = np.array([[2.0, 0.0], [1.0, 1.0]])
    x = np.array([1.0, 2.0])
    assert ma.weighted_norm_sq(x, S) == pytest.approx(x @ S.T @ S @ x)
    with pytest.raises(ValueError, match="S: must be nonsingular"):
        ma.weighted_norm_sq(x, [[1.0, 1.0], [1.0, 1.0]])


def test_inversion_lemma_against_numpy_and_bad_input():
    rng = np.random.default_rng(5)
    A, C = ma.random_matrix(rng, 6), ma.random_matrix(rng, 2)
    U, V = rng.standard_normal((6, 2)), rng.standard_normal((2, 6))
    np.testing.assert_allclose(ma.matrix_inversion_lemma(A, U, C, V), np.linalg.inv(A + U @ C @ V),
                               rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError, match="A: must be nonsingular"):
        ma.matrix_inversion_lemma(np.zeros((6, 6)), U, C, V)
    with pytest.raises(ValueError, match="U: must have shape"):
        ma.matrix_inversion_lemma(A, U[:5], C, V)
    # A + UCV singular <=> C^-1 + V A^-1 U singular: choose U = -A V^T-like rank-one cancellation
    A1, u = np.eye(2), np.array([[1.0], [0.0]])
    with pytest.raises(ValueError, match=r"C\^-1 \+ V A\^-1 U: must be nonsingular"):
        ma.matrix_inversion_lemma(A1, u, [[-1.0]], u.T)


def test_block_diag_helpers():
    blocks = [np.array([[2.0]]), np.array([[1.0, 2.0], [3.0, 4.0]])]
    assert ma.block_diag_det(blocks) == pytest.approx(2.0 * -2.0)
    np.testing.assert_allclose(ma.block_diag_inv(blocks)[1:, 1:], np.linalg.inv(blocks[1]))
    with pytest.raises(ValueError, match=r"blocks\[1\]: must be square"):
        ma.block_diag_det([np.eye(2), np.ones((2, 3))])
    with pytest.raises(ValueError, match="blocks: must contain"):
        ma.block_diag_det([])


def test_random_matrix_conditioning_and_determinism():
    A = ma.random_matrix(np.random.default_rng(0), 5, 3, cond=7.0)
    s = np.linalg.svd(A, compute_uv=False)
    assert s.max() == pytest.approx(7.0) and s.min() == pytest.approx(1.0)
    np.testing.assert_array_equal(A, ma.random_matrix(np.random.default_rng(0), 5, 3, cond=7.0))
    lam = np.linalg.eigvals(ma.random_matrix(np.random.default_rng(2), 6, cond=5.0))
    assert np.all((np.abs(lam) >= 1 - 1e-12) & (np.abs(lam) <= 5 + 1e-12))
    with pytest.raises(ValueError, match="rng: must be a numpy.random.Generator"):
        ma.random_matrix(0, 3)


@pytest.mark.parametrize("call, message", [
    (lambda: ma.identity_table(1, 0), "n: must be >= 2"),
    (lambda: ma.identity_table(9, 0), "n: must be <= 8"),
    (lambda: ma.identity_table(3, -1), "seed: must be >= 0"),
    (lambda: ma.identity_table(3, 0, sections=["A.5"]), "sections: 'A.5'"),
    (lambda: ma.check_identity("nope"), "key: unknown identity"),
    (lambda: ma.kron(np.eye(2), np.eye(2), convention="left"), "convention: must be"),
    (lambda: ma.vec(np.ones(3)), "A: must be a 2-D matrix"),
    (lambda: ma.unvec(np.ones(5), (2, 3)), "v: has 5 entries"),
    (lambda: ma.quadratic_form(np.ones(3), np.eye(2)), "x: must have 2 entries"),
    (lambda: ma.sym_antisym(np.ones((2, 3))), "Q: must be square"),
    (lambda: ma.definiteness([[np.nan, 0], [0, 1]]), "Q: must be finite"),
    (lambda: ma.relative_residual(np.ones(2), np.ones(3)), "lhs: shape"),
])
def test_bad_input_names_argument(call, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace("'", "'")):
        call()


def test_format_table_stable_form_has_no_residuals():
    results = ma.identity_table(2, 0, sections=["A.2"])
    stable = ma.format_table(results, residuals=False)
    assert "residual" not in stable and stable.count("yes") == 2
    assert "residual" in ma.format_table(results)
