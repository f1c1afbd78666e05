"""Mortar tie of two non-matching meshes on a flat interface.

Two bodies meshed independently meet on a plane Gamma: the slave side's faces S and the
master side's faces M cover the same region with different triangles. The slave trace is
the L2 projection of the master trace onto the slave space (the mortar condition
int_Gamma (u_s - u_m) psi_i dA = 0 for every slave shape function psi_i):

    M_ss u_s = M_sm u_m,   M_ss = int psi_i psi_j dA,   M_sm = int psi_i phi_k dA,

so u_s = C u_m with C = M_ss^-1 M_sm (dense over one interface). Because the slave space
holds the constants, int u_s dA = int u_m dA for every master field: the tractions of a
constant stress balance across Gamma and the patch test is passed exactly (a nodal tie,
u_s = u_m at the slave nodes, passes it only approximately). M_sm is integrated exactly: each
slave triangle is clipped against each master triangle it overlaps (Sutherland-Hodgman), and
the intersection polygon is fanned into triangles carrying a degree-4 rule (P2 x P2).
The faces must be flat with straight edges (midside nodes at the edge midpoints); make the
finer side the slave. Lengths in mm.
"""
from __future__ import annotations

import numpy as np

from .elements import tri_shape
from .errors import FEInputError
from .quadrature import tri_rule

MORTAR_DEGREE = 4
"""Exact for the product of two quadratic shape functions on a flat triangle."""


def mortar_coefficients(points: np.ndarray, slave_faces: np.ndarray, master_faces: np.ndarray,
                        tol_mm: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(slave nodes (s,), master nodes (m,), C (s, m)) with u_slave = C u_master (module docstring).

    Parameters
    ----------
    points : (n, 3) node coordinates, mm.
    slave_faces, master_faces : (k, 3) or (k, 6) node indices of the two sides' faces (the
        same order on both).
    tol_mm : how far a node may lie off the common plane or a midside node off its edge's
        midpoint, and the area mismatch allowed (tol_mm times the interface's size).

    Raises
    ------
    FEInputError
        The faces are not flat and straight, or the two sides do not cover the same region.
    """
    slave_faces, master_faces = np.asarray(slave_faces), np.asarray(master_faces)
    if slave_faces.shape[1] != master_faces.shape[1] or slave_faces.shape[1] not in (3, 6):
        raise FEInputError("faces", f"{slave_faces.shape[1]} and {master_faces.shape[1]} nodes",
                           "3- or 6-node faces, the same on both sides")
    order = 1 if slave_faces.shape[1] == 3 else 2
    uv = _plane_coordinates(points, np.concatenate([slave_faces, master_faces]), tol_mm)
    slave_nodes, s_local = np.unique(slave_faces, return_inverse=True)
    master_nodes, m_local = np.unique(master_faces, return_inverse=True)
    s_local, m_local = s_local.reshape(slave_faces.shape), m_local.reshape(master_faces.shape)
    s_tri, m_tri = uv[slave_faces[:, :3]], uv[master_faces[:, :3]]
    M_ss = _mass(s_tri, s_local, slave_nodes.size, order)
    M_sm = np.zeros((slave_nodes.size, master_nodes.size))
    covered = 0.0
    ref_pts, ref_w = tri_rule(MORTAR_DEGREE)
    for i, j in _overlapping(s_tri, m_tri):
        polygon = _clip(s_tri[i], m_tri[j])
        if len(polygon) < 3:
            continue
        for a, b, c in zip(polygon[:1].repeat(len(polygon) - 2, 0), polygon[1:-1], polygon[2:]):
            area2 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
            if area2 <= 0.0:
                continue
            covered += 0.5 * area2
            x = a + ref_pts[:, :1] * (b - a) + ref_pts[:, 1:] * (c - a)
            psi, _ = tri_shape(_reference(s_tri[i], x), order)
            phi, _ = tri_shape(_reference(m_tri[j], x), order)
            M_sm[np.ix_(s_local[i], m_local[j])] += (psi * (ref_w * area2)[:, None]).T @ phi
    areas = [0.5 * np.abs(_cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])).sum() for t in (s_tri, m_tri)]
    size = np.ptp(uv, axis=0).max()
    if abs(areas[0] - areas[1]) > tol_mm * size or abs(covered - areas[0]) > tol_mm * size:
        raise FEInputError("faces", f"slave area {areas[0]:.6g} mm2, master {areas[1]:.6g} mm2, "
                                    f"overlap {covered:.6g} mm2", "two sides covering the same region")
    C = np.linalg.solve(M_ss, M_sm)
    C[np.abs(C) < 1e-13] = 0.0
    return slave_nodes, master_nodes, C


def plane_groups(points: np.ndarray, faces: np.ndarray, tol_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """Label (k,) of the plane of each face and the planes' unit normals and offsets (g, 4):
    faces whose normals agree within 1e-6 (up to sign) and whose offsets n . x agree within
    `tol_mm` share a label."""
    p = points[faces[:, :3]]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    n *= np.sign(n[np.arange(len(n)), np.argmax(np.abs(n), axis=1)])[:, None]
    d = np.einsum("ij,ij->i", p[:, 0], n)
    labels = np.full(len(faces), -1)
    planes = []
    for i in range(len(faces)):
        if labels[i] >= 0:
            continue
        same = (labels < 0) & (np.linalg.norm(n - n[i], axis=1) < 1e-6) & (np.abs(d - d[i]) < tol_mm)
        labels[same] = len(planes)
        planes.append([*n[i], d[i]])
    return labels, np.array(planes).reshape(-1, 4)


def _plane_coordinates(points: np.ndarray, faces: np.ndarray, tol_mm: float) -> np.ndarray:
    """(n, 2) in-plane coordinates of every point (only the faces' nodes are meaningful)."""
    nodes = np.unique(faces)
    x = points[nodes]
    centre = x.mean(axis=0)
    _, _, vt = np.linalg.svd(x - centre, full_matrices=False)
    off = np.abs((x - centre) @ vt[2])
    if off.max() > tol_mm:
        raise FEInputError("faces", f"nodes up to {off.max():.3g} mm off their mean plane",
                           f"a flat interface (within {tol_mm:.3g} mm)")
    if faces.shape[1] == 6:
        corners = points[faces[:, :3]]
        mid = 0.5 * (corners + np.roll(corners, -1, axis=1))       # edges 01, 12, 20
        bend = np.linalg.norm(points[faces[:, 3:]] - mid, axis=2).max()
        if bend > tol_mm:
            raise FEInputError("faces", f"midside nodes up to {bend:.3g} mm off their edge midpoints",
                               f"straight edges (within {tol_mm:.3g} mm)")
    return (points - centre) @ vt[:2].T


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _mass(tri: np.ndarray, local: np.ndarray, n: int, order: int) -> np.ndarray:
    """Assembled (n, n) mass matrix int psi_i psi_j dA of flat triangles (corners `tri`)."""
    pts, w = tri_rule(MORTAR_DEGREE)
    psi, _ = tri_shape(pts, order)
    ref = (psi * w[:, None]).T @ psi                                # over the reference triangle
    area2 = np.abs(_cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]))
    M = np.zeros((n, n))
    rows = np.repeat(local, local.shape[1], axis=1).ravel()
    cols = np.tile(local, (1, local.shape[1])).ravel()
    np.add.at(M, (rows, cols), (area2[:, None, None] * ref).ravel())
    return M


