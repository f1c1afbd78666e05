"""Symmetry, tie and periodic constraints by elimination."""
import numpy as np
import pytest

import fe
from fe.mesh import merge_meshes

E, NU = 210e3, 0.3
MAT = fe.Material(E, NU)


def shifted(mesh, dx):
    mesh.points = mesh.points + np.array([dx, 0.0, 0.0])
    return mesh


def cantilever(mesh, load_tag, clamp_tag, cons=None):
    K = fe.assemble_stiffness(mesh, MAT)
    f = fe.traction_load(mesh, load_tag, (0.0, 0.0, 1.0))
    cons = (cons or fe.Constraints(mesh)).fix(clamp_tag)
    return fe.LinearSystem(K, cons).solve(f).reshape(-1, 3)


def test_tie_matching_split_equals_uncut():
    whole = fe.primitives.box((4.0, 1.0, 1.0), (8, 2, 2), order=2)
    u_whole = cantilever(whole, "xmax", "xmin")
    left = fe.primitives.box((2.0, 1.0, 1.0), (4, 2, 2), order=2)
    right = shifted(fe.primitives.box((2.0, 1.0, 1.0), (4, 2, 2), order=2), 2.0)
    split = merge_meshes({"a": left, "b": right})
    cons = fe.Constraints(split).tie("b/xmin", "a/xmax")
    u_split = cantilever(split, "b/xmax", "a/xmin", cons)
    tree_idx = [np.flatnonzero(np.all(np.isclose(whole.points, p), axis=1))[0] for p in split.points[::7]]
    err = np.max(np.abs(u_split[::7] - u_whole[tree_idx])) / np.max(np.abs(u_whole))
    print(f"matching tie vs uncut: {err:.2e}")
    assert err < 1e-9


def test_tie_nonmatching_patch_and_bending():
    left = fe.primitives.box((2.0, 1.0, 1.0), (4, 2, 2), order=2)
    right = shifted(fe.primitives.box((2.0, 1.0, 1.0), (5, 3, 3), order=2), 2.0)
    split = merge_meshes({"a": left, "b": right})
    # the tie interpolates any linear field exactly: u = T q reproduces it from the free DOFs
    # (the full patch test does not hold for a node-to-surface tie: between the slave nodes
    # the two sides differ, so a constant stress does work on the interface)
    grad = np.array([[1e-3, 2e-4, 0.0], [0.0, -3e-4, 1e-4], [5e-4, 0.0, 2e-4]])
    lin = (split.points @ grad.T).ravel()
    built = fe.Constraints(split).tie("b/xmin", "a/xmax").build()
    assert built.dependent_dofs.size == 3 * split.tag_nodes("b/xmin").size
    assert np.max(np.abs(built.expand(lin[built.free_dofs]) - lin)) < 1e-15
    # bending: close to the uncut fine solution
    assert abs(_tip_ratio(split, "tie") - 1) < 5e-3


def _tip_ratio(split, tie: str) -> float:
    """Tip deflection of the tied cantilever over that of an uncut finer one."""
    whole = fe.primitives.box((4.0, 1.0, 1.0), (10, 3, 3), order=2)
    tip_whole = cantilever(whole, "xmax", "xmin")[whole.tag_nodes("xmax"), 2].mean()
    u_split = cantilever(split, "b/xmax", "a/xmin", getattr(fe.Constraints(split), tie)("b/xmin", "a/xmax"))
    ratio = u_split[split.tag_nodes("b/xmax"), 2].mean() / tip_whole
    print(f"{tie}: tip / uncut tip {ratio:.5f}")
    return float(ratio)


