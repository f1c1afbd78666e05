"""The verification sections of a case file: [material], [checks] and [verify].

Each section is declared once with `common.schema` and read by `verify.case.read_case`:
unknown keys and out-of-range values raise InputError naming the key. Units: MPa for stresses, mm for lengths.

[material]  youngs_modulus_mpa, poisson_ratio, yield_strength_mpa (required);
            fatigue_limit_mpa, ultimate_strength_mpa (optional)
[checks]    min_yield_margin (default 0.0: yield / max von Mises - 1 must be >= this)
            min_fatigue_margin (default 0.0, Goodman, when a fatigue limit is given)
[verify]    wave_generator = "bearing" (default: the cam, the flexible ball bearing's balls as Hertz
                             springs and its elastic outer race against the bore, from
                             [wave_generator.bearing]; verify.model), "rigid_cam" (the rigid
                             cam contour in frictionless contact with the bore), "winkler"
                             (the cam on a Winkler layer of bearing_modulus_mpa_per_mm) or
                             "prescribed" (bore displacement of the rigid kinematics)
            solver = "auto" | "pardiso" | "cholmod" | "splu" | "amg-cg"
            contact_tolerance_mm (default 1e-7), obstacle_spacing_mm (polyline spacing of
            the circular-spline obstacle before exact refinement, default 0.005),
            contact_constraint: the rows of the circular-spline contact, "nodal" (default: one
            row on every flexspline surface node, so no node lies inside the circular spline;
            tests/verify/test_verify_end_to_end.py checks it against the gear's own outline)
            or "weighted" (mean gaps over the faces around each face corner: fewer rows, but
            between corners a face, and a sharp tip-corner node, may sit a few micrometres inside
            the circular spline on a coarse mesh, which the report shows as the nodal FE gap;
            on the small case with a resolved tip rounding its tooth forces differed from
            CalculiX's by up to 11 %, the nodal rows' by 1.7-3.5 %). The wave generator's
            contact (cam or race on the smooth bore) always has weighted rows,
            bearing_modulus_mpa_per_mm (required with "winkler" and only there: the bearing as
            a Winkler layer on the cam, radial pressure = modulus x compression; MPa per mm),
            rounding_rows (default true): points on the circular spline's tip roundings are
            also held outside the deformed flexspline faces (a two-pass contact,
            `fe.contact.ContactPair.obstacle_points_mm`; verify.tip_indentation), so that a
            rounding smaller than the faces cannot press into a face between its nodes; false
            leaves only the node rows (the rounding then reached 0.3-1.2 um into the seed's
            faces, and the tooth forces moved with where the nodes fell),
            level_start: where the contact stages of each finer mesh level start, "cold"
            (default: as level 1 does, from the unloaded rim) or "previous_level" (the previous
            level's converged contact carried over to the finer mesh,
            `fe.contact.transferred_start`); the converged result is the same, only the time
            and the robustness differ: with the rounding rows the carried start's point phase
            ran off on all three seed level meshes tried, the cold start converged on each,
            prefetch_levels (default true): while a mesh level runs, a background process
            makes the next level's mesh, stiffness, METIS ordering and half-solve factor
            (verify.prefetch; the same results to round-off); false makes them in turn
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from common.errors import InputError
from common.schema import Section, setting
from fe.contact import RowKind
from fe.solvers import Solver


class LevelStart(StrEnum):
    """Where each finer mesh level's contact stages start ([verify] level_start)."""

    PREVIOUS_LEVEL = "previous_level"
    COLD = "cold"


class WaveGeneratorModel(StrEnum):
    """How the wave generator loads the bore ([verify] wave_generator)."""

    BEARING = "bearing"
    RIGID_CAM = "rigid_cam"
    WINKLER = "winkler"
    PRESCRIBED = "prescribed"


@dataclass(frozen=True)
class MaterialData(Section, section="material"):
    """[material]: elastic constants and strengths (MPa)."""

    youngs_modulus_mpa: float = setting(float, low=0.0, low_open=True, high=1e7)
    poisson_ratio: float = setting(float, low=-0.99, high=0.499)
    yield_strength_mpa: float = setting(float, low=0.0, low_open=True, high=1e5)
    fatigue_limit_mpa: float | None = setting(float, optional=True, low=0.0, low_open=True, high=1e5)
    ultimate_strength_mpa: float | None = setting(float, optional=True, low=0.0, low_open=True,
                                                  high=1e5)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.ultimate_strength_mpa is not None and self.ultimate_strength_mpa < self.yield_strength_mpa:
            raise InputError("material.ultimate_strength_mpa", self.ultimate_strength_mpa,
                             f"must be >= yield_strength_mpa ({self.yield_strength_mpa})")


@dataclass(frozen=True, kw_only=True)
class CheckSettings(Section, section="checks"):
    """[checks]: the required margins."""

    min_yield_margin: float = setting(float, 0.0, low=-1.0, high=100.0)
    min_fatigue_margin: float = setting(float, 0.0, low=-1.0, high=100.0)


@dataclass(frozen=True, kw_only=True)
class VerifyOptions(Section, section="verify"):
    """[verify]: the FE model and solver options."""

    wave_generator: WaveGeneratorModel = setting(WaveGeneratorModel, WaveGeneratorModel.BEARING)
    solver: Solver = setting(Solver, Solver.AUTO)
    contact_tolerance_mm: float = setting(float, 1e-7, low=0.0, low_open=True, high=1e-3)
    obstacle_spacing_mm: float = setting(float, 0.005, low=0.0, low_open=True, high=0.1)
    contact_constraint: RowKind = setting(RowKind, RowKind.NODAL)
    rounding_rows: bool = setting(bool, True)
    level_start: LevelStart = setting(LevelStart, LevelStart.COLD)
    prefetch_levels: bool = setting(bool, True)
    bearing_modulus_mpa_per_mm: float | None = setting(float, optional=True, low=0.0, low_open=True,
                                                       high=1e7)

    def __post_init__(self) -> None:
        super().__post_init__()
        winkler = self.wave_generator is WaveGeneratorModel.WINKLER
        if winkler != (self.bearing_modulus_mpa_per_mm is not None):
            raise InputError("verify.bearing_modulus_mpa_per_mm", self.bearing_modulus_mpa_per_mm,
                             'given with wave_generator = "winkler" and only there (the layer\'s modulus)')


@dataclass(frozen=True, kw_only=True)
class VerifySettings(CheckSettings, VerifyOptions):
    """Everything the FE check reads: the [checks] and [verify] keys and the material."""

    material: MaterialData

