"""`swg crosscheck`: the same FE model solved by CalculiX (ccx), compared tooth by tooth.

Runs `swg verify`'s model at wave-generator angle 0 with our solver, writes it as an Abaqus
deck (verify.abaqus; the circular-spline pair split per tooth so that ccx prints the force
on each), runs ccx on 2 threads and compares. The rigid contacts in ccx (``--contact``):
- "nodes" (default): gap elements on every slave node and obstacle point, the same
  discretisation of the contact as our solver's rows, the obstacle relinearised at ccx's own
  result until it stands still (verify.ccx_gap_passes), so that the comparison measures the
  two solvers on one discrete problem;
- "surface": ccx's face-to-face penalty contact (``--penalty-factor``), another
  discretisation of the contact, which agrees with ours only where both have converged in
  the mesh (the contact at a tip rounding is narrower than the faces).
Compared per tooth row of the report (half teeth at symmetry cuts completed by their
image, full face width):
- contact force F_k: |F_ccx - F_ours| <= FORCE_TOL x max(F_ours, 0.1 max_j F_ours,j);
- displacement of the tooth's tip nodes and of the bore nodes of its elements:
  max |u_ccx - u_ours| <= DISP_TOL x max |u_ours| over all compared nodes;
- von Mises at the integration points of the root-fillet elements more than
  PATCH_CLEARANCE_MM from every node that carries contact force (ours), the maximum per tooth:
  |s_ccx - s_ours| <= STRESS_TOL x max(s_ours, 0.1 max_j s_ours,j). Both at ccx's own
  integration points (our stress evaluated there from our displacement), so like is
  compared with like;
- how well each code holds the circular spline out, measured on each code's deformed mesh
  with the same geometry (ccx's displacement from its .frd): the deepest flexspline tooth-face
  node inside the exact circular-spline outline, and the deepest reach of a circular-spline
  tip rounding into the deformed faces between the nodes (`verify.tip_indentation`), in um
  per tooth. A penalty contact that lets the nodes sink deeper than PENETRATION_LIMIT_MM
  (2 % of the method's -5 um interference) is not the model's contact: a failure that names
  the option to raise (``--penalty-factor``; gap elements sink by F / k, k their stiffness);
- with gap elements, a failure if the passes end with ccx's displacement still moving by
  more than CHANGE_TOL_MM.
Writes crosscheck.json, crosscheck.md, crosscheck.png and the deck with ccx's output files
into results/<name>/; exit code 1 if a difference is above its tolerance, 2 if ccx is
missing or fails.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from fe.contact import Obstacle
from fe.mesh import TetMesh
from fe.stress import strain_at, von_mises
from mesh import BORE_FACE_TAG, TOOTH_FACE_TAGS

from .abaqus import CONTACT_KINDS, DeckLayout, face_owners, write_deck
from .case import read_case
from .ccx import CCX_C3D10_POINTS, CcxError, DatResults, ccx_executable, read_dat, read_frd, run_ccx
from .ccx_gap_passes import CHANGE_TOL_MM, GapPass, GapRun, run_gap_passes
from .exit_codes import EXIT_ERROR, EXIT_MARGIN, EXIT_OK
from .export_command import add_penalty_argument, tooth_groups
from .model import CIRCULAR_SPLINE_STAGE, FEModel, build_model
from .output import ResultFolder, to_json
from .pyplot import pyplot
from .run import TIP_INDENTATION_LIMIT_MM, Verification, run_verification
from .teeth import node_tooth_index, row_forces, tooth_labels
from .tip_indentation import tip_indentation_mm
from .verify_command import add_mesh_arguments, cache_dir_of

FORCE_TOL = 0.03
DISP_TOL = 0.01
STRESS_TOL = 0.05
PATCH_CLEARANCE_MM = 0.1
PENETRATION_LIMIT_MM = TIP_INDENTATION_LIMIT_MM
TIP_TAG = "tip"
FILLET_TAG = "root_fillet"


@dataclass(frozen=True)
class ToothComparison:
    """One tooth row: forces (N, full face width), largest displacement difference of its
    tip and bore nodes (mm), root-fillet von Mises maxima away from contact (MPa, NaN
    without such elements), the deepest tooth-face node inside the circular spline and the
    deepest tip-rounding indentation of the faces, each code's (um, >= 0)."""

    tooth: int
    phi_deg: float
    force_ours_n: float
    force_ccx_n: float
    disp_diff_mm: float
    fillet_ours_mpa: float
    fillet_ccx_mpa: float
    penetration_ours_um: float
    penetration_ccx_um: float
    indentation_ours_um: float
    indentation_ccx_um: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def add_crosscheck_arguments(p: argparse.ArgumentParser) -> None:
    add_mesh_arguments(p)
    p.add_argument("--threads", type=int, default=2, help="ccx threads (OMP_NUM_THREADS, default 2)")
    p.add_argument("--json", action="store_true", help="print only crosscheck.json on stdout")
    p.add_argument("--contact", choices=CONTACT_KINDS, default="nodes",
                   help="ccx's rigid contacts: gap elements on the slave nodes, relinearised until converged "
                        "(default), or face-to-face penalty contact (surface)")
    add_penalty_argument(p)


