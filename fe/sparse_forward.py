"""Sparse half solves of a Cholesky factor: Y = L^-1 P b for loads on a few unknowns.

For any Cholesky factor P A P^T = L L^T of an SPD matrix A, the compliance of two load
patterns is a_i^T A^-1 a_j = Y_i . Y_j with Y = L^-1 P a. For a load on a few unknowns, Y is
nonzero only on their ancestors in the elimination tree of L (the Gilbert-Peierls reach; the
pattern of column j of L lies on the path from j to the root), and the forward substitution
costs the sum of the lengths of the factor's columns on those paths, instead of all of L for a
dense right-hand side. With a nested-dissection ordering the reach of a surface node of the
seed's level-1 ring slice (269k unknowns) is about 0.4 % of the unknowns: 0.17 ms a column on
2 threads, against 9 ms for PARDISO's dense forward substitution (phase 331) on the same matrix.

The factor: METIS nested dissection of the matrix graph (pymetis; or the caller's ordering, e.g.
the one `fe.solvers` gave PARDISO), then CHOLMOD's supernodal LL^T with that ordering (cvxopt); L
is kept as CSC arrays and the factor object is freed.
The substitution runs in numba kernels, the columns split between the threads.
"""
from __future__ import annotations

import numba
import numpy as np
import scipy.sparse as sp

from common.progress import Progress

from .errors import FESolverError

__all__ = ["SparseCholesky", "gram", "matrix_fingerprint", "nested_dissection"]


@numba.njit(cache=True)
def _etree_parents(colptr: np.ndarray, rowind: np.ndarray) -> np.ndarray:
    """Parent of each column in the elimination tree: its first row below the diagonal (-1: a root)."""
    n = colptr.size - 1
    parent = np.full(n, -1, np.int64)
    for j in range(n):
        if colptr[j + 1] - colptr[j] > 1:
            parent[j] = rowind[colptr[j] + 1]
    return parent


@numba.njit(cache=True)
def _reach(starts: np.ndarray, parent: np.ndarray, mark: np.ndarray, stamp: int, buf: np.ndarray) -> np.ndarray:
    """The ancestors of `starts` (with them), ascending: a topological order of L's columns."""
    k = 0
    for s in starts:
        j = s
        while j != -1 and mark[j] != stamp:
            mark[j] = stamp
            buf[k] = j
            k += 1
            j = parent[j]
    return np.sort(buf[:k])


@numba.njit(parallel=True, cache=True)
def _reach_sizes(parent: np.ndarray, b_ptr: np.ndarray, b_row: np.ndarray, threads: int) -> np.ndarray:
    """Number of nonzeros of each column of L^-1 b (b: CSC pointers and rows, permuted), the
    columns split in `threads` chunks."""
    n, k = parent.size, b_ptr.size - 1
    chunk = (k + threads - 1) // threads
    sizes = np.zeros(k, np.int64)
    for t in numba.prange(threads):
        mark, buf = np.zeros(n, np.int64), np.zeros(n, np.int64)
        for c in range(t * chunk, min(k, (t + 1) * chunk)):
            sizes[c] = _reach(b_row[b_ptr[c]:b_ptr[c + 1]], parent, mark, c + 1, buf).size
    return sizes


@numba.njit(parallel=True, cache=True)
def _forward(colptr: np.ndarray, rowind: np.ndarray, values: np.ndarray, parent: np.ndarray,
             b_ptr: np.ndarray, b_row: np.ndarray, b_val: np.ndarray, y_ptr: np.ndarray,
             y_row: np.ndarray, y_val: np.ndarray, threads: int) -> None:
    """Columns of Y = L^-1 b into the CSC arrays (y_ptr from `_reach_sizes`): over the reach in
    ascending order, y_j = x_j / L_jj and x_i -= L_ij y_j below the diagonal."""
    n, k = parent.size, b_ptr.size - 1
    chunk = (k + threads - 1) // threads
    for t in numba.prange(threads):
        mark, buf, x = np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros(n)
        for c in range(t * chunk, min(k, (t + 1) * chunk)):
            reach = _reach(b_row[b_ptr[c]:b_ptr[c + 1]], parent, mark, c + 1, buf)
            for p in range(b_ptr[c], b_ptr[c + 1]):
                x[b_row[p]] += b_val[p]
            for j in reach:
                xj = x[j] / values[colptr[j]]
                x[j] = xj
                if xj != 0.0:
                    for p in range(colptr[j] + 1, colptr[j + 1]):
                        x[rowind[p]] -= values[p] * xj
            start = y_ptr[c]
            for i in range(reach.size):
                y_row[start + i] = reach[i]
                y_val[start + i] = x[reach[i]]
                x[reach[i]] = 0.0


