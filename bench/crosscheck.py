"""CalculiX (ccx) against our solver on the same model, 2 threads each (goal: ours >= 5x faster
at equal accuracy).

Usage: python bench/crosscheck.py [CASE] [--penalty-factor F [F ...]] [--size-tooth-mm H]
(default: cases/small_m03_z100.toml with the bore prescribed; H replaces the case's
``[mesh] size_tooth_mm``). Prints our time (the whole `run_verification`: mesh from cache,
assembly, factorization, both stages, stresses), then ccx's wall time (deck already written),
the ratio, the largest per-tooth force difference and how deep each code's deformed
tooth-face nodes sit inside the circular spline:
- with gap elements on the slave nodes (`swg crosscheck`'s default, the same discretisation
  of the contact as ours, so equal accuracy when the forces agree): each pass of
  `verify.ccx_gap_passes` from our solution, the ratio against ccx's first pass (the time ccx
  needs when handed a linearisation state as good as the answer: a lower bound of its cost)
  and against all passes;
- with face-to-face penalty contact at each penalty factor F (slope F x E / h; default 50,
  the export's; none with ``--penalty-factor`` and no value): another discretisation, more
  accurate and slower as F grows.
"""
from __future__ import annotations

import argparse
import os
import re
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "2")

import numpy as np  # noqa: E402

from verify.abaqus import PENALTY_FACTOR, write_deck  # noqa: E402
from verify.case import read_case  # noqa: E402
from verify.ccx import ccx_executable, read_dat, read_frd, run_ccx  # noqa: E402
from verify.ccx_gap_passes import run_gap_passes  # noqa: E402
from verify.crosscheck_command import ToothComparison, compare, model_displacement_mm, output_sets  # noqa: E402
from verify.export_command import tooth_groups  # noqa: E402
from verify.gap_command import positive_float  # noqa: E402
from verify.model import build_model  # noqa: E402
from verify.run import run_verification  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0], allow_abbrev=False)
    p.add_argument("case", nargs="?", help="case file (default: the small case, bore prescribed)")
    p.add_argument("--penalty-factor", type=positive_float, nargs="*", default=[PENALTY_FACTOR])
    p.add_argument("--size-tooth-mm", type=positive_float, default=None)
    args = p.parse_args(argv)
    if ccx_executable() is None:
        print("bench/crosscheck.py: ccx not on PATH (apt-get install calculix-ccx)")
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        if args.case:
            text = Path(args.case).read_text()
        else:
            text = ((ROOT / "cases" / "small_m03_z100.toml").read_text()
                    + '\n[verify]\nwave_generator = "prescribed"\n')
        if args.size_tooth_mm is not None:
            text, count = re.subn(r"(?m)^size_tooth_mm\s*=.*$", f"size_tooth_mm = {args.size_tooth_mm}", text)
            if count != 1:
                print("bench/crosscheck.py: --size-tooth-mm needs one size_tooth_mm line in the case's [mesh]")
                return 2
        case_file = Path(tmp) / (Path(args.case).name if args.case else "small_prescribed.toml")
        case_file.write_text(text)
        case = read_case(case_file)
        cache = ROOT / "results" / ".cache"
        run_verification(case, cache_dir=cache)                      # warm the mesh cache
        t0 = time.perf_counter()
        v = run_verification(case, cache_dir=cache)
        ours_s = time.perf_counter() - t0
        model = build_model(v.pair, v.mesh, v.settings, v.extent, 0.0, v.mesh_report.plane_strain)
        nodes, elements = output_sets(v)
        print(f"{case.name}: {v.mesh.n_dofs:,} DOF; ours {ours_s:.1f} s (contact "
              f"{v.timings_s.get('contact_s', np.nan):.1f} s)", flush=True)
        gaps = run_gap_passes(model, Path(tmp) / f"{case.name}_gaps.inp", model_displacement_mm(v),
                              groups=tooth_groups(model), print_elements=elements, print_nodes=nodes)
        rows = compare(v, model, gaps.layout, gaps.dat, gaps.u_ccx_mm)
        passes = ", ".join(f"{p.ccx_s:.1f} s (moved {p.change_mm * 1e3:.4f} um)" for p in gaps.passes)
        print(f"gap elements, passes {passes}: ratio ccx / ours = {gaps.passes[0].ccx_s / ours_s:.2f} (first pass), "
              f"{gaps.ccx_s / ours_s:.2f} (all); {_accuracy(rows)}", flush=True)
        for factor in args.penalty_factor:
            deck = Path(tmp) / f"{case.name}_{factor:g}.inp"
            layout = write_deck(model, deck, groups=tooth_groups(model), print_elements=elements, print_nodes=nodes,
                                penalty_factor=factor)
            run = run_ccx(deck, threads=2)
            frd = read_frd(deck.with_suffix(".frd"), layout.n_nodes)
            rows = compare(v, model, layout, read_dat(deck.with_suffix(".dat")), frd.disp[max(frd.disp)])
            print(f"penalty {factor:g} E / h ({len(layout.pairs)} contact pairs): ccx {run.wall_s:.1f} s on 2 threads, "
                  f"ratio ccx / ours = {run.wall_s / ours_s:.2f}; {_accuracy(rows)}", flush=True)
    return 0


def _accuracy(rows: list[ToothComparison]) -> str:
    """The largest per-tooth force and fillet-stress differences and the node penetrations."""
    f_max = max(r.force_ours_n for r in rows)
    s_max = np.nanmax([r.fillet_ours_mpa for r in rows])
    force = max(abs(r.force_ccx_n - r.force_ours_n) / max(r.force_ours_n, 0.1 * f_max) for r in rows)
    stress = np.nanmax([abs(r.fillet_ccx_mpa - r.fillet_ours_mpa) / max(r.fillet_ours_mpa, 0.1 * s_max) for r in rows])
    return (f"largest per-tooth force difference {100.0 * force:.2f} % (of max(F, 0.1 F_max)), fillet von Mises "
            f"{100.0 * stress:.2f} %; tooth-face nodes inside the circular spline: ours "
            f"{max(r.penetration_ours_um for r in rows):.3f} um, ccx {max(r.penetration_ccx_um for r in rows):.3f} um; "
            f"tip-rounding indentation of the faces: ours {max(r.indentation_ours_um for r in rows):.3f} um, ccx "
            f"{max(r.indentation_ccx_um for r in rows):.3f} um")


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
