"""VTK output: unstructured grids (.vtu, quadratic tetra = VTK type 24) and .pvd series."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np

from .errors import FEInputError
from .mesh import TetMesh


def _check_data(kind: str, data: dict[str, np.ndarray] | None, size: int) -> dict[str, np.ndarray]:
    out = {}
    for name, values in (data or {}).items():
        arr = np.asarray(values)
        if arr.shape[:1] != (size,):
            raise FEInputError(f"{kind}[{name!r}]", f"shape {arr.shape}", f"first dimension {size}")
        if arr.ndim == 1 and arr.dtype.kind == "u":
            arr = arr.astype(np.int64)
        out[name] = arr.reshape(size, -1) if arr.ndim > 2 else arr
    return out


def write_vtu(path: str | os.PathLike, mesh: TetMesh, point_data: dict[str, np.ndarray] | None = None,
              cell_data: dict[str, np.ndarray] | None = None) -> Path:
    """Write a mesh with point and cell data to a .vtu file (meshio ``tetra`` / ``tetra10``).

    Face tags and point tags are added as int8 point masks ``tag:<name>``; arrays with more
    than two dimensions (for example (n, 3, 3) tensors) are flattened per node / cell.
    """
    path = Path(path)
    if path.suffix != ".vtu":
        raise FEInputError("path", str(path), "a file name ending in .vtu")
    pdata = _check_data("point_data", point_data, mesh.n_nodes)
    cdata = _check_data("cell_data", {**mesh.cell_data, **(cell_data or {})}, mesh.n_cells)
    for name in list(mesh.face_tags) + list(mesh.point_tags):
        mask = np.zeros(mesh.n_nodes, dtype=np.int8)
        mask[mesh.tag_nodes(name)] = 1
        pdata[f"tag:{name}"] = mask
    kind = "tetra" if mesh.order == 1 else "tetra10"
    out = meshio.Mesh(mesh.points, [(kind, mesh.cells)], point_data=pdata,
                      cell_data={k: [v] for k, v in cdata.items()})
    path.parent.mkdir(parents=True, exist_ok=True)
    meshio.write(path, out, file_format="vtu")
    return path


def write_pvd(path: str | os.PathLike, entries: Sequence[tuple[float, str]]) -> Path:
    """Write a ParaView collection (.pvd) of (time, vtu file name relative to the .pvd)."""
    path = Path(path)
    if path.suffix != ".pvd":
        raise FEInputError("path", str(path), "a file name ending in .pvd")
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "  <Collection>"]
    for entry in entries:
        try:
            t, name = float(entry[0]), str(entry[1])
        except (TypeError, ValueError, IndexError) as exc:
            raise FEInputError("entries", entry, "(time, vtu file name) pairs") from exc
        lines.append(f'    <DataSet timestep="{t:.10g}" group="" part="0" file={quoteattr(name)}/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines))
    return path
