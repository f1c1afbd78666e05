"""One verification run: mesh, FE contact solves, stresses, checks, tooth comparison.

All contact solves share one factorization (the constraints do not depend on the angle,
unless the bore displacement is prescribed): the wave generator alone, whose stresses give
the share of the maximum von Mises stress caused by the tooth interference, then the full
model (wave generator and circular spline) at each wave-generator angle, each from the
previous state. With a fatigue limit, the angle series gives the Goodman check
(verify.fatigue). Timings in seconds.
"""
from __future__ import annotations

import dataclasses
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import fe
from fe.contact import ContactOptions, ContactResult, FEContactError, solve_contact
from gear.case import CaseFile
from gear.errors import InputError
from gear.checks import Finding, design_findings, require_feasible
from gear.gap import GapResult, MeshingPair, gap_analysis
from mesh import MeshOptions, MeshReport, build_flexspline_mesh

from .fatigue import FatigueResult, fatigue_check
from .model import FEModel, build_model
from .settings import VerifySettings, read_settings
from .stress_checks import StressSummary, summarize_stress
from .teeth import ToothRow, compare_teeth


@dataclass
class AngleState:
    """The solution at one wave-generator angle (rad, flexspline frame).

    torque_nmm: torques about the axis on the whole flexspline, full face width (N mm), by
    the wave generator, by the circular spline, and the holding torque of the rotation
    constraint (minus their sum; 0 by symmetry on the quarter ring).
    """

    wg_angle_rad: float
    contact: ContactResult
    stress: fe.StressResult
    summary: StressSummary
    summary_without_circular_spline: StressSummary
    teeth: list[ToothRow]
    torque_nmm: dict[str, float]


@dataclass
class Verification:
    """Everything a report needs (units: mm, N, MPa, s)."""

    case: CaseFile
    settings: VerifySettings
    pair: MeshingPair
    findings: list[Finding]
    gap: GapResult
    mesh: fe.TetMesh
    mesh_report: MeshReport
    extent: str
    angles: list[AngleState]
    fatigue: FatigueResult | None
    width_scale: float
    solver: str
    timings_s: dict[str, float] = field(default_factory=dict)

    @property
    def critical(self) -> AngleState:
        """The angle with the largest nodal von Mises stress."""
        return max(self.angles, key=lambda a: a.summary.max_nodal_mpa)

    @property
    def summary(self) -> StressSummary:
        return self.critical.summary

    @property
    def summary_without_circular_spline(self) -> StressSummary:
        """The wave generator alone at the critical angle."""
        return self.critical.summary_without_circular_spline

    @property
    def interference_share(self) -> float:
        """Share of the maximum nodal von Mises stress caused by the tooth contact (at the
        critical angle)."""
        with_cs = self.summary.max_nodal_mpa
        return 0.0 if with_cs <= 0.0 else 1.0 - self.summary_without_circular_spline.max_nodal_mpa / with_cs

    @property
    def fatigue_passed(self) -> bool:
        return self.fatigue is None or self.fatigue.margin >= self.settings.min_fatigue_margin

    @property
    def passed(self) -> bool:
        return self.summary.yield_margin >= self.settings.min_yield_margin and self.fatigue_passed


def _say(progress: bool, text: str) -> None:
    if progress:
        print(f"[verify] {text}", file=sys.stderr, flush=True)


def wave_generator_angles_rad(teeth_flexspline: int, count: int) -> np.ndarray:
    """`count` wave-generator angles spread over one flexspline pitch: i 2 pi / (Z_f count)."""
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or not 1 <= count <= 64:
        raise InputError("wg_angles", count, "an integer in [1, 64]")
    return 2.0 * np.pi * np.arange(count) / (teeth_flexspline * count)


def verification_mesh_options(case: CaseFile, wg_angles: int, mesh_options: MeshOptions | dict | None
                              ) -> MeshOptions | dict:
    """The case's [mesh] table (or `mesh_options`); a half ring when several angles are asked."""
    options = dict(case.sections.get("mesh", {})) if mesh_options is None else mesh_options
    if wg_angles > 1:
        options = (dataclasses.replace(options, extent="half") if isinstance(options, MeshOptions)
                   else dict(options) | {"extent": "half"})
    return options


