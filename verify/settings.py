"""The verification sections of a case file: [material], [checks] and [verify].

Validated like the gear sections (gear.case.Key): unknown keys and out-of-range values
raise InputError naming the key. Units: MPa for stresses, mm for lengths.

[material]  youngs_modulus_mpa, poisson_ratio, yield_strength_mpa (required);
            fatigue_limit_mpa, ultimate_strength_mpa (optional)
[checks]    min_yield_margin (default 0.0: yield / max von Mises - 1 must be >= this)
            min_fatigue_margin (default 0.0, Goodman, when a fatigue limit is given)
[verify]    wave_generator = "cam" (rigid cam contour in frictionless contact with the bore)
                             or "prescribed" (bore displacement of the rigid kinematics)
            solver = "auto" | "pardiso" | "cholmod" | "splu" | "amg-cg"
            contact_tolerance_mm (default 1e-7), obstacle_spacing_mm (polyline spacing of
            the circular-spline obstacle before exact refinement, default 0.005),
            contact_constraint = "weighted" (default: gaps weighted over the faces around each
            face corner; robust, but a sharp tip-corner node may sit a few micrometres inside
            the circular spline on a coarse mesh, which the report shows as the nodal FE gap)
            or "nodal" (no surface node penetrates; about 1.3x the time, and it diverged on
            the seed case's squeeze in a trial),
            bearing_modulus_mpa_per_mm (optional, cam only: the wave-generator bearing as a
            Winkler layer on the cam, radial pressure = modulus x compression; MPa per mm;
            none = a rigid cam)
"""
from __future__ import annotations

from dataclasses import dataclass

from gear.case import CaseFile, Key, validate_table
from gear.errors import InputError

MATERIAL_KEYS = {
    "youngs_modulus_mpa": Key(float, low=0.0, low_open=True, high=1e7),
    "poisson_ratio": Key(float, low=-0.99, high=0.499),
    "yield_strength_mpa": Key(float, low=0.0, low_open=True, high=1e5),
    "fatigue_limit_mpa": Key(float, low=0.0, low_open=True, high=1e5),
    "ultimate_strength_mpa": Key(float, low=0.0, low_open=True, high=1e5),
}
CHECK_KEYS = {
    "min_yield_margin": Key(float, 0.0, low=-1.0, high=100.0),
    "min_fatigue_margin": Key(float, 0.0, low=-1.0, high=100.0),
}
VERIFY_KEYS = {
    "wave_generator": Key(str, "cam", choices=("cam", "prescribed")),
    "solver": Key(str, "auto", choices=("auto", "pardiso", "cholmod", "splu", "amg-cg")),
    "contact_tolerance_mm": Key(float, 1e-7, low=0.0, low_open=True, high=1e-3),
    "obstacle_spacing_mm": Key(float, 0.005, low=0.0, low_open=True, high=0.1),
    "contact_constraint": Key(str, "weighted", choices=("weighted", "nodal")),
    "bearing_modulus_mpa_per_mm": Key(float, low=0.0, low_open=True, high=1e7),
}
OPTIONAL = frozenset({"fatigue_limit_mpa", "ultimate_strength_mpa", "bearing_modulus_mpa_per_mm"})


def _table(case: CaseFile, section: str, schema: dict[str, Key]) -> dict:
    return validate_table(case.sections.get(section, {}), section, schema, OPTIONAL)


@dataclass(frozen=True)
class MaterialData:
    youngs_modulus_mpa: float
    poisson_ratio: float
    yield_strength_mpa: float
    fatigue_limit_mpa: float | None = None
    ultimate_strength_mpa: float | None = None


@dataclass(frozen=True)
class VerifySettings:
    material: MaterialData
    min_yield_margin: float
    min_fatigue_margin: float
    wave_generator: str
    solver: str
    contact_tolerance_mm: float
    obstacle_spacing_mm: float
    contact_constraint: str
    bearing_modulus_mpa_per_mm: float | None = None


def read_settings(case: CaseFile) -> VerifySettings:
    """Validated verification settings of a case."""
    mat = _table(case, "material", MATERIAL_KEYS)
    checks = _table(case, "checks", CHECK_KEYS)
    ver = _table(case, "verify", VERIFY_KEYS)
    material = MaterialData(**mat)
    if material.ultimate_strength_mpa is not None and material.ultimate_strength_mpa < material.yield_strength_mpa:
        raise InputError("material.ultimate_strength_mpa", material.ultimate_strength_mpa,
                         f"must be >= yield_strength_mpa ({material.yield_strength_mpa})")
    if ver.get("bearing_modulus_mpa_per_mm") is not None and ver["wave_generator"] != "cam":
        raise InputError("verify.bearing_modulus_mpa_per_mm", ver["bearing_modulus_mpa_per_mm"],
                         'only with wave_generator = "cam" (the bearing sits between the cam and the bore)')
    return VerifySettings(material, checks["min_yield_margin"], checks["min_fatigue_margin"], **ver)
