"""The mesh report: sizes, quality, accuracy against the exact geometry, timings."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from .assemble import Extent
from .options import WidthKind


@dataclass(kw_only=True)
class MeshReport:
    """What was meshed and how well.  Lengths mm, distances um, angles deg, times s.

    volume_error_rel = V_mesh / V_exact - 1, with V_mesh the integral of the
    curved (10-node) element Jacobians and V_exact = A_section * width * half
    pitches.  dof_estimate = 3 * nodes (displacement P2).  cached: the whole
    mesh came from the cache (load_s); piece_cached: only the half-pitch piece.  Quality numbers are
    those of the straight corner tetrahedra; p2_jacobian_ratio_min is the
    smallest det J / 6V of the curved elements (1 = straight).  ``extent`` and ``width``:
    the meshed half pitches (with their [mesh] extent kind) and the width kind.

    In :meth:`to_dict`, ``extent`` is the extent kind's string, ``extent_range`` the
    extent's fields (`Extent.to_dict`), ``width`` the width kind's string and
    ``plane_strain`` the property of that name.

    A graded ring (``fine_sector_deg`` not None) has `coarse_half_pitches` copies of a coarse
    piece (`coarse_piece_elements`, teeth at `size_coarse_tooth_mm`) outside the fine sectors
    of ``fine_sector_deg`` (total angle) around the major axes; the quality and accuracy
    figures cover both, the elements across the tooth are the fine piece's.
    """

    case: str
    extent: Extent
    width: WidthKind
    theta_range_deg: tuple[float, float]
    width_mm: float
    size_tooth_mm: float
    size_rim_mm: float
    envelope_um: float
    half_pitches: int
    elements: int
    nodes: int
    dof_estimate: int
    piece_elements: int
    tooth_elements_across: float
    rim_elements_through: float
    scaled_jacobian_min: float
    scaled_jacobian_mean: float
    dihedral_min_deg: float
    dihedral_max_deg: float
    p2_jacobian_ratio_min: float
    surface_distance_max_um: float
    surface_distance_um: dict[str, float]
    volume_mm3: float
    volume_exact_mm3: float
    volume_error_rel: float
    tetwild_s: float
    meshing_s: float
    cache_key: str
    cached: bool = False
    piece_cached: bool = False
    load_s: float = 0.0
    tags: dict[str, int] = field(default_factory=dict)
    fine_sector_deg: float | None = None
    size_coarse_tooth_mm: float | None = None
    coarse_half_pitches: int = 0
    coarse_piece_elements: int = 0

    @property
    def plane_strain(self) -> bool:
        """Whether the mesh is a thin slice standing for plane strain."""
        return self.width == WidthKind.SLICE

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dictionary of every field (class docstring)."""
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return d | {"extent": str(self.extent.kind), "extent_range": self.extent.to_dict(),
                    "width": str(self.width), "plane_strain": self.plane_strain,
                    "theta_range_deg": list(self.theta_range_deg),
                    "surface_distance_um": dict(self.surface_distance_um), "tags": dict(self.tags)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "MeshReport":
        """Inverse of :meth:`to_dict`."""
        fields = {k: v for k, v in d.items() if k not in ("extent", "extent_range", "plane_strain")}
        return cls(**fields | {"extent": Extent.from_dict(d["extent_range"]), "width": WidthKind(d["width"]),
                               "theta_range_deg": tuple(d["theta_range_deg"])})

    def format_text(self) -> str:
        """Human-readable multi-line summary for the terminal."""
        t0, t1 = self.theta_range_deg
        timing = (f"loaded from cache in {self.load_s:.2f} s (meshed in {self.meshing_s:.1f} s)"
                  if self.cached else f"{self.meshing_s:.1f} s (" + (
                      "half-pitch piece from cache" if self.piece_cached
                      else f"pytetwild {self.tetwild_s:.1f} s") + ")")
        worst = max(self.surface_distance_um, key=self.surface_distance_um.get)
        lines = [
            f"mesh of {self.case}: {self.extent.kind}, theta {t0:.3f}..{t1:.3f} deg, "
            f"width {self.width_mm:g} mm, {self.half_pitches} half pitches",
            f"  sizes: tooth {self.size_tooth_mm:g} mm, rim {self.size_rim_mm:g} mm, "
            f"envelope {self.envelope_um:g} um" + (
                "" if self.fine_sector_deg is None else
                f"; graded: {self.fine_sector_deg:g} deg fine around each major axis, "
                f"{self.coarse_half_pitches} half pitches with teeth at {self.size_coarse_tooth_mm:g} mm "
                f"({self.coarse_piece_elements} elements per piece)"),
            f"  elements {self.elements} (P2 tetra10), nodes {self.nodes}, "
            f"DOF estimate {self.dof_estimate}; half-pitch piece {self.piece_elements} elements",
            f"  elements across the tooth >= {self.tooth_elements_across:.1f}, "
            f"through the rim {self.rim_elements_through:.1f} (length / mean edge)",
            f"  scaled Jacobian min {self.scaled_jacobian_min:.3f} mean "
            f"{self.scaled_jacobian_mean:.3f}; dihedral {self.dihedral_min_deg:.1f}.."
            f"{self.dihedral_max_deg:.1f} deg; P2 det J/6V min {self.p2_jacobian_ratio_min:.3f}",
            f"  boundary nodes off the exact surface: max {self.surface_distance_max_um:.2e} um "
            f"({worst})",
            f"  volume {self.volume_mm3:.6f} mm^3, exact {self.volume_exact_mm3:.6f} mm^3, "
            f"error {100.0 * self.volume_error_rel:+.2e} %",
            "  face tags: " + ", ".join(f"{k} {v}" for k, v in self.tags.items()),
            f"  time: {timing}; cache key {self.cache_key[:16]}",
        ]
        return "\n".join(lines)
