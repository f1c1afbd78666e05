"""Stiffness matrices against scikit-fem on the same mesh and quadrature (reference only)."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

import fe

skfem = pytest.importorskip("skfem")
from skfem.models.elasticity import lame_parameters, linear_elasticity  # noqa: E402

E, NU = 210e3, 0.3


def skfem_stiffness(mesh: fe.TetMesh, intorder: int, curved: bool):
    """scikit-fem stiffness with our quadrature rule of degree ``intorder`` and, for each of
    our DOFs, the scikit-fem DOF at the same node."""
    if curved:
        sm = skfem.MeshTet2(mesh.points.T.copy(), mesh.cells.T.copy())
    else:
        sm = skfem.MeshTet(mesh.points[: mesh.cells[:, :4].max() + 1].T.copy(), mesh.cells[:, :4].T.copy())
    elem = skfem.ElementTetP1() if mesh.order == 1 else skfem.ElementTetP2()
    xi, w = fe.quadrature.tet_rule(intorder)  # the same points: curved integrands are rational
    basis = skfem.Basis(sm, skfem.ElementVector(elem), quadrature=(xi.T.copy(), w))
    Ks = skfem.asm(linear_elasticity(*lame_parameters(E, NU)), basis)
    ours = np.full(mesh.n_dofs, -1)
    tree = cKDTree(mesh.points)
    for c in range(3):
        dofs = basis.nodal_dofs[c]
        if mesh.order == 2:
            dofs = np.concatenate([dofs, basis.edge_dofs[c]])
        dist, node = tree.query(basis.doflocs[:, dofs].T)
        assert dist.max() < 1e-12
        ours[3 * node + c] = dofs
    assert np.all(ours >= 0) and np.unique(ours).size == ours.size
    return Ks, ours


@pytest.mark.parametrize("order", [1, 2])
def test_stiffness_matches_skfem(order):
    mesh = fe.primitives.box((1.0, 2.0, 1.5), (3, 4, 3), order=1, distort=0.2, seed=7)
    if order == 2:
        mesh = mesh.to_p2()  # straight P2, the geometry scikit-fem's MeshTet represents
    q = 2 * (order - 1) or 1
    K = fe.assemble_stiffness(mesh, fe.Material(E, NU), quadrature_order=q)
    Ks, ours = skfem_stiffness(mesh, q, curved=False)
    rel = abs(K - Ks[ours][:, ours]).max() / abs(K).max()
    print(f"P{order} max relative difference to scikit-fem: {rel:.2e}")
    assert rel < 1e-12


def test_curved_p2_stiffness_matches_skfem_meshtet2():
    """Isoparametric P2 on a cylinder sector (midside nodes on the arcs) vs MeshTet2."""
    mesh = fe.primitives.cylinder_sector(1.0, 2.0, np.pi / 2, 1.0, (2, 3, 2), order=2)
    K = fe.assemble_stiffness(mesh, fe.Material(E, NU), quadrature_order=3)
    Ks, ours = skfem_stiffness(mesh, 3, curved=True)
    rel = abs(K - Ks[ours][:, ours]).max() / abs(K).max()
    print(f"curved P2 max relative difference to scikit-fem MeshTet2: {rel:.2e}")
    assert rel < 1e-12
