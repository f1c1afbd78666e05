"""Block principal pivoting LCP solver against NNLS."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import nnls

from fe.contact.lcp import FEContactError, solve_lcp


@pytest.mark.parametrize("seed", range(5))
def test_matches_nnls(seed):
    rng = np.random.default_rng(seed)
    m = 60
    a = rng.normal(size=(m, m))
    c = a @ a.T / m + 1e-2 * np.eye(m)
    q = rng.normal(size=m)
    sol = solve_lcp(c, q, tol_w=1e-12)
    low = sla.cholesky(c, lower=True)
    ref, _ = nnls(low.T, -sla.solve_triangular(low, q, lower=True))
    assert np.allclose(sol.lam, ref, atol=1e-8)
    assert sol.lam.min() >= 0.0 and sol.w.min() >= -1e-10
    assert np.abs(sol.lam * sol.w).max() < 1e-10


def test_dense_contact_like_problem_needs_few_pivots():
    """Compliance of a 1D chain on springs: contact set found in a handful of exchanges."""
    m = 400
    c = sla.toeplitz(0.9 ** np.arange(m)) + 0.1 * np.eye(m)
    x = np.linspace(-1.0, 1.0, m)
    q = x ** 2 - 0.3
    sol = solve_lcp(c, q)
    assert sol.iterations <= 10
    assert np.all(sol.active == (sol.lam > 0.0))


def test_anti_cycling_terminates_from_a_bad_guess():
    """Murty's degenerate-prone family: the backup rule guarantees termination."""
    m = 12
    c = np.eye(m) + 2.0 * np.triu(np.ones((m, m)), 1)
    c = 0.5 * (c + c.T) + m * np.eye(m)
    q = -np.ones(m)
    sol = solve_lcp(c, q, active=np.arange(m) % 2 == 0, warm_iter=500)
    assert sol.w.min() >= -1e-12 and sol.lam.min() >= 0.0


def test_failure_is_reported():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(30, 30))
    with pytest.raises(FEContactError, match="LCP not solved"):
        solve_lcp(a @ a.T + np.eye(30), rng.normal(size=30), max_iter=0)


def test_active_blocks_definite_indefinite_and_singular():
    """Block solves: Cholesky, the symmetric indefinite factorization and least squares give
    the linear system's solution, the minimum-norm one for a singular block."""
    from fe.contact.lcp import _solve_active

    rng = np.random.default_rng(7)
    a = rng.normal(size=(8, 8))
    q = rng.normal(size=8)
    active = np.ones(8, dtype=bool)
    for c in (a @ a.T + np.eye(8), a + a.T):                     # definite, indefinite
        assert np.allclose(c @ _solve_active(c, q, active, True), -q, atol=1e-10)
    low_rank = a[:, :5] @ a[:, :5].T                              # rank 5
    with_singular = _solve_active(low_rank, q, active, True)
    assert np.allclose(with_singular, np.linalg.pinv(low_rank) @ -q, atol=1e-8)
    with pytest.raises(FEContactError, match="singular"):
        _solve_active(low_rank, q, active, False)


def test_a_guess_into_a_singular_block_falls_back_to_nnls():
    """Two identical rows (the same constraint twice) both in the guess: the pivoting stops at the
    singular block and the NNLS set gives the solution."""
    rng = np.random.default_rng(5)
    a = rng.normal(size=(20, 20))
    c = a @ a.T / 20 + 0.1 * np.eye(20)
    c = np.vstack([c, c[:1]])
    c = np.hstack([c, c[:, :1]])                                  # row 20 repeats row 0
    q = rng.normal(size=21)
    q[20] = q[0]
    guess = np.zeros(21, dtype=bool)
    guess[[0, 20]] = True
    sol = solve_lcp(c, q, active=guess, tol_w=1e-12)
    assert sol.lam.min() >= 0.0 and sol.w.min() >= -1e-10 and np.abs(sol.lam * sol.w).max() < 1e-10


def test_working_set_nnls_finds_the_rows_a_bending_ring_pulls_in():
    """The NNLS route's working set starts from the guess and the penetrating rows (q < 0) and grows
    by the rows its solution leaves penetrating: on a ring-like compliance with negative
    off-diagonals (pressing one side pulls the other in) rows with q > 0 must join, and the set
    is that of NNLS on all rows."""
    from fe.contact.lcp import _nnls_active

    m = 120
    theta = 2.0 * np.pi * np.arange(m) / m
    c = sum(np.cos(k * (theta[:, None] - theta[None, :])) / k**3 for k in range(2, 12)) + 1e-3 * np.eye(m)
    q = 0.05 + 0.02 * np.cos(theta)
    q[:6] = -0.1                                                 # pressed at 0 deg only
    low = sla.cholesky(c, lower=True)
    ref, _ = nnls(low.T, -sla.solve_triangular(low, q, lower=True))
    active = _nnls_active(c, q, 1e-12, None)
    assert active[6:].any()                                      # rows that were not penetrating joined
    assert np.array_equal(active, ref > 0.0)
    sol = solve_lcp(c, q, tol_w=1e-12)
    assert np.allclose(sol.lam, ref, atol=1e-9) and sol.w.min() >= -1e-10
