"""VTU round trip through meshio, pyvista and read_mesh_vtu."""

from __future__ import annotations

import meshio
import numpy as np
import pyvista as pv

from mesh import read_mesh_vtu, write_mesh_vtu


def _keys(faces):
    return set(map(tuple, np.sort(faces[:, :3], axis=1)))


def test_vtu_round_trip(sector, tmp_path):
    mesh, _, _ = sector
    path = write_mesh_vtu(tmp_path / "out" / "mesh.vtu", mesh)
    assert [p.name for p in path.parent.iterdir()] == ["mesh.vtu"]  # no temporary left

    m = meshio.read(path)
    assert np.array_equal(m.cells_dict["tetra10"], mesh.cells)
    assert np.allclose(m.points, mesh.points, rtol=0, atol=1e-12)
    assert np.array_equal(np.asarray(m.cell_data["face_tag"][0]).reshape(-1, 4),
                          mesh.cell_data["face_tag"])
    assert np.array_equal(np.flatnonzero(m.point_data["tag:bore"]), mesh.point_tags["bore"])

    back = read_mesh_vtu(path)
    assert set(back.face_tags) == set(mesh.face_tags)
    for name, faces in mesh.face_tags.items():
        assert _keys(back.face_tags[name]) == _keys(faces)
        assert np.array_equal(back.point_tags[name], mesh.point_tags[name])
    assert np.array_equal(back.cell_data["tooth"], mesh.cell_data["tooth"])

    grid = pv.read(path)
    assert grid.n_cells == mesh.n_cells
    assert set(np.unique(grid.celltypes)) == {pv.CellType.QUADRATIC_TETRA}
    assert "tag:flank_left" in grid.point_data and "face_tag" in grid.cell_data
    quality = grid.linear_copy().cell_quality("scaled_jacobian")
    name = [k for k in quality.cell_data if "jacobian" in k.lower() or "quality" in k.lower()][0]
    assert quality.cell_data[name].min() > 0.0
