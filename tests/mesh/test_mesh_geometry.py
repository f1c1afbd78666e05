"""Watertightness, orientation, exact-surface distance, volume and quality of a sector."""

from __future__ import annotations

import numpy as np

from fe.elements import TET_EDGES

from fe.mesh import TET_FACES, boundary_faces
from mesh.assemble import interface_angles_rad
from mesh.outline import PATCH_KINDS
from mesh.quality import corner_volumes6, p2_jacobian_ratio, scaled_jacobian


def _sorted_rows(a: np.ndarray) -> np.ndarray:
    return np.unique(np.sort(a, axis=1), axis=0)


def test_every_face_shared_by_two_elements_or_on_the_boundary(sector):
    mesh, _, _ = sector
    tri = np.sort(mesh.cells[:, TET_FACES].reshape(-1, 3), axis=1)
    _, counts = np.unique(tri, axis=0, return_counts=True)
    assert set(np.unique(counts)) <= {1, 2}
    bnd = boundary_faces(mesh.cells)
    assert len(bnd) == np.sum(counts == 1)


def test_boundary_surface_is_closed_manifold(sector):
    mesh, _, _ = sector
    bnd = boundary_faces(mesh.cells)[:, :3]
    edges = np.sort(np.vstack([bnd[:, [0, 1]], bnd[:, [1, 2]], bnd[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 2)
    # consistent orientation: each directed edge appears exactly once
    directed = np.vstack([bnd[:, [0, 1]], bnd[:, [1, 2]], bnd[:, [2, 0]]])
    assert len(np.unique(directed, axis=0)) == len(directed)


def test_elements_positive_and_faces_outward(sector):
    mesh, _, _ = sector
    assert corner_volumes6(mesh.points, mesh.cells).min() > 0.0
    assert p2_jacobian_ratio(mesh.points, mesh.cells).min() > 0.2
    faces = np.vstack(list(mesh.face_tags.values()))[:, :3]
    p = mesh.points[faces]
    # divergence theorem on the straight surface: V = 1/3 sum (x_c . n) A
    flux = np.einsum("ij,ij->i", p.mean(axis=1), np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]))
    v_surface = flux.sum() / 6.0
    v_cells = corner_volumes6(mesh.points, mesh.cells).sum() / 6.0
    assert np.isclose(v_surface, v_cells, rtol=1e-9)


def test_boundary_nodes_on_exact_surfaces(sector):
    _, report, _ = sector
    assert set(report.surface_distance_um) >= {"bore", "end_z0", "end_z1", "cut_theta0",
                                               "cut_theta1", "tip", "flank_left",
                                               "flank_right", "root_fillet"}
    # round-off, except the few midside nodes put back on their straight edges where a curved
    # element folded (mesh.piece.straighten_folded; checked node by node below)
    assert report.surface_distance_max_um < 2.0


def _on_straight_edges(mesh) -> np.ndarray:
    """Mask of the nodes that sit exactly on the midpoint of an element edge (straight P2)."""
    corners = mesh.points[mesh.cells[:, TET_EDGES]]                  # (m, 6, 2, 3)
    gap = np.linalg.norm(mesh.points[mesh.cells[:, 4:]] - corners.mean(axis=2), axis=2)
    mask = np.zeros(mesh.n_nodes, dtype=bool)
    mask[mesh.cells[:, 4:][gap < 1e-12]] = True
    return mask


def test_cut_planes_exactly_planar_and_matching(sector):
    mesh, _, plan = sector
    t0, t1 = plan.extent.theta_range_rad
    for tag, a in (("cut_theta0", t0), ("cut_theta1", t1)):
        p = mesh.points[mesh.point_tags[tag]]
        assert np.abs(-p[:, 0] * np.sin(a) + p[:, 1] * np.cos(a)).max() < 1e-12
    # rotating the start cut face by the extent angle gives the end cut face node for node
    p0 = mesh.points[mesh.point_tags["cut_theta0"]]
    p1 = mesh.points[mesh.point_tags["cut_theta1"]]
    da = t1 - t0
    rot = np.array([[np.cos(da), -np.sin(da), 0], [np.sin(da), np.cos(da), 0], [0, 0, 1]])
    a = np.round(p0 @ rot.T, 9)
    b = np.round(p1, 9)
    assert len(a) == len(b)
    assert np.array_equal(a[np.lexsort(a.T)], b[np.lexsort(b.T)])


def test_volume_and_quality(sector):
    mesh, report, _ = sector
    assert abs(report.volume_error_rel) < 5e-4
    assert scaled_jacobian(mesh.points, mesh.cells).min() >= 0.1
    assert report.scaled_jacobian_min >= 0.1
    assert report.tooth_elements_across >= 3.0
    assert report.rim_elements_through >= 2.0
    assert 0.0 < report.dihedral_min_deg < report.dihedral_max_deg < 180.0


def test_boundary_nodes_on_exact_surfaces_independent_of_tags(sector):
    """Every node of every boundary face (corners and midsides) lies on some exact surface."""
    mesh, _, plan = sector
    outline, w = plan.outline, plan.options.width_mm
    p = mesh.points[np.unique(boundary_faces(mesh.cells))]
    r, theta = np.hypot(p[:, 0], p[:, 1]), np.arctan2(p[:, 1], p[:, 0])
    h = outline.half_pitch_rad
    t = np.mod(theta, 2 * h)
    t = np.minimum(t, 2 * h - t)
    folded = np.column_stack([r * np.cos(t), r * np.sin(t)])
    exact = [PATCH_KINDS.index(k) for k in ("tip", "flank", "fillet", "root", "bore")]
    d_outline = outline.distances(folded)[:, exact].min(axis=1)  # the inner cut lines excluded
    t0, t1 = plan.extent.theta_range_rad
    planes = (t0, t1, *interface_angles_rad(plan.extent, plan.zones))    # cuts and zone interfaces
    d_cut = np.min([np.abs(-p[:, 0] * np.sin(a) + p[:, 1] * np.cos(a)) for a in planes], axis=0)
    d_end = np.minimum(np.abs(p[:, 2]), np.abs(p[:, 2] - w))
    distance = np.minimum.reduce([d_outline, d_cut, d_end])
    off = distance > 1e-7                                          # 0.1 um
    # only midside nodes put back on straight edges of folded curved elements, and by little
    nodes = np.unique(boundary_faces(mesh.cells))
    assert np.all(_on_straight_edges(mesh)[nodes[off]]) and distance.max() < 2e-3


def test_tip_rounding_nodes_on_the_exact_rounding(sector, seed_section):
    """The flexspline tip-edge rounding (0.1 m, tangent to the tip arc and the flank, faces
    tagged "tip") carries boundary nodes, and they lie on its circle (< 1e-9 mm) except the
    midside nodes of folded elements put back on their straight edges; the chain
    has no sharp corner but the cut and bore ones."""
    mesh, _, plan = sector
    outline = plan.outline
    rounding = seed_section.tip_rounding
    nodes = np.unique(mesh.face_tags["tip"])
    nodes = nodes[~_on_straight_edges(mesh)[nodes]]  # midsides put back on straight edges are off it
    p = mesh.points[nodes]
    r, theta = np.hypot(p[:, 0], p[:, 1]), np.arctan2(p[:, 1], p[:, 0])
    h = outline.half_pitch_rad
    t = np.mod(theta, 2 * h)
    t = np.minimum(t, 2 * h - t)
    folded = np.column_stack([r * np.cos(t), r * np.sin(t)])
    foot, param = rounding.project(folded)
    on = (param > 0.0) & (param < 1.0) & (np.linalg.norm(foot - folded, axis=1) < 1e-6)
    assert on.sum() >= 10
    gap = np.abs(np.linalg.norm(folded[on] - rounding.centre_mm, axis=1) - rounding.radius_mm)
    assert gap.max() < 1e-9
    kinds = [(outline.curves[i].kind, outline.curves[j].kind) for i, j, _ in outline.sharp_corners()]
    assert kinds == [("cut0", "tip"), ("root", "cut1"), ("cut1", "bore"), ("bore", "cut0")]
