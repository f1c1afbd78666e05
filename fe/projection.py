"""Closest points on 3- and 6-node triangle faces (mm): the feet of points on a meshed surface.

For a point x and a face x(xi) = sum_a N_a(xi) X_a (the P1/P2 triangle of `fe.elements`), the
foot minimises |x(xi) - x|^2 over the reference triangle xi1, xi2 >= 0, xi1 + xi2 <= 1. It is
found by Gauss-Newton from the centroid: J = dx/dxi (3 x 2), step = -(J^T J)^-1 J^T r with the
2 x 2 system solved in closed form, xi clipped back onto the triangle after each step; a P1 face
is flat, so two steps reach its foot. The steps run in a numba kernel, one point and candidate
face at a time, the points split between the threads (the stacked numpy products of the same
steps made a tenth of a seed level's contact time).
"""
from __future__ import annotations

import numba
import numpy as np
from scipy.spatial import cKDTree

__all__ = ["project_on_faces"]

INSIDE = 1e-9
"""Smallest barycentric coordinate of a foot counted as strictly inside its face."""


@numba.njit(cache=True, inline="always")
def _shape(x: float, y: float, order: int, n: np.ndarray, dn: np.ndarray) -> None:
    """Values n (nf,) and reference gradients dn (nf, 2) of the P1/P2 triangle at (x, y),
    VTK node order (`fe.elements.tri_shape`)."""
    l0, l1, l2 = 1.0 - x - y, x, y
    if order == 1:
        n[0], n[1], n[2] = l0, l1, l2
        dn[0, 0], dn[0, 1], dn[1, 0], dn[1, 1], dn[2, 0], dn[2, 1] = -1.0, -1.0, 1.0, 0.0, 0.0, 1.0
        return
    n[0], n[1], n[2] = l0 * (2.0 * l0 - 1.0), l1 * (2.0 * l1 - 1.0), l2 * (2.0 * l2 - 1.0)
    n[3], n[4], n[5] = 4.0 * l0 * l1, 4.0 * l1 * l2, 4.0 * l2 * l0
    c0 = 4.0 * l0 - 1.0
    dn[0, 0], dn[0, 1] = -c0, -c0
    dn[1, 0], dn[1, 1] = 4.0 * l1 - 1.0, 0.0
    dn[2, 0], dn[2, 1] = 0.0, 4.0 * l2 - 1.0
    dn[3, 0], dn[3, 1] = 4.0 * (l0 - l1), -4.0 * l1
    dn[4, 0], dn[4, 1] = 4.0 * l2, 4.0 * l1
    dn[5, 0], dn[5, 1] = -4.0 * l2, 4.0 * (l0 - l2)


@numba.njit(parallel=True, cache=True)
def _gauss_newton(xf: np.ndarray, idx: np.ndarray, x: np.ndarray, order: int, n_iter: int
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Feet xi (p, c, 2) and distances (p, c) of x (p, 3) on the candidate faces idx (p, c) of
    the face coordinates xf (k, nf, 3) (module docstring)."""
    p, c = idx.shape
    nf = xf.shape[1]
    xi_out = np.empty((p, c, 2))
    dist = np.empty((p, c))
    for i in numba.prange(p):
        n, dn, r = np.empty(nf), np.empty((nf, 2)), np.empty(3)
        j0, j1 = np.empty(3), np.empty(3)
        for k in range(c):
            f = idx[i, k]
            u, v = 1.0 / 3.0, 1.0 / 3.0
            for step in range(n_iter + 1):
                _shape(u, v, order, n, dn)
                for d in range(3):
                    r[d], j0[d], j1[d] = -x[i, d], 0.0, 0.0
                    for a in range(nf):
                        r[d] += n[a] * xf[f, a, d]
                        j0[d] += dn[a, 0] * xf[f, a, d]
                        j1[d] += dn[a, 1] * xf[f, a, d]
                if step == n_iter:          # the residual at the last foot
                    break
                aa = j0[0] * j0[0] + j0[1] * j0[1] + j0[2] * j0[2]
                bb = j0[0] * j1[0] + j0[1] * j1[1] + j0[2] * j1[2]
                dd = j1[0] * j1[0] + j1[1] * j1[1] + j1[2] * j1[2]
                g0 = j0[0] * r[0] + j0[1] * r[1] + j0[2] * r[2]
                g1 = j1[0] * r[0] + j1[1] * r[1] + j1[2] * r[2]
                det = aa * dd - bb * bb
                if det > 0.0:
                    u += (bb * g1 - dd * g0) / det
                    v += (bb * g0 - aa * g1) / det
                u, v = max(u, 0.0), max(v, 0.0)           # clip onto the reference triangle
                s = u + v
                if s > 1.0:
                    u, v = u - 0.5 * (s - 1.0), v - 0.5 * (s - 1.0)
                u, v = min(max(u, 0.0), 1.0), min(max(v, 0.0), 1.0)
            xi_out[i, k, 0], xi_out[i, k, 1] = u, v
            dist[i, k] = np.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    return xi_out, dist


def project_on_faces(points: np.ndarray, faces: np.ndarray, x: np.ndarray, n_candidates: int = 8,
                     n_iter: int = 8, hint: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closest points of x (p, 3) mm on the 3-/6-node faces (k, nf) of node coordinates
    `points` (n, 3) mm: Gauss-Newton (module docstring) on the `n_candidates` faces nearest by
    centroid, the foot of smallest distance.

    With ``hint`` (p,) (a face index per point, e.g. its last foot's, -1 for none), a point
    whose foot on its hinted face lies strictly inside that face (every barycentric coordinate
    above `INSIDE`) keeps it (a stationary point of the distance inside a face, the closest
    point for points nearer than the surface's radii of curvature), and only the others search
    the candidates. Returns xi (p, 2), face index (p,), distance (p,) mm.
    """
    order = 1 if faces.shape[1] == 3 else 2
    n_iter = n_iter if order == 2 else 2
    xf = np.ascontiguousarray(points[faces], dtype=np.float64)  # (k, nf, 3)
    x = np.ascontiguousarray(x, dtype=np.float64)
    xi = np.zeros((x.shape[0], 2))
    face = np.full(x.shape[0], -1, dtype=np.int64)
    dist = np.zeros(x.shape[0])
    search = np.ones(x.shape[0], dtype=bool)
    hinted = np.zeros(0, dtype=np.int64) if hint is None else np.flatnonzero(np.asarray(hint) >= 0)
    if hinted.size:
        hint_faces = np.asarray(hint, dtype=np.int64)[hinted, None]
        xi_h, dist_h = _gauss_newton(xf, hint_faces, x[hinted], order, n_iter)
        inside = np.min(np.column_stack([xi_h[:, 0], 1.0 - xi_h[:, 0].sum(axis=-1)]), axis=1) > INSIDE
        keep = hinted[inside]
        xi[keep], face[keep], dist[keep] = xi_h[inside, 0], hint_faces[inside, 0], dist_h[inside, 0]
        search[keep] = False
    todo = np.flatnonzero(search)
    if todo.size:
        cand = min(n_candidates, faces.shape[0])
        _, idx = cKDTree(xf.mean(axis=1)).query(x[todo], k=cand)
        idx = np.ascontiguousarray(idx.reshape(todo.size, cand), dtype=np.int64)
        xi_c, dist_c = _gauss_newton(xf, idx, x[todo], order, n_iter)
        best = np.argmin(dist_c, axis=1)
        rows = np.arange(todo.size)
        xi[todo], face[todo], dist[todo] = xi_c[rows, best], idx[rows, best], dist_c[rows, best]
    return xi, face, dist