@numba.njit(parallel=True, cache=True)
def _gram_rows(a_ptr: np.ndarray, a_row: np.ndarray, a_val: np.ndarray, position: np.ndarray,
               dense: np.ndarray, out: np.ndarray) -> None:
    """out[i, :] += sum_k a_val[k] dense[position[a_row[k]], :] over column i's entries whose row
    is one of dense's (position >= 0), the columns i of a split between the threads."""
    for i in numba.prange(a_ptr.size - 1):
        for k in range(a_ptr[i], a_ptr[i + 1]):
            p = position[a_row[k]]
            if p >= 0:
                v = a_val[k]
                for j in range(dense.shape[1]):
                    out[i, j] += v * dense[p, j]


def gram(a: sp.spmatrix, b: sp.spmatrix, block_columns: int = 64) -> np.ndarray:
    """A^T B (m, k) dense for sparse A (n, m) and B (n, k), e.g. the compliance Y_A^T Y_B of
    half solves (`SparseCholesky.forward`).

    B is scattered into a dense block on the union of its rows, `block_columns` columns at a
    time, and each column of A is dotted with it over its own rows (numba, parallel over A's
    columns). Half solves share most of their rows (every reach ends at the root separator),
    which makes this 3-4 times faster than scipy's sparse product with its symbolic pass."""
    a, b = sp.csc_matrix(a), sp.csc_matrix(b)
    if a.shape[0] != b.shape[0]:
        raise ValueError(f"gram: A {a.shape} and B {b.shape} need the same number of rows")
    out = np.zeros((a.shape[1], b.shape[1]))
    a_ptr, a_row, a_val = a.indptr.astype(np.int64), a.indices.astype(np.int64), a.data.astype(np.float64)
    position = np.full(a.shape[0], -1, dtype=np.int64)
    for start in range(0, b.shape[1], block_columns):
        part = b[:, start:start + block_columns].tocoo()
        rows = np.unique(part.row)
        position[rows] = np.arange(rows.size)
        dense = np.zeros((rows.size, part.shape[1]))
        np.add.at(dense, (position[part.row], part.col), part.data)
        block = np.zeros((a.shape[1], part.shape[1]))
        _gram_rows(a_ptr, a_row, a_val, position, dense, block)
        out[:, start:start + part.shape[1]] = block
        position[rows] = -1
    return out


def nested_dissection(A: sp.csr_matrix) -> np.ndarray:
    """METIS nested-dissection ordering of the graph of A (new-to-old: A[p][:, p] is ordered).

    The unknowns with the same row pattern (the three of a node) are ordered as one vertex of
    the quotient graph, one after the other: an eighth of the edges for METIS. Patterns are
    told apart by their length and two sums of their column indices (A has a diagonal, so no
    row is empty); the quotient graph's edges are those of each group's first unknown,
    symmetrized (unknowns merged by a coincidence of both sums only order a little worse).
    Building the quotient graph from the first unknowns' rows instead of the product
    G^T A G of the group matrix G took the ordering of a 150k-unknown P2 block from 2.3 to
    1.3 s (METIS itself 1.2 s), with the same factor (141.2 against 141.0 M nonzeros)."""
    import pymetis

    A = sp.csr_matrix(A)
    index = A.indices.astype(np.int64)
    starts = A.indptr[:-1]
    n = A.shape[0]
    length = np.diff(A.indptr).astype(np.int64)
    total = np.add.reduceat(index, starts)
    squares = np.add.reduceat(index * index % 1_000_003, starts)
    by_pattern = np.lexsort((squares, total, length))
    signature = np.stack([length, total, squares])[:, by_pattern]
    new = np.r_[True, np.any(signature[:, 1:] != signature[:, :-1], axis=0)]
    group = np.empty(n, dtype=np.int64)
    group[by_pattern] = np.cumsum(new) - 1
    first = by_pattern[new]
    picked = A[first]
    quotient = sp.csr_matrix((np.ones(picked.nnz), group[picked.indices], picked.indptr), shape=(first.size,) * 2)
    quotient = (quotient + quotient.T).tocoo()
    off = quotient.row != quotient.col
    quotient = sp.csr_matrix((np.ones(int(off.sum())), (quotient.row[off], quotient.col[off])), shape=quotient.shape)
    order, _ = pymetis.nested_dissection(pymetis.CSRAdjacency(quotient.indptr, quotient.indices))
    rank = np.empty(quotient.shape[0], dtype=np.int64)
    rank[np.asarray(order, dtype=np.int64)] = np.arange(rank.size)
    return np.argsort(rank[group], kind="stable")


