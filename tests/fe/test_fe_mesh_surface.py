"""Mesh container, primitives, surface quadrature and load vectors."""
import numpy as np
import pytest

import fe
from fe.mesh import boundary_faces


def test_mesh_validation_errors():
    pts = np.eye(4, 3)
    with pytest.raises(fe.FEInputError, match="points"):
        fe.TetMesh(np.zeros((4, 2)), [[0, 1, 2, 3]])
    with pytest.raises(fe.FEInputError, match="cells"):
        fe.TetMesh(pts, [[0, 1, 2, 7]])
    with pytest.raises(fe.FEInputError, match="cells"):
        fe.TetMesh(pts, [[0, 1, 2]])
    with pytest.raises(fe.FEInputError, match="face_tags"):
        fe.TetMesh(pts, [[0, 1, 2, 3]], face_tags={"a": [[0, 1, 2, 3]]})
    with pytest.raises(fe.FEInputError, match="tag"):
        fe.TetMesh(pts, [[0, 1, 2, 3]]).tag_nodes("missing")
    with pytest.raises(fe.FEInputError, match="youngs_modulus_mpa"):
        fe.Material(-1.0, 0.3)
    with pytest.raises(fe.FEInputError, match="poisson_ratio"):
        fe.Material(1.0, 0.5)
    with pytest.raises(fe.FEInputError, match="divisions"):
        fe.primitives.box((1, 1, 1), (0, 1, 1))
    inverted = fe.TetMesh(np.array([[0, 0, 0], [0, 1, 0], [1, 0, 0], [0, 0, 1.0]]), [[0, 1, 2, 3]])
    with pytest.raises(fe.FEInputError, match="cells"):
        fe.assemble_stiffness(inverted, fe.Material(1.0, 0.3))


def test_to_p2_and_tags():
    p1 = fe.primitives.box((1.0, 2.0, 3.0), (2, 2, 2), order=1)
    p2 = p1.to_p2()
    assert p2.order == 2 and p2.n_dofs == 3 * p2.n_nodes
    mids = p2.cells[:, 4:]
    pairs = fe.elements.TET_EDGES
    assert np.allclose(p2.points[mids], 0.5 * (p2.points[p2.cells[:, pairs[:, 0]]] + p2.points[p2.cells[:, pairs[:, 1]]]))
    # tags of the P2 primitive equal the converted P1 tags
    direct = fe.primitives.box((1.0, 2.0, 3.0), (2, 2, 2), order=2)
    for name in p1.face_tags:
        assert p2.face_tags[name].shape[1] == 6
        assert np.allclose(np.sort(p2.points[p2.face_tags[name]].reshape(-1, 3), axis=0),
                           np.sort(direct.points[direct.face_tags[name]].reshape(-1, 3), axis=0))
    assert sum(len(f) for f in direct.face_tags.values()) == len(boundary_faces(direct.cells))


@pytest.mark.parametrize("order", [1, 2])
def test_outward_normals_and_areas(order):
    mesh = fe.primitives.box((1.0, 2.0, 3.0), (2, 3, 2), order=order)
    expected = {"xmin": ([-1, 0, 0], 6.0), "xmax": ([1, 0, 0], 6.0), "ymin": ([0, -1, 0], 3.0),
                "ymax": ([0, 1, 0], 3.0), "zmin": ([0, 0, -1], 2.0), "zmax": ([0, 0, 1], 2.0)}
    for name, (normal, area) in expected.items():
        _, n, _ = fe.face_normals_at_quadrature(mesh, name)
        assert np.allclose(n, normal)
        assert np.isclose(fe.tag_area(mesh, name), area)
        assert np.isclose(fe.surface_mass_matrix(mesh, name).sum(), area)
        nodes = mesh.tag_nodes(name)
        assert np.allclose(fe.nodal_normals(mesh, name)[nodes], normal)


def test_curved_surface_quadrature_converges():
    errs = []
    for n in (8, 16):
        mesh = fe.primitives.cylinder_sector(1.0, 2.0, None, 1.0, (1, n, 1), order=2)
        errs.append(abs(fe.tag_area(mesh, "inner") - 2 * np.pi) / (2 * np.pi))
        nodes = mesh.tag_nodes("outer")
        x = mesh.points[nodes]
        radial = np.column_stack([x[:, 0], x[:, 1], 0 * x[:, 0]]) / np.hypot(x[:, 0], x[:, 1])[:, None]
        assert np.max(np.linalg.norm(fe.nodal_normals(mesh, "outer")[nodes] - radial, axis=1)) < 0.02
    assert errs[1] < errs[0] / 12  # isoparametric P2 arcs: area error ~ h^4


def test_load_resultants():
    mesh = fe.primitives.cylinder_sector(1.0, 2.0, np.pi / 2, 3.0, (2, 8, 2), order=2)
    f = fe.pressure_load(mesh, "inner", 2.0).reshape(-1, 3)
    # pressure on the quarter bore pushes outward: resultant 2 * r * L along (1, 1, 0)
    assert np.allclose(f.sum(axis=0), [2.0 * 1.0 * 3.0, 2.0 * 1.0 * 3.0, 0.0], rtol=1e-3)
    t = fe.traction_load(mesh, "zmax", lambda x: np.column_stack([x[:, 0] * 0, x[:, 0] * 0, np.ones(len(x))]))
    assert np.isclose(t.sum(), fe.tag_area(mesh, "zmax"))
    b = fe.body_force_load(mesh, (0.0, 0.0, -1.0)).reshape(-1, 3)
    assert np.isclose(b[:, 2].sum(), -np.pi / 4 * 3.0 * 3.0, rtol=1e-3)
    # P2 pitfall: a uniform pressure puts no force on the vertex nodes of a flat face
    box = fe.primitives.box((1, 1, 1), (2, 2, 2), order=2)
    fz = fe.pressure_load(box, "zmax", 1.0).reshape(-1, 3)
    corners = np.unique(box.face_tags["zmax"][:, :3])
    assert np.allclose(fz[corners], 0.0) and np.isclose(fz[:, 2].sum(), -1.0)
    with pytest.raises(fe.FEInputError, match="traction_mpa"):
        fe.traction_load(box, "zmax", (1.0, 2.0))


def test_p2_mesh_accepts_corner_faces():
    p2 = fe.primitives.box((1.0, 1.0, 1.0), (2, 2, 2), order=2)
    rebuilt = fe.TetMesh(p2.points, p2.cells, {"top": p2.face_tags["zmax"][:, :3]})
    assert np.array_equal(rebuilt.face_tags["top"], p2.face_tags["zmax"])
    with pytest.raises(fe.FEInputError, match="face_tags"):
        fe.TetMesh(p2.points, p2.cells, {"bad": [[0, 1, 2 + p2.n_nodes - 3]]})
