"""Case files (TOML): read, validate and write a design candidate.

Lengths in mm and angles in degrees in the file; `read_case` returns a `GearDesign`
in mm and radians. The gear sections ([gear], [gear.flexspline], [gear.circular_spline],
[wave_generator], [flexspline], [gap]) are validated here; the sections of later stages
([mesh], [material], [checks], [fe], [verify]) are passed on raw in `CaseFile.sections`
for those stages to validate. Unknown keys and out-of-range values raise `InputError`
naming the key.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

from .design import WAVE_SHAPES, GearDesign, ToothSpec, article_flexspline_shift
from .errors import InputError

DOWNSTREAM_SECTIONS = ("mesh", "material", "checks", "fe", "verify")


@dataclass(frozen=True)
class Key:
    """One allowed key: type, inclusive/exclusive range and default (None = required)."""

    kind: type
    default: Any = None
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    choices: tuple = ()
    allow_auto: bool = False

    def check(self, path: str, value: Any) -> Any:
        if self.allow_auto and value == "auto":
            return value
        if self.kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, self.kind) or isinstance(value, bool) and self.kind is not bool:
            extra = ' or "auto"' if self.allow_auto else ""
            raise InputError(path, value, f"must be a {self.kind.__name__}{extra}")
        if self.choices and value not in self.choices:
            raise InputError(path, value, f"must be one of {', '.join(map(str, self.choices))}")
        if self.kind in (int, float):
            if not math.isfinite(value):
                raise InputError(path, value, "must be finite")
            if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
                op = ">" if self.low_open else ">="
                raise InputError(path, value, f"must be {op} {self.low:g}")
            if self.high is not None and value > self.high:
                raise InputError(path, value, f"must be <= {self.high:g}")
        return value


SCHEMA: dict[str, dict[str, Key]] = {
    "gear": {
        "module_mm": Key(float, low=0.0, low_open=True, high=50.0),
        "pressure_angle_deg": Key(float, 20.0, low=10.0, high=35.0),
        "teeth_flexspline": Key(int, low=20, high=2000),
        "teeth_circular": Key(int, low=20, high=2000),
        "wave_number": Key(int, 2, low=2, high=3),
    },
    "gear.flexspline": {
        "profile_shift": Key(float, allow_auto=True, low=-2.0, high=20.0),
        "shift_correction": Key(float, 0.0, low=-2.0, high=2.0),
        "addendum_coef": Key(float, low=0.0, low_open=True, high=2.0),
        "tip_clearance_coef": Key(float, low=0.0, high=2.0),
        "tool_tip_radius_coef": Key(float, 0.38, low=0.0, high=1.0),
    },
    "gear.circular_spline": {
        "profile_shift": Key(float, low=-2.0, high=20.0),
        "addendum_coef": Key(float, low=0.0, low_open=True, high=2.0),
        "tip_clearance_coef": Key(float, low=0.0, high=2.0),
        "tool_tip_radius_coef": Key(float, 0.38, low=0.0, high=1.0),
        "tip_rounding_coef": Key(float, 0.1, low=0.0, high=0.5),
    },
    "wave_generator": {
        "shape": Key(str, "cosine", choices=WAVE_SHAPES),
        "radial_deformation_mm": Key(float, low=0.0, low_open=True, high=10.0),
    },
    "flexspline": {
        "rim_thickness_mm": Key(float, low=0.0, low_open=True, high=50.0),
        "face_width_mm": Key(float, low=0.0, low_open=True, high=1000.0),
        "neutral_radius_mm": Key(float, low=0.0, low_open=True, high=10000.0),
    },
    "gap": {
        "positions": Key(int, 210, low=3, high=100000),
    },
}


#: Keys whose absence means "use the documented default rule".
OPTIONAL_KEYS = {"flexspline": frozenset({"neutral_radius_mm"})}


@dataclass(frozen=True)
class GapOptions:
    """Rigid-geometry gap model settings from [gap]."""

    positions: int = 210


@dataclass(frozen=True)
class CaseFile:
    """A validated case: name, design, gap options, and the raw downstream sections."""

    name: str
    design: GearDesign
    gap: GapOptions
    sections: dict[str, dict] = field(default_factory=dict)
    path: Path | None = None


def validate_table(table: Any, section: str, schema: dict[str, Key],
                   optional: frozenset[str] = frozenset()) -> dict[str, Any]:
    """Check a table against its schema: known keys, types, ranges; fill defaults.

    Keys in `optional` without a default may be absent (value None); other keys without a
    default are required. Errors name the dotted key `section.key`.
    """
    if not isinstance(table, dict):
        raise InputError(section, table, "must be a table")
    out = {}
    for key, value in table.items():
        path = f"{section}.{key}"
        if key not in schema:
            raise InputError(path, value, f"unknown key; allowed: {', '.join(schema)}")
        out[key] = schema[key].check(path, value)
    for key, spec in schema.items():
        if key not in out:
            if spec.default is None and key not in optional:
                raise InputError(f"{section}.{key}", None, "is required")
            out[key] = spec.default
    return out


def _validated(raw: dict, section: str) -> dict[str, Any]:
    table = raw.get(section, {})
    if isinstance(table, dict):       # sub-tables such as [gear.flexspline] are checked on their own
        table = {k: v for k, v in table.items() if not (isinstance(v, dict) and f"{section}.{k}" in SCHEMA)}
    return validate_table(table, section, SCHEMA[section], OPTIONAL_KEYS.get(section, frozenset()))


def parse_case(raw: dict, path: Path | None = None) -> CaseFile:
    """Validate a parsed TOML document and build the `CaseFile`."""
    allowed_top = {"name", "gear", "wave_generator", "flexspline", "gap", *DOWNSTREAM_SECTIONS}
    for key, value in raw.items():
        if key not in allowed_top:
            raise InputError(key, value if not isinstance(value, dict) else "{...}",
                             f"unknown section; allowed: {', '.join(sorted(allowed_top))}")
    name = raw.get("name")
    if not isinstance(name, str) or not name or any(c in name for c in "/\\ \t"):
        raise InputError("name", name, "must be a non-empty string without spaces or slashes")
    gear = _validated(raw, "gear")
    fs = _sub(raw, "flexspline")
    cs = _sub(raw, "circular_spline")
    wg = _validated(raw, "wave_generator")
    rim = _validated(raw, "flexspline")
    gap = _validated(raw, "gap")
    z_f, z_c, n_w = gear["teeth_flexspline"], gear["teeth_circular"], gear["wave_number"]
    if z_c <= z_f:
        raise InputError("gear.teeth_circular", z_c,
                         f"must exceed teeth_flexspline ({z_f}) for an internal circular spline")
    if (z_c - z_f) % n_w:
        raise InputError("gear.teeth_circular", z_c,
                         f"the tooth-count difference {z_c - z_f} must be a multiple of "
                         f"wave_number {n_w}")
    xi_f0 = fs["profile_shift"]
    if xi_f0 == "auto":
        try:
            xi_f0 = article_flexspline_shift(z_f, gear["pressure_angle_deg"], z_f / (z_f - z_c))
        except ValueError as err:
            raise InputError("gear.flexspline.profile_shift", "auto", str(err)) from None
    design = GearDesign(
        module_mm=gear["module_mm"],
        pressure_angle_rad=math.radians(gear["pressure_angle_deg"]),
        teeth_flexspline=z_f, teeth_circular=z_c, wave_number=n_w,
        flexspline=ToothSpec(xi_f0, fs["addendum_coef"], fs["tip_clearance_coef"],
                             fs["tool_tip_radius_coef"]),
        circular_spline=ToothSpec(cs["profile_shift"], cs["addendum_coef"],
                                  cs["tip_clearance_coef"], cs["tool_tip_radius_coef"],
                                  cs["tip_rounding_coef"]),
        wave_shape=wg["shape"], radial_deformation_mm=wg["radial_deformation_mm"],
        rim_thickness_mm=rim["rim_thickness_mm"], face_width_mm=rim["face_width_mm"],
        neutral_radius_mm=rim["neutral_radius_mm"],
        shift_correction=fs["shift_correction"])
    sections = {s: raw[s] for s in DOWNSTREAM_SECTIONS if s in raw}
    for s, table in sections.items():
        if not isinstance(table, dict):
            raise InputError(s, table, "must be a table")
    return CaseFile(name=name, design=design, gap=GapOptions(gap["positions"]),
                    sections=sections, path=path)


def _sub(raw: dict, name: str) -> dict[str, Any]:
    """Validate [gear.<name>], reporting keys with their full dotted path."""
    gear = raw.get("gear", {})
    return _validated({f"gear.{name}": gear.get(name, {})}, f"gear.{name}")


def read_raw_case(path: str | Path) -> dict:
    """The parsed TOML document of a case file; InputError for a missing file or bad TOML."""
    p = Path(path)
    if not p.is_file():
        raise InputError("case", str(path), "no such case file")
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise InputError("case", str(path), f"is not valid TOML ({err})") from None


def read_case(path: str | Path) -> CaseFile:
    """Read and validate a case file."""
    return parse_case(read_raw_case(path), Path(path))


def case_to_toml(case: CaseFile, name: str | None = None,
                 shift_correction: float | None = None) -> str:
    """TOML text of a case, optionally renamed and with a new delta xi_f."""
    d = case.design
    doc: dict[str, Any] = {
        "name": name or case.name,
        "gear": {
            "module_mm": d.module_mm,
            "pressure_angle_deg": math.degrees(d.pressure_angle_rad),
            "teeth_flexspline": d.teeth_flexspline,
            "teeth_circular": d.teeth_circular,
            "wave_number": d.wave_number,
            "flexspline": {
                "profile_shift": d.flexspline.profile_shift,
                "shift_correction": d.shift_correction if shift_correction is None
                else float(shift_correction),
                "addendum_coef": d.flexspline.addendum_coef,
                "tip_clearance_coef": d.flexspline.tip_clearance_coef,
                "tool_tip_radius_coef": d.flexspline.tool_tip_radius_coef,
            },
            "circular_spline": {
                "profile_shift": d.circular_spline.profile_shift,
                "addendum_coef": d.circular_spline.addendum_coef,
                "tip_clearance_coef": d.circular_spline.tip_clearance_coef,
                "tool_tip_radius_coef": d.circular_spline.tool_tip_radius_coef,
                "tip_rounding_coef": d.circular_spline.tip_rounding_coef,
            },
        },
        "wave_generator": {"shape": d.wave_shape,
                           "radial_deformation_mm": d.radial_deformation_mm},
        "flexspline": {"rim_thickness_mm": d.rim_thickness_mm,
                       "face_width_mm": d.face_width_mm},
        "gap": {"positions": case.gap.positions},
    }
    if d.neutral_radius_mm is not None:
        doc["flexspline"]["neutral_radius_mm"] = d.neutral_radius_mm
    doc.update(case.sections)
    return tomli_w.dumps(doc)
