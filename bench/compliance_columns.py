"""Compliance columns from sparse forward substitutions against full solves, on the same factored model.

The contact solver's columns C = B^T K^-1 B come from the sparse half solves Y = L^-1 P B of a
Cholesky factor (C = Y^T Y, `fe.LinearSystem.forward_columns`, `fe.sparse_forward`; the time
of that factor counts in the forward runs' first stage); the baseline is the full solve per
column with PARDISO observed on the rows' support (`fe.LinearSystem.solve_columns`, what an
iterative backend does). This script meshes a case once (cached), factors its verification
model once, and solves both contact stages (the wave generator alone, then with the circular
spline) with each method in turn, forward / full / forward / full ..., so that a drift of the
machine's speed hits both alike. Prints per run the contact time of each stage, its
compliance time and number of columns, and per pair of runs the ratio

    full / forward = contact time of both stages with full solves / with forward substitutions

and the largest relative difference of the per-pair total contact forces (the same solution).

Run: .venv/bin/python bench/compliance_columns.py [CASE] [--pairs 2]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import fe  # noqa: E402
from gear.gap import MeshingPair  # noqa: E402
from gear.profile import flexspline_section  # noqa: E402
from mesh import build_flexspline_mesh  # noqa: E402
from verify.case import read_case  # noqa: E402
from verify.model import CIRCULAR_SPLINE_STAGE, WAVE_GENERATOR_STAGE, build_model  # noqa: E402
from verify.run import verification_mesh_options  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def solve_both_stages(model, system: fe.LinearSystem, forward: bool) -> tuple[dict[str, float], dict]:
    """Contact time (s), compliance time (s) and columns of each stage, and the final pair forces (N)."""
    system.half_solves = forward
    system.release_half_factor()            # each forward run builds its factor anew
    out: dict[str, float] = {}
    result = None
    for name in (WAVE_GENERATOR_STAGE, CIRCULAR_SPLINE_STAGE):
        t = time.perf_counter()
        result = model.solve_stage(system, name, initial=result)
        out[f"{name} s"] = time.perf_counter() - t
        out[f"{name} compliance s"] = result.timings["compliance"]
        out[f"{name} columns"] = result.n_compliance_solves
    return out, {k: np.asarray(s.force) for k, s in result.surfaces.items()}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case", nargs="?", default=str(ROOT / "cases" / "seed_m03_z170.toml"))
    p.add_argument("--pairs", type=int, default=2, help="forward/full pairs of runs")
    args = p.parse_args()
    case = read_case(args.case)
    pair = MeshingPair.from_design(case.design)
    cache = Path(tempfile.gettempdir()) / "swg-bench-columns-cache"
    mesh, report = build_flexspline_mesh(flexspline_section(case.design), verification_mesh_options(case, 1, None),
                                         name=case.name, cache_dir=cache)
    model = build_model(pair, mesh, case.settings, report.extent.kind, 0.0, report.plane_strain)
    t = time.perf_counter()
    system = fe.LinearSystem(model.stiffness(), model.constraints, solver=case.settings.solver)
    print(f"{case.name}: {model.mesh.n_dofs:,} DOF, {system.solver}, factorization {time.perf_counter() - t:.1f} s",
          flush=True)
    if not system.has_cholesky_forward:
        print("the system has no sparse half solves (an iterative backend): nothing to compare")
        return
    ratios, force_diff = [], 0.0
    for k in range(args.pairs):
        totals, forces = {}, {}
        for label, forward in (("forward", True), ("full", False)):
            t = time.perf_counter()
            times, forces[label] = solve_both_stages(model, system, forward)
            totals[label] = time.perf_counter() - t
            print(f"pair {k + 1} {label:>7}: contact {totals[label]:6.1f} s; " + ", ".join(
                f"{key} {value:.1f}" if "columns" not in key else f"{key} {value:.0f}"
                for key, value in times.items()), flush=True)
        ratios.append(totals["full"] / totals["forward"])
        force_diff = max(force_diff, max(float(np.linalg.norm(forces["full"][n] - forces["forward"][n])
                                               / max(np.linalg.norm(forces["full"][n]), 1e-300))
                                         for n in forces["full"]))
    print(f"full / forward = {', '.join(f'{r:.2f}' for r in ratios)} (median {np.median(ratios):.2f}); "
          f"largest relative difference of the pair forces {force_diff:.1e}")


if __name__ == "__main__":
    main()