def run_verification(case: CaseFile, mesh_options: MeshOptions | dict | None = None,
                     cache_dir: Path | None = None, progress: bool = True, wg_angles: int = 1) -> Verification:
    """Verify one design candidate at `wg_angles` wave-generator angles over one flexspline
    pitch (1: angle 0 on the case's extent, quarter by default; more: a half ring)."""
    timings: dict[str, float] = {}
    t_all = time.perf_counter()
    settings = read_settings(case)
    pair = MeshingPair.from_design(case.design)
    findings = design_findings(case.design, pair)
    require_feasible(findings)
    angles = wave_generator_angles_rad(case.design.teeth_flexspline, wg_angles)
    gap = gap_analysis(case.design, case.gap.positions, pair)

    t = time.perf_counter()
    mesh, mesh_report = build_flexspline_mesh(case, verification_mesh_options(case, wg_angles, mesh_options),
                                              cache_dir=cache_dir, progress=progress)
    timings["mesh_s"] = time.perf_counter() - t
    _say(progress, f"mesh: {mesh.n_cells:,} P2 elements, {mesh.n_dofs:,} DOF")

    findings += mesh_findings(pair, mesh_report)
    plane_strain = mesh_report.width_mm < case.design.face_width_mm * (1.0 - 1e-9)
    model = build_model(pair, mesh, settings, angles[0], plane_strain)
    t = time.perf_counter()
    stiffness = fe.assemble_stiffness(mesh, model.material)
    timings["assembly_s"] = time.perf_counter() - t
    system = _factorize(model, stiffness, settings, timings, progress)
    options = ContactOptions(tol_gap_mm=settings.contact_tolerance_mm, progress=progress,
                             constraint=settings.contact_constraint)
    load = np.zeros(mesh.n_dofs)

    # At each angle, stage 1 is the wave generator alone: the unloaded rim overlaps the
    # circular-spline teeth by up to 0.13 mm, so the full problem starts from this state, and
    # it is the reference without the circular spline for the interference share. Stage 2
    # adds the circular spline. The rim is squeezed between the rigid cam and the rigid
    # circular spline: the contact forces are far larger than what bends the ring, so every
    # step includes the curvature stiffness of the loaded nodes, and all near rows get columns
    # at once. (Starting stage 2 from the previous angle's squeezed state diverged in a trial.)
    squeeze = dataclasses.replace(options, curvature="always", probe_spacing=0.0)
    limit = settings.material.yield_strength_mpa
    width_scale = case.design.face_width_mm / mesh_report.width_mm
    states: list[AngleState] = []
    alone = None
    for key in ("wave_generator_solve_s", "contact_s", "stress_s"):
        timings[key] = 0.0
    for i, psi in enumerate(angles):
        if i:
            model = build_model(pair, mesh, settings, psi, plane_strain)
            if settings.wave_generator == "prescribed":
                system = _factorize(model, stiffness, settings, timings, progress)
        label = f"at {np.degrees(psi):.3f} deg ({i + 1}/{angles.size})"
        t = time.perf_counter()
        _say(progress, f"stage 1: wave generator alone {label}")
        alone = _wave_generator_alone(model, system, load, options, alone)
        u_alone = alone.u if alone is not None else system.solve(load)
        summary_alone = summarize_stress(mesh, fe.compute_stress(mesh, model.material, u_alone), limit, pair,
                                         psi, model.extent)
        timings["wave_generator_solve_s"] += time.perf_counter() - t
        t = time.perf_counter()
        _say(progress, f"stage 2: wave generator and circular spline {label}")
        contact = _squeeze(mesh, system, load, model, squeeze, alone, findings, psi)
        timings["contact_s"] += time.perf_counter() - t
        t = time.perf_counter()
        stress = fe.compute_stress(mesh, model.material, contact.u)
        timings["stress_s"] += time.perf_counter() - t
        teeth = compare_teeth(pair, mesh, contact.surfaces["circular_spline"], width_scale, psi, model.extent)
        states.append(AngleState(float(psi), contact, stress, summarize_stress(mesh, stress, limit, pair, psi,
                                                                               model.extent),
                                 summary_alone, teeth, _torques(contact, model.extent, width_scale)))

    fatigue = None
    if settings.material.fatigue_limit_mpa is not None:
        t = time.perf_counter()
        fatigue = fatigue_check(mesh, [s.stress.nodal for s in states], case.design.teeth_flexspline,
                                model.extent, settings.material)
        timings["fatigue_s"] = time.perf_counter() - t
    timings["total_s"] = time.perf_counter() - t_all
    return Verification(case, settings, pair, findings, gap, mesh, mesh_report, model.extent, states,
                        fatigue, width_scale, system.solver, timings)


