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
fine_sector_deg       none (not graded)      total angle of the fine zone centred on each major
                                             axis (0 and 180 deg); the other teeth are meshed
                                             at size_coarse_tooth_mm (a graded ring)
size_coarse_tooth_mm  size_rim_mm            target edge at the teeth outside the fine zone
====================  =====================  =========================================

`swg verify` sets ``fine_sector_deg`` from the rigid gap model when the case does not
(verify.grading.graded_mesh_options); ``fine_sector_deg = 360`` meshes every tooth fine.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from enum import StrEnum

from common.errors import InputError
from common.schema import Section, setting

ENVELOPE_FRACTION = 30.0
"""Default pytetwild envelope = size_tooth_mm / ENVELOPE_FRACTION (it only has to keep the
features; the snap puts the boundary on the exact surface whatever its size)."""


class ExtentKind(StrEnum):
    """Which part of the ring is meshed (``[mesh] extent``)."""

    FULL = "full"
    HALF = "half"
    QUARTER = "quarter"
    SECTOR = "sector"


class WidthKind(StrEnum):
    """Axial width of the mesh (``[mesh] width``): a thin plane-strain SLICE or the FULL face."""

    SLICE = "slice"
    FULL = "full"


@dataclass(frozen=True, kw_only=True)
class MeshOptions(Section, section="mesh"):
    """Validated mesh options (the [mesh] section); ``None`` lengths mean "default relative
    to the module". Checked on construction; `from_table` reads a case file's table."""

    extent: ExtentKind = setting(ExtentKind, ExtentKind.QUARTER)
    sector_deg: float = setting(float, 30.0, low=0.0, low_open=True, high=360.0)
    width: WidthKind = setting(WidthKind, WidthKind.SLICE)
    slice_mm: float | None = setting(float, optional=True, low=0.0, low_open=True)
    size_tooth_mm: float | None = setting(float, optional=True, low=0.0, low_open=True)
    size_rim_mm: float | None = setting(float, optional=True, low=0.0, low_open=True)
    envelope_um: float | None = setting(float, optional=True, low=0.0, low_open=True, high=100.0)
    num_opt_iter: int = setting(int, 20, low=1, high=1000)
    min_scaled_jacobian: float = setting(float, 0.1, low=0.0, low_open=True, high=1.0)
    fine_sector_deg: float | None = setting(float, optional=True, low=0.0, low_open=True, high=360.0)
    size_coarse_tooth_mm: float | None = setting(float, optional=True, low=0.0, low_open=True)

    def resolved(self, module_mm: float, face_width_mm: float) -> "ResolvedOptions":
        """Concrete lengths for a design of module ``module_mm`` and face width (mm)."""
        m = float(module_mm)
        width = face_width_mm if self.width == WidthKind.FULL else (self.slice_mm or 0.5 * m)
        if width > face_width_mm:
            raise InputError("mesh.slice_mm", width, f"<= the face width {face_width_mm} mm")
        size_tooth = self.size_tooth_mm or 0.2 * m
        size_rim = self.size_rim_mm or 0.5 * m
        if size_rim < size_tooth:
            raise InputError("mesh.size_rim_mm", size_rim,
                             f">= size_tooth_mm = {size_tooth} mm")
        envelope_um = self.envelope_um or 1e3 * size_tooth / ENVELOPE_FRACTION
        size_coarse = self.size_coarse_tooth_mm or size_rim
        if size_coarse < size_tooth:
            raise InputError("mesh.size_coarse_tooth_mm", size_coarse, f">= size_tooth_mm = {size_tooth} mm")
        return ResolvedOptions(extent=self.extent, sector_deg=float(self.sector_deg),
                               width=self.width, width_mm=float(width),
                               size_tooth_mm=float(size_tooth), size_rim_mm=float(size_rim),
                               envelope_um=float(envelope_um), num_opt_iter=int(self.num_opt_iter),
                               min_scaled_jacobian=float(self.min_scaled_jacobian),
                               fine_sector_deg=None if self.fine_sector_deg is None else float(self.fine_sector_deg),
                               size_coarse_tooth_mm=float(size_coarse))


@dataclass(frozen=True, kw_only=True)
class ResolvedOptions:
    """Mesh options with every length fixed (mm); this is what shapes the mesh.

    `SHAPE_FIELDS` are those that shape the half-pitch piece (its cache key); the extent
    and the grading (`fine_sector_deg`, None: every tooth fine) are keyed separately and the
    width kind only names the width. The coarse teeth of a graded ring are copies of a second
    piece, `coarse_piece_options`.
    """

    extent: ExtentKind
    sector_deg: float
    width: WidthKind
    width_mm: float
    size_tooth_mm: float
    size_rim_mm: float
    envelope_um: float
    num_opt_iter: int
    min_scaled_jacobian: float
    fine_sector_deg: float | None = None
    size_coarse_tooth_mm: float | None = None

    SHAPE_FIELDS = ("width_mm", "size_tooth_mm", "size_rim_mm", "envelope_um", "num_opt_iter",
                    "min_scaled_jacobian")

    def piece_options(self) -> dict[str, float | int]:
        """The values of `SHAPE_FIELDS` by name (the options part of the piece cache key)."""
        return {name: getattr(self, name) for name in self.SHAPE_FIELDS}

    def coarse_piece_options(self) -> "ResolvedOptions":
        """The options of the piece of the coarse teeth: tooth size `size_coarse_tooth_mm`, the
        rim size (not below it) and the envelope of the fine piece (mm)."""
        coarse = self.size_coarse_tooth_mm or self.size_rim_mm
        return dataclasses.replace(self, size_tooth_mm=coarse, size_rim_mm=max(self.size_rim_mm, coarse))
