"""``build_flexspline_mesh``: flexspline section + mesh options -> quadratic tetrahedral rim mesh + report.

Steps (logged on the ``swg.mesh`` logger; 2 and 3 cached):

1. exact half-pitch outline from gear/'s flexspline section;
2. half-pitch piece: pytetwild, snapped onto the exact surfaces, 10-node,
   cached as ``piece-<key>.npz`` (independent of the extent);
3. extent assembled from mirrored / rotated copies, measured, cached as
   ``mesh-<key>.npz`` together with its report.

Before anything is meshed, :func:`plan_mesh` estimates the size of the mesh from the options
and the outline (`MeshEstimate`) and refuses one above `MAX_ELEMENTS` elements or
`MAX_PIECE_ELEMENTS` pytetwild tetrahedra in the half-pitch piece.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from common.errors import InputError
from common.progress import Progress
from fe.mesh import TetMesh
from gear.profile import FlexsplineSection

from . import cache
from .assemble import Extent, assemble, graded_zones, interface_angles_rad
from .metrics import surface_distances_mm, tooth_and_rim_counts
from .options import MeshOptions, ResolvedOptions
from .outline import HalfPitchOutline, build_outline
from .piece import Piece, build_piece
from .quality import dihedral_angles_deg, p2_jacobian_ratio, p2_volume, scaled_jacobian
from .report import MeshReport

DEFAULT_CACHE_DIR = Path("results") / ".cache"

TETS_PER_SIZE_CUBE = 9.7
"""Tetrahedra per h^3 of volume (h the local target edge): 9.4-10.0 on the seed's half-pitch
pieces at 0.06 / 0.15 mm, 0.04 / 0.1 mm and the full 5 mm face width (mesh/README.md)."""
SLAB_SIZE_FRACTION = 0.7
"""pytetwild's elements in a slice stay below about this fraction of its thickness whatever the
target size (a coarse piece of 0.15-0.2 mm in a 0.15 mm slice has 3.6-5 times the elements of
the target): the estimate uses min(h, fraction * width)."""
NODES_PER_ELEMENT = 1.65
"""P2 nodes per element of an assembled extent (201 344 / 122 230 on the seed quarter ring)."""
BYTES_PER_ELEMENT = 2.0e3
"""Peak memory of meshing per assembled element (255 MB for the seed quarter ring, 128k elements)."""
TETWILD_S = (0.5, 1.2e-3)
"""pytetwild time of the piece: a + b * tetrahedra (2.4 s for 1.5k, 5.8 s for 4.6k, 61 s for 47k)."""
ASSEMBLY_S_PER_ELEMENT = 1.7e-5
"""Assembly and measurement time per element (2.0 s for 122k, 6.5 s for 390k elements)."""
MAX_ELEMENTS = 5_000_000
"""Largest estimated mesh meshed (about 10 GB while meshing, 25 M DOF)."""
MAX_PIECE_ELEMENTS = 250_000
"""Largest estimated half-pitch piece given to pytetwild (about 5 min)."""


@dataclass(frozen=True)
class MeshEstimate:
    """The size of a mesh estimated before meshing (:func:`estimate_mesh`)."""

    piece_elements: int
    elements: int
    dofs: int
    memory_gb: float
    time_s: float

    def plus(self, other: "MeshEstimate") -> "MeshEstimate":
        """The estimate of two meshes together (of the larger piece)."""
        return MeshEstimate(piece_elements=max(self.piece_elements, other.piece_elements),
                            elements=self.elements + other.elements, dofs=self.dofs + other.dofs,
                            memory_gb=self.memory_gb + other.memory_gb, time_s=self.time_s + other.time_s)

    def describe(self) -> str:
        """One line: elements, piece, DOF, memory and time."""
        duration = f"{self.time_s:.2g} s" if self.time_s < 120.0 else f"{self.time_s / 60.0:.0f} min"
        return (f"about {self.elements:,} P2 elements ({self.piece_elements:,} per half-pitch piece in "
                f"pytetwild), {self.dofs:,} DOF, {self.memory_gb:.2g} GB and {duration} to mesh")


def estimate_mesh(outline: HalfPitchOutline, options: ResolvedOptions, half_pitches: int) -> MeshEstimate:
    """Estimate the mesh of `half_pitches` copies of the piece from the sizing field.

    Tetrahedra = `TETS_PER_SIZE_CUBE` * width * integral of dA / h^3 over the half-pitch
    section, with h = size_tooth above the root circle (tooth area = outline area minus the
    rim's annular sector) and the radial ramp of `mesh.tetwild.sizing_grid` in the rim, both
    capped at `SLAB_SIZE_FRACTION` * width.
    """
    cap = SLAB_SIZE_FRACTION * options.width_mm
    ht, hr = min(options.size_tooth_mm, cap), min(options.size_rim_mm, cap)
    r = np.linspace(outline.r_bore_mm, outline.r_root_mm, 65)
    h = hr + (ht - hr) * (r - outline.r_bore_mm) / (outline.r_root_mm - outline.r_bore_mm)
    rim_area = 0.5 * outline.half_pitch_rad * (outline.r_root_mm**2 - outline.r_bore_mm**2)
    ring = outline.half_pitch_rad * r / h**3                       # dA / h^3 per unit radius
    per_volume = (max(outline.area_mm2() - rim_area, 0.0) / ht**3
                  + float(np.sum(0.5 * (ring[1:] + ring[:-1]) * np.diff(r))))
    piece = max(1, round(TETS_PER_SIZE_CUBE * options.width_mm * per_volume))
    elements = piece * half_pitches
    return MeshEstimate(piece_elements=piece, elements=elements,
                        dofs=3 * round(NODES_PER_ELEMENT * elements),
                        memory_gb=BYTES_PER_ELEMENT * elements / 1e9,
                        time_s=TETWILD_S[0] + TETWILD_S[1] * piece + ASSEMBLY_S_PER_ELEMENT * elements)


def _check_size(estimate: MeshEstimate, options: ResolvedOptions) -> None:
    """InputError with the estimate if the mesh is above `MAX_ELEMENTS` or its piece above
    `MAX_PIECE_ELEMENTS`."""
    if estimate.elements <= MAX_ELEMENTS and estimate.piece_elements <= MAX_PIECE_ELEMENTS:
        return
    asked = (f"size_tooth_mm {options.size_tooth_mm:g}, size_rim_mm {options.size_rim_mm:g}, "
             f"extent {options.extent}, width {options.width_mm:g} mm")
    raise InputError("mesh", asked, f"too large to mesh: {estimate.describe()}; the limits are "
                                    f"{MAX_ELEMENTS:,} elements and {MAX_PIECE_ELEMENTS:,} per piece "
                                    "(use larger sizes, a smaller extent or the slice width)")


@dataclass(frozen=True)
class MeshPlan:
    """Everything that shapes a mesh, resolved, with its two cache keys."""

    name: str
    outline: HalfPitchOutline
    options: ResolvedOptions
    extent: Extent
    piece_key: str
    mesh_key: str
    estimate: MeshEstimate
    zones: np.ndarray
    coarse_piece_key: str | None = None

    @property
    def graded(self) -> bool:
        """Whether some half pitches are copies of the coarse piece."""
        return bool(np.any(self.zones))

    def piece_options(self, zone: int) -> ResolvedOptions:
        """The options of the piece of zone 0 (fine) or 1 (coarse)."""
        return self.options.coarse_piece_options() if zone else self.options


def plan_mesh(section: FlexsplineSection, options: MeshOptions, *,
              name: str = "flexspline") -> MeshPlan:
    """Resolve geometry, options, extent and cache keys of a mesh (no meshing).

    Parameters
    ----------
    section : gear.profile.FlexsplineSection
        The exact flexspline section (``gear.profile.flexspline_section(design)``).
    options : MeshOptions
        The [mesh] options.
    name : str
        Name of the mesh in its report (the case name).

    Raises
    ------
    InputError
        For options that do not fit the geometry, impossible geometry, or a mesh estimated
        too large (`MAX_ELEMENTS`, `MAX_PIECE_ELEMENTS`; the message gives the estimate).
    """
    outline = build_outline(section)
    ropts = options.resolved(section.module_mm, section.face_width_mm)
    rim = outline.r_root_mm - outline.r_bore_mm
    if ropts.size_rim_mm > 0.5 * rim:
        raise InputError("mesh.size_rim_mm", ropts.size_rim_mm,
                         f"<= half the rim thickness, {0.5 * rim:g} mm (>= 2 elements through the rim)")
    extent = Extent.from_options(ropts.extent, ropts.sector_deg, int(section.teeth))
    zones = graded_zones(extent, ropts.fine_sector_deg)
    coarse = int(np.count_nonzero(zones))
    estimate = estimate_mesh(outline, ropts, extent.j1 - extent.j0 - coarse)
    if coarse:
        estimate = estimate.plus(estimate_mesh(outline, ropts.coarse_piece_options(), coarse))
    _check_size(estimate, ropts)
    geometry = cache.geometry_fingerprint(outline, int(section.teeth))
    keys = [cache.cache_key({"geometry": geometry, "options": o.piece_options()})
            for o in (ropts, ropts.coarse_piece_options())]
    mesh_key = cache.cache_key({"piece": keys[0], "j0": extent.j0, "j1": extent.j1, "closed": extent.closed}
                               | ({"coarse_piece": keys[1], "zones": zones.tolist()} if coarse else {}))
    return MeshPlan(name, outline, ropts, extent, keys[0], mesh_key, estimate, zones,
                    keys[1] if coarse else None)


def build_flexspline_mesh(section: FlexsplineSection, options: MeshOptions, *,
                          name: str = "flexspline",
                          cache_dir: str | os.PathLike | None = DEFAULT_CACHE_DIR
                          ) -> tuple[TetMesh, MeshReport]:
    """Mesh the flexspline rim of a section with the given options.

    Parameters
    ----------
    section, options, name
        As in :func:`plan_mesh`.
    cache_dir : path or None
        Directory of the .npz cache (None disables it).

    Returns
    -------
    (fe.TetMesh, MeshReport)

    Raises
    ------
    InputError
        For bad options or impossible geometry.
    MeshQualityError
        If no valid mesh results.
    """
    t_start = time.perf_counter()
    plan = plan_mesh(section, options, name=name)
    log = Progress("mesh")
    root = None if cache_dir is None else Path(cache_dir)
    mesh_path = None if root is None else root / f"mesh-{plan.mesh_key[:32]}.npz"
    if root is not None:
        cache.prepare_cache_dir(root)
        hit = cache.load_arrays(mesh_path, required=("points", "cells", "report"))
        report = None if hit is None else _cached_report(hit, plan)
        if report is not None:
            report.cached = True
            report.load_s = time.perf_counter() - t_start
            log.say(f"mesh loaded from cache ({report.elements} elements)")
            return cache.mesh_from_arrays(hit), report

    log.say(f"estimated mesh: {plan.estimate.describe()}")
    built = [_piece(plan, zone, root, log) for zone in range(1 + plan.graded)]
    pieces = [piece for piece, _ in built]
    with log.step(f"assembling {plan.extent.j1 - plan.extent.j0} half pitches"
                  + (f" ({int(plan.zones.sum())} coarse)" if plan.graded else "")):
        mesh = assemble(pieces, plan.extent, plan.zones)
    with log.step("measuring quality and accuracy"):
        report = _measure(plan, mesh, pieces)
    report.piece_cached = all(cached for _, cached in built)
    report.meshing_s = time.perf_counter() - t_start
    if mesh_path is not None:
        arrays = cache.mesh_to_arrays(mesh)
        arrays["report"] = np.array(json.dumps(report.to_dict()))
        cache.save_arrays(mesh_path, arrays)
    return mesh, report


def _cached_report(arrays: dict[str, np.ndarray], plan: MeshPlan) -> MeshReport | None:
    """The report stored with a cached mesh (removed from ``arrays``), None if unreadable.

    The name, extent and width kind are the plan's (the cache key does not hold the names,
    and reports cached before the kinds were recorded lack them).
    """
    try:
        stored = json.loads(str(arrays.pop("report")))
        return MeshReport.from_dict(stored | {"case": plan.name, "extent_range": plan.extent.to_dict(),
                                              "width": str(plan.options.width)})
    except (KeyError, TypeError, ValueError):
        return None


def _piece(plan: MeshPlan, zone: int, root: Path | None, log: Progress) -> tuple[Piece, bool]:
    """The half-pitch piece of zone 0 (fine) or 1 (coarse) and whether it came from the cache
    (else it is cached now)."""
    key = plan.coarse_piece_key if zone else plan.piece_key
    which = ("coarse " if zone else "") + "half-pitch piece"
    path = None if root is None else root / f"piece-{key[:32]}.npz"
    if path is not None:
        hit = cache.load_arrays(path, required=[f.name for f in dataclasses.fields(Piece)])
        if hit is not None:
            log.say(f"{which} loaded from cache")
            return Piece.from_arrays(hit), True
    ropts = plan.piece_options(zone)
    with log.step(f"tetrahedralising the {which} with pytetwild "
                  f"(tooth {ropts.size_tooth_mm:g} mm, rim {ropts.size_rim_mm:g} mm)"):
        piece = build_piece(plan.outline, ropts)
    if path is not None:
        cache.save_arrays(path, piece.arrays())
    return piece, False


def _measure(plan: MeshPlan, mesh: TetMesh, pieces: list[Piece]) -> MeshReport:
    """Quality, accuracy and size figures of an assembled mesh (its fine piece first)."""
    outline, ropts, extent = plan.outline, plan.options, plan.extent
    piece = pieces[0]
    sj = scaled_jacobian(mesh.points, mesh.cells)
    dihedral = dihedral_angles_deg(mesh.points, mesh.cells)
    theta = extent.theta_range_rad
    dist = surface_distances_mm(mesh, outline, ropts.width_mm, theta, interface_angles_rad(extent, plan.zones))
    volume = p2_volume(mesh.points, mesh.cells)
    exact = outline.area_mm2() * ropts.width_mm * (extent.j1 - extent.j0)
    across, through = tooth_and_rim_counts(piece.points, piece.cells, outline, ropts.width_mm)
    return MeshReport(
        case=plan.name, extent=extent, width=ropts.width,
        theta_range_deg=(float(np.degrees(theta[0])), float(np.degrees(theta[1]))),
        width_mm=ropts.width_mm, size_tooth_mm=ropts.size_tooth_mm,
        size_rim_mm=ropts.size_rim_mm, envelope_um=ropts.envelope_um,
        half_pitches=extent.j1 - extent.j0, elements=mesh.n_cells, nodes=mesh.n_nodes,
        dof_estimate=mesh.n_dofs, piece_elements=len(piece.cells),
        tooth_elements_across=across, rim_elements_through=through,
        scaled_jacobian_min=float(sj.min()), scaled_jacobian_mean=float(sj.mean()),
        dihedral_min_deg=float(dihedral.min()), dihedral_max_deg=float(dihedral.max()),
        p2_jacobian_ratio_min=float(p2_jacobian_ratio(mesh.points, mesh.cells).min()),
        surface_distance_max_um=1e3 * max(dist.values()),
        surface_distance_um={k: 1e3 * v for k, v in dist.items()},
        volume_mm3=volume, volume_exact_mm3=exact, volume_error_rel=volume / exact - 1.0,
        tetwild_s=sum(p.tetwild_s for p in pieces), meshing_s=0.0, cache_key=plan.mesh_key,
        tags={k: len(v) for k, v in mesh.face_tags.items()},
        fine_sector_deg=ropts.fine_sector_deg if plan.graded else None,
        size_coarse_tooth_mm=ropts.size_coarse_tooth_mm if plan.graded else None,
        coarse_half_pitches=int(plan.zones.sum()),
        coarse_piece_elements=len(pieces[1].cells) if plan.graded else 0)
