"""10-node tetrahedra whose boundary midside nodes lie on the exact curved surfaces.

Each corner edge gets a midside node at its midpoint.  For an edge of a
boundary face on an outline-curve patch, the midpoint's (x, y) is projected
onto that curve (z is unchanged: every exact surface is a z-extrusion or a
z-plane, and an end-plane edge has both ends at the plane's z already).  The
sagitta moved is c^2 / (8 R) for a chord c on radius R, a small fraction of
the element size, so the element map stays one-to-one (checked afterwards).
"""

from __future__ import annotations

import numpy as np

from fe.mesh import boundary_faces, unique_edges

from .outline import PATCH_KINDS, HalfPitchOutline
from .snap import patch_incidence, project_to_incident_curves


def to_quadratic(points: np.ndarray, cells: np.ndarray, faces: np.ndarray,
                 face_code: np.ndarray, outline: HalfPitchOutline
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """P2 points (n + e, 3), cells (m, 10) and boundary faces (k, 6) of a snapped P1 piece.

    ``faces`` (k, 3) must be ``fe.mesh.boundary_faces(cells)``; the returned
    faces are in the same order, so ``face_code`` applies to them unchanged.
    """
    edges, inverse = unique_edges(cells)
    n = len(points)
    mid = 0.5 * (points[edges[:, 0]] + points[edges[:, 1]])
    cells10 = np.hstack([cells, n + inverse.reshape(-1, 6)])
    faces6 = boundary_faces(cells10)
    if not np.array_equal(faces6[:, :3], faces):
        raise RuntimeError("boundary faces of the P1 and P2 piece differ")
    face_edges = faces6[:, 3:] - n  # (k, 3) edge ids of the midside nodes 01, 12, 20
    inc = patch_incidence(len(edges), face_edges, face_code)[:, : len(PATCH_KINDS)]
    on_curve = np.flatnonzero(inc.any(axis=1))
    mid[on_curve, :2] = project_to_incident_curves(mid[on_curve, :2], inc[on_curve], outline)
    return np.vstack([points, mid]), cells10, faces6
