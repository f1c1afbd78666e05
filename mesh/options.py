"""Mesh options: the ``[mesh]`` table of a case file, validated, with defaults.

All lengths in mm unless the key says otherwise.  Defaults scale with the
module m so that a design of any size gets a comparable mesh:

====================  =====================  =========================================
key                   default                meaning
====================  =====================  =========================================
extent                "quarter"              "full", "half" (0..pi), "quarter" (0..pi/2),
                                             "sector" (centred on the major axis +x)
sector_deg            30                     total angle of a "sector" extent, degrees,
                                             rounded to whole half pitches on each side
width                 "slice"                "slice" (thin plane-strain slice) or "full"
slice_mm              0.5 m                  axial thickness of a "slice"
size_tooth_mm         0.2 m                  target edge length at tip, flank, fillet, root
size_rim_mm           0.5 m                  target edge length at the bore
envelope_um           size_tooth / 30        pytetwild surface envelope (absolute, um; 2 um for m 0.3)
num_opt_iter          20                     pytetwild optimisation passes
min_scaled_jacobian   0.1                    smallest accepted scaled Jacobian after snapping
====================  =====================  =========================================
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping

from gear.errors import InputError

EXTENTS = ("full", "half", "quarter", "sector")
ENVELOPE_FRACTION = 30.0
"""Default pytetwild envelope = size_tooth_mm / ENVELOPE_FRACTION (it only has to keep the
features; the snap puts the boundary on the exact surface whatever its size)."""
WIDTHS = ("slice", "full")


@dataclass(frozen=True)
class MeshOptions:
    """Validated mesh options; ``None`` lengths mean "default relative to the module"."""

    extent: str = "quarter"
    sector_deg: float = 30.0
    width: str = "slice"
    slice_mm: float | None = None
    size_tooth_mm: float | None = None
    size_rim_mm: float | None = None
    envelope_um: float | None = None
    num_opt_iter: int = 20
    min_scaled_jacobian: float = 0.1

    def __post_init__(self) -> None:
        _choice("extent", self.extent, EXTENTS)
        _choice("width", self.width, WIDTHS)
        _positive("sector_deg", self.sector_deg, upper=360.0)
        for key in ("slice_mm", "size_tooth_mm", "size_rim_mm"):
            if getattr(self, key) is not None:
                _positive(key, getattr(self, key))
        if self.envelope_um is not None:
            _positive("envelope_um", self.envelope_um, upper=100.0)
        if isinstance(self.num_opt_iter, bool) or not isinstance(self.num_opt_iter, int) \
                or not 1 <= self.num_opt_iter <= 1000:
            raise InputError("mesh.num_opt_iter", self.num_opt_iter, "an integer in [1, 1000]")
        _positive("min_scaled_jacobian", self.min_scaled_jacobian, upper=1.0)

    @classmethod
    def from_table(cls, table: Mapping[str, Any] | None) -> "MeshOptions":
        """Options from a case file's ``[mesh]`` table; unknown keys raise InputError."""
        table = dict(table or {})
        known = {f.name for f in dataclasses.fields(cls)}
        for key in table:
            if key not in known:
                raise InputError(f"mesh.{key}", table[key],
                                 f"a known [mesh] key: {', '.join(sorted(known))}")
        return cls(**table)

    def resolved(self, module_mm: float, face_width_mm: float) -> "ResolvedOptions":
        """Concrete lengths for a design of module ``module_mm`` and face width (mm)."""
        m = float(module_mm)
        width = face_width_mm if self.width == "full" else (self.slice_mm or 0.5 * m)
        if width > face_width_mm:
            raise InputError("mesh.slice_mm", width, f"<= the face width {face_width_mm} mm")
        size_tooth = self.size_tooth_mm or 0.2 * m
        size_rim = self.size_rim_mm or 0.5 * m
        if size_rim < size_tooth:
            raise InputError("mesh.size_rim_mm", size_rim,
                             f">= size_tooth_mm = {size_tooth} mm")
        envelope_um = self.envelope_um or 1e3 * size_tooth / ENVELOPE_FRACTION
        return ResolvedOptions(self.extent, float(self.sector_deg), float(width),
                               float(size_tooth), float(size_rim), float(envelope_um),
                               int(self.num_opt_iter), float(self.min_scaled_jacobian))


@dataclass(frozen=True)
class ResolvedOptions:
    """Mesh options with every length fixed (mm); this is what shapes the mesh."""

    extent: str
    sector_deg: float
    width_mm: float
    size_tooth_mm: float
    size_rim_mm: float
    envelope_um: float
    num_opt_iter: int
    min_scaled_jacobian: float


def _choice(key: str, value: Any, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise InputError(f"mesh.{key}", value, f"one of {', '.join(allowed)}")


def _positive(key: str, value: Any, upper: float | None = None) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0
    if ok and upper is not None:
        ok = value <= upper
    if not ok:
        rng = f"a number in (0, {upper}]" if upper is not None else "a number > 0"
        raise InputError(f"mesh.{key}", value, rng)
