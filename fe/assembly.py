"""Isotropic linear elasticity: material, element geometry and stiffness assembly.

The stiffness is K_{(a,i),(b,j)} = sum_q w_q det J_q [lam G_ai G_bj + mu G_aj G_bi
+ mu delta_ij G_a . G_b], with G_a = grad N_a at the quadrature point q (isoparametric map),
which is B^T D B written without the 6x(3 nn) B matrix. DOFs are node-major:
dof = 3 node + component. Units: mm, MPa -> K in N/mm.

Everything is vectorized over elements (in cache-sized chunks): straight elements contract
per-element Jacobian coefficients with a constant reference tensor in one matrix product,
curved (isoparametric P2) elements sum over quadrature points. The sparse matrix is gathered
row by row from the element blocks (`fe.scatter.scatter_blocks`); there is no per-element
Python loop.
"""
from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse as sp

from .elements import TET_EDGES, tet_shape
from .errors import FEInputError
from .mesh import TetMesh
from .quadrature import tet_rule
from .scatter import scatter_blocks


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material: Young's modulus (MPa) and Poisson's ratio."""

    youngs_modulus_mpa: float
    poisson_ratio: float

    def __post_init__(self) -> None:
        e, nu = self.youngs_modulus_mpa, self.poisson_ratio
        if not (isinstance(e, (int, float, np.floating, np.integer)) and np.isfinite(e) and e > 0):
            raise FEInputError("youngs_modulus_mpa", e, "a positive finite number (MPa)")
        if not (isinstance(nu, (int, float, np.floating, np.integer)) and -1.0 < nu < 0.5):
            raise FEInputError("poisson_ratio", nu, "a number in (-1, 0.5)")

    @property
    def lame_lambda(self) -> float:
        e, nu = self.youngs_modulus_mpa, self.poisson_ratio
        return e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))

    @property
    def shear_modulus(self) -> float:
        return self.youngs_modulus_mpa / (2.0 * (1.0 + self.poisson_ratio))

    def stress(self, strain: np.ndarray) -> np.ndarray:
        """Stress tensors (..., 3, 3) in MPa from strain tensors (..., 3, 3)."""
        tr = np.trace(strain, axis1=-2, axis2=-1)[..., None, None]
        return self.lame_lambda * tr * np.eye(3) + 2.0 * self.shear_modulus * strain


def is_curved(mesh: TetMesh) -> bool:
    """True if any P2 midside node is off the midpoint of its straight edge."""
    return bool(_curved_mask(mesh.points[mesh.cells].transpose(1, 2, 0)).any())


def default_quadrature_order(mesh: TetMesh) -> int:
    """Default stiffness quadrature degree.

    1 for P1, 2 for straight P2 (both exact), 3 for curved P2: the cofactors of the
    isoparametric Jacobian are quadratic, so degree 3 integrates int grad N_a dV exactly
    and the patch test holds on curved meshes.
    """
    if mesh.order == 1:
        return 1
    return 3 if is_curved(mesh) else 2


def element_gradients(mesh: TetMesh, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Physical shape-function gradients at reference points.

    Returns G (m, q, nn, 3) with G[e, q, a] = grad N_a (1/mm) and det J (m, q) (mm^3 per
    reference volume). Raises FEInputError on an inverted or degenerate element.
    J_ij = dx_i / dxi_j = sum_a x_ai dN_a/dxi_j and G_a = J^-T dN_a/dxi, J^-1 from its adjugate,
    per element and point in a numba kernel (`_gradients`: the elements split between the
    threads, G written in its final layout).
    """
    _, dref = tet_shape(xi, mesh.order)  # (q, nn, 3)
    nq, nn = dref.shape[:2]
    grads, det = np.empty((mesh.n_cells, nq, nn, 3)), np.empty((mesh.n_cells, nq))
    _gradients(np.ascontiguousarray(mesh.points, dtype=np.float64), np.ascontiguousarray(mesh.cells, dtype=np.int64),
               np.ascontiguousarray(dref), grads, det)
    _check_det(det)
    return grads, det


@numba.njit(cache=True, inline="always")
def nodal_gradient(values: np.ndarray, cell: np.ndarray, grads: np.ndarray) -> tuple[float, ...]:
    """The nine entries, row by row, of sum_a v_a (x) g_a: the gradient d v_i / d y_k of a nodal
    vector field v (n, 3) over an element with nodes `cell` (nn,), from its shape functions'
    gradients g (nn, 3) with respect to y (the Jacobian dx/dxi for v = x and g = dN/dxi; the
    displacement gradient for v = u and g = dN/dx)."""
    h00 = h01 = h02 = h10 = h11 = h12 = h20 = h21 = h22 = 0.0
    for a in range(grads.shape[0]):
        n = cell[a]
        v0, v1, v2 = values[n, 0], values[n, 1], values[n, 2]
        g0, g1, g2 = grads[a, 0], grads[a, 1], grads[a, 2]
        h00 += v0 * g0
        h01 += v0 * g1
        h02 += v0 * g2
        h10 += v1 * g0
        h11 += v1 * g1
        h12 += v1 * g2
        h20 += v2 * g0
        h21 += v2 * g1
        h22 += v2 * g2
    return h00, h01, h02, h10, h11, h12, h20, h21, h22


