"""Face tags: complete and exclusive, tooth indices, sides, cell and point data."""

from __future__ import annotations

import numpy as np

from fe.mesh import boundary_faces
from mesh import FACE_TAGS, face_teeth
from mesh.topology import element_faces, locate_faces


def _keys(faces: np.ndarray) -> set[tuple[int, int, int]]:
    return set(map(tuple, np.sort(faces[:, :3], axis=1)))


def test_every_boundary_face_has_exactly_one_tag(sector):
    mesh, _, _ = sector
    assert set(mesh.face_tags) == set(FACE_TAGS)  # a sector has every kind of face
    boundary = _keys(boundary_faces(mesh.cells))
    tagged = [_keys(f) for f in mesh.face_tags.values()]
    assert sum(len(t) for t in tagged) == len(boundary)
    assert set().union(*tagged) == boundary
    for f in mesh.face_tags.values():
        assert f.shape[1] == 6


def test_face_tag_cell_data_matches_face_tags(sector):
    mesh, _, _ = sector
    code = mesh.cell_data["face_tag"]
    assert code.shape == (mesh.n_cells, 4)
    for i, name in enumerate(FACE_TAGS):
        elem, local = np.nonzero(code == i)
        assert _keys(element_faces(mesh.cells, elem, local)) == _keys(mesh.face_tags[name])


def test_tooth_index_and_flank_side(sector):
    mesh, _, plan = sector
    teeth = plan.extent.teeth
    pitch = 2.0 * np.pi / teeth
    for tag in ("tip", "flank_left", "flank_right", "root_fillet"):
        faces = mesh.face_tags[tag]
        elem, _ = locate_faces(mesh.cells, faces)
        c = mesh.points[faces[:, :3]].mean(axis=1)
        theta = np.arctan2(c[:, 1], c[:, 0])
        k = np.rint(theta / pitch).astype(int)
        assert np.array_equal(face_teeth(mesh, tag), np.mod(k, teeth))
        assert np.allclose(np.radians(mesh.cell_data["tooth_angle_deg"][elem]), k * pitch)
        offset = theta - k * pitch
        if tag == "flank_left":
            assert np.all(offset > 0)
        if tag == "flank_right":
            assert np.all(offset < 0)
    assert set(np.unique(mesh.cell_data["tooth"])) == {teeth - 1, 0, 1}


def test_point_tags_are_face_tag_nodes(sector):
    mesh, _, _ = sector
    for name, faces in mesh.face_tags.items():
        assert np.array_equal(mesh.point_tags[name], np.unique(faces))
