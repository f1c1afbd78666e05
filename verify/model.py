"""The FE model of a design: flexspline rim, wave-generator loading, rigid circular spline.

At wave-generator angle 0 the quarter ring from the major axis (+x) to the minor axis (+y)
with symmetry planes is exact (zero output torque by symmetry): zero normal displacement on
both cut planes, and on both end faces of the plane-strain slice. Loading, as the case's
[verify] wave_generator says:
- "cam": the deformed bore contour of the rigid kinematics (gear.contours.deformed_bore) is a
  rigid cam in frictionless contact with the bore;
- "prescribed": the bore nodes get the displacement of the rigid kinematics.
The circular spline is a rigid prismatic obstacle of its exact internal outline (polyline
with exact refinement of the foot points); every tooth surface of the model may touch it.
Units: mm, N, MPa.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import fe
from fe.contact_surface import ContactPair
from fe.obstacles import PrismaticCurve
from gear.contours import bore_displacement, circular_spline_foot, circular_spline_pattern, deformed_bore
from gear.errors import InputError
from gear.gap import MeshingPair

from .settings import VerifySettings

TOOTH_TAGS = ("tip", "flank_left", "flank_right", "root_fillet")
SYMMETRY_TAGS = ("cut_theta0", "cut_theta1", "end_z0", "end_z1")


@dataclass
class FEModel:
    """Mesh, material, constraints and contact pairs of one verification run."""

    mesh: fe.TetMesh
    material: fe.Material
    constraints: fe.Constraints
    wave_generator: ContactPair | None
    circular_spline: ContactPair

    def pairs(self, with_circular_spline: bool = True) -> list[ContactPair]:
        out = [] if self.wave_generator is None else [self.wave_generator]
        return out + ([self.circular_spline] if with_circular_spline else [])


def _check_extent(mesh: fe.TetMesh) -> None:
    missing = [t for t in ("bore", *SYMMETRY_TAGS) if t not in mesh.face_tags]
    if missing:
        raise InputError("mesh.extent", f"a mesh without the tags {missing}",
                         "the verification needs the quarter ring (cut planes) and a slice (end faces)")


def circular_spline_obstacle(pair: MeshingPair, spacing_mm: float) -> PrismaticCurve:
    """The rigid internal outline: Z_c copies of one pitch, exact foot-point refinement."""
    return PrismaticCurve.rotational(circular_spline_pattern(pair, spacing_mm), pair.circular.teeth,
                                     body="inside", refine=lambda xy, _foot: circular_spline_foot(pair, xy))


def build_model(pair: MeshingPair, mesh: fe.TetMesh, settings: VerifySettings) -> FEModel:
    """Constraints and contact pairs of the quarter-ring model (see module docstring)."""
    _check_extent(mesh)
    mat = settings.material
    material = fe.Material(mat.youngs_modulus_mpa, mat.poisson_ratio)
    constraints = fe.Constraints(mesh)
    for tag in SYMMETRY_TAGS:
        constraints.symmetry(tag)
    wave_generator = None
    if settings.wave_generator == "cam":
        cam = PrismaticCurve(deformed_bore(pair), body="outside")
        wave_generator = ContactPair(cam, "bore", name="wave_generator")
    else:
        nodes = mesh.tag_nodes("bore")
        disp = np.zeros((nodes.size, 3))
        disp[:, :2] = bore_displacement(pair, mesh.points[nodes, :2])
        constraints.prescribe(nodes, disp, components=(0, 1))
    cs = ContactPair(circular_spline_obstacle(pair, settings.obstacle_spacing_mm),
                     tuple(t for t in TOOTH_TAGS if t in mesh.face_tags), name="circular_spline")
    return FEModel(mesh, material, constraints, wave_generator, cs)
