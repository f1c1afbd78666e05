"""VTU output: quadratic tetra (VTK type 24) node order, round trip, positive volume."""
import meshio
import numpy as np
import pytest

import fe


@pytest.mark.parametrize("order", [1, 2])
def test_vtu_roundtrip_and_volume(tmp_path, order):
    mesh = fe.primitives.cylinder_sector(2.0, 3.0, np.pi / 2, 1.0, (2, 4, 2), order=order)
    disp = np.random.default_rng(0).normal(size=(mesh.n_nodes, 3))
    vm = np.arange(mesh.n_cells, dtype=float)
    path = fe.write_vtu(tmp_path / "part.vtu", mesh, {"u": disp}, {"vm": vm})
    back = meshio.read(path)
    kind = "tetra10" if order == 2 else "tetra"
    assert back.cells[0].type == kind
    assert np.array_equal(back.cells[0].data, mesh.cells)
    assert np.allclose(back.points, mesh.points)
    assert np.allclose(back.point_data["u"], disp)
    assert back.point_data["tag:inner"].sum() == mesh.tag_nodes("inner").size
    pv = pytest.importorskip("pyvista")
    grid = pv.read(path)
    assert set(np.unique(grid.celltypes)) == {24 if order == 2 else 10}
    vol = grid.compute_cell_sizes(length=False, area=False)["Volume"]
    assert np.all(vol > 0)
    # VTK sums a linear subdivision of the quadratic cell: close to, not equal to, the exact volume
    assert abs(vol.sum() - np.pi / 4 * (3.0**2 - 2.0**2)) < 0.05 * np.pi / 4 * 5.0
    if order == 2:  # VTK's own edge table: edge l joins corners TET_EDGES[l] through node 4 + l
        for e in (0, mesh.n_cells - 1):
            cell = grid.get_cell(e)
            for local, edge in enumerate(cell.edges):
                a, b = fe.elements.TET_EDGES[local]
                ids = list(edge.point_ids)
                assert set(ids[:2]) == {mesh.cells[e, a], mesh.cells[e, b]} and ids[2] == mesh.cells[e, 4 + local]
    pvd = fe.write_pvd(tmp_path / "series.pvd", [(0.0, "part.vtu"), (1.0, "part.vtu")])
    assert pvd.read_text().count("<DataSet") == 2


def test_vtu_bad_input(tmp_path):
    mesh = fe.primitives.box((1, 1, 1), (1, 1, 1), order=1)
    with pytest.raises(fe.FEInputError, match="point_data"):
        fe.write_vtu(tmp_path / "a.vtu", mesh, {"u": np.zeros(3)})
    with pytest.raises(fe.FEInputError, match="path"):
        fe.write_vtu(tmp_path / "a.vtk", mesh)