@numba.njit(parallel=True, cache=True)
def _gradients(points: np.ndarray, cells: np.ndarray, dref: np.ndarray, grads: np.ndarray, det: np.ndarray) -> None:
    """G (m, q, nn, 3) and det J (m, q) into `grads` and `det` (`element_gradients`)."""
    nq, nn = dref.shape[0], dref.shape[1]
    for e in numba.prange(cells.shape[0]):
        for q in range(nq):
            j00, j01, j02, j10, j11, j12, j20, j21, j22 = nodal_gradient(points, cells[e], dref[q])
            c00, c01, c02 = j11 * j22 - j12 * j21, j12 * j20 - j10 * j22, j10 * j21 - j11 * j20
            c10, c11, c12 = j02 * j21 - j01 * j22, j00 * j22 - j02 * j20, j01 * j20 - j00 * j21
            c20, c21, c22 = j01 * j12 - j02 * j11, j02 * j10 - j00 * j12, j00 * j11 - j01 * j10
            d = j00 * c00 + j01 * c01 + j02 * c02       # det J; J^-1 = C^T / det (C the cofactors)
            det[e, q] = d
            r = 1.0 / d if d != 0.0 else 0.0
            for a in range(nn):
                d0, d1, d2 = dref[q, a, 0], dref[q, a, 1], dref[q, a, 2]
                # G_i = sum_j (J^-1)_ji dN/dxi_j = sum_j C_ij dN/dxi_j / det
                grads[e, q, a, 0] = (c00 * d0 + c01 * d1 + c02 * d2) * r
                grads[e, q, a, 1] = (c10 * d0 + c11 * d1 + c12 * d2) * r
                grads[e, q, a, 2] = (c20 * d0 + c21 * d1 + c22 * d2) * r


def _quadrature(mesh: TetMesh, quadrature_order: int | None) -> tuple[np.ndarray, np.ndarray]:
    degree = default_quadrature_order(mesh) if quadrature_order is None else quadrature_order
    return tet_rule(degree)


