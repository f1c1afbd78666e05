"""`swg verify` wall time on a case: cold, with the mesh cached, and the one-level quick mode.

Runs, one after the other in the same run (default case: the seed):

1. cold: a new output folder, so every mesh level is meshed anew (all levels);
2. cached: the same folder again, the meshes read from its cache (all levels);
3. quick: `--levels 1` on the cached mesh (no error bars).

Prints each wall time, the ratios against the targets of the verdict issue (all levels in at
most 180 s cold and 90 s cached, on 2 cores) and the price of the error bar, cached all levels /
cached one level, both measured here. Also each run's exit code (1 is a margin that fails, the
design's verdict, not an error), and a gauge of the machine timed before and after the runs
(`machine_gauge_s`: three fixed jobs that use nothing of swg), because a shared machine's speed
drifts: the same cached one-level run took 94 s on one stop's machine and 48 s on the one before,
and the gauge's memory job took 1.7 s and 0.7 s an hour apart; compare times with their gauge.

Run: .venv/bin/python bench/swg_verify.py [CASE]
(Not bench/verify.py: a script of that name would shadow the `verify` package for the other
bench scripts, which Python runs with bench/ first on the path.)
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

ROOT = Path(__file__).resolve().parents[1]
TARGET_COLD_S = 180.0
TARGET_CACHED_S = 90.0


def timed_verify(case: Path, out: Path, *extra: str) -> tuple[float, int]:
    """Wall seconds and exit code of `swg verify CASE --out OUT --quiet EXTRA`."""
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "verify.cli", "verify", str(case), "--out", str(out), "--quiet",
                           *extra], cwd=ROOT, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if proc.returncode not in (0, 1):
        sys.exit(f"swg verify failed (exit {proc.returncode}): {proc.stderr.strip()[-2000:]}")
    return elapsed, proc.returncode


def machine_gauge_s() -> dict[str, float]:
    """Seconds of three fixed jobs: memory bandwidth (ten scaled copies of 20M doubles, 160 MB
    each), a sparse direct solve (SuperLU on the 5-point Laplacian of a 400 x 400 grid) and the
    interpreter (10M steps of a Python loop)."""
    gauge = {}
    a = np.random.default_rng(0).random(20_000_000)
    start = time.perf_counter()
    for _ in range(10):
        b = 2.0 * a
    gauge["memory"] = time.perf_counter() - start
    del a, b
    line = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(400, 400))
    laplacian = (sp.kron(line, sp.identity(400)) + sp.kron(sp.identity(400), line)).tocsc()
    start = time.perf_counter()
    spla.splu(laplacian).solve(np.ones(laplacian.shape[0]))
    gauge["sparse solve"] = time.perf_counter() - start
    start = time.perf_counter()
    total = 0
    for i in range(10_000_000):
        total += i
    gauge["interpreter"] = time.perf_counter() - start
    return gauge


def _gauge_text(gauge: dict[str, float]) -> str:
    return ", ".join(f"{name} {seconds:.2f} s" for name, seconds in gauge.items())


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case", nargs="?", default=str(ROOT / "cases" / "seed_m03_z170.toml"))
    case = Path(p.parse_args().case).resolve()
    before = machine_gauge_s()
    with tempfile.TemporaryDirectory(prefix="swg-bench-verify-") as tmp:
        out = Path(tmp)
        cold, rc_cold = timed_verify(case, out)
        cached, rc_cached = timed_verify(case, out)
        quick, rc_quick = timed_verify(case, out, "--levels", "1")
    after = machine_gauge_s()
    print(f"{case.name}: cold {cold:.0f} s (exit {rc_cold}), cached {cached:.0f} s (exit {rc_cached}), "
          f"--levels 1 {quick:.0f} s (exit {rc_quick})")
    print(f"cold / target {TARGET_COLD_S:.0f} s = {cold / TARGET_COLD_S:.2f}; "
          f"cached / target {TARGET_CACHED_S:.0f} s = {cached / TARGET_CACHED_S:.2f} (goal <= 1)")
    print(f"error bar price: cached all levels / cached one level = {cached / quick:.2f}")
    print(f"machine gauge before: {_gauge_text(before)}; after: {_gauge_text(after)}")


if __name__ == "__main__":
    main()
