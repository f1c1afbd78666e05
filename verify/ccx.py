"""Running CalculiX (ccx) on a deck and reading its results back.

Reader: our own, of the ASCII blocks we need. meshio reads neither the .frd nor the .dat,
and ccx2paraview (PyPI) converts whole .frd files to VTU for viewing, not to arrays by node
and step; the two formats are simple and fixed:
- .frd: `-4  DISP` / `-4  STRESS` blocks after a `100CL` header holding the total time; data lines
  ` -1` + node (I10) + values (E12.5, 6 significant digits), stresses SXX SYY SZZ SXY SYZ SZX
  (extrapolated by ccx from the integration points to the corner nodes of each element,
  midsides as corner means, and averaged over the elements at a node);
- .dat: `displacements (vx,vy,vz) for set ... and time t` (E13.6, 7 digits),
  `stresses (elem, integ.pnt.,sxx,syy,szz,sxy,sxz,syz) for set ...` at the integration
  points, and `statistics for slave set S, master set M and time t` whose first line of six
  numbers is the total force (fx, fy, fz) on the slave surface and its moment about the
  origin (the *CONTACT PRINT CF of a face-to-face pair), and `forces (fx,fy,fz) for set N
  and time t` with one line of the node and its force per node of set N (*NODE PRINT RF).
  Static steps of
  period 1 print the total time, so block time t belongs to step ceil(t); the last block of
  a step is its converged end state.

C3D10 in ccx: 4-point integration (the degree-2 rule, a = 0.1381966011250105, b = 1 - 3 a),
point k at the barycentric position with b on corner k - 1 in ccx's order given by
CCX_C3D10_POINTS (reference coordinates of `fe.elements.TET_NODES`).
Units: mm, N, MPa.
"""
from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

_A = 0.1381966011250105
_B = 1.0 - 3.0 * _A
CCX_C3D10_POINTS = np.array([[_A, _A, _A], [_B, _A, _A], [_A, _B, _A], [_A, _A, _B]])
"""Reference coordinates (xi, eta, zeta) of ccx's 4 integration points of C3D10, in its order."""
CCX_VOIGT = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
"""Tensor components of the .dat stress columns sxx, syy, szz, sxy, sxz, syz."""


class CcxError(RuntimeError):
    """ccx is missing, failed, or its results are not what the deck asked for."""


@dataclass(kw_only=True)
class CcxRun:
    """One ccx run: job path (without suffix), wall time (s), threads, and the log tail."""

    job: Path
    wall_s: float
    threads: int
    log_tail: str


def ccx_executable() -> str | None:
    """Path of ccx on PATH, or None."""
    return shutil.which("ccx")


def run_ccx(deck: str | Path, threads: int = 2, timeout_s: float | None = None) -> CcxRun:
    """Run ccx on `deck` (.inp) in its folder with OMP_NUM_THREADS = CCX_NPROC_EQUATION_SOLVER
    = `threads`; CcxError (one line) if ccx is missing, fails or reports an error."""
    exe = ccx_executable()
    if exe is None:
        raise CcxError("ccx not found on PATH (apt-get install calculix-ccx)")
    deck = Path(deck).resolve()
    job = deck.with_suffix("")
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), CCX_NPROC_EQUATION_SOLVER=str(threads),
               CCX_NPROC_STIFFNESS=str(threads))
    t0 = time.perf_counter()
    try:
        proc = subprocess.run([exe, "-i", job.name], cwd=job.parent, env=env, capture_output=True, text=True,
                              timeout=timeout_s, check=False)
    except subprocess.TimeoutExpired:
        raise CcxError(f"ccx did not finish within {timeout_s:.0f} s") from None
    wall = time.perf_counter() - t0
    log = proc.stdout + proc.stderr
    (job.parent / f"{job.name}.log").write_text(log, encoding="utf-8")
    errors = [line.strip() for line in log.splitlines() if "*ERROR" in line]
    if proc.returncode != 0 or errors or not deck.with_suffix(".frd").exists():
        reason = errors[0] if errors else f"exit code {proc.returncode}"
        raise CcxError(f"ccx failed on {deck.name}: {reason} (log: {job.name}.log)")
    return CcxRun(job=job, wall_s=wall, threads=threads, log_tail="\n".join(log.splitlines()[-5:]))


# -- .frd --------------------------------------------------------------------------------------
@dataclass(kw_only=True)
class FrdResults:
    """Nodal fields of a .frd by step (1-based), last increment of each step.

    disp[step] (n, 3) mm and stress[step] (n, 3, 3) MPa, indexed by deck node - 1 (NaN where
    a node has no value, e.g. rigid nodes without stress)."""

    disp: dict[int, np.ndarray] = field(default_factory=dict)
    stress: dict[int, np.ndarray] = field(default_factory=dict)


def _frd_values(line: str, count: int) -> tuple[int, list[float]]:
    node = int(line[3:13])
    return node, [float(line[13 + 12 * i:25 + 12 * i]) for i in range(count)]


