"""Global sparse matrices from element blocks: K = sum_e P_e^T K_e P_e, straight into CSR.

The pattern is that of the node graph: row node r couples with every node of the elements
that hold r. It is built row by row (the elements of each node from one stable sort of the
connectivity, their nodes collected with a marker and sorted), and each row's values are
gathered from the blocks of its elements, so the rows are independent: numba kernels, the
rows split between the threads, no atomics, no sort of the m nn^2 element entries (the sort
and bincounts of the numpy version took 2.6 s of 3.1 s on a 150k-DOF P2 block, this 0.6 s). DOF rows are
node-major: row b r + i holds, for each neighbour node c in ascending order, the columns
b c + j, j = 0 .. b - 1, so the indices come out sorted and without duplicates.
"""
from __future__ import annotations

import numba
import numpy as np
import scipy.sparse as sp

__all__ = ["scatter_blocks"]


@numba.njit(parallel=True, cache=True)
def _node_pattern(cells: np.ndarray, node_ptr: np.ndarray, node_elems: np.ndarray, n_nodes: int,
                  threads: int) -> tuple[np.ndarray, np.ndarray]:
    """CSR (pointers, sorted columns) of the node graph: r ~ c when an element holds both."""
    nn = cells.shape[1]
    counts = np.zeros(n_nodes, np.int64)
    chunk = (n_nodes + threads - 1) // threads
    for t in numba.prange(threads):
        mark = np.full(n_nodes, -1, np.int64)
        for r in range(t * chunk, min(n_nodes, (t + 1) * chunk)):
            k = 0
            for p in range(node_ptr[r], node_ptr[r + 1]):
                for a in range(nn):
                    c = cells[node_elems[p], a]
                    if mark[c] != r:
                        mark[c] = r
                        k += 1
            counts[r] = k
    ptr = np.zeros(n_nodes + 1, np.int64)
    ptr[1:] = np.cumsum(counts)
    cols = np.empty(ptr[-1], np.int64)
    for t in numba.prange(threads):
        mark = np.full(n_nodes, -1, np.int64)
        for r in range(t * chunk, min(n_nodes, (t + 1) * chunk)):
            k = ptr[r]
            for p in range(node_ptr[r], node_ptr[r + 1]):
                for a in range(nn):
                    c = cells[node_elems[p], a]
                    if mark[c] != r:
                        mark[c] = r
                        cols[k] = c
                        k += 1
            cols[ptr[r]:ptr[r + 1]] = np.sort(cols[ptr[r]:ptr[r + 1]])
    return ptr, cols


@numba.njit(parallel=True, cache=True)
def _gather_rows(cells: np.ndarray, blocks: np.ndarray, node_ptr: np.ndarray, node_elems: np.ndarray,
                 node_local: np.ndarray, ptr: np.ndarray, cols: np.ndarray, n_nodes: int, threads: int,
                 indices: np.ndarray, data: np.ndarray) -> None:
    """Column indices and values of the DOF rows (module docstring) for blocks (b, b, m, nn, nn):
    node row r's b DOF rows start at b^2 ptr[r] and are b width_r long."""
    bs, nn = blocks.shape[0], cells.shape[1]
    chunk = (n_nodes + threads - 1) // threads
    for t in numba.prange(threads):
        position = np.empty(n_nodes, np.int64)
        for r in range(t * chunk, min(n_nodes, (t + 1) * chunk)):
            width = ptr[r + 1] - ptr[r]
            row0 = bs * bs * ptr[r]
            for q in range(width):
                c = cols[ptr[r] + q]
                position[c] = q
                for i in range(bs):
                    for j in range(bs):
                        indices[row0 + i * bs * width + bs * q + j] = bs * c + j
            for p in range(node_ptr[r], node_ptr[r + 1]):
                e, a = node_elems[p], node_local[p]
                for c in range(nn):
                    at = row0 + bs * position[cells[e, c]]
                    for i in range(bs):
                        for j in range(bs):
                            data[at + i * bs * width + j] += blocks[i, j, e, a, c]


def scatter_blocks(cells: np.ndarray, blocks: np.ndarray, n_nodes: int) -> sp.csr_matrix:
    """Sum element blocks (b, b, m, nn, nn) into a CSR matrix of size (b n_nodes)^2 with
    sorted indices.

    Entry (i, j, e, a, c) goes to row b*cells[e, a] + i, column b*cells[e, c] + j (module
    docstring).
    """
    cells = np.ascontiguousarray(cells, dtype=np.int64)
    blocks = np.ascontiguousarray(blocks, dtype=np.float64)
    bs, nn = blocks.shape[0], cells.shape[1]
    flat = cells.ravel()
    order = np.argsort(flat, kind="stable")
    node_ptr = np.zeros(n_nodes + 1, np.int64)
    np.cumsum(np.bincount(flat, minlength=n_nodes), out=node_ptr[1:])
    node_elems, node_local = np.divmod(order, nn)        # element and local index of each incidence
    threads = numba.get_num_threads()
    ptr, cols = _node_pattern(cells, node_ptr, node_elems, n_nodes, threads)
    nnz = bs * bs * int(ptr[-1])
    indices, data = np.empty(nnz, np.int64), np.zeros(nnz)
    _gather_rows(cells, blocks, node_ptr, node_elems, node_local, ptr, cols, n_nodes, threads, indices, data)
    indptr = np.zeros(bs * n_nodes + 1, np.int64)
    indptr[1:] = np.cumsum(np.repeat(bs * np.diff(ptr), bs))
    itype = np.int32 if max(nnz, bs * n_nodes) < 2**31 else np.int64
    matrix = sp.csr_matrix((data, indices.astype(itype), indptr.astype(itype)), shape=(bs * n_nodes,) * 2)
    matrix.has_sorted_indices = True
    return matrix