def node_penetration_mm(mesh: TetMesh, obstacle: Obstacle, u: np.ndarray) -> dict[int, float]:
    """Deepest flexspline tooth-face node inside `obstacle` (mm, >= 0) per mesh tooth index, at
    displacement `u` (n_dofs,) mm of `mesh`: the exact signed distance at the deformed nodes."""
    nodes = np.unique(np.concatenate([mesh.faces(t).ravel() for t in TOOTH_FACE_TAGS if t in mesh.face_tags]))
    distance, _ = obstacle.evaluate(mesh.points[nodes] + np.asarray(u).reshape(-1, 3)[nodes])
    tooth = node_tooth_index(mesh)[nodes]
    out = {int(k): 0.0 for k in np.unique(np.asarray(mesh.cell_data["tooth"], dtype=np.int64))}
    for k in out:
        depth = -distance[tooth == k]
        out[k] = max(0.0, float(depth.max())) if depth.size else 0.0
    return out


def compare(v: Verification, model: FEModel, layout: DeckLayout, dat: DatResults,
            u_ccx_mm: np.ndarray) -> list[ToothComparison]:
    """The tooth rows of our run against ccx's last step (module docstring); `u_ccx_mm`
    (n_nodes, 3) is ccx's displacement of every body node (its .frd)."""
    body = v.mesh                       # the flexspline: the model's first nodes and elements
    state = v.angles[0]
    step = len(layout.steps)
    teeth_f = v.case.design.teeth_flexspline
    extent = str(v.extent)
    cell_tooth = np.asarray(body.cell_data["tooth"], dtype=np.int64)
    surface_tooth = node_tooth_index(body)
    ours_f = state.contact.surfaces[CIRCULAR_SPLINE_STAGE].nodal_forces[:body.n_nodes]
    ours_by_tooth = {int(k): ours_f[surface_tooth == k].sum(axis=0) for k in np.unique(cell_tooth)}
    forces = dat.contact_force.get(step, {})
    ccx_by_tooth = {int(k): np.zeros(3) for k in ours_by_tooth}
    for p in layout.pairs_of_step[CIRCULAR_SPLINE_STAGE]:
        if p.pair == CIRCULAR_SPLINE_STAGE and p.group is not None:
            ccx_by_tooth[p.group] = forces.get((p.slave.upper(), p.master.upper()), np.full(3, np.nan))
    rows_ours = row_forces(ours_by_tooth, teeth_f, state.wg_angle_rad, extent)
    rows_ccx = row_forces(ccx_by_tooth, teeth_f, state.wg_angle_rad, extent)

    u_ours = state.contact.u.reshape(-1, 3)
    disp = dat.disp.get(step, {})
    nodes = layout.print_nodes
    u_ccx = np.array([disp.get(int(n) + 1, np.full(3, np.nan)) for n in nodes]).reshape(-1, 3)
    node_diff = np.linalg.norm(u_ccx - u_ours[nodes], axis=1)
    node_cell_tooth = np.full(body.n_nodes, -1, dtype=np.int64)
    node_cell_tooth[body.cells.ravel()] = np.repeat(cell_tooth, body.cells.shape[1])

    elements = layout.print_elements
    eps, _ = strain_at(body, state.contact.u, CCX_C3D10_POINTS)
    vm_ours = von_mises(model.material.stress(eps[elements])).max(axis=1)
    ip = dat.ip_stress.get(step, {})
    vm_ccx = np.array([von_mises(ip[int(e) + 1]).max() if int(e) + 1 in ip else np.nan for e in elements])
    el_tooth = cell_tooth[elements]

    u_ccx_body = np.asarray(u_ccx_mm, dtype=float)[:body.n_nodes].ravel()
    obstacle = next(p.obstacle for s in model.stages for p in s.pairs if p.name == CIRCULAR_SPLINE_STAGE)
    held = {"penetration_ours": node_penetration_mm(body, obstacle, state.contact.u),
            "penetration_ccx": node_penetration_mm(body, obstacle, u_ccx_body),
            "indentation_ccx": tip_indentation_mm(v.pair, body, u_ccx_body, state.wg_angle_rad)}
    indentation_ours_mm = {r.tooth: r.tip_indentation_mm for r in state.teeth}     # the run's own check

    labels_of = {}
    indices = np.unique(cell_tooth)
    for k, label in zip(indices, tooth_labels(indices, teeth_f, state.wg_angle_rad, extent)[0]):
        labels_of.setdefault(int(label), []).append(int(k))
    out = []
    for label in sorted(rows_ours):
        members = labels_of[label]
        pick_n = np.isin(node_cell_tooth[nodes], members)
        pick_e = np.isin(el_tooth, members)
        out.append(ToothComparison(
            tooth=label, phi_deg=float(np.degrees(rows_ours[label][0])),
            force_ours_n=float(np.linalg.norm(rows_ours[label][1])) * v.width_scale,
            force_ccx_n=float(np.linalg.norm(rows_ccx[label][1])) * v.width_scale,
            disp_diff_mm=float(node_diff[pick_n].max()) if pick_n.any() else float("nan"),
            fillet_ours_mpa=float(vm_ours[pick_e].max()) if pick_e.any() else float("nan"),
            fillet_ccx_mpa=float(vm_ccx[pick_e].max()) if pick_e.any() else float("nan"),
            indentation_ours_um=1e3 * indentation_ours_mm[label],
            **{f"{key}_um": 1e3 * max(depth[k] for k in members) for key, depth in held.items()}))
    return out


