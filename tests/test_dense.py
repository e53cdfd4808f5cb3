"""The small dense solvers: the certified Cholesky fast path of the pseudo-inverse solve, and
the QR least-norm solve."""

import numpy as np
import pytest

from coopdyn.algorithms.dense import (
    PINV_RCOND, certified_cholesky_solve, least_norm_solve, psd_pinv_solve,
)


def _spd(rng, eigenvalues):
    Q, _ = np.linalg.qr(rng.normal(size=(len(eigenvalues), len(eigenvalues))))
    return (Q * np.asarray(eigenvalues)) @ Q.T


def _truncated_pinv_solve(A, b):
    w, V = np.linalg.eigh(A)
    keep = w > PINV_RCOND * w.max()
    return V[:, keep] @ ((V[:, keep].T @ b) / w[keep])


@pytest.mark.parametrize("condition", [1.0, 1e3, 1e6])
def test_well_conditioned_systems_take_the_cholesky_path(condition):
    rng = np.random.default_rng(int(np.log10(condition)))
    A = _spd(rng, np.geomspace(1.0, 1.0 / condition, 12))
    b = rng.normal(size=12)
    x, ok = certified_cholesky_solve(A, b)
    assert ok
    exact = np.linalg.solve(A, b)
    rounding = 1e-13 * condition * np.abs(exact).max()
    assert np.abs(x - exact).max() <= rounding
    assert np.abs(psd_pinv_solve(A, b) - x).max() <= rounding


@pytest.mark.parametrize("kind", ["rank-deficient", "below the cutoff"])
def test_systems_the_pseudo_inverse_would_truncate_take_the_eigen_path(kind):
    rng = np.random.default_rng(7)
    if kind == "rank-deficient":                      # e.g. over-constraining grasps: J Jᵀ, rank 8
        J = rng.normal(size=(12, 8))
        A = J @ J.T
    else:                                             # full rank, one eigenvalue below 1e-10
        A = _spd(rng, [1.0] * 11 + [1e-12])
    b = rng.normal(size=12)
    assert not certified_cholesky_solve(A, b)[1]
    expected = _truncated_pinv_solve(A, b)
    got = psd_pinv_solve(A, b)
    assert np.abs(got - expected).max() <= 1e-9 * np.abs(expected).max()


def _wide(rng, singular_values, columns):
    """A (r, columns) matrix with the given singular values and random singular vectors."""
    r = len(singular_values)
    U, _ = np.linalg.qr(rng.normal(size=(r, r)))
    V, _ = np.linalg.qr(rng.normal(size=(columns, r)))
    return (U * np.asarray(singular_values)) @ V.T


@pytest.mark.parametrize("condition", [1.0, 1e2, 1e4])
def test_least_norm_solve_error_grows_with_the_condition_not_its_square(condition):
    rng = np.random.default_rng(int(np.log10(condition)) + 7)
    A = _wide(rng, np.geomspace(1.0, 1.0 / condition, 12), 14)
    x_true = A.T @ rng.normal(size=12)                   # in the row space: the least-norm one
    b = A @ x_true
    x = least_norm_solve(A, b)
    assert np.abs(x - x_true).max() <= 1e-14 * condition * np.abs(x_true).max()
    assert np.abs(A @ x - b).max() <= 1e-14 * np.abs(b).max()


def test_least_norm_solve_of_a_rank_deficient_or_tall_matrix_is_the_pseudo_inverse():
    rng = np.random.default_rng(3)
    deficient = _wide(rng, [1.0, 0.5, 0.2, 1e-7], 9)    # below √PINV_RCOND: dropped
    tall = rng.normal(size=(12, 7))
    for A in (deficient, tall):
        b = rng.normal(size=A.shape[0])
        expected = np.linalg.pinv(A, rcond=np.sqrt(PINV_RCOND)) @ b
        np.testing.assert_allclose(least_norm_solve(A, b), expected, rtol=0,
                                   atol=1e-12 * np.abs(expected).max())
