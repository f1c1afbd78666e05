"""Linear tetrahedralisation of the half-pitch prism with pytetwild.

The closed input surface is the outline polygon extruded from z = 0 to z = w,
with chords short enough (sagitta s = c^2 / (8 R) well below the envelope)
that the polygon is as exact as the envelope needs.  pytetwild's ``epsilon``
is relative to the bounding-box diagonal D, so the absolute envelope e (mm)
is passed as e / D.

Target edge length (sizing field, on a background tetrahedral grid):

    h(r) = h_rim + (h_tooth - h_rim) * clip((r - r_bore) / (r_root - r_bore), 0, 1)

i.e. h_tooth over the whole tooth (tip, flank, fillet, root) and a linear
ramp to h_rim at the bore.

pytetwild resets SIGINT (and SIGTERM) to the default action; the handlers in place before
the call are restored when it returns, so Ctrl-C and SIGTERM afterwards still reach Python
(and clean up) instead of killing the process.
"""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
import threading
import warnings
from collections.abc import Iterator

import numpy as np
import pytetwild
import pyvista as pv
from pyvista.core.errors import PyVistaDeprecationWarning

from .outline import HalfPitchOutline

CHORD_SAGITTA_FRACTION = 0.05
"""Input-polygon chord sagitta as a fraction of the envelope."""


def prism_surface(outline: HalfPitchOutline, width_mm: float, envelope_mm: float,
                  max_chord_mm: float) -> pv.PolyData:
    """Closed, outward-oriented triangulated prism over the outline (mm).

    Chord length c = min(max_chord, sqrt(8 R_min s)) with R_min = 0.05 mm a
    lower bound of the fillet radius and s = CHORD_SAGITTA_FRACTION * envelope.
    """
    chord = min(max_chord_mm, np.sqrt(8.0 * 0.05 * CHORD_SAGITTA_FRACTION * envelope_mm))
    ring = outline.sample(chord)
    n = len(ring)
    bottom = np.column_stack([ring, np.zeros(n)])
    top = np.column_stack([ring, np.full(n, width_mm)])
    cap = pv.PolyData(top, faces=np.concatenate([[n], np.arange(n)])).triangulate()
    cap_tri = cap.faces.reshape(-1, 4)[:, 1:]
    i = np.arange(n)
    j = (i + 1) % n
    side = np.vstack([np.column_stack([i, j, n + j]), np.column_stack([i, n + j, n + i])])
    tris = np.vstack([cap_tri[:, ::-1], n + cap_tri, side])
    faces = np.column_stack([np.full(len(tris), 3), tris]).ravel()
    return pv.PolyData(np.vstack([bottom, top]), faces=faces)


def sizing_grid(outline: HalfPitchOutline, width_mm: float, size_tooth_mm: float,
                size_rim_mm: float) -> pv.UnstructuredGrid:
    """Background tetrahedral grid with the target edge length h(r) as point data."""
    h = outline.half_pitch_rad
    lo = np.array([outline.r_bore_mm * np.cos(h), 0.0, 0.0]) - size_tooth_mm
    hi = np.array([outline.r_tip_mm, outline.r_tip_mm * np.sin(h), width_mm]) + size_tooth_mm
    dims = np.maximum(3, np.ceil((hi - lo) / size_tooth_mm).astype(int) + 1)
    grid = pv.ImageData(dimensions=dims, spacing=(hi - lo) / (dims - 1), origin=lo)
    tets = grid.triangulate()
    r = np.hypot(tets.points[:, 0], tets.points[:, 1])
    s = np.clip((r - outline.r_bore_mm) / (outline.r_root_mm - outline.r_bore_mm), 0.0, 1.0)
    tets.point_data["size"] = size_rim_mm + (size_tooth_mm - size_rim_mm) * s
    return tets


@contextlib.contextmanager
def _scratch_directory() -> Iterator[None]:
    """Run inside a temporary working directory: fTetWild writes __tracked_surface.stl there."""
    previous = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="swg-tetwild-") as scratch:
        os.chdir(scratch)
        try:
            yield
        finally:
            os.chdir(previous)


@contextlib.contextmanager
def _kept_signal_handlers() -> Iterator[None]:
    """Restore the SIGINT and SIGTERM handlers on exit (only the main thread can set them)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in saved.items():
            if handler is not None:              # None: set outside Python, cannot be restored
                signal.signal(sig, handler)


_threads = 0


def set_tetwild_threads(count: int) -> None:
    """Threads pytetwild may use in this process (0: all cores, the default). A background
    process meshing beside a running solve takes 1: with all cores, pytetwild's threads waited on
    the busy core and a piece took 34 s instead of 5-10 s (small case, level 2)."""
    global _threads
    _threads = int(count)


def tetrahedralize_piece(outline: HalfPitchOutline, width_mm: float, size_tooth_mm: float,
                         size_rim_mm: float, envelope_mm: float,
                         num_opt_iter: int) -> tuple[np.ndarray, np.ndarray]:
    """pytetwild tetrahedra of the half-pitch prism: points (n, 3) mm, cells (m, 4) VTK order."""
    surface = prism_surface(outline, width_mm, envelope_mm, size_tooth_mm / 4.0)
    diag = float(np.linalg.norm(np.ptp(surface.points, axis=0)))
    with warnings.catch_warnings(), _scratch_directory(), _kept_signal_handlers():
        warnings.simplefilter("ignore", PyVistaDeprecationWarning)  # pytetwild 0.4.2's accessor
        grid = pytetwild.tetrahedralize_pv(
            surface, edge_length_abs=size_rim_mm, epsilon=envelope_mm / diag,
            num_opt_iter=num_opt_iter, num_threads=_threads, sizing_field=sizing_grid(
                outline, width_mm, size_tooth_mm, size_rim_mm), sizing_field_scalars="size")
    cells = grid.cells_dict[pv.CellType.TETRA].astype(np.int64)
    return np.asarray(grid.points, dtype=float), cells