def failures(rows: list[ToothComparison], u_scale_mm: float, remedy: str = "raise --penalty-factor") -> list[str]:
    """The differences above their tolerances (module docstring), one line each; `remedy`
    ends the line of a ccx contact that lets the nodes sink too deep."""
    f_max = max((r.force_ours_n for r in rows), default=0.0)
    s_max = np.nanmax([r.fillet_ours_mpa for r in rows] + [0.0])
    bad = []
    for r in rows:
        if abs(r.force_ccx_n - r.force_ours_n) > FORCE_TOL * max(r.force_ours_n, 0.1 * f_max) or np.isnan(r.force_ccx_n):
            bad.append(f"tooth {r.tooth}: force {r.force_ccx_n:.4g} N (ccx) vs {r.force_ours_n:.4g} N")
        if not r.disp_diff_mm <= DISP_TOL * u_scale_mm and np.isfinite(r.disp_diff_mm):
            bad.append(f"tooth {r.tooth}: displacement differs by {r.disp_diff_mm * 1e3:.3g} um")
        if np.isfinite(r.fillet_ours_mpa) and not abs(r.fillet_ccx_mpa - r.fillet_ours_mpa) \
                <= STRESS_TOL * max(r.fillet_ours_mpa, 0.1 * s_max):
            bad.append(f"tooth {r.tooth}: fillet von Mises {r.fillet_ccx_mpa:.4g} MPa (ccx) vs {r.fillet_ours_mpa:.4g}")
    limit_um = 1e3 * PENETRATION_LIMIT_MM
    for code, field in (("ccx", "penetration_ccx_um"), ("ours", "penetration_ours_um")):
        worst = max(rows, key=lambda r: getattr(r, field), default=None)
        if worst is not None and getattr(worst, field) > limit_um:
            bad.append(f"{code}: tooth-face nodes {getattr(worst, field):.3g} um inside the circular spline (tooth "
                       f"{worst.tooth}; limit {limit_um:.3g} um, 2 % of the interference"
                       + (f"): {remedy}" if code == "ccx" else ")"))
    return bad


def model_displacement_mm(v: Verification) -> np.ndarray:
    """Our displacement (n_nodes, 3) mm of every node of the model's mesh at angle 0: the
    flexspline's, then the bearing's outer race's (the bearing model's merged mesh)."""
    state = v.angles[0]
    u = state.contact.u.reshape(-1, 3)
    return u if state.bearing is None else np.vstack([u, np.asarray(state.bearing.race_u).reshape(-1, 3)])


