"""ccx on a gap-element deck, relinearised at its own result until the result stands still.

A gap-element deck (`verify.abaqus`, contact="nodes") replaces each rigid obstacle by its
tangent planes at a linearisation state u* (`verify.abaqus_gaps`); the gap then errs by
about s^2 / (2 R) where a node ends a distance s from where it was linearised (R the
obstacle's radius of curvature there). Pass 0 linearises at a start (our solution); pass
k + 1 at ccx's result of pass k. The passes stop when the largest nodal displacement change
of a pass, max |u_k - u*_k|, is at most `change_tol_mm`: its result is then ccx's solution of
the exact obstacles to within change^2 / (2 R) in the gaps (1e-4 mm moved on the small case's
0.09 mm rounding: 6e-8 mm), whatever the start, and so does not depend on our solver.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .abaqus import DeckLayout, write_deck
from .ccx import DatResults, read_dat, read_frd, run_ccx
from .model import FEModel

CHANGE_TOL_MM = 1e-4
"""A pass whose displacement moved at most this (mm) from its linearisation state ends the passes."""
MAX_PASSES = 3


@dataclass(frozen=True)
class GapPass:
    """One ccx run: its wall time (s) and the largest nodal displacement change from its
    linearisation state (mm)."""

    ccx_s: float
    change_mm: float


@dataclass(frozen=True)
class GapRun:
    """The last pass's deck layout, .dat results and ccx displacement (n_nodes, 3) mm; every
    pass; whether the last change is within the tolerance."""

    layout: DeckLayout
    dat: DatResults
    u_ccx_mm: np.ndarray
    passes: list[GapPass]
    converged: bool

    @property
    def ccx_s(self) -> float:
        """Total ccx wall time of the passes (s)."""
        return sum(p.ccx_s for p in self.passes)


def run_gap_passes(model: FEModel, deck: Path, start_mm: np.ndarray, *, groups: Mapping[str, np.ndarray],
                   print_elements: np.ndarray, print_nodes: np.ndarray, threads: int = 2,
                   change_tol_mm: float = CHANGE_TOL_MM, max_passes: int = MAX_PASSES,
                   progress: Callable[[str], None] | None = None) -> GapRun:
    """Run ccx on gap-element decks of `model` from the linearisation state `start_mm`
    (n_nodes, 3) mm of the model's mesh, written to `deck` (each pass overwrites it; module
    docstring). CcxError if a run fails."""
    n_nodes = model.mesh.n_nodes
    u_lin = np.asarray(start_mm, dtype=float).reshape(-1, 3)
    passes: list[GapPass] = []
    while True:
        layout = write_deck(model, deck, title=f"gap-element pass {len(passes)}", groups=groups, contact="nodes",
                            linearized_at_mm=u_lin, print_elements=print_elements, print_nodes=print_nodes)
        run = run_ccx(deck, threads=threads)
        frd = read_frd(deck.with_suffix(".frd"), layout.n_nodes)
        u_ccx = frd.disp[max(frd.disp)][:n_nodes]
        passes.append(GapPass(run.wall_s, float(np.nanmax(np.abs(u_ccx - u_lin)))))
        if progress is not None:
            progress(f"ccx pass {len(passes) - 1}: {run.wall_s:.1f} s, displacement moved "
                     f"{passes[-1].change_mm * 1e3:.4f} um from its linearisation state")
        converged = passes[-1].change_mm <= change_tol_mm
        if converged or len(passes) >= max_passes:
            return GapRun(layout, read_dat(deck.with_suffix(".dat")), u_ccx, passes, converged)
        u_lin = u_ccx
