"""`swg export`: the verification model of a case as an Abaqus input deck (runs in ccx).

Writes results/<name>/<name>.inp (one deck per stage sequence at wave-generator angle 0, the
model `swg verify` solves first) and export.json (what the deck holds: steps, contact pairs
and their penalty slopes, the rigid outlines).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from gear.checks import design_findings, require_feasible
from gear.gap import MeshingPair

from .abaqus import PENALTY_FACTOR, DeckLayout, write_deck
from .case import Case, read_case
from .exit_codes import EXIT_OK
from .gap_command import positive_float
from .model import CIRCULAR_SPLINE_STAGE, FEModel, build_model
from .output import ResultFolder, to_json
from .run import level_mesh
from .verify_command import add_mesh_arguments, cache_dir_of

FORMATS = ("inp",)


def add_export_arguments(p: argparse.ArgumentParser) -> None:
    add_mesh_arguments(p)
    p.add_argument("--format", choices=FORMATS, default="inp", help="deck format (default inp: Abaqus/CalculiX)")
    p.add_argument("--json", action="store_true", help="print only export.json on stdout")
    add_penalty_argument(p)


def add_penalty_argument(p: argparse.ArgumentParser) -> None:
    """``--penalty-factor F``: the rigid contacts' penalty slope F x E / h (MPa/mm)."""
    p.add_argument("--penalty-factor", type=positive_float, default=PENALTY_FACTOR, metavar="F",
                   help=f"penalty slope of the rigid contacts = F x E / h, h the median tooth-face edge "
                        f"(default {PENALTY_FACTOR:g})")


def case_model(case: Case, cache_dir: Path | None) -> FEModel:
    """The FE model `swg verify` builds first for `case` (angle 0, the case's extent)."""
    pair = MeshingPair.from_design(case.design)
    require_feasible(design_findings(case.design, pair))
    mesh, report = level_mesh(case, None, cache_dir, 1)            # graded as verify's (verify.grading)
    return build_model(pair, mesh, case.settings, report.extent.kind, 0.0, report.plane_strain)


NO_TOOTH = np.iinfo(np.int64).min
"""Group label of the elements of a body without teeth (the bearing's race)."""


def tooth_groups(model: FEModel) -> dict[str, np.ndarray]:
    """The circular-spline pair split per flexspline tooth: a label per element of the model's
    mesh, the flexspline's cell data "tooth", NO_TOOTH on the race's elements (after the
    flexspline's in the bearing model's merged mesh; they own no tooth face)."""
    flexspline = model.mesh if model.balls is None else model.balls.bodies.bodies[0].mesh
    labels = np.full(model.mesh.n_cells, NO_TOOTH, dtype=np.int64)
    labels[:flexspline.n_cells] = np.asarray(flexspline.cell_data["tooth"], dtype=np.int64)
    return {CIRCULAR_SPLINE_STAGE: labels}


def layout_dict(layout: DeckLayout, deck: str) -> dict:
    """export.json: the deck's steps, pairs and rigid outlines."""
    return {"deck": deck, "nodes": layout.n_nodes, "elements": layout.n_cells, "lines": layout.lines,
            "steps": layout.steps, "rigid_nodes": layout.rigid_nodes,
            "contact": layout.contact, "penalty_mpa_per_mm": layout.penalty_mpa_per_mm,
            "gap_stiffness_n_per_mm": layout.gap_stiffness_n_per_mm, "rigid_outlines": layout.notes,
            "contact_pairs": [{"pair": p.pair, "group": p.group, "slave": p.slave, "master": p.master}
                              for p in layout.pairs]}


def run_export(args: argparse.Namespace) -> int:
    case = read_case(args.case)
    model = case_model(case, cache_dir_of(args))
    deck = f"{case.name}.inp"
    with ResultFolder(args.out, case.name) as folder:
        layout = write_deck(model, folder.path(deck), title=f"swg {case.name}, wave-generator angle 0",
                            groups=tooth_groups(model), penalty_factor=args.penalty_factor)
        data = layout_dict(layout, deck)
        folder.write_json("export.json", data)
    if args.json:
        print(to_json(data))
    else:
        print(f"{deck}: {layout.n_nodes:,} nodes, {layout.n_cells:,} C3D10, {len(layout.pairs)} contact pairs, "
              f"steps {', '.join(layout.steps)}")
        for note in layout.notes:
            print(f"  {note}")
        print(f"written: {Path(args.out) / case.name}/{deck}, export.json (run: ccx -i {case.name})")
    return EXIT_OK