def mesh_findings(pair: MeshingPair, mesh_report: MeshReport) -> list[Finding]:
    """Warn when the circular-spline tip rounding is smaller than the flexspline surface
    mesh: the rigid tip then presses into the faces between nodes, which node-to-surface
    contact cannot see, so the peak stress depends on the mesh and the iteration may not
    converge (seen with 0.03 mm rounding on 0.06 mm faces; 0.09 mm rounding converged)."""
    rounding = pair.circular.tip_rounding
    if rounding is None or rounding.radius_mm >= mesh_report.size_tooth_mm:
        return []
    return [Finding("warning", "tip_rounding_unresolved",
                    f"circular-spline tip rounding radius {rounding.radius_mm:.4f} mm is smaller than the "
                    f"flexspline tooth mesh size {mesh_report.size_tooth_mm:.4f} mm: the contact at the "
                    "circular-spline tip is not resolved, so the local peak stress there is mesh-dependent "
                    "(raise circular_spline.tip_rounding_coef or refine mesh.size_tooth_mm)")]


def _factorize(model: FEModel, stiffness, settings: VerifySettings, timings: dict[str, float],
               progress: bool) -> fe.LinearSystem:
    t = time.perf_counter()
    _say(progress, f"factorizing {model.mesh.n_dofs:,} DOF ({settings.solver}) ...")
    system = fe.LinearSystem(stiffness, model.constraints, solver=settings.solver, progress=False)
    timings["factorization_s"] = timings.get("factorization_s", 0.0) + time.perf_counter() - t
    _say(progress, f"factorized with {system.solver} in {time.perf_counter() - t:.1f} s")
    return system


def _squeeze(mesh: fe.TetMesh, system: fe.LinearSystem, load: np.ndarray, model: FEModel,
             options: ContactOptions, alone: ContactResult | None, findings: list[Finding],
             wg_angle_rad: float) -> ContactResult:
    """Stage 2; a failure names the angle and, when the report warns of it, the likely cause."""
    try:
        return solve_contact(mesh, system, load, model.pairs(True), options, initial=alone)
    except FEContactError as err:
        hint = next((f.message for f in findings if f.check == "tip_rounding_unresolved"), None)
        where = f"at wave-generator angle {np.degrees(wg_angle_rad):.3f} deg"
        raise FEContactError(f"{err} {where}" + (f"; likely cause: {hint}" if hint else "")) from err


def _torques(contact: ContactResult, extent: str, width_scale: float) -> dict[str, float]:
    """Axial torques on the whole flexspline (N mm, full face width); see AngleState."""
    copies = {"quarter": 0.0, "half": 2.0}[extent]       # mirrored quarters cancel
    out = {f"{name}_nmm": copies * width_scale * float(s.moment[2]) for name, s in contact.surfaces.items()}
    out["holding_nmm"] = -sum(out.values())
    return out


def _wave_generator_alone(model: FEModel, system: fe.LinearSystem, load: np.ndarray,
                          options: ContactOptions, initial: ContactResult | None) -> ContactResult | None:
    """Cam contact without the circular spline (None when the bore is prescribed)."""
    pairs = model.pairs(False)
    return solve_contact(model.mesh, system, load, pairs, options, initial=initial) if pairs else None


SYMMETRY_TEXT = {
    "quarter": "quarter ring, zero normal displacement on both cut planes (exact at wave-generator "
               "angle 0, zero output torque)",
    "half": "half ring, cyclic symmetry u(theta + pi) = R(pi) u(theta); rigid rotation removed by zero "
            "mean rotation of a ring of bore nodes (the flexspline held in the kinematic position; "
            "its holding torque is reported per angle)",
}


