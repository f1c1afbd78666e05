"""The graded ring against the ring meshed fine all round, in the same run.

Runs one verification level of a case (default: the seed) twice per round, alternating: on the
graded mesh of `swg verify` and with `[mesh] fine_sector_deg = 360` (every tooth fine). Both
share one cache, so the fine piece is the same and the engaged teeth have the same mesh: the
differences are the coarse teeth's. Prints per run the DOF, the time without meshing, the
largest tooth forces and stresses, and

    uniform / graded = verification time (without meshing) on the uniform ring / on the graded one
    largest relative difference of the tooth forces (teeth above 1 % of the largest force),
    of the maximum nodal von Mises stress and of the bulk mechanisms (root fillet, rim, bore)

Run: .venv/bin/python bench/grading.py [CASE] [--rounds 2]
"""
from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from verify.case import read_case  # noqa: E402
from verify.mechanisms import BULK_MECHANISMS  # noqa: E402
from verify.run import run_verification, verification_mesh_options  # noqa: E402
from verify.verdict import level_mechanisms  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case", nargs="?", default=str(ROOT / "cases" / "seed_m03_z170.toml"))
    p.add_argument("--rounds", type=int, default=2)
    args = p.parse_args()
    case = read_case(args.case)
    graded = verification_mesh_options(case, 1, None)
    variants = {"graded": graded, "uniform": dataclasses.replace(graded, fine_sector_deg=360.0)}
    cache = Path(tempfile.gettempdir()) / f"swg-bench-grading-{case.name}"
    times: dict[str, list[float]] = {name: [] for name in variants}
    results = {}
    for _ in range(args.rounds):
        for name, options in variants.items():
            v = run_verification(case, mesh_options=options, cache_dir=cache)
            t = v.timings_s
            times[name].append(t["total_s"] - t.get("mesh_s", 0.0))
            forces = {r.tooth: r.contact_force_n for r in v.critical.teeth}
            bulk = {m.mechanism: m.von_mises_mpa for m in level_mechanisms(v) if m.mechanism in BULK_MECHANISMS}
            results[name] = (forces, v.summary.max_nodal_mpa, bulk)
            shown = ", ".join(f"{k}: {f:.1f}" for k, f in forces.items() if f > 0.0)
            print(f"{name:>8}: {v.mesh.n_dofs:,} DOF (flexspline), {times[name][-1]:6.1f} s without meshing "
                  f"(contact {t['wave_generator_solve_s'] + t['contact_s']:.1f} s); max von Mises "
                  f"{v.summary.max_nodal_mpa:.1f} MPa; " + ", ".join(f"{k} {b:.1f}" for k, b in bulk.items())
                  + f" MPa; tooth forces [N] {shown}")
    (fg, sg, bg), (fu, su, bu) = results["graded"], results["uniform"]
    largest = max(fu.values())
    df = max(abs(fg[k] / f - 1.0) for k, f in fu.items() if f > 0.01 * largest)
    db = max(abs(bg[k] / bu[k] - 1.0) for k in bu)
    ratio = statistics.median(times["uniform"]) / statistics.median(times["graded"])
    print(f"uniform / graded = {ratio:.2f} (medians of {args.rounds}); differences: tooth forces {100 * df:.2f} %, "
          f"max von Mises {100 * abs(sg / su - 1.0):.2f} %, bulk mechanisms {100 * db:.2f} %")


if __name__ == "__main__":
    main()
