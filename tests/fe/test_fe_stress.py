"""Stress invariants, strain energy and element maxima against closed forms."""
import numpy as np
import pytest

import fe


def test_invariants_closed_form():
    s = np.diag([120.0, 0.0, 0.0])
    assert np.isclose(fe.von_mises(s), 120.0)
    assert np.allclose(fe.principal_stresses(s), [120.0, 0.0, 0.0])
    assert np.isclose(fe.max_shear(s), 60.0)
    shear = np.array([[0, 50.0, 0], [50.0, 0, 0], [0, 0, 0]])
    assert np.isclose(fe.von_mises(shear), np.sqrt(3) * 50.0)
    assert np.allclose(fe.principal_stresses(shear), [50.0, 0.0, -50.0])


def test_uniaxial_bar_energy_and_maxima():
    e, nu, s, L = 200e3, 0.3, 80.0, 3.0
    mesh = fe.primitives.box((L, 1.0, 1.0), (6, 2, 2), order=2, distort=0.1)
    mat = fe.Material(e, nu)
    K = fe.assemble_stiffness(mesh, mat)
    f = fe.traction_load(mesh, "xmax", (s, 0, 0))
    cons = fe.Constraints(mesh).symmetry("xmin").symmetry("ymin").symmetry("zmin")
    u = fe.LinearSystem(K, cons).solve(f)
    energy = fe.strain_energy(mesh, mat, u)
    exact = 0.5 * s**2 / e * L  # volume L * 1 * 1
    assert np.isclose(energy, exact, rtol=1e-10)
    assert np.isclose(energy, 0.5 * u @ (K @ u), rtol=1e-10)
    res = fe.compute_stress(mesh, mat, u)
    assert np.allclose(res.element_max_von_mises, s, rtol=1e-8)
    assert np.allclose(res.element_max_principal, s, rtol=1e-8)
    assert np.allclose(res.element_mean[:, 0, 0], s, rtol=1e-8)
    assert np.allclose(res.nodal_von_mises, s, rtol=1e-7)
    assert set(res.point_data()) >= {"stress", "von_mises"} and "von_mises_max" in res.cell_data()


def test_closed_form_largest_eigenvalue_against_lapack():
    """Smith's closed form against LAPACK's eigvalsh, random tensors and the degenerate ones
    (uniaxial, equal biaxial: the two largest equal, where acos is steepest; hydrostatic, zero)."""
    from fe.stress import to_voigt
    from fe.stress_kernel import largest_eigenvalue

    rng = np.random.default_rng(7)
    a = rng.standard_normal((2000, 3, 3)) * 300.0
    q, _ = np.linalg.qr(rng.standard_normal((4, 3, 3)))
    special = [np.diag([120.0, 0.0, 0.0]), np.diag([80.0, 80.0, -5.0]), np.diag([70.0, 70.0, 70.0]),
               np.zeros((3, 3)), np.diag([1e3, 1e3 * (1 + 1e-9), 0.0])]
    special += [r @ np.diag([50.0, 50.0, -20.0]) @ r.T for r in q]
    tensors = np.concatenate([0.5 * (a + a.transpose(0, 2, 1)), np.array(special)])
    closed = np.array([largest_eigenvalue(v) for v in to_voigt(tensors)])
    exact = np.linalg.eigvalsh(tensors)[:, -1]
    scale = np.maximum(np.abs(tensors).max(axis=(1, 2)), 1e-300)
    assert np.all(np.abs(closed - exact) <= 1e-7 * scale)


def test_element_pass_against_numpy_forms():
    """The one-kernel pass (strain, stress, maxima, projection) against the numpy forms of the same
    quantities on a distorted curved P2 box with a nonlinear displacement."""
    mesh = fe.primitives.box((2.0, 1.0, 1.5), (3, 2, 3), order=2, distort=0.15)
    mat = fe.Material(207e3, 0.3)
    x = mesh.points
    u = np.column_stack([1e-3 * np.sin(x[:, 0]) * x[:, 1], 1e-3 * np.cos(3 * x[:, 1]) * x[:, 2],
                         1e-4 * x[:, 0] ** 2 * np.sin(5 * x[:, 2])])
    recovery = fe.StressRecovery(mesh, mat)
    res = recovery.compute(u)
    eps, _ = fe.stress.strain_at(mesh, u, recovery.xi)
    sig = mat.stress(eps)
    scale = np.abs(sig).max()
    assert np.allclose(res.quadrature_stress, sig, rtol=0, atol=1e-12 * scale)
    nodes = mat.stress(fe.stress.strain_at(mesh, u, fe.elements.TET_NODES)[0])
    assert np.allclose(res.element_node_stress, nodes, rtol=0, atol=1e-12 * scale)
    vm = np.maximum(fe.von_mises(sig).max(axis=1), fe.von_mises(nodes).max(axis=1))
    assert np.allclose(res.element_max_von_mises, vm, rtol=1e-12)
    assert np.allclose(res.element_max_principal, fe.principal_stresses(nodes)[..., 0].max(axis=1),
                       rtol=0, atol=1e-9 * scale)
    w = recovery.weights
    assert np.allclose(res.element_mean, np.einsum("eq,eqij->eij", w, sig) / w.sum(axis=1)[:, None, None],
                       rtol=0, atol=1e-12 * scale)
    # the projection: M s = int N sigma dV, assembled here with numpy
    n, _ = fe.elements.tet_shape(recovery.xi, mesh.order)
    rhs = np.zeros((mesh.n_nodes, 6))
    np.add.at(rhs, mesh.cells.ravel(), np.einsum("qa,eq,eqc->eac", n, w, fe.stress.to_voigt(sig)).reshape(-1, 6))
    assert np.allclose(recovery.mass @ fe.stress.to_voigt(res.nodal), rhs, rtol=0, atol=1e-9 * np.abs(rhs).max())


def test_block_cg_against_a_direct_solve():
    """Block CG on a P2 mass matrix with three columns (one of them zero) against SuperLU, and
    its error when it runs out of iterations."""
    import scipy.sparse.linalg as spla

    from fe.assembly import mass_from_weights
    from fe.block_cg import block_pcg
    from fe.errors import FESolverError

    mesh = fe.primitives.box((2.0, 1.0, 1.5), (3, 2, 3), order=2, distort=0.15)
    recovery = fe.StressRecovery(mesh, fe.Material(207e3, 0.3))
    mass = mass_from_weights(mesh, recovery.xi, recovery.weights)
    b = np.random.default_rng(3).normal(size=(mesh.n_nodes, 3))
    b[:, 1] = 0.0
    x = block_pcg(mass, b, 1e-12)
    exact = spla.splu(mass.tocsc()).solve(b)
    assert np.allclose(x, exact, rtol=0, atol=1e-9 * np.abs(exact).max()) and not x[:, 1].any()
    with pytest.raises(FESolverError, match="did not converge in 3 iterations"):
        block_pcg(mass, b, 1e-12, maxiter=3)
    with pytest.raises(fe.FEInputError, match="right-hand sides"):
        block_pcg(mass, b[:, 0], 1e-12)          # one column must be given as (n, 1)
