"""Boundary-face bookkeeping: which element face a boundary triangle is, and back.

Local face f of a tetrahedron has the corners ``fe.mesh.TET_FACES[f]``
(outward for a positively oriented element); a 6-node face row holds those
corners and the midside nodes of its edges 01, 12, 20.
"""

from __future__ import annotations

import numpy as np

from fe.elements import TET_EDGES, TRI_EDGES
from fe.mesh import TET_FACES, TetMesh

_MID = np.full((4, 4), -1, dtype=np.int64)
_MID[TET_EDGES[:, 0], TET_EDGES[:, 1]] = np.arange(4, 10)
_MID[TET_EDGES[:, 1], TET_EDGES[:, 0]] = np.arange(4, 10)
FACE_NODES = np.hstack([TET_FACES, _MID[TET_FACES[:, TRI_EDGES[:, 0]], TET_FACES[:, TRI_EDGES[:, 1]]]])
"""(4, 6) local tetra10 node ids of the 6-node triangle of each local face."""


def locate_faces(cells: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Element (k,) and local face (k,) of each boundary triangle (k, >=3) of ``cells``.

    Matches the sorted corner triples; raises ValueError for a face that is
    not an element face.
    """
    tet = np.sort(cells[:, TET_FACES].reshape(-1, 3), axis=1)
    tri = np.sort(faces[:, :3], axis=1)
    _, inverse = np.unique(np.vstack([tet, tri]), axis=0, return_inverse=True)
    inverse = inverse.ravel()
    where = np.full(inverse.max() + 1, -1, dtype=np.int64)
    where[inverse[: len(tet)]] = np.arange(len(tet))
    pos = where[inverse[len(tet):]]
    if np.any(pos < 0):
        raise ValueError("a boundary face is not a face of any element")
    return pos // 4, pos % 4


def element_faces(cells: np.ndarray, elem: np.ndarray, local: np.ndarray) -> np.ndarray:
    """6-node face rows (k, 6) of local faces ``local`` of elements ``elem``, outward."""
    return cells[elem[:, None], FACE_NODES[local]]


def face_teeth(mesh: TetMesh, name: str) -> np.ndarray:
    """Tooth index (k,) of each face of face tag ``name``: the "tooth" of its element."""
    elem, _ = locate_faces(mesh.cells, mesh.faces(name))
    return np.asarray(mesh.cell_data["tooth"])[elem]
