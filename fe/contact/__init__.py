"""Frictionless contact of linear-elastic bodies with rigid obstacles (units: mm, N, MPa).

Pairs (`surface`): `ContactPair` (a face tag set against a rigid obstacle, optionally on a
Winkler layer, optionally with points of the obstacle held outside the faces), `SurfacePair` (two surfaces of a merged mesh: two deformable bodies),
`SpringPair` (point springs with a linear or nonlinear force law between nodes and an
obstacle). Modules: `obstacles` (signed-distance obstacles), `master` (the deformable master
surface of a two-body pair), `laws` (force-deflection laws), `surface` (pairs, constraint
rows and weighted gaps), `compliance` (compliance columns), `lcp` (the complementarity
problem), `curvature` (curvature stiffness of curved obstacles), `solver` (the dual method,
`solve_contact`), `result` (pressures, forces, residuals), `transfer` (a start carried over
from another mesh), `penalty` (an independent penalty solution, a cross-check).
"""
from .compliance import ColumnStore
from .laws import ForceLaw, LinearLaw, PowerLaw
from .lcp import FEContactError, LCPSolution, solve_lcp
from .obstacles import Cylinder, Obstacle, Plane, PrismaticCurve, Sphere, Transformed, Union
from .nearfield import (FarField, LineContact, NearFieldStress, composite_modulus, far_field_stress,
                        solve_line_contact, subsurface_stress)
from .penalty import solve_contact_penalty
from .result import ContactResiduals, ContactResult, SurfaceResult
from .solver import ContactOptions, CurvaturePolicy, solve_contact
from .surface import ContactPair, ContactSurfaces, Pair, RowKind, SpringPair, SurfacePair
from .transfer import transferred_start

__all__ = [
    "ColumnStore", "ContactOptions", "ContactPair", "ContactResiduals", "ContactResult", "ContactSurfaces",
    "CurvaturePolicy", "Cylinder", "FEContactError", "ForceLaw", "LCPSolution", "LinearLaw", "Obstacle",
    "Pair", "Plane", "PowerLaw", "PrismaticCurve", "RowKind", "Sphere", "SpringPair", "SurfacePair",
    "SurfaceResult", "Transformed", "Union", "solve_contact", "solve_contact_penalty", "solve_lcp",
    "FarField", "LineContact", "NearFieldStress", "composite_modulus", "far_field_stress",
    "solve_line_contact", "subsurface_stress", "transferred_start",
]