def _jacobian_soa(x: np.ndarray, dref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse Jacobians and determinants, elements on the last axis.

    x: node coordinates (nn, 3, m); dref: reference gradients (q, nn, 3). Returns
    inv (q, 3, 3, m) with inv[q, j, i] = dxi_j / dx_i, and det (q, m).
    """
    jac = np.einsum("qaj,aie->qije", dref, x, optimize=True)  # dx_i / dxi_j
    a, b, c = jac[:, 0], jac[:, 1], jac[:, 2]
    cof = np.stack([np.cross(b, c, axis=1), np.cross(c, a, axis=1), np.cross(a, b, axis=1)], axis=1)
    det = np.einsum("qie,qie->qe", a, cof[:, 0])
    # inverse of J: (J^-1)_{j i} = cof_{i j} / det, cof rows are the cofactor vectors
    return cof.transpose(0, 2, 1, 3) / det[:, None, None, :], det


def _straight_chunk(x: np.ndarray, dref: np.ndarray, w: np.ndarray, lam: float, mu: float,
                    out: np.ndarray) -> None:
    """Stiffness of straight elements into ``out`` (9, m, nn^2): K[3 i + j, e, nn a + b].

    J is constant, so with the reference tensor S[k, l, a, b] = sum_q w_q dN_a/dxi_k
    dN_b/dxi_l (exact for the quadrature), P[i, j, a, b] = det J sum_kl (J^-1)_ki
    (J^-1)_lj S[k, l, a, b] and K[i, j] = lam P[i, j] + mu P[j, i] + mu delta_ij
    sum_n P[n, n]. The coefficients are combined first, then contracted with S in one
    matrix product (9 m x 9) @ (9 x nn^2).
    """
    inv, det = _jacobian_soa(x, dref[:1])
    _check_det(det)
    nn, m = dref.shape[1], x.shape[-1]
    S = np.einsum("q,qak,qbl->klab", w, dref, dref)
    c = np.einsum("kie,lje->ijekl", inv[0] * det[0], inv[0])  # (3, 3, m, 3, 3)
    np.matmul(_isotropic(c, lam, mu).reshape(9, m, 9), S.reshape(9, nn * nn), out=out)


_CURVED_CHUNK = 256  # elements per curved-kernel pass (keeps the batched products in cache)


def _curved_chunk(x: np.ndarray, dref: np.ndarray, w: np.ndarray, lam: float, mu: float,
                  out: np.ndarray) -> None:
    """Stiffness of curved (isoparametric) elements into ``out`` (9, m, nn^2).

    P[i, j, a, b] = sum_q w_q det J_q G_qai G_qbj with G_qa = J_q^-T grad_ref N_a, one
    batched (3 nn x q) @ (q x 3 nn) product per element; K as in :func:`_straight_chunk`.
    """
    m = x.shape[-1]
    if m > _CURVED_CHUNK:
        for start in range(0, m, _CURVED_CHUNK):
            sl = slice(start, min(start + _CURVED_CHUNK, m))
            _curved_chunk(np.ascontiguousarray(x[..., sl]), dref, w, lam, mu, out[:, sl])
        return
    inv, det = _jacobian_soa(x, dref)
    _check_det(det)
    nq, nn = dref.shape[:2]
    G = np.einsum("qaj,qjie->eqia", dref, inv).reshape(m, nq, 3 * nn)
    wG = G * (det * w[:, None]).T[:, :, None]
    P = np.matmul(wG.transpose(0, 2, 1), G).reshape(m, 3, nn, 3, nn).transpose(1, 3, 0, 2, 4)
    out[...] = _isotropic(P, lam, mu).reshape(9, m, nn * nn)


def _isotropic(P: np.ndarray, lam: float, mu: float) -> np.ndarray:
    """K[i, j] = lam P[i, j] + mu P[j, i] + mu delta_ij sum_n P[n, n] on the leading axes."""
    K = lam * P
    K += mu * np.swapaxes(P, 0, 1)
    tr = mu * (P[0, 0] + P[1, 1] + P[2, 2])
    for i in range(3):
        K[i, i] += tr
    return K


def _check_det(det: np.ndarray) -> None:
    if np.min(det) <= 0.0:
        raise FEInputError("cells", "elements with det J <= 0",
                           "positively oriented, non-degenerate tetrahedra (VTK order)")


def _curved_mask(x: np.ndarray, rtol: float = 1e-10) -> np.ndarray:
    """Per element (m,): True if a P2 midside node is off its edge midpoint. x: (nn, 3, m)."""
    if x.shape[0] == 4:
        return np.zeros(x.shape[-1], dtype=bool)
    mid = 0.5 * (x[TET_EDGES[:, 0]] + x[TET_EDGES[:, 1]])
    size = np.abs(x[1] - x[0]).max(axis=0)
    return np.abs(x[4:] - mid).max(axis=(0, 1)) > rtol * size


def element_stiffness(mesh: TetMesh, material: Material, quadrature_order: int | None = None,
                      chunk: int = 1024) -> np.ndarray:
    """Element stiffness blocks (3, 3, m, nn, nn) in N/mm: K[i, j, e, a, b] couples
    component i of local node a with component j of local node b in element e.

    Computed on chunks of ``chunk`` elements (small enough to stay in cache); straight and
    curved elements take separate kernels (:func:`_straight_chunk`, :func:`_curved_chunk`).
    """
    xi, w = _quadrature(mesh, quadrature_order)
    _, dref = tet_shape(xi, mesh.order)
    lam, mu = material.lame_lambda, material.shear_modulus
    nn, m = mesh.cells.shape[1], mesh.n_cells
    out = np.empty((9, m, nn * nn))
    for start in range(0, m, chunk):
        stop = min(start + chunk, m)
        x = np.ascontiguousarray(mesh.points[mesh.cells[start:stop]].transpose(1, 2, 0))
        curved = _curved_mask(x)
        if not curved.any():
            _straight_chunk(x, dref, w, lam, mu, out[:, start:stop])
            continue
        for sel, kernel in ((np.flatnonzero(~curved), _straight_chunk), (np.flatnonzero(curved), _curved_chunk)):
            if sel.size:
                part = np.empty((9, sel.size, nn * nn))
                kernel(np.ascontiguousarray(x[..., sel]), dref, w, lam, mu, part)
                out[:, start + sel] = part
    return out.reshape(3, 3, m, nn, nn)


def assemble_stiffness(mesh: TetMesh, material: Material,
                       quadrature_order: int | None = None) -> sp.csr_matrix:
    """Global stiffness matrix (n_dofs, n_dofs), CSR, N/mm; node-major DOFs."""
    if not isinstance(mesh, TetMesh):
        raise FEInputError("mesh", type(mesh).__name__, "a fe.TetMesh")
    if not isinstance(material, Material):
        raise FEInputError("material", type(material).__name__, "a fe.Material")
    return scatter_blocks(mesh.cells, element_stiffness(mesh, material, quadrature_order), mesh.n_nodes)


def assemble_mass(mesh: TetMesh, quadrature_order: int | None = None) -> sp.csr_matrix:
    """Scalar consistent mass matrix M_ab = int N_a N_b dV (n_nodes, n_nodes), mm^3."""
    degree = 2 * mesh.order if quadrature_order is None else quadrature_order
    xi, w = tet_rule(degree)
    _, det = element_gradients(mesh, xi)
    return mass_from_weights(mesh, xi, det * w)


def mass_from_weights(mesh: TetMesh, xi: np.ndarray, weights: np.ndarray) -> sp.csr_matrix:
    """Scalar mass matrix M_ab = sum_q weights[e, q] N_a(xi_q) N_b(xi_q) (n_nodes, n_nodes), mm^3,
    for reference points xi (q, 3) with weights (m, q) = w_q det J (mm^3)."""
    n, _ = tet_shape(xi, mesh.order)
    blocks = (weights @ (n[:, :, None] * n[:, None, :]).reshape(len(xi), -1)).reshape(-1, n.shape[1], n.shape[1])
    return scatter_blocks(mesh.cells, blocks[None, None], mesh.n_nodes)
