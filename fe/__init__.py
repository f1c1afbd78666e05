"""Linear-elastic finite elements on 4- and 10-node tetrahedra (units: mm, N, MPa).

Public API::

    TetMesh, boundary_faces, merge_meshes, Material, assemble_stiffness, assemble_mass, Body, Bodies,
    Constraints, ConstraintSet, LinearSystem, PreparedFactor, prepare_factor,
    pressure_load, traction_load, stress_load, body_force_load,
    surface_mass_matrix, face_normals_at_quadrature, tag_area, nodal_normals,
    compute_stress, StressRecovery, StressResult, von_mises, principal_stresses, max_shear, strain_energy,
    write_vtu, write_pvd, primitives, FEError, FEInputError, FEMemoryError, FESolverError

Conventions: node-major DOFs (dof = 3 node + component); VTK node order for 10-node
tetrahedra and 6-node faces; constraints by elimination u = T q + g.
"""
from . import elements, primitives, quadrature
from .assembly import Material, assemble_mass, assemble_stiffness
from .bodies import Bodies, Body
from .constraints import Constraints, ConstraintSet
from .errors import FEError, FEInputError, FEMemoryError, FESolverError
from .loads import body_force_load, pressure_load, stress_load, traction_load
from .mesh import TetMesh, boundary_faces, merge_meshes
from .io import write_pvd, write_vtu
from .solvers import LinearSystem, PreparedFactor, available_solvers, prepare_factor, rigid_body_modes
from .stress import StressRecovery, StressResult, compute_stress, max_shear, principal_stresses, strain_energy, von_mises
from .surface import face_normals_at_quadrature, nodal_normals, surface_mass_matrix, tag_area

from . import contact  # noqa: E402  (contact solver, built on the API above)

__all__ = [
    "TetMesh", "boundary_faces", "merge_meshes", "Material", "assemble_stiffness", "Bodies", "Body",
    "assemble_mass", "Constraints", "ConstraintSet", "LinearSystem", "PreparedFactor", "prepare_factor", "available_solvers",
    "rigid_body_modes", "pressure_load", "traction_load", "stress_load", "body_force_load",
    "surface_mass_matrix", "face_normals_at_quadrature", "tag_area", "nodal_normals",
    "compute_stress", "StressRecovery", "StressResult", "von_mises", "principal_stresses", "max_shear",
    "strain_energy", "write_vtu", "write_pvd", "primitives", "elements", "quadrature",
    "contact",
    "FEError", "FEInputError", "FEMemoryError", "FESolverError",
]
