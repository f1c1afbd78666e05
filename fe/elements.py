"""Lagrange shape functions on the reference tetrahedron and triangle (VTK node order).

Tetrahedron, barycentric coordinates L0 = 1 - x - y - z, L1 = x, L2 = y, L3 = z:

* P1 (4 nodes): N_i = L_i.
* P2 (10 nodes): corners N_i = L_i (2 L_i - 1); midside nodes N = 4 L_i L_j on the edges
  01, 12, 02, 03, 13, 23 (VTK ``QUADRATIC_TETRA``, meshio ``tetra10``).

Triangle, L0 = 1 - x - y, L1 = x, L2 = y: P1 (3 nodes) and P2 (6 nodes: corners, then
midside nodes on the edges 01, 12, 20; VTK ``QUADRATIC_TRIANGLE``).
"""
from __future__ import annotations

import numpy as np

#: Local corner pairs of the six tetrahedron edges, in VTK midside-node order.
TET_EDGES = np.array([[0, 1], [1, 2], [0, 2], [0, 3], [1, 3], [2, 3]], dtype=np.int64)
#: Local corner pairs of the three triangle edges, in VTK midside-node order.
TRI_EDGES = np.array([[0, 1], [1, 2], [2, 0]], dtype=np.int64)
#: Reference coordinates of the 10 tetrahedron nodes.
TET_NODES = np.array(
    [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1],
     [0.5, 0, 0], [0.5, 0.5, 0], [0, 0.5, 0], [0, 0, 0.5], [0.5, 0, 0.5], [0, 0.5, 0.5]],
    dtype=float,
)
#: Reference coordinates of the 6 triangle nodes.
TRI_NODES = np.array([[0, 0], [1, 0], [0, 1], [0.5, 0], [0.5, 0.5], [0, 0.5]], dtype=float)


def _barycentric(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Barycentric coordinates (q, d+1) and their constant gradients (d+1, d)."""
    xi = np.atleast_2d(np.asarray(xi, dtype=float))
    d = xi.shape[1]
    lam = np.column_stack([1.0 - xi.sum(axis=1), xi])
    dlam = np.vstack([-np.ones((1, d)), np.eye(d)])
    return lam, dlam


def _lagrange(xi: np.ndarray, order: int, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lam, dlam = _barycentric(xi)
    if order == 1:
        return lam, np.broadcast_to(dlam, (lam.shape[0],) + dlam.shape).copy()
    corner = lam * (2.0 * lam - 1.0)
    dcorner = (4.0 * lam - 1.0)[:, :, None] * dlam[None, :, :]
    i, j = edges[:, 0], edges[:, 1]
    mid = 4.0 * lam[:, i] * lam[:, j]
    dmid = 4.0 * (lam[:, i, None] * dlam[None, j, :] + lam[:, j, None] * dlam[None, i, :])
    return np.hstack([corner, mid]), np.concatenate([dcorner, dmid], axis=1)


def tet_shape(xi: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Values (q, nn) and reference gradients (q, nn, 3) of the P1/P2 tetrahedron."""
    return _lagrange(xi, order, TET_EDGES)


def tri_shape(xi: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Values (q, nn) and reference gradients (q, nn, 2) of the P1/P2 triangle."""
    return _lagrange(xi, order, TRI_EDGES)