def _patch_test_error(mesh, interface, tie) -> float:
    """Relative displacement error of the traction patch test (constant stress of a linear
    field, tractions sigma n on every outer face, three nodes held at the exact values) with
    the two sides of `interface` tied by `tie` ("tie" or "mortar_tie")."""
    grad = np.array([[1e-3, 2e-4, 0.0], [-1e-4, -5e-4, 3e-4], [2e-4, 1e-4, 4e-4]])
    sigma = MAT.stress(0.5 * (grad + grad.T))
    exact = mesh.points @ grad.T
    f = sum(fe.stress_load(mesh, tag, sigma) for tag in set(mesh.face_tags) - set(interface))
    slaves = mesh.tag_nodes(interface[0])
    held = np.setdiff1d(np.arange(mesh.n_nodes), slaves)[[0, -1, mesh.n_nodes // 3]]
    cons = getattr(fe.Constraints(mesh).prescribe(held, exact[held]), tie)(*interface)
    u = fe.LinearSystem(fe.assemble_stiffness(mesh, MAT), cons).solve(f).reshape(-1, 3)
    return float(np.max(np.abs(u - exact)) / np.max(np.abs(exact)))


def test_mortar_tie_passes_the_patch_test_where_the_nodal_tie_does_not():
    left = fe.primitives.box((2.0, 1.0, 1.0), (4, 2, 2), order=2)
    right = shifted(fe.primitives.box((2.0, 1.0, 1.0), (5, 3, 3), order=2), 2.0)
    split = merge_meshes({"a": left, "b": right})
    mortar = _patch_test_error(split, ("b/xmin", "a/xmax"), "mortar_tie")
    nodal = _patch_test_error(split, ("b/xmin", "a/xmax"), "tie")
    print(f"traction patch test, non-matching interface: mortar {mortar:.1e}, nodal tie {nodal:.1e}")
    assert mortar < 1e-10 and nodal > 1e-4
    # bending: as close to the uncut fine solution as the nodal tie
    assert abs(_tip_ratio(split, "mortar_tie") - 1) < 5e-3


def test_mortar_tie_refuses_sides_that_do_not_cover_the_same_region():
    left = fe.primitives.box((2.0, 1.0, 1.0), (4, 2, 2), order=2)
    right = shifted(fe.primitives.box((2.0, 0.8, 1.0), (5, 3, 3), order=2), 2.0)
    split = merge_meshes({"a": left, "b": right})
    with pytest.raises(fe.FEInputError, match="covering the same region"):
        fe.Constraints(split).mortar_tie("b/xmin", "a/xmax")
    bent = merge_meshes({"a": left, "b": shifted(fe.primitives.box((2.0, 1.0, 1.0), (5, 3, 3), order=2), 2.0)})
    bent.points[bent.tag_nodes("b/xmin")[:1], 0] += 0.01
    with pytest.raises(fe.FEInputError, match="flat interface|the plane of each part"):
        fe.Constraints(bent).mortar_tie("b/xmin", "a/xmax")


def test_symmetry_inclined_plane():
    """A bar under tension along a rotated axis: symmetry on an inclined face."""
    base = fe.primitives.box((2.0, 1.0, 1.0), (4, 2, 2), order=2)
    a = 0.4
    R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])
    mesh = fe.TetMesh(base.points @ R.T, base.cells, base.face_tags)
    s = 30.0
    f = fe.traction_load(mesh, "xmax", R @ np.array([s, 0, 0]))
    cons = fe.Constraints(mesh).symmetry("xmin").symmetry("ymin").symmetry("zmin")
    K = fe.assemble_stiffness(mesh, MAT)
    u = fe.LinearSystem(K, cons).solve(f).reshape(-1, 3)
    local = (base.points * np.array([s / E, -NU * s / E, -NU * s / E])) @ R.T
    assert np.max(np.abs(u - local)) < 1e-12


@pytest.mark.parametrize("use_pairs", [False, True])
def test_periodic_sector_matches_lame(use_pairs):
    a, b, p, angle = 10.0, 15.0, 20.0, np.pi / 3
    mesh = fe.primitives.cylinder_sector(a, b, angle, 1.0, (4, 8, 1), order=2)
    K = fe.assemble_stiffness(mesh, MAT)
    cons = fe.Constraints(mesh)
    if use_pairs:
        s_nodes, m_nodes = mesh.tag_nodes("theta1"), mesh.tag_nodes("theta0")
        c, s = np.cos(angle), np.sin(angle)
        target = mesh.points[m_nodes] @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]).T
        match = [s_nodes[np.argmin(np.linalg.norm(mesh.points[s_nodes] - t, axis=1))] for t in target]
        cons.periodic(np.column_stack([match, m_nodes]), angle)
    else:
        cons.periodic(("theta1", "theta0"), angle)
    cons.symmetry("zmin").symmetry("zmax")
    mid = mesh.tag_nodes("theta0")
    cons.fix(mid[:1], (1,))  # rigid rotation about z
    u = fe.LinearSystem(K, cons).solve(fe.pressure_load(mesh, "inner", p)).reshape(-1, 3)
    x = mesh.points
    r = np.hypot(x[:, 0], x[:, 1])
    ur = (u[:, 0] * x[:, 0] + u[:, 1] * x[:, 1]) / r
    ut = (-u[:, 0] * x[:, 1] + u[:, 1] * x[:, 0]) / r
    c1 = p * a**2 / (b**2 - a**2)
    exact = (1 + NU) / E * ((1 - 2 * NU) * c1 * r + c1 * b**2 / r)
    print(f"periodic sector u_r error {np.max(np.abs(ur - exact)) / exact.max():.2e}")
    assert np.max(np.abs(ur - exact)) < 1e-3 * exact.max()
    assert np.max(np.abs(ut)) < 1e-4 * exact.max()


