"""VTU output and input of rim meshes (VTK quadratic tetra, cell type 24).

Written with ``fe.io.write_vtu``: tetra10 cells; cell data "tooth",
"tooth_angle_deg", "half_pitch" and "face_tag" (4 components: the
:data:`mesh.assemble.FACE_TAGS` index of each local face, -1 inside), which
carries the tagged boundary faces exactly; point data "tag:<name>" (int8
masks of the nodes of each tag).  The file is written to a temporary name
next to the target and renamed.
"""

from __future__ import annotations

import os
from pathlib import Path

import meshio
import numpy as np

from fe.io import write_vtu
from fe.mesh import TetMesh

from .assemble import FACE_TAGS
from .atomic import atomic_path
from .topology import element_faces


def write_mesh_vtu(path: str | os.PathLike, mesh: TetMesh) -> Path:
    """Write ``mesh`` to ``path`` (.vtu) atomically; returns the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        write_vtu(tmp, mesh)
    return path


def read_mesh_vtu(path: str | os.PathLike) -> TetMesh:
    """Read a mesh written by :func:`write_mesh_vtu` back into a TetMesh with its tags."""
    m = meshio.read(path)
    cells = m.cells_dict["tetra10"].astype(np.int64)
    cell_data = {k: np.asarray(v[0]) for k, v in m.cell_data.items()}
    face_tag = cell_data["face_tag"].reshape(len(cells), 4)
    cell_data["face_tag"] = face_tag
    face_tags = {}
    for code, name in enumerate(FACE_TAGS):
        elem, local = np.nonzero(face_tag == code)
        if elem.size:
            face_tags[name] = element_faces(cells, elem, local)
    point_tags = {k[4:]: np.flatnonzero(v) for k, v in m.point_data.items() if k.startswith("tag:")}
    return TetMesh(np.asarray(m.points, dtype=float), cells, face_tags, point_tags, cell_data)