def matrix_fingerprint(A: sp.spmatrix) -> tuple[int, int, float, float]:
    """(n, nnz, sum of the values, sum of the values weighted by their column + 1) of a sparse
    matrix in canonical CSR form: tells whether a factor was made from this matrix (assembled
    again, in another process with the same thread counts, it gives the same numbers)."""
    A = sp.csr_matrix(A)
    if not A.has_canonical_format:
        A = A.copy()
        A.sum_duplicates()
    return (int(A.shape[0]), int(A.nnz), float(A.data.sum()), float(A.data @ (A.indices + 1.0)))


class SparseCholesky:
    """The factor P A P^T = L L^T of an SPD matrix A (n, n), kept for sparse forward substitutions.

    ``order`` (n,), new-to-old, is the fill-reducing ordering (default: `nested_dissection`).

    Attributes
    ----------
    n : int
        Order of A.
    perm : ndarray of int
        The ordering: (P b)_i = b[perm[i]].
    nnz : int
        Nonzeros of L.
    memory_bytes : float
        Memory of L's arrays (values and row indices).
    """

    def __init__(self, A: sp.spmatrix, progress: Progress, order: np.ndarray | None = None) -> None:
        from cvxopt import cholmod, matrix, spmatrix

        A = sp.csr_matrix(A)
        self.n = A.shape[0]
        if order is None:
            with progress.step(f"METIS ordering of {self.n:,} unknowns for the sparse half solves", "half_factor"):
                order = nested_dissection(A)
        lower = sp.tril(A, format="coo")
        with progress.step("CHOLMOD: Cholesky factor for the sparse half solves", "half_factor"):
            saved = dict(cholmod.options)
            cholmod.options.update(supernodal=2, nmethods=1)     # LL^T, with exactly the given ordering
            try:
                a = spmatrix(lower.data, lower.row.astype(int), lower.col.astype(int), (self.n, self.n))
                factor = cholmod.symbolic(a, p=matrix(order.astype(int)), uplo="L")
                cholmod.numeric(a, factor)
            except ArithmeticError as exc:
                raise FESolverError(f"CHOLMOD: the matrix is not positive definite (column {exc}): "
                                    "an ill-conditioned or singular system") from exc
            finally:
                cholmod.options.clear()
                cholmod.options.update(saved)
            p = matrix(np.arange(self.n, dtype=float))
            cholmod.solve(factor, p, sys=7)                       # P b for b = 0, 1, ..., n - 1
            self.perm = np.asarray(p, dtype=float).ravel().astype(np.int64)
            self._position = np.empty(self.n, dtype=np.int64)      # row i of A is row _position[i] of P A
            self._position[self.perm] = np.arange(self.n)
            L = cholmod.getfactor(factor)
            del factor
            colptr, rowind, values = L.CCS
            self.colptr = np.asarray(colptr, dtype=np.int64).ravel()
            self.rowind = np.asarray(rowind, dtype=np.int64).ravel()
            self.values = np.asarray(values, dtype=float).ravel()
            del L
        self.parent = _etree_parents(self.colptr, self.rowind)
        self.nnz = int(self.values.size)
        self.memory_bytes = 16.0 * self.nnz
        progress.say(f"sparse half-solve factor: {self.nnz:,} nonzeros, {self.memory_bytes / 2**30:.2f} GiB")

    def forward(self, b: sp.spmatrix) -> sp.csc_matrix:
        """Y = L^-1 P b (n, k) for sparse columns b (n, k), sparse."""
        coo = sp.coo_matrix(b, dtype=float)
        pb = sp.csc_matrix((coo.data, (self._position[coo.row], coo.col)), shape=coo.shape)
        b_ptr, b_row = pb.indptr.astype(np.int64), pb.indices.astype(np.int64)
        threads = numba.get_num_threads()
        sizes = _reach_sizes(self.parent, b_ptr, b_row, threads)
        y_ptr = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        y_row, y_val = np.empty(y_ptr[-1], dtype=np.int64), np.empty(y_ptr[-1])
        _forward(self.colptr, self.rowind, self.values, self.parent, b_ptr, b_row, pb.data, y_ptr, y_row, y_val, threads)
        return sp.csc_matrix((y_val, y_row, y_ptr), shape=b.shape)