def _overlapping(a: np.ndarray, b: np.ndarray) -> zip:
    """Index pairs (i, j) of triangles a[i], b[j] whose bounding boxes overlap."""
    lo_a, hi_a, lo_b, hi_b = a.min(axis=1), a.max(axis=1), b.min(axis=1), b.max(axis=1)
    hit = np.all((lo_a[:, None] <= hi_b[None]) & (lo_b[None] <= hi_a[:, None]), axis=2)
    return zip(*np.nonzero(hit))


def _clip(subject: np.ndarray, clipper: np.ndarray) -> np.ndarray:
    """Polygon (p, 2) of the intersection of two triangles (Sutherland-Hodgman)."""
    if _cross(clipper[1] - clipper[0], clipper[2] - clipper[0]) < 0.0:
        clipper = clipper[::-1]
    polygon = list(subject if _cross(subject[1] - subject[0], subject[2] - subject[0]) > 0.0 else subject[::-1])
    for k in range(3):
        p, q = clipper[k], clipper[(k + 1) % 3]
        edge = q - p
        inside = [_cross(edge, v - p) >= 0.0 for v in polygon]
        out = []
        for n, v in enumerate(polygon):
            u, u_in = polygon[n - 1], inside[n - 1]
            if inside[n] != u_in:
                du, dv = _cross(edge, u - p), _cross(edge, v - p)
                out.append(u + (v - u) * du / (du - dv))
            if inside[n]:
                out.append(v)
        polygon = out
        if len(polygon) < 3:
            return np.zeros((0, 2))
    return np.array(polygon)


def _reference(tri: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Reference coordinates (q, 2) of points x (q, 2) in the triangle with corners tri (3, 2)."""
    J = np.column_stack([tri[1] - tri[0], tri[2] - tri[0]])
    return np.linalg.solve(J, (x - tri[0]).T).T
