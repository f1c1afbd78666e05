"""Quadratic tetrahedral meshes of the flexspline rim on the exact tooth geometry.

Public API::

    build_flexspline_mesh(case_file_or_design, options=None, cache_dir="results/.cache",
                          progress=True) -> (fe.TetMesh, MeshReport)
    write_mesh_vtu(path, mesh) -> Path,  read_mesh_vtu(path) -> fe.TetMesh
    plan_mesh(case_file_or_design, options=None) -> MeshPlan  (validation + cache keys)
    face_teeth(mesh, tag) -> (k,) tooth index of each face of a face tag
    MeshOptions (the [mesh] table), MeshReport, FACE_TAGS, MeshQualityError
"""

from .assemble import FACE_TAGS
from .build import DEFAULT_CACHE_DIR, MeshPlan, build_flexspline_mesh, plan_mesh
from .errors import MeshQualityError
from .options import MeshOptions
from .report import MeshReport
from .topology import face_teeth
from .vtu import read_mesh_vtu, write_mesh_vtu

__all__ = ["build_flexspline_mesh", "plan_mesh", "MeshPlan", "write_mesh_vtu", "read_mesh_vtu",
           "face_teeth", "MeshOptions", "MeshReport", "FACE_TAGS", "MeshQualityError",
           "DEFAULT_CACHE_DIR"]
