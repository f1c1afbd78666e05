"""report.md of a verification (the JSON is verify.run.report_dict)."""
from __future__ import annotations

from typing import Any


def _fmt(value: float | None, scale: float = 1.0, digits: int = 2) -> str:
    return "-" if value is None else f"{value * scale:.{digits}f}"


def _angles_table(report: dict[str, Any]) -> list[str]:
    if len(report["angles"]) == 1:
        return []
    out = ["## Wave-generator angles", "",
           "| angle [deg] | max von Mises [MPa] | location, tooth | yield margin | teeth in contact (FE) "
           "| negative rigid | torque by CS / WG / holding [N mm] |", "|---:|---:|---|---:|---|---|---|"]
    for a in report["angles"]:
        t = a["torque_on_flexspline_nmm"]
        out.append(f"| {a['wave_generator_angle_deg']:.3f} | {a['max_von_mises_mpa']:.1f} | "
                   f"{a['max_von_mises_location']}, {a['max_von_mises_tooth']} | {a['yield_margin']:.3f} | "
                   f"{a['teeth_in_contact_fe']} | {a['teeth_negative_rigid']} | "
                   f"{t.get('circular_spline_nmm', 0.0):.0f} / {t.get('wave_generator_nmm', 0.0):.0f} / "
                   f"{t['holding_nmm']:.0f} |")
    return out + [""]


def _fatigue_lines(fatigue: dict[str, Any] | None) -> list[str]:
    if fatigue is None:
        return []
    verdict = "passed" if fatigue["passed"] else "FAILED"
    return ["## Fatigue check (" + verdict + ")", "",
            f"{fatigue['criterion']}, {fatigue['samples_per_wave_generator_turn']} samples per wave-generator "
            f"turn; mean-stress strength: {fatigue['mean_stress_strength']} "
            f"{fatigue['mean_stress_strength_mpa']:.0f} MPa, fatigue limit {fatigue['fatigue_limit_mpa']:.0f} MPa.", "",
            "| quantity | value |", "|---|---:|",
            f"| Goodman margin | {fatigue['fatigue_margin']:.3f} (required >= {fatigue['min_fatigue_margin']:g}) |",
            f"| stress amplitude / mean at the critical node | {fatigue['stress_amplitude_mpa']:.1f} / "
            f"{fatigue['stress_mean_mpa']:.1f} MPa |",
            f"| critical node angle | {fatigue['critical_node_angle_deg']:.3f} deg |", ""]


def format_markdown(report: dict[str, Any]) -> str:
    """People's version of report.json, with the plots."""
    verdict = "PASSED" if report["passed"] else "FAILED"
    model = report["model"]
    res = report["contact"]["residuals"]
    out = [
        f"# FE contact verification: {report['case']} - {verdict}", "",
        f"Wave-generator angles {', '.join(f'{a:.3f}' for a in report['wave_generator_angles_deg'])} deg "
        f"(flexspline frame); {model['symmetry']}; "
        f"{model['width']} ({model['modelled_width_mm']:g} mm of {model['face_width_mm']:g} mm; forces "
        f"scaled to the face width); wave generator: {model['wave_generator_loading']}; "
        f"{model['elements']:,} quadratic tetrahedra, {model['dof']:,} DOF, solver {model['solver']}.", "",
        "## Elastic check", "",
        "| quantity | value |", "|---|---:|",
        f"| max von Mises, recovered nodal | {report['max_von_mises_mpa']:.1f} MPa |",
        f"| max von Mises, raw element | {report['max_von_mises_element_mpa']:.1f} MPa |",
        f"| location | {report['max_von_mises_location']}, tooth {report['max_von_mises_tooth']} |",
        f"| yield strength | {report['yield_strength_mpa']:.0f} MPa |",
        f"| yield margin (nodal / element) | {report['yield_margin']:.3f} / {report['yield_margin_element']:.3f} "
        f"(required >= {report['min_yield_margin']:g}) |",
        f"| max von Mises without the circular spline | "
        f"{report['max_von_mises_without_circular_spline_mpa']:.1f} MPa |",
        f"| share of the maximum caused by the tooth interference | "
        f"{100 * report['interference_share_of_max_stress']:.1f} % |", "",
    ]
    out += _angles_table(report) + _fatigue_lines(report["fatigue"])
    out += [
        "## FE contact against the rigid-geometry gap model"
        + (f" (wave-generator angle {report['wave_generator_angle_deg']:g} deg)" if len(report["angles"]) > 1 else ""),
        "",
        f"Teeth in contact (FE): {report['teeth_in_contact_fe']}  ",
        f"Teeth with negative rigid clearance: {report['teeth_negative_rigid']}", "",
        "| tooth | phi [deg] | rigid clearance [um] | FE gap, nodes [um] | FE gap, rows [um] | contact force [N] "
        "| accommodated [um] |",
        "|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in report["per_tooth"]:
        if r["rigid_clearance_mm"] is None and not r["in_contact_fe"]:
            continue
        out.append(f"| {r['tooth']} | {r['phi_deg']:.2f} | {_fmt(r['rigid_clearance_mm'], 1e3, 3)} | "
                   f"{_fmt(r['fe_gap_mm'], 1e3, 3)} | {_fmt(r['fe_row_gap_mm'], 1e3, 3)} | {r['contact_force_n']:.2f} | "
                   f"{_fmt(r['accommodation_mm'], 1e3, 3)} |")
    out += ["", "![clearance and FE gaps](clearance_fe.png)", "", "![contact forces](contact_forces.png)", "",
            "![von Mises](von_mises.png)", "",
            "## Contact solution", "",
            f"{report['contact']['iterations']} geometric iterations, {report['contact']['candidates']} "
            f"candidate rows, {report['contact']['compliance_solves']} compliance solves; residuals: "
            + ", ".join(f"{k} {v:.2e}" for k, v in res.items()), ""]
    if "refinement" in report:
        r = report["refinement"]
        out += ["## Discretization uncertainty (--refine)", "",
                f"Mesh sizes / {r['refine_factor']:g} ({r['fine_dof']:,} DOF): max von Mises "
                f"{r['max_von_mises_fine_mpa']:.1f} MPa nodal ({100 * r['max_von_mises_change_rel']:+.1f} %), "
                f"{r['max_von_mises_element_fine_mpa']:.1f} MPa element; yield margin {r['yield_margin_fine']:.3f} "
                f"({r['yield_margin_change']:+.3f}).", ""]
    if report["findings"]:
        out += ["## Design checks", ""] + [f"- **{f['severity']}** `{f['check']}`: {f['message']}"
                                           for f in report["findings"]] + [""]
    out += ["## Timings", "", "| step | s |", "|---|---:|"]
    out += [f"| {k} | {v:.2f} |" for k, v in report["timings_s"].items()]
    return "\n".join(out) + "\n"
