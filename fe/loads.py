"""Consistent load vectors (n_dofs,) in N, node-major DOFs (dof = 3 node + component).

Surface loads f_(a,i) = int_tag N_a t_i dA and body loads f_(a,i) = int_V N_a b_i dV.
On 6-node faces the vertex entries of a uniform pressure are zero and the midside entries
carry the whole force: that is the consistent load, not an error.
"""
from __future__ import annotations

from typing import Callable, Union

import numpy as np

from .assembly import element_gradients
from .elements import tet_shape
from .errors import FEInputError
from .mesh import TetMesh
from .quadrature import tet_rule
from .surface import face_quadrature

VectorField = Union[np.ndarray, tuple, list, Callable[[np.ndarray], np.ndarray]]


def _field_values(name: str, value: VectorField, x: np.ndarray) -> np.ndarray:
    """Evaluate a constant (3,) vector or a callable x (k, 3) -> (k, 3) at points (..., 3)."""
    flat = x.reshape(-1, 3)
    if callable(value):
        try:
            out = np.asarray(value(flat), dtype=float)
        except FEInputError:
            raise
        except Exception as exc:
            raise FEInputError(name, value, "a callable mapping points (k, 3) to vectors (k, 3)") from exc
        if out.shape != flat.shape:
            raise FEInputError(name, f"callable returned shape {out.shape}", f"shape {flat.shape}")
    else:
        try:
            vec = np.asarray(value, dtype=float).reshape(3)
        except (TypeError, ValueError) as exc:
            raise FEInputError(name, value, "a 3-vector or a callable") from exc
        out = np.broadcast_to(vec, flat.shape)
    if not np.all(np.isfinite(out)):
        raise FEInputError(name, "non-finite values", "finite numbers")
    return out.reshape(x.shape)


def _scatter(mesh: TetMesh, nodes: np.ndarray, values: np.ndarray) -> np.ndarray:
    f = np.zeros((mesh.n_nodes, 3))
    np.add.at(f, nodes.ravel(), values.reshape(-1, 3))
    return f.ravel()


def traction_load(mesh: TetMesh, tag: str, traction_mpa: VectorField,
                  quadrature_order: int | None = None) -> np.ndarray:
    """Load vector of a traction t (MPa, constant (3,) or callable x -> (k, 3)) on a tag."""
    fq = face_quadrature(mesh, tag, quadrature_order)
    t = _field_values("traction_mpa", traction_mpa, fq.points)
    contrib = np.einsum("kq,qa,kqi->kai", fq.weights, fq.shape, t)
    return _scatter(mesh, fq.faces, contrib)


def pressure_load(mesh: TetMesh, tag: str, pressure_mpa: float | Callable[[np.ndarray], np.ndarray],
                  quadrature_order: int | None = None) -> np.ndarray:
    """Load vector of a pressure p (MPa; positive pushes into the body: t = -p n).

    ``pressure_mpa`` is a number or a callable x (k, 3) -> (k,).
    """
    fq = face_quadrature(mesh, tag, quadrature_order)
    if callable(pressure_mpa):
        p = np.asarray(pressure_mpa(fq.points.reshape(-1, 3)), dtype=float)
        if p.shape != (fq.points.shape[0] * fq.points.shape[1],):
            raise FEInputError("pressure_mpa", f"callable returned shape {p.shape}",
                               "one pressure per point, shape (k,)")
        p = p.reshape(fq.weights.shape)
    else:
        try:
            p = float(pressure_mpa)
        except (TypeError, ValueError) as exc:
            raise FEInputError("pressure_mpa", pressure_mpa, "a number (MPa) or a callable") from exc
    if not np.all(np.isfinite(p)):
        raise FEInputError("pressure_mpa", pressure_mpa, "finite values")
    t = -np.asarray(p)[..., None] * fq.normals if np.ndim(p) else -p * fq.normals
    contrib = np.einsum("kq,qa,kqi->kai", fq.weights, fq.shape, t)
    return _scatter(mesh, fq.faces, contrib)


def stress_load(mesh: TetMesh, tag: str, stress_mpa: np.ndarray, quadrature_order: int | None = None) -> np.ndarray:
    """Load vector of the tractions t = sigma n of a constant stress tensor sigma (3, 3) MPa on
    a tag (n the outward normal): the load of the patch test's boundary."""
    sigma = np.asarray(stress_mpa, dtype=float)
    if sigma.shape != (3, 3) or not np.allclose(sigma, sigma.T) or not np.all(np.isfinite(sigma)):
        raise FEInputError("stress_mpa", stress_mpa, "a finite symmetric (3, 3) tensor (MPa)")
    fq = face_quadrature(mesh, tag, quadrature_order)
    contrib = np.einsum("kq,qa,kqi->kai", fq.weights, fq.shape, fq.normals @ sigma)
    return _scatter(mesh, fq.faces, contrib)


def body_force_load(mesh: TetMesh, force_density_n_per_mm3: VectorField,
                    quadrature_order: int | None = None) -> np.ndarray:
    """Load vector of a body force density b (N/mm^3, constant (3,) or callable x -> (k, 3))."""
    degree = 2 * mesh.order + 1 if quadrature_order is None else quadrature_order
    xi, w = tet_rule(degree)
    n, _ = tet_shape(xi, mesh.order)
    _, det = element_gradients(mesh, xi)
    xq = np.einsum("qa,eai->eqi", n, mesh.points[mesh.cells])
    b = _field_values("force_density_n_per_mm3", force_density_n_per_mm3, xq)
    contrib = np.einsum("eq,qa,eqi->eai", det * w, n, b)
    return _scatter(mesh, mesh.cells, contrib)
