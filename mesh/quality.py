"""Element quality and volume of straight and curved (10-node) tetrahedra.

Scaled Jacobian of the straight tetrahedron with corners p0..p3 (Verdict's
definition, 1 for the regular tetrahedron, <= 0 when inverted):

    SJ = sqrt(2) * 6 V / max_i (l_i1 l_i2 l_i3)

where 6 V = (p1 - p0) . ((p2 - p0) x (p3 - p0)) and l_ij are the lengths of
the three edges at corner i.  Dihedral angles are the angles between the two
faces at each of the six edges (regular tetrahedron: 70.53 deg).

For 10-node elements the Jacobian ratio det J(xi) / (6 V) is sampled at the
ten nodes and the centroid; a ratio <= 0 anywhere means a folded element.
The curved volume is the integral of det J, a cubic in xi, integrated exactly
by a degree-3 rule.
"""

from __future__ import annotations

import numpy as np

from fe.elements import TET_EDGES, TET_NODES, tet_shape
from fe.quadrature import tet_rule

_OPPOSITE = np.array([[2, 3], [0, 3], [1, 3], [1, 2], [0, 2], [0, 1]])
"""For each edge (i, j) of TET_EDGES, the two other corners (k, l)."""


def corner_volumes6(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Six times the signed volume of each straight tetrahedron (m,) mm^3."""
    p = points[cells[:, :4]]
    return np.einsum("ij,ij->i", p[:, 1] - p[:, 0], np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]))


def scaled_jacobian(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Scaled Jacobian (m,) of the straight tetrahedra spanned by the corners."""
    p = points[cells[:, :4]]
    length = np.linalg.norm(p[:, TET_EDGES[:, 1]] - p[:, TET_EDGES[:, 0]], axis=2)  # (m, 6)
    at_corner = np.stack([length[:, [0, 2, 3]].prod(axis=1), length[:, [0, 1, 4]].prod(axis=1),
                          length[:, [1, 2, 5]].prod(axis=1), length[:, [3, 4, 5]].prod(axis=1)],
                         axis=1)
    return np.sqrt(2.0) * corner_volumes6(points, cells) / at_corner.max(axis=1)


def dihedral_angles_deg(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Dihedral angles (m, 6) in degrees at the six edges of each straight tetrahedron."""
    p = points[cells[:, :4]]
    a, b = p[:, TET_EDGES[:, 0]], p[:, TET_EDGES[:, 1]]
    e = b - a
    e /= np.linalg.norm(e, axis=2, keepdims=True)
    u = p[:, _OPPOSITE[:, 0]] - a
    v = p[:, _OPPOSITE[:, 1]] - a
    u -= np.sum(u * e, axis=2, keepdims=True) * e
    v -= np.sum(v * e, axis=2, keepdims=True) * e
    cos = np.sum(u * v, axis=2) / (np.linalg.norm(u, axis=2) * np.linalg.norm(v, axis=2))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


_CHUNK = 50_000
"""Elements per block in the Jacobian evaluation (bounds the temporary memory)."""


def _jacobian_dets(points: np.ndarray, cells: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """det J (m, q) of the 10-node map at reference points xi (q, 3)."""
    _, dref = tet_shape(xi, 2)
    out = np.empty((len(cells), len(xi)))
    for start in range(0, len(cells), _CHUNK):
        block = cells[start:start + _CHUNK]
        out[start:start + len(block)] = np.linalg.det(
            np.einsum("eai,qaj->eqij", points[block], dref))
    return out


def p2_jacobian_ratio(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """min over nodes and centroid of det J / (6 V) (m,) for 10-node tetrahedra."""
    xi = np.vstack([TET_NODES, np.full((1, 3), 0.25)])
    return _jacobian_dets(points, cells, xi).min(axis=1) / corner_volumes6(points, cells)


def p2_volume(points: np.ndarray, cells: np.ndarray) -> float:
    """Total volume (mm^3) of curved 10-node tetrahedra, exact for their cubic det J."""
    xi, w = tet_rule(3)
    return float(np.sum(_jacobian_dets(points, cells, xi) @ w))