def test_constraint_input_errors():
    mesh = fe.primitives.box((1.0, 1.0, 1.0), (1, 1, 1), order=1)
    cons = fe.Constraints(mesh)
    with pytest.raises(fe.FEInputError, match="components"):
        cons.fix([0], components=(3,))
    with pytest.raises(fe.FEInputError, match="nodes"):
        cons.fix([99])
    with pytest.raises(fe.FEInputError, match="tag"):
        cons.symmetry("nope")
    with pytest.raises(fe.FEInputError, match="rotation"):
        cons.periodic(("xmin", "xmax"), np.ones((3, 3)))


def test_fix_value_shapes_and_precedence():
    mesh = fe.primitives.box((1.0, 1.0, 1.0), (1, 1, 1), order=1)
    built = (fe.Constraints(mesh).fix([0], (0, 1, 2), [0.1, 0.2, 0.3]).fix([1, 2], (2,), [0.5, 0.6])
             .symmetry("zmin").build())
    assert np.allclose(built.g[:3], [0.1, 0.2, 0.3])
    assert np.allclose(built.g[[5, 8]], [0.5, 0.6])
    # prescribed DOFs win over the symmetry rule; the other zmin nodes get u_z dependent
    assert set(built.prescribed_dofs) == {0, 1, 2, 5, 8}
    assert 3 * 3 + 2 in set(built.dependent_dofs)
    with pytest.raises(fe.FEInputError, match="values_mm"):
        fe.Constraints(mesh).fix([0, 1], (0, 1, 2), [1.0, 2.0, 3.0, 4.0])


def test_zero_mean_rotation_on_a_cyclic_half_ring():
    """A half ring with cyclic symmetry u(theta + pi) = R(pi) u(theta) keeps only the rigid
    rotation about z free; zero_mean_rotation removes it. Under internal pressure the Lame
    solution follows with no rotation; under tangential nodal forces (a torque T) the
    constraint reacts with tangential forces lambda r on its nodes that carry -T."""
    a, b, p = 10.0, 15.0, 20.0
    mesh = fe.primitives.cylinder_sector(a, b, np.pi, 1.0, (3, 16, 1), order=2)
    K = fe.assemble_stiffness(mesh, MAT)
    inner = np.intersect1d(mesh.tag_nodes("inner"), mesh.tag_nodes("zmin"))
    inner = inner[np.isin(inner, np.concatenate([mesh.tag_nodes("theta0"), mesh.tag_nodes("theta1")]),
                          invert=True)][::3]

    def constraints():
        return (fe.Constraints(mesh).periodic(("theta1", "theta0"), np.pi).symmetry("zmin").symmetry("zmax")
                .zero_mean_rotation(inner))

    with pytest.raises(fe.FESolverError, match="rigid-body"):
        fe.LinearSystem(K, fe.Constraints(mesh).periodic(("theta1", "theta0"), np.pi).symmetry("zmin")
                        .symmetry("zmax"))
    system = fe.LinearSystem(K, constraints())
    x = mesh.points
    r = np.hypot(x[:, 0], x[:, 1])
    u = system.solve(fe.pressure_load(mesh, "inner", p)).reshape(-1, 3)
    ur = (u[:, 0] * x[:, 0] + u[:, 1] * x[:, 1]) / r
    ut = (-u[:, 0] * x[:, 1] + u[:, 1] * x[:, 0]) / r
    c1 = p * a**2 / (b**2 - a**2)
    exact = (1 + NU) / E * ((1 - 2 * NU) * c1 * r + c1 * b**2 / r)
    assert np.max(np.abs(ur - exact)) < 1e-3 * exact.max()
    assert np.max(np.abs(ut)) < 1e-3 * exact.max()          # below the radial discretisation error

    outer = mesh.tag_nodes("outer")
    f = np.zeros((mesh.n_nodes, 3))
    f[outer, 0], f[outer, 1] = -x[outer, 1] / r[outer], x[outer, 0] / r[outer]    # 1 N tangential each
    torque = float(np.sum(r[outer]))
    u = system.solve(f.ravel()).reshape(-1, 3)
    assert abs(np.sum(x[inner, 0] * u[inner, 1] - x[inner, 1] * u[inner, 0])) < 1e-12 * np.abs(u).max()
    reaction = (K @ u.ravel()).reshape(-1, 3) - f                   # nonzero only where constrained
    moment = x[:, 0] * reaction[:, 1] - x[:, 1] * reaction[:, 0]
    assert moment[inner].sum() == pytest.approx(-torque, rel=1e-9)
    tangential = (-x[inner, 1] * reaction[inner, 0] + x[inner, 0] * reaction[inner, 1]) / r[inner]
    assert np.allclose(tangential, tangential[0], rtol=1e-6)            # lambda r, equal radii


