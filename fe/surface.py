"""Quadrature on tagged boundary triangles (3-node flat or 6-node curved faces).

A face is mapped from the reference triangle by x(xi) = sum_a N_a(xi) x_a; the tangents
t1 = dx/dxi1, t2 = dx/dxi2 give the area element dA = |t1 x t2| dxi and the outward unit
normal n = t1 x t2 / |t1 x t2| (faces are oriented by the right-hand rule).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .scatter import scatter_blocks
from .elements import TRI_NODES, tri_shape
from .errors import FEInputError
from .mesh import TetMesh
from .quadrature import tri_rule


@dataclass(frozen=True)
class FaceQuadrature:
    """Quadrature data of one face tag: k faces, q points per face.

    points (k, q, 3) mm, normals (k, q, 3) outward unit, weights (k, q) mm^2 (reference
    weight times area Jacobian), shape (q, nf) face shape-function values, faces (k, nf).
    """

    points: np.ndarray
    normals: np.ndarray
    weights: np.ndarray
    shape: np.ndarray
    faces: np.ndarray


def _face_order(faces: np.ndarray) -> int:
    return 1 if faces.shape[1] == 3 else 2


def _tangent_cross(x: np.ndarray, dref: np.ndarray) -> np.ndarray:
    """t1 x t2 (k, q, 3) from face node coordinates (k, nf, 3), gradients (q, nf, 2)."""
    t = np.einsum("kai,qaj->kqij", x, dref)
    return np.cross(t[..., 0], t[..., 1])


def face_quadrature(mesh: TetMesh, tag: str, quadrature_order: int | None = None) -> FaceQuadrature:
    """Quadrature points, outward normals and weights on the faces of ``tag``.

    The default degree 2 order + 1 integrates N_a N_b exactly on flat faces with one degree
    to spare for curved (isoparametric) faces.
    """
    faces = mesh.faces(tag)
    order = _face_order(faces)
    degree = 2 * order + 1 if quadrature_order is None else quadrature_order
    xi, w = tri_rule(degree)
    n, dref = tri_shape(xi, order)
    x = mesh.points[faces]
    cross = _tangent_cross(x, dref)
    jac = np.linalg.norm(cross, axis=-1)
    if faces.shape[0] and np.min(jac) <= 0.0:
        raise FEInputError(f"face_tags[{tag!r}]", "a degenerate face (zero area)", "non-degenerate triangles")
    return FaceQuadrature(np.einsum("qa,kai->kqi", n, x), cross / jac[..., None], jac * w, n, faces)


def face_normals_at_quadrature(mesh: TetMesh, tag: str, quadrature_order: int | None = None
                               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(points (k, q, 3), unit outward normals (k, q, 3), weights (k, q) in mm^2)."""
    fq = face_quadrature(mesh, tag, quadrature_order)
    return fq.points, fq.normals, fq.weights


def tag_area(mesh: TetMesh, tag: str) -> float:
    """Area of a face tag in mm^2."""
    return float(face_quadrature(mesh, tag).weights.sum())


def surface_mass_matrix(mesh: TetMesh, tag: str, quadrature_order: int | None = None) -> sp.csr_matrix:
    """Scalar boundary mass matrix M_ab = int_tag N_a N_b dA, (n_nodes, n_nodes), mm^2."""
    fq = face_quadrature(mesh, tag, quadrature_order)
    blocks = np.einsum("kq,qa,qb->kab", fq.weights, fq.shape, fq.shape)
    return scatter_blocks(fq.faces, blocks[None, None], mesh.n_nodes)


def nodal_normals(mesh: TetMesh, tag: str) -> np.ndarray:
    """Area-weighted outward unit normals at the nodes of a tag, (n_nodes, 3).

    Each face contributes its exact geometric normal at the node (for curved 6-node faces
    the normal of the isoparametric surface there), weighted by the face area; the sum is
    normalised. Rows of nodes outside the tag are zero.
    """
    faces = mesh.faces(tag)
    order = _face_order(faces)
    nf = faces.shape[1]
    _, dref = tri_shape(TRI_NODES[:nf], order)  # (nf, nf, 2): gradients at each node
    x = mesh.points[faces]
    cross = _tangent_cross(x, dref)  # (k, nf, 3)
    unit = cross / np.linalg.norm(cross, axis=-1, keepdims=True)
    area = face_quadrature(mesh, tag).weights.sum(axis=1)
    out = np.zeros((mesh.n_nodes, 3))
    np.add.at(out, faces.ravel(), (unit * area[:, None, None]).reshape(-1, 3))
    norm = np.linalg.norm(out, axis=1)
    nz = norm > 0
    out[nz] /= norm[nz, None]
    return out