def read_frd(path: str | Path, n_nodes: int) -> FrdResults:
    """DISP and STRESS blocks of an ASCII .frd for deck nodes 1..n_nodes."""
    out = FrdResults()
    step = 0
    kind: str | None = None
    block: dict[int, list[float]] = {}
    with open(path, encoding="ascii", errors="replace") as fh:
        for line in fh:
            if line.startswith("  100CL"):
                step = int(math.ceil(float(line.split()[2]) - 1e-9))
                continue
            if line.startswith(" -4"):
                name = line[5:11].strip()
                kind = name if name in ("DISP", "STRESS") else None
                block = {}
                continue
            if kind is None:
                continue
            if line.startswith(" -1"):
                node, values = _frd_values(line, 3 if kind == "DISP" else 6)
                block[node] = values
            elif line.startswith(" -3"):
                _store(out, kind, step, block, n_nodes)
                kind = None
    return out


def _store(out: FrdResults, kind: str, step: int, block: dict[int, list[float]], n_nodes: int) -> None:
    width = 3 if kind == "DISP" else 6
    arr = np.full((n_nodes, width), np.nan)
    nodes = np.array([k for k in block if k <= n_nodes], dtype=np.int64)
    if nodes.size:
        arr[nodes - 1] = np.array([block[k] for k in nodes])
    if kind == "DISP":
        out.disp[step] = arr
        return
    tensor = np.empty((n_nodes, 3, 3))
    for k, (i, j) in enumerate(((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (2, 0))):
        tensor[:, i, j] = tensor[:, j, i] = arr[:, k]
    out.stress[step] = tensor


# -- .dat --------------------------------------------------------------------------------------
@dataclass(kw_only=True)
class DatResults:
    """Printed results of a .dat by step (1-based), last increment of each step.

    disp[step]: {deck node: (3,) mm}; ip_stress[step]: {deck element: (4, 3, 3) MPa};
    contact_force[step]: {(slave, master) surface names (upper case): (3,) N on the slave},
    and {(node set name (upper case), ""): (3,) N} the summed reaction forces of a node set
    (*NODE PRINT RF; a gap-element deck's ground nodes, whose reaction is the force of their
    gaps on the body)."""

    disp: dict[int, dict[int, np.ndarray]] = field(default_factory=dict)
    ip_stress: dict[int, dict[int, np.ndarray]] = field(default_factory=dict)
    contact_force: dict[int, dict[tuple[str, str], np.ndarray]] = field(default_factory=dict)


_HEADER = re.compile(r"^\s*(displacements|stresses|statistics|forces)\b.*?time\s+(\S+)\s*$")
_NODE_SET = re.compile(r"for set\s+(\S+)\s+and time", re.IGNORECASE)
_SURFACES = re.compile(r"slave set\s+(\S+?),?\s+master set\s+(\S+)", re.IGNORECASE)


def read_dat(path: str | Path) -> DatResults:
    """Displacements, integration-point stresses and contact forces of a .dat (module docstring)."""
    out = DatResults()
    kind: str | None = None
    step = 0
    key: tuple[str, str] | None = None
    disp: dict[int, np.ndarray] = {}
    with open(path, encoding="ascii", errors="replace") as fh:
        for line in fh:
            head = _HEADER.match(line)
            if head:
                kind, step = head.group(1), int(math.ceil(float(head.group(2)) - 1e-9))
                if kind == "displacements":
                    disp = out.disp.setdefault(step, {})
                elif kind == "stresses":
                    out.ip_stress[step] = {}
                elif kind == "forces":
                    m = _NODE_SET.search(line)
                    key = (m.group(1).upper(), "") if m else None
                    if key is not None:
                        out.contact_force.setdefault(step, {})[key] = np.zeros(3)
                else:
                    m = _SURFACES.search(line)
                    key = (m.group(1).upper(), m.group(2).upper()) if m else None
                continue
            fields = line.split()
            if not fields or kind is None:
                continue
            try:
                values = [float(v) for v in fields]
            except ValueError:
                if kind != "statistics":       # its numbers follow a caption line
                    kind = None
                continue
            if kind == "displacements" and len(values) == 4:
                disp[int(values[0])] = np.array(values[1:])
            elif kind == "stresses" and len(values) == 8:
                element, point = int(values[0]), int(values[1])
                tensor = out.ip_stress[step].setdefault(element, np.zeros((4, 3, 3)))
                for k, (i, j) in enumerate(CCX_VOIGT):
                    tensor[point - 1, i, j] = tensor[point - 1, j, i] = values[2 + k]
            elif kind == "forces" and len(values) == 4 and key is not None:
                out.contact_force[step][key] += values[1:]
            elif kind == "statistics" and len(values) == 6 and key is not None:
                out.contact_force.setdefault(step, {})[key] = np.array(values[:3])
                kind = None
    return out
