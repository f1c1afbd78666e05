"""`swg verify` wall time on a case: cold, with the mesh cached, and the one-level quick mode.

Runs, one after the other in the same run (default case: the seed):

1. cold: a new output folder, so every mesh level is meshed anew (all levels);
2. cached: the same folder again, the meshes read from its cache (all levels);
3. quick: `--levels 1` on the cached mesh (no error bars).

Prints each wall time, the ratios against the targets of the verdict issue (all levels in at
most 180 s cold and 90 s cached, on 2 cores) and the price of the error bar, cached all levels /
cached one level, both measured here. Also each run's exit code (1 is a margin that fails, the
design's verdict, not an error).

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


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case", nargs="?", default=str(ROOT / "cases" / "seed_m03_z170.toml"))
    case = Path(p.parse_args().case).resolve()
    with tempfile.TemporaryDirectory(prefix="swg-bench-verify-") as tmp:
        out = Path(tmp)
        cold, rc_cold = timed_verify(case, out)
        cached, rc_cached = timed_verify(case, out)
        quick, rc_quick = timed_verify(case, out, "--levels", "1")
    print(f"{case.name}: cold {cold:.0f} s (exit {rc_cold}), cached {cached:.0f} s (exit {rc_cached}), "
          f"--levels 1 {quick:.0f} s (exit {rc_quick})")
    print(f"cold / target {TARGET_COLD_S:.0f} s = {cold / TARGET_COLD_S:.2f}; "
          f"cached / target {TARGET_CACHED_S:.0f} s = {cached / TARGET_CACHED_S:.2f} (goal <= 1)")
    print(f"error bar price: cached all levels / cached one level = {cached / quick:.2f}")


if __name__ == "__main__":
    main()