def _points_near_a_cylinder_face(k: int, seed: int) -> tuple[fe.TetMesh, np.ndarray, np.ndarray, np.ndarray]:
    """A P2 quarter ring (R 24-25 mm), its inner faces, k random points within 10 um of them
    (k, 3) and their radii (k,)."""
    mesh = fe.primitives.cylinder_sector(24.0, 25.0, 0.5 * np.pi, 1.0, (2, 64, 3), 2)
    rng = np.random.default_rng(seed)
    theta, z, r = rng.uniform(0.0, 0.5 * np.pi, k), rng.uniform(0.0, 1.0, k), 24.0 + rng.uniform(-0.01, 0.01, k)
    return mesh, mesh.faces("inner"), np.column_stack([r * np.cos(theta), r * np.sin(theta), z]), r


def test_projection_on_curved_faces_finds_the_closest_point():
    """Points within 10 um of a P2 cylinder face (R 24 mm): the distance is |r - R| to the
    P2 geometry error, the foot point is on the cylinder, and xi is inside the triangle."""
    from fe.projection import project_on_faces
    from fe.elements import tri_shape

    mesh, faces, x, r = _points_near_a_cylinder_face(500, seed=0)
    xi, face, dist = project_on_faces(mesh.points, faces, x)
    assert np.max(np.abs(dist - np.abs(r - 24.0))) < 1e-7
    assert np.all(xi >= 0.0) and np.all(xi.sum(axis=1) <= 1.0 + 1e-12)
    shape, _ = tri_shape(xi, 2)
    foot = np.einsum("ka,kai->ki", shape, mesh.points[faces[face]])
    assert np.max(np.abs(np.hypot(foot[:, 0], foot[:, 1]) - 24.0)) < 1e-7
    assert np.max(np.abs(np.linalg.norm(foot - x, axis=1) - dist)) < 1e-12


def test_projection_on_flat_faces_reaches_edges_and_corners():
    """3-node faces: the foot of a point above a triangle is its orthogonal projection, of a
    point beyond an edge or a corner the nearest point of that edge or corner (closed form),
    and the nearer of two triangles wins."""
    from fe.projection import project_on_faces

    points = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [5.0, 0.0, 1.0], [7.0, 0.0, 1.0],
                       [5.0, 2.0, 1.0]])
    faces = np.array([[0, 1, 2], [3, 4, 5]])
    x = np.array([[0.5, 0.5, 0.3],      # above face 0's interior
                  [1.5, 1.5, 0.0],      # beyond its hypotenuse: foot (1, 1, 0)
                  [-1.0, -2.0, 0.4],    # beyond its corner 0
                  [5.5, 0.5, 1.2]])     # above face 1
    xi, face, dist = project_on_faces(points, faces, x)
    assert face.tolist() == [0, 0, 0, 1]
    assert np.allclose(dist, [0.3, np.sqrt(0.5), np.sqrt(1.0 + 4.0 + 0.16), 0.2], atol=1e-12)
    assert np.allclose(xi, [[0.25, 0.25], [0.5, 0.5], [0.0, 0.0], [0.25, 0.25]], atol=1e-12)


def test_projection_with_hints_is_the_full_search():
    """Hinted faces (the last feet of points that moved by up to 20 um, some hints wrong or
    missing) give the full search's feet exactly on a P2 cylinder face (R 24 mm), at a point
    within 10 um of it; a hint whose foot falls on its face's edge is searched again."""
    from fe.projection import project_on_faces

    mesh, faces, before, _ = _points_near_a_cylinder_face(400, seed=1)
    rng = np.random.default_rng(1)
    _, hint, _ = project_on_faces(mesh.points, faces, before)
    hint[:40] = rng.integers(0, faces.shape[0], 40)     # wrong faces
    hint[40:60] = -1                                    # none
    after = before + rng.uniform(-0.02, 0.02, before.shape)
    full = project_on_faces(mesh.points, faces, after)
    hinted = project_on_faces(mesh.points, faces, after, hint=hint)
    for a, b in zip(full, hinted):
        assert np.array_equal(a, b)
    assert np.count_nonzero(hint == full[1]) > 200       # most hints hold
