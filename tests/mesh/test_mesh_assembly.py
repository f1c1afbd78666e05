"""Extents from mirrored and rotated half-pitch pieces: closure, cyclic cut faces, outline."""

from __future__ import annotations

import numpy as np
import pytest

from fe.mesh import boundary_faces
from mesh.assemble import Extent, assemble
from mesh.cache import load_arrays
from mesh.outline import PATCH_KINDS
from mesh.piece import Piece


@pytest.fixture(scope="module")
def piece(sector, mesh_cache) -> Piece:
    _, _, plan = sector
    return Piece.from_arrays(load_arrays(mesh_cache / f"piece-{plan.piece_key[:32]}.npz"))


def _rounded(p: np.ndarray) -> np.ndarray:
    p = np.round(p, 9) + 0.0
    return p[np.lexsort(p.T)]


def test_outline_chain_is_closed(sector):
    _, _, plan = sector
    curves = plan.outline.curves
    for a, b in zip(curves, curves[1:] + curves[:1]):
        assert np.linalg.norm(a.evaluate(np.array([1.0]))[0] - b.evaluate(np.array([0.0]))[0]) < 1e-9
    assert [c.kind for c in curves][0] == "cut0" and [c.kind for c in curves][-2:] == ["cut1", "bore"]


def test_half_ring_cut_faces_pair_cyclically(piece):
    mesh = assemble([piece], Extent(0, 170, 170, False))
    p0 = mesh.points[mesh.point_tags["cut_theta0"]]
    p1 = mesh.points[mesh.point_tags["cut_theta1"]]
    rotated = p0 * np.array([-1.0, -1.0, 1.0])  # rotation by pi about z
    assert np.array_equal(_rounded(rotated), _rounded(p1))
    assert np.abs(p0[:, 1]).max() == 0.0 and np.abs(p1[:, 1]).max() < 1e-12


def test_full_ring_is_closed(piece):
    mesh = assemble([piece], Extent(0, 340, 170, True))
    assert not {"cut_theta0", "cut_theta1"} & set(mesh.face_tags)
    tagged = sum(len(f) for f in mesh.face_tags.values())
    assert len(boundary_faces(mesh.cells)) == tagged
    # every one of the 340 cut planes merges one copy of the piece's cut0 or cut1 nodes
    cut0 = len(np.unique(piece.faces[piece.face_code == PATCH_KINDS.index("cut0")]))
    cut1 = len(np.unique(piece.faces[piece.face_code == PATCH_KINDS.index("cut1")]))
    assert mesh.n_nodes == 340 * len(piece.points) - 170 * (cut0 + cut1)
    assert set(np.unique(mesh.cell_data["tooth"])) == set(range(170))
