"""Quadratic tetrahedral meshes of the flexspline rim on the exact tooth geometry.

Public API::

    build_flexspline_mesh(section, options, *, name="flexspline", cache_dir="results/.cache")
        -> (fe.TetMesh, MeshReport)      (section: gear.profile.FlexsplineSection)
    write_mesh_vtu(path, mesh) -> Path,  read_mesh_vtu(path) -> fe.TetMesh
    plan_mesh(section, options, *, name="flexspline") -> MeshPlan  (validation + cache keys)
    face_teeth(mesh, tag) -> (k,) tooth index of each face of a face tag
    MeshOptions (the [mesh] section), ExtentKind, WidthKind, Extent, MeshReport, FACE_TAGS,
    MeshQualityError
"""

from .assemble import BORE_FACE_TAG, CUT_FACE_TAGS, END_FACE_TAGS, FACE_TAGS, TIE_FACE_TAGS, TOOTH_FACE_TAGS
from .build import DEFAULT_CACHE_DIR, MeshPlan, build_flexspline_mesh, plan_mesh
from .errors import MeshQualityError
from .assemble import Extent
from .options import ExtentKind, MeshOptions, WidthKind
from .race import build_race_mesh, race_angular_step_rad
from .report import MeshReport
from .topology import face_teeth
from .vtu import read_mesh_vtu, write_mesh_vtu

__all__ = ["build_flexspline_mesh", "plan_mesh", "MeshPlan", "write_mesh_vtu", "read_mesh_vtu",
           "face_teeth", "MeshOptions", "ExtentKind", "WidthKind", "Extent", "MeshReport",
           "FACE_TAGS", "MeshQualityError",
           "DEFAULT_CACHE_DIR", "build_race_mesh", "race_angular_step_rad", "TOOTH_FACE_TAGS", "TIE_FACE_TAGS", "CUT_FACE_TAGS", "END_FACE_TAGS", "BORE_FACE_TAG"]