def output_sets(v: Verification) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (tip and bore) and root-fillet elements away from the contact patches (0-based)."""
    mesh = v.mesh
    nodes = np.union1d(mesh.tag_nodes(TIP_TAG), mesh.tag_nodes(BORE_FACE_TAG))
    elements, _ = face_owners(mesh, mesh.faces(FILLET_TAG))
    elements = np.unique(elements)
    forces = np.linalg.norm(v.angles[0].contact.nodal_forces[:mesh.n_nodes], axis=1)     # the flexspline's
    loaded = mesh.points[forces > 1e-9 * max(forces.max(), 1e-300)]
    if loaded.size:
        dist = cKDTree(loaded).query(mesh.points[mesh.cells[elements]].reshape(-1, 3))[0]
        elements = elements[dist.reshape(elements.size, -1).min(axis=1) > PATCH_CLEARANCE_MM]
    return nodes, elements


def format_markdown(name: str, rows: list[ToothComparison], summary: dict, bad: list[str]) -> str:
    lines = [f"# Cross-check of {name} with CalculiX", "",
             f"ccx {summary['ccx_s']:.1f} s ({summary['threads']} threads) vs ours {summary['ours_s']:.1f} s "
             f"(ratio {summary['ratio']:.2f}); max |u| {summary['u_max_mm'] * 1e3:.2f} um", "",
             _ccx_contact_line(summary), "",
             "| tooth | phi [deg] | force ours [N] | force ccx [N] | diff [%] | tip/bore du [um] | "
             "fillet vM ours [MPa] | fillet vM ccx [MPa] | diff [%] | nodes inside ours / ccx [um] | "
             "tip indentation ours / ccx [um] |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        df = 100.0 * (r.force_ccx_n - r.force_ours_n) / r.force_ours_n if r.force_ours_n > 0 else float("nan")
        ds = 100.0 * (r.fillet_ccx_mpa - r.fillet_ours_mpa) / r.fillet_ours_mpa if r.fillet_ours_mpa > 0 else float("nan")
        lines.append(f"| {r.tooth} | {r.phi_deg:.2f} | {r.force_ours_n:.1f} | {r.force_ccx_n:.1f} | {df:.2f} | "
                     f"{r.disp_diff_mm * 1e3:.3f} | {r.fillet_ours_mpa:.1f} | {r.fillet_ccx_mpa:.1f} | {ds:.2f} | "
                     f"{r.penetration_ours_um:.3f} / {r.penetration_ccx_um:.3f} | "
                     f"{r.indentation_ours_um:.3f} / {r.indentation_ccx_um:.3f} |")
    lines += ["", f"Tolerances: force {FORCE_TOL:.0%} of max(F, 0.1 F_max), displacement {DISP_TOL:.0%} of max |u|, "
              f"fillet von Mises {STRESS_TOL:.0%} of max(s, 0.1 s_max) (elements farther than "
              f"{PATCH_CLEARANCE_MM} mm from contact), tooth-face nodes inside the circular spline "
              f"{1e3 * PENETRATION_LIMIT_MM:.3g} um (each code's deformed nodes against the exact outline).", "",
              "**PASS**" if not bad else "**FAIL**: " + "; ".join(bad), ""]
    return "\n".join(lines)


def plot_crosscheck(path: Path, rows: list[ToothComparison], name: str) -> None:
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    phi = [r.phi_deg for r in rows]
    a.plot(phi, [r.force_ours_n for r in rows], "o-", label="ours")
    a.plot(phi, [r.force_ccx_n for r in rows], "x--", label="CalculiX")
    a.set(xlabel="phi [deg]", ylabel="contact force per tooth [N]", title=name)
    b.plot(phi, [r.fillet_ours_mpa for r in rows], "o-", label="ours")
    b.plot(phi, [r.fillet_ccx_mpa for r in rows], "x--", label="CalculiX")
    b.set(xlabel="phi [deg]", ylabel="root-fillet von Mises, off contact [MPa]")
    for ax in (a, b):
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _ccx_contact_line(summary: dict) -> str:
    if summary["contact"] == "surface":
        return f"Rigid contacts in ccx: face-to-face penalty contact, slope {summary['penalty_factor']:g} E / h."
    passes = ", ".join(f"{p['ccx_s']:.1f} s / {p['change_mm'] * 1e3:.4f} um" for p in summary["ccx_passes"])
    return ("Rigid contacts in ccx: gap elements on the slave nodes and obstacle points (stiffness "
            + ", ".join(f"{k:.4g} N/mm" for k in summary["gap_stiffness_n_per_mm"].values())
            + "), the obstacles linearised at our solution, then at ccx's own result; passes (time / largest "
            f"displacement change): {passes}" + ("" if summary["ccx_converged"] else " (not converged)") + ".")


def _run_ccx_model(args: argparse.Namespace, v: Verification, model: FEModel, deck: Path,
                   nodes: np.ndarray, elements: np.ndarray) -> tuple[GapRun, dict]:
    """ccx on `model` with the contact of ``--contact``: the last (or only) pass and the
    summary fields of the ccx side."""
    groups = tooth_groups(model)
    if args.contact == "nodes":
        gap_run = run_gap_passes(model, deck, model_displacement_mm(v), groups=groups, print_elements=elements,
                                 print_nodes=nodes, threads=args.threads,
                                 progress=None if args.quiet else
                                 lambda text: print(f"swg crosscheck: {text}", file=sys.stderr))
        layout = gap_run.layout
    else:
        layout = write_deck(model, deck, title=f"swg crosscheck {v.case.name}", groups=groups,
                            print_elements=elements, print_nodes=nodes, penalty_factor=args.penalty_factor)
        run = run_ccx(deck, threads=args.threads)
        frd = read_frd(deck.with_suffix(".frd"), layout.n_nodes)
        gap_run = GapRun(layout, read_dat(deck.with_suffix(".dat")), frd.disp[max(frd.disp)],
                         [GapPass(run.wall_s, float("nan"))], True)         # one run, nothing relinearised
    fields = {"contact": args.contact, "threads": args.threads, "ccx_s": gap_run.ccx_s,
              "penalty_mpa_per_mm": layout.penalty_mpa_per_mm, "penalty_factor": args.penalty_factor,
              "gap_stiffness_n_per_mm": layout.gap_stiffness_n_per_mm,
              "ccx_passes": [{"ccx_s": p.ccx_s, "change_mm": p.change_mm} for p in gap_run.passes],
              "ccx_converged": gap_run.converged, "change_tol_mm": CHANGE_TOL_MM}
    return gap_run, fields


def run_crosscheck(args: argparse.Namespace) -> int:
    case = read_case(args.case)
    if ccx_executable() is None:                      # before our run, not after it
        print("swg crosscheck: error: ccx not found on PATH (apt-get install calculix-ccx)", file=sys.stderr)
        return EXIT_ERROR
    t0 = time.perf_counter()
    v = run_verification(case, cache_dir=cache_dir_of(args))
    ours_s = time.perf_counter() - t0
    model = build_model(v.pair, v.mesh, v.settings, v.extent, 0.0, v.mesh_report.plane_strain)
    nodes, elements = output_sets(v)
    try:                                  # a failed ccx run leaves no result folder behind
        with ResultFolder(args.out, case.name) as folder:
            deck = folder.path(f"{case.name}.inp")
            ccx, fields = _run_ccx_model(args, v, model, deck, nodes, elements)
            for suffix in (".dat", ".frd", ".sta", ".cvg", ".log"):
                if (produced := deck.with_suffix(suffix)).exists():
                    folder.written.append(produced.name)
            rows = compare(v, model, ccx.layout, ccx.dat, ccx.u_ccx_mm)
            u_max = float(np.abs(v.angles[0].contact.u).max())
            remedy = "raise --penalty-factor" if args.contact == "surface" else "stiffer gap elements"
            bad = failures(rows, u_max, remedy)
            if not ccx.converged:
                bad.append(f"ccx: the gap-element passes end with the displacement still moving by "
                           f"{ccx.passes[-1].change_mm * 1e3:.3g} um (tolerance {CHANGE_TOL_MM * 1e3:.3g} um)")
            summary = {"case": case.name, "ours_s": ours_s, **fields, "ratio": ccx.ccx_s / ours_s, "u_max_mm": u_max,
                       "tolerances": {"force": FORCE_TOL, "displacement": DISP_TOL, "fillet_von_mises": STRESS_TOL,
                                      "patch_clearance_mm": PATCH_CLEARANCE_MM,
                                      "penetration_um": 1e3 * PENETRATION_LIMIT_MM},
                       "passed": not bad, "failures": bad, "teeth": [r.to_dict() for r in rows]}
            folder.write_json("crosscheck.json", summary)
            text = format_markdown(case.name, rows, summary, bad)
            folder.write_text("crosscheck.md", text)
            plot_crosscheck(folder.path("crosscheck.png"), rows, case.name)
    except CcxError as err:
        print(f"swg crosscheck: error: {err}", file=sys.stderr)
        return EXIT_ERROR
    print(to_json(summary) if args.json else text)
    return EXIT_MARGIN if bad else EXIT_OK