def _angle_dict(a: AngleState, width_scale: float) -> dict[str, Any]:
    in_contact = [r.tooth for r in a.teeth if r.in_contact_fe]
    negative = [r.tooth for r in a.teeth if r.rigid_clearance_mm is not None and r.rigid_clearance_mm < 0]
    s = a.summary
    return {
        "wave_generator_angle_deg": float(np.degrees(a.wg_angle_rad)),
        "max_von_mises_mpa": s.max_nodal_mpa, "max_von_mises_element_mpa": s.max_element_mpa,
        "max_von_mises_location": s.location, "max_von_mises_tooth": s.tooth,
        "yield_margin": s.yield_margin,
        "teeth_in_contact_fe": in_contact, "teeth_negative_rigid": negative,
        "torque_on_flexspline_nmm": a.torque_nmm,
        "per_tooth": [r.to_dict() for r in a.teeth],
        "contact": {
            "iterations": a.contact.iterations,
            "candidates": a.contact.n_candidates,
            "compliance_solves": a.contact.n_compliance_solves,
            "curvature_solves": a.contact.n_curvature_solves,
            "residuals": {k: float(x) for k, x in a.contact.residuals.as_dict().items()},
            "total_force_n": [float(x) * width_scale for x in a.contact.total_force],
        },
    }


def report_dict(v: Verification) -> dict[str, Any]:
    """The report.json contents (units in the key names). The top-level stress values are
    the maxima over the angles; `per_tooth`, the tooth lists and `contact` are those of the
    first angle (0), and `angles` holds every angle's values."""
    s = v.summary
    first = _angle_dict(v.angles[0], v.width_scale)
    report = {
        "case": v.case.name,
        "passed": v.passed,
        "max_von_mises_mpa": s.max_nodal_mpa,
        "max_von_mises_element_mpa": max(a.summary.max_element_mpa for a in v.angles),
        "max_von_mises_location": s.location,
        "max_von_mises_tooth": s.tooth,
        "max_von_mises_wave_generator_angle_deg": float(np.degrees(v.critical.wg_angle_rad)),
        "yield_strength_mpa": v.settings.material.yield_strength_mpa,
        "yield_margin": s.yield_margin,
        "yield_margin_element": min(a.summary.yield_margin_element for a in v.angles),
        "min_yield_margin": v.settings.min_yield_margin,
        "max_von_mises_without_circular_spline_mpa": v.summary_without_circular_spline.max_nodal_mpa,
        "interference_share_of_max_stress": v.interference_share,
        "fatigue": None if v.fatigue is None else v.fatigue.to_dict() | {
            "min_fatigue_margin": v.settings.min_fatigue_margin, "passed": v.fatigue_passed},
        "teeth_in_contact_fe": first["teeth_in_contact_fe"],
        "teeth_negative_rigid": first["teeth_negative_rigid"],
        "per_tooth": first["per_tooth"],
        "wave_generator_angle_deg": first["wave_generator_angle_deg"],
        "wave_generator_angles_deg": [float(np.degrees(a.wg_angle_rad)) for a in v.angles],
        "angles": [_angle_dict(a, v.width_scale) for a in v.angles],
        "model": {
            "extent": v.extent,
            "symmetry": SYMMETRY_TEXT[v.extent],
            "width": "plane-strain slice" if v.width_scale > 1.0 + 1e-9
                     else "full face width (end z0 axially held, open end z1 free)",
            "modelled_width_mm": v.mesh_report.width_mm,
            "face_width_mm": v.case.design.face_width_mm,
            "contact_force_scale_to_face_width": v.width_scale,
            "wave_generator_loading": v.settings.wave_generator,
            "bearing_modulus_mpa_per_mm": v.settings.bearing_modulus_mpa_per_mm,
            "elements": v.mesh.n_cells, "nodes": v.mesh.n_nodes, "dof": v.mesh.n_dofs,
            "solver": v.solver,
        },
        "contact": first["contact"],
        "rigid_gap": {"h_min_mm": v.gap.h_min_mm, "h_max_mm": v.gap.h_max_mm,
                      "n_negative": v.gap.n_negative, "n_positions": v.gap.n_positions},
        "findings": [f.to_dict() for f in v.findings],
        "mesh": v.mesh_report.to_dict(),
        "timings_s": v.timings_s | {f"contact_{k}_s": float(sum(a.contact.timings[k] for a in v.angles))
                                    for k in v.angles[0].contact.timings},
    }
    return report
