"""A start for a contact solve on another mesh of the same bodies: the converged contact
state of a previous mesh, carried over.

A solve on a finer mesh of a model already solved on a coarser one (the levels of a
convergence study) spends most of its geometric iterations, and most of its compliance
columns, on the first steps from nothing: the bodies slide into place, the normals at small
roundings turn by tenths of a radian and every turn costs columns. The previous mesh's
solution is a close guess of the new one. With both meshes in the same reference frame
(the previous node positions times `point_scale`, mm):

* displacement u_s: on the faces of every pair's tags (slave and master), the previous
  displacement interpolated with the face shape functions at the closest point of the
  previous mesh's faces of the same tag (`fe.projection.project_on_faces`: exact for the
  previous P2 field on its surface); elsewhere the displacement of the nearest previous node;
* multipliers: the force lambda_b of each previous row b, times `force_scale` (the ratio of
  the new model's extent to the previous one's, e.g. of two plane-strain slice widths; 1 for
  the same extent), is shared among the new rows a whose nearest previous row (reference
  positions of the rows' nodes) is b, in proportion to their areas A_a (mm^2; 1 for
  springs): lambda_a = force_scale lambda_b A_a / sum_{a' -> b} A_a'. Every previous row's
  force lands on the new mesh where it was, a uniform pressure stays uniform, and a
  previous row that no new row is nearest to (possible only when the new mesh is coarser
  there) gives its force to none.

u_s is not the displacement of the carried multipliers: forces mapped from row to row are
out of balance by a few per cent, and a body squeezed between two obstacles answers such an
imbalance with a rigid-like motion of millimetres. So `solve_contact` takes a first, plain
step linearised about u_s, g(u) = g(u_s) + B^T (u - u_s) with u = u0 + K^-1 B lambda, and the
carried multipliers only as the first guess of the contact set; an error e of u_s cancels to
first order in g(u_s) - B^T u_s and enters through the curvature of the obstacles (e^2 / R)
and the normals. The result is a `ContactResult` on the new mesh (method `TRANSFERRED`) for
``solve_contact(initial=...)``. The converged solution does not depend on it (the fixed
point of the dual method satisfies the exact conditions, whatever the start): only the
number of iterations and columns does.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from ..projection import project_on_faces
from ..elements import tri_shape
from ..errors import FEInputError
from ..mesh import TetMesh
from .result import ContactResult, build_result, compute_residuals
from .surface import ContactSurfaces, Pair, RowKind, SpringPair, SurfacePair

__all__ = ["TRANSFERRED", "transferred_start"]

#: The `ContactResult.method` of a carried-over start, whose displacement is not that of its multipliers.
TRANSFERRED = "transferred"


def _surface_displacement(previous_mesh: TetMesh, points: np.ndarray, u: np.ndarray, tag: str,
                          x: np.ndarray) -> np.ndarray:
    """The displacement (k, 3) mm of the previous mesh's faces of `tag` (node positions
    `points`, nodal displacement u (n, 3)) at their closest points to x (k, 3)."""
    faces = previous_mesh.faces(tag)
    xi, face, _ = project_on_faces(points, faces, x)
    shape, _ = tri_shape(xi, 1 if faces.shape[1] == 3 else 2)
    return np.einsum("ka,kai->ki", shape, u[faces[face]])


def _carried_displacement(previous: ContactResult, previous_mesh: TetMesh, points: np.ndarray, mesh: TetMesh,
                          pairs: Sequence[Pair]) -> np.ndarray:
    """u_s (n_dofs,) mm on `mesh` (module docstring)."""
    u_old = previous.u.reshape(-1, 3)
    u = u_old[cKDTree(points).query(mesh.points)[1]]
    tags = {t for p in pairs if not isinstance(p, SpringPair)
            for t in (*p.tags, *(p.master_tags if isinstance(p, SurfacePair) else ()))}
    for tag in sorted(tags):
        if tag in previous_mesh.face_tags and tag in mesh.face_tags:
            nodes = mesh.tag_nodes(tag)
            u[nodes] = _surface_displacement(previous_mesh, points, u_old, tag, mesh.points[nodes])
    return u.ravel()


def transferred_start(previous: ContactResult, previous_mesh: TetMesh, mesh: TetMesh,
                      pairs: Sequence[Pair] | Pair, rows: RowKind = RowKind.WEIGHTED,
                      force_scale: float = 1.0, point_scale: Sequence[float] = (1.0, 1.0, 1.0)
                      ) -> ContactResult:
    """The contact state `previous` on `previous_mesh`, whose node positions times
    `point_scale` (3,) are in the frame of `mesh`, carried over to `mesh` (module docstring)
    for a solve with `pairs` and `rows` (the ``ContactOptions.rows`` of that solve). Pairs are
    matched by name and tags by name; a pair that `previous` lacks starts unloaded."""
    if previous.u.shape != (previous_mesh.n_dofs,):
        raise FEInputError("previous_mesh", f"{previous_mesh.n_nodes} nodes",
                           f"the mesh of the previous result ({previous.u.size // 3} nodes)")
    if not (np.isfinite(force_scale) and force_scale > 0.0):
        raise FEInputError("force_scale", force_scale, "a finite number > 0")
    scale = np.asarray(point_scale, dtype=float)
    if scale.shape != (3,) or not np.all(np.isfinite(scale) & (scale > 0.0)):
        raise FEInputError("point_scale", point_scale, "three finite factors > 0")
    points = previous_mesh.points * scale
    surfaces = ContactSurfaces(mesh, pairs, rows)
    u = _carried_displacement(previous, previous_mesh, points, mesh, surfaces.pairs)
    lam = np.zeros(surfaces.n_rows)
    for _, s, pair_rows, _ in surfaces.iter_pairs():
        old = previous.surfaces.get(s.pair.name)
        if old is None or old.multipliers.size == 0:
            continue
        nearest_row = cKDTree(points[old.row_nodes]).query(mesh.points[s.row_nodes])[1]
        receiving = np.bincount(nearest_row, weights=s.area, minlength=old.multipliers.size)
        lam[pair_rows] = force_scale * old.multipliers[nearest_row] * s.area / receiving[nearest_row]
    slot_gap, slot_normal = surfaces.evaluate(u)
    return build_result(surfaces, u, lam, slot_normal, slot_gap,
                        compute_residuals(surfaces, lam, slot_gap, slot_normal, slot_normal),
                        iterations=0, method=TRANSFERRED)
