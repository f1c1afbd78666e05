"""One verification run: mesh, FE contact solves, stresses, checks, tooth comparison.

Two contact solves share one factorization: the full model (wave generator and circular
spline) and the same model without the circular spline, whose stresses give the share of
the maximum von Mises stress caused by the tooth interference. Timings in seconds.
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
from fe.contact import ContactOptions, ContactResult, solve_contact
from gear.case import CaseFile
from gear.checks import Finding, design_findings, require_feasible
from gear.gap import GapResult, MeshingPair, gap_analysis
from mesh import MeshOptions, MeshReport, build_flexspline_mesh

from .model import FEModel, build_model
from .settings import VerifySettings, read_settings
from .stress_checks import StressSummary, summarize_stress
from .teeth import ToothRow, compare_teeth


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
    contact: ContactResult
    stress: fe.StressResult
    summary: StressSummary
    summary_without_circular_spline: StressSummary
    teeth: list[ToothRow]
    width_scale: float
    solver: str
    timings_s: dict[str, float] = field(default_factory=dict)

    @property
    def interference_share(self) -> float:
        """Share of the maximum nodal von Mises stress caused by the tooth contact."""
        with_cs = self.summary.max_nodal_mpa
        return 0.0 if with_cs <= 0.0 else 1.0 - self.summary_without_circular_spline.max_nodal_mpa / with_cs

    @property
    def passed(self) -> bool:
        return self.summary.yield_margin >= self.settings.min_yield_margin


def _say(progress: bool, text: str) -> None:
    if progress:
        print(f"[verify] {text}", file=sys.stderr, flush=True)


def run_verification(case: CaseFile, mesh_options: MeshOptions | dict | None = None,
                     cache_dir: Path | None = None, progress: bool = True) -> Verification:
    """Verify one design candidate at wave-generator angle 0 (quarter ring, see verify.model)."""
    timings: dict[str, float] = {}
    t_all = time.perf_counter()
    settings = read_settings(case)
    pair = MeshingPair.from_design(case.design)
    findings = design_findings(case.design, pair)
    require_feasible(findings)
    gap = gap_analysis(case.design, case.gap.positions, pair)

    t = time.perf_counter()
    mesh, mesh_report = build_flexspline_mesh(case, mesh_options, cache_dir=cache_dir, progress=progress)
    timings["mesh_s"] = time.perf_counter() - t
    _say(progress, f"mesh: {mesh.n_cells:,} P2 elements, {mesh.n_dofs:,} DOF")

    model = build_model(pair, mesh, settings)
    t = time.perf_counter()
    stiffness = fe.assemble_stiffness(mesh, model.material)
    timings["assembly_s"] = time.perf_counter() - t
    t = time.perf_counter()
    _say(progress, f"factorizing {mesh.n_dofs:,} DOF ({settings.solver}) ...")
    system = fe.LinearSystem(stiffness, model.constraints, solver=settings.solver, progress=False)
    timings["factorization_s"] = time.perf_counter() - t
    _say(progress, f"factorized with {system.solver} in {timings['factorization_s']:.1f} s")
    options = ContactOptions(tol_gap_mm=settings.contact_tolerance_mm, progress=progress,
                             constraint=settings.contact_constraint)
    load = np.zeros(mesh.n_dofs)

    # Stage 1, the wave generator alone: the unloaded rim overlaps the circular-spline
    # teeth by up to 0.13 mm, so the full problem starts from this state. It is also the
    # reference without the circular spline for the interference share.
    t = time.perf_counter()
    _say(progress, "stage 1: wave generator alone")
    alone = _wave_generator_alone(model, system, load, options)
    stress_alone = fe.compute_stress(mesh, model.material, alone.u if alone is not None else system.solve(load))
    timings["wave_generator_solve_s"] = time.perf_counter() - t

    t = time.perf_counter()
    _say(progress, "stage 2: wave generator and circular spline")
    # The rim is squeezed between the rigid cam and the rigid circular spline: the contact
    # forces are far larger than what bends the ring, so every step includes the curvature
    # stiffness of the loaded nodes, and all near rows get columns at once.
    squeeze = dataclasses.replace(options, curvature="always", probe_spacing=0.0)
    contact = solve_contact(mesh, system, load, model.pairs(True), squeeze, initial=alone)
    timings["contact_s"] = time.perf_counter() - t
    t = time.perf_counter()
    stress = fe.compute_stress(mesh, model.material, contact.u)
    timings["stress_s"] = time.perf_counter() - t

    limit = settings.material.yield_strength_mpa
    summary = summarize_stress(mesh, stress, limit, pair)
    summary_alone = summarize_stress(mesh, stress_alone, limit, pair)
    width_scale = case.design.face_width_mm / mesh_report.width_mm
    teeth = compare_teeth(pair, mesh, contact.surfaces["circular_spline"], width_scale)
    timings["total_s"] = time.perf_counter() - t_all
    return Verification(case, settings, pair, findings, gap, mesh, mesh_report, contact, stress,
                        summary, summary_alone, teeth, width_scale, system.solver, timings)


def _wave_generator_alone(model: FEModel, system: fe.LinearSystem, load: np.ndarray,
                          options: ContactOptions) -> ContactResult | None:
    """Cam contact without the circular spline (None when the bore is prescribed)."""
    pairs = model.pairs(False)
    return solve_contact(model.mesh, system, load, pairs, options) if pairs else None


def report_dict(v: Verification) -> dict[str, Any]:
    """The report.json contents (units in the key names)."""
    s = v.summary
    in_contact = [r.tooth for r in v.teeth if r.in_contact_fe]
    negative = [r.tooth for r in v.teeth if r.rigid_clearance_mm is not None and r.rigid_clearance_mm < 0]
    res = v.contact.residuals
    return {
        "case": v.case.name,
        "passed": v.passed,
        "max_von_mises_mpa": s.max_nodal_mpa,
        "max_von_mises_element_mpa": s.max_element_mpa,
        "max_von_mises_location": s.location,
        "max_von_mises_tooth": s.tooth,
        "yield_strength_mpa": v.settings.material.yield_strength_mpa,
        "yield_margin": s.yield_margin,
        "yield_margin_element": s.yield_margin_element,
        "min_yield_margin": v.settings.min_yield_margin,
        "max_von_mises_without_circular_spline_mpa": v.summary_without_circular_spline.max_nodal_mpa,
        "interference_share_of_max_stress": v.interference_share,
        "teeth_in_contact_fe": in_contact,
        "teeth_negative_rigid": negative,
        "per_tooth": [r.to_dict() for r in v.teeth],
        "wave_generator_angle_deg": 0.0,
        "model": {
            "extent": v.mesh_report.extent,
            "symmetry": "quarter ring, zero normal displacement on both cut planes (exact at "
                        "wave-generator angle 0, zero output torque)",
            "width": "plane-strain slice" if v.width_scale > 1.0 + 1e-9 else "full face width",
            "modelled_width_mm": v.mesh_report.width_mm,
            "face_width_mm": v.case.design.face_width_mm,
            "contact_force_scale_to_face_width": v.width_scale,
            "wave_generator_loading": v.settings.wave_generator,
            "elements": v.mesh.n_cells, "nodes": v.mesh.n_nodes, "dof": v.mesh.n_dofs,
            "solver": v.solver,
        },
        "contact": {
            "iterations": v.contact.iterations,
            "candidates": v.contact.n_candidates,
            "compliance_solves": v.contact.n_compliance_solves,
            "residuals": {k: float(x) for k, x in res.as_dict().items()},
            "total_force_n": [float(x) * v.width_scale for x in v.contact.total_force],
        },
        "rigid_gap": {"h_min_mm": v.gap.h_min_mm, "h_max_mm": v.gap.h_max_mm,
                      "n_negative": v.gap.n_negative, "n_positions": v.gap.n_positions},
        "findings": [f.to_dict() for f in v.findings],
        "mesh": v.mesh_report.to_dict(),
        "timings_s": v.timings_s | {f"contact_{k}_s": float(x) for k, x in v.contact.timings.items()},
    }
