"""Jacobi-preconditioned conjugate gradients on several right-hand sides at once, in numba.

For an SPD matrix M (CSR) and right-hand sides B (n, k), each column runs its own CG with the
preconditioner D^-1 = diag(M)^-1:

    alpha = (r . z) / (p . M p),  x += alpha p,  r -= alpha M p,  z = D^-1 r,
    beta = (r . z)_new / (r . z),  p = z + beta p,

until |r| <= rtol |b| for every column. One iteration is three passes over the rows, split
between numba's threads with per-thread partial sums: M p with p . M p, the updates of x and r
with r . z and r . r, and the new directions. The numpy form (scipy's single-threaded product
and five column reductions an iteration) took 21 ms an iteration on the seed's level-3 mass
matrix (120k nodes, 2.9M entries, six columns), 45 iterations a projection.
"""
from __future__ import annotations

import numba
import numpy as np
import scipy.sparse as sp

from .errors import FEInputError, FESolverError

__all__ = ["block_pcg"]


@numba.njit(parallel=True, cache=True)
def _product(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, p: np.ndarray, mp: np.ndarray,
             partial: np.ndarray) -> None:
    """mp = M p and partial[t, c] = the thread's share of p_c . (M p)_c."""
    n, k = p.shape
    threads = partial.shape[0]
    chunk = (n + threads - 1) // threads
    for t in numba.prange(threads):
        acc = np.zeros(k)
        for c in range(k):
            partial[t, c] = 0.0
        for i in range(t * chunk, min(n, (t + 1) * chunk)):
            for c in range(k):
                acc[c] = 0.0
            for jj in range(indptr[i], indptr[i + 1]):
                v, j = data[jj], indices[jj]
                for c in range(k):
                    acc[c] += v * p[j, c]
            for c in range(k):
                mp[i, c] = acc[c]
                partial[t, c] += p[i, c] * acc[c]


@numba.njit(parallel=True, cache=True)
def _update(x: np.ndarray, r: np.ndarray, p: np.ndarray, mp: np.ndarray, dinv: np.ndarray,
            alpha: np.ndarray, partial: np.ndarray) -> None:
    """x += alpha p, r -= alpha M p; partial[t, 0, c] and [t, 1, c] the thread's shares of
    r . D^-1 r and r . r."""
    n, k = x.shape
    threads = partial.shape[0]
    chunk = (n + threads - 1) // threads
    for t in numba.prange(threads):
        for c in range(k):
            partial[t, 0, c] = 0.0
            partial[t, 1, c] = 0.0
        for i in range(t * chunk, min(n, (t + 1) * chunk)):
            for c in range(k):
                x[i, c] += alpha[c] * p[i, c]
                r[i, c] -= alpha[c] * mp[i, c]
                partial[t, 0, c] += r[i, c] * r[i, c] * dinv[i]
                partial[t, 1, c] += r[i, c] * r[i, c]


@numba.njit(parallel=True, cache=True)
def _direction(r: np.ndarray, p: np.ndarray, dinv: np.ndarray, beta: np.ndarray) -> None:
    """p = D^-1 r + beta p."""
    n, k = r.shape
    for i in numba.prange(n):
        for c in range(k):
            p[i, c] = dinv[i] * r[i, c] + beta[c] * p[i, c]


def _ratio(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a / b where b > 0, else 0 (a converged column keeps its iterate)."""
    return np.divide(a, b, out=np.zeros_like(a), where=b > 0)


def block_pcg(M: sp.spmatrix, B: np.ndarray, rtol: float, maxiter: int = 2000) -> np.ndarray:
    """X (n, k) with M X = B for an SPD M (n, n) and B (n, k), every column to |r| <= rtol |b|
    (module docstring). Raises FESolverError after `maxiter` iterations."""
    if np.ndim(B) != 2 or np.shape(B)[0] != M.shape[0]:
        raise FEInputError("B", f"shape {np.shape(B)}", f"({M.shape[0]}, k) right-hand sides")
    M = sp.csr_matrix(M)
    indptr, indices = M.indptr.astype(np.int64), M.indices.astype(np.int64)
    data = np.ascontiguousarray(M.data, dtype=np.float64)
    dinv = 1.0 / M.diagonal()
    r = np.array(B, dtype=np.float64, order="C")
    x, mp = np.zeros_like(r), np.empty_like(r)
    p = dinv[:, None] * r
    threads = numba.get_num_threads()
    partial, sums = np.empty((threads, r.shape[1])), np.empty((threads, 2, r.shape[1]))
    rz = np.einsum("ij,ij->j", r, p)
    rr = np.einsum("ij,ij->j", r, r)
    target = rtol * np.sqrt(rr)
    for _ in range(maxiter):
        if np.all(np.sqrt(rr) <= target):
            return x
        _product(indptr, indices, data, p, mp, partial)
        _update(x, r, p, mp, dinv, _ratio(rz, partial.sum(axis=0)), sums)
        rz_new, rr = sums.sum(axis=0)
        _direction(r, p, dinv, _ratio(rz_new, rz))
        rz = rz_new
    raise FESolverError(f"block CG on the mass matrix did not converge in {maxiter} iterations")
