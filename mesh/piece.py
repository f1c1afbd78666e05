"""The half-pitch piece: pytetwild, boundary snapping, P2 nodes, quality gate.

The piece spans theta in [0, h], h = pi / Zf (tooth-centre plane to
space-centre plane), r from the bore to the tooth outline, z in [0, w].
Every extent of the rim is assembled from mirrored and rotated copies of it
(see :mod:`mesh.assemble`), so this is the only tetrahedralisation run.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from common.progress import Progress
from fe.elements import TET_EDGES
from fe.mesh import boundary_faces

from .errors import MeshQualityError
from .options import ResolvedOptions
from .outline import HalfPitchOutline
from .quadratic import to_quadratic
from .quality import p2_jacobian_ratio, scaled_jacobian
from .snap import classify_faces, snap_points
from .topology import locate_faces

P2_MIN_JACOBIAN_RATIO = 0.2
"""Smallest accepted det J / (6 V) of a curved element (1 for a straight one)."""
RETRY_OPT_FACTOR = 4
"""pytetwild optimisation passes of the retries, relative to the first attempt."""
RETRIES = 3
RETRY_ENVELOPE_FACTOR = 0.8
"""Envelope of retry k relative to the case's: RETRY_ENVELOPE_FACTOR ** k (a tighter envelope leaves
the snapping less to move; with the same envelope pytetwild returned the same two meshes on every
retry, the same element below the quality limit each time, in a CI run)."""


@dataclass(frozen=True)
class Piece:
    """Quadratic half-pitch piece in its own frame (mm).

    points (n, 3); cells (m, 10) VTK tetra10; faces (k, 6) outward boundary
    triangles, being local face ``face_local`` (fe.mesh.TET_FACES) of element
    ``face_elem``; face_code (k,) patch codes of :data:`mesh.outline.PATCH_NAMES`;
    tetwild_s the wall time of the pytetwild runs (s; with a retry, from the start of
    the first run to the end of the second).
    """

    points: np.ndarray
    cells: np.ndarray
    faces: np.ndarray
    face_elem: np.ndarray
    face_local: np.ndarray
    face_code: np.ndarray
    tetwild_s: float

    def arrays(self) -> dict[str, np.ndarray]:
        """The piece as named arrays (for the .npz cache)."""
        return {f.name: np.asarray(getattr(self, f.name)) for f in dataclasses.fields(self)}

    @classmethod
    def from_arrays(cls, a) -> "Piece":
        """Inverse of :meth:`arrays` (accepts an opened .npz)."""
        return cls(**{f.name: a[f.name] for f in dataclasses.fields(cls) if f.name != "tetwild_s"},
                   tetwild_s=float(a["tetwild_s"]))


def check_quality(points: np.ndarray, cells: np.ndarray, min_scaled_jacobian: float,
                  what: str) -> None:
    """Raise MeshQualityError if a corner tet has SJ below the limit or a P2 map folds."""
    sj = scaled_jacobian(points, cells)
    bad = np.flatnonzero(sj < min_scaled_jacobian)
    if bad.size:
        raise MeshQualityError(
            f"{what}: {bad.size} elements with scaled Jacobian below {min_scaled_jacobian} "
            f"(worst {sj.min():.3g} at element {int(np.argmin(sj))}); try a smaller "
            f"mesh.envelope_um or other mesh sizes")
    if cells.shape[1] == 10:
        ratio = p2_jacobian_ratio(points, cells)
        if ratio.min() < P2_MIN_JACOBIAN_RATIO:
            raise MeshQualityError(
                f"{what}: {int(np.sum(ratio < P2_MIN_JACOBIAN_RATIO))} curved elements with "
                f"det J / 6V below {P2_MIN_JACOBIAN_RATIO} (worst {ratio.min():.3g}); "
                f"refine mesh.size_tooth_mm")


def straighten_folded(points: np.ndarray, cells: np.ndarray, passes: int = 5) -> np.ndarray:
    """Points with the midside nodes of curved elements whose map folds (det J / 6V below
    `P2_MIN_JACOBIAN_RATIO`, e.g. one element edge spanning a tip rounding of a smaller radius)
    put back on their straight edges' midpoints; a straight P2 element is as valid as its
    corner tetrahedron. Those few boundary midside nodes leave the exact surface by up to the
    arc's sagitta over the edge: a warning says how many and how far (the mesh report's surface
    distances show it too)."""
    out = np.array(points, dtype=float)
    moved = np.zeros(0, dtype=np.int64)
    for _ in range(passes):
        bad = np.flatnonzero(p2_jacobian_ratio(out, cells) < P2_MIN_JACOBIAN_RATIO)
        if bad.size == 0:
            break
        mids = cells[bad, 4:]
        straight = 0.5 * (out[cells[bad][:, TET_EDGES[:, 0]]] + out[cells[bad][:, TET_EDGES[:, 1]]])
        shift = np.linalg.norm(out[mids] - straight, axis=2)
        out[mids.ravel()] = straight.reshape(-1, 3)
        moved = np.union1d(moved, mids.ravel()[shift.ravel() > 0.0])
    if moved.size:
        distance = np.linalg.norm(out[moved] - points[moved], axis=1).max()
        Progress("mesh").warn(f"{moved.size} midside nodes of folded curved elements put back on their straight "
                              f"edges (up to {1e3 * distance:.2f} um off the exact surface)")
    return out


def build_piece(outline: HalfPitchOutline, opts: ResolvedOptions) -> Piece:
    """Tetrahedralise, snap and lift to P2 the half-pitch piece; quality-checked.

    pytetwild runs are not reproducible and its optimisation stops after
    ``num_opt_iter`` passes; if the snapped piece fails the quality gate, it
    is redone up to RETRIES times with RETRY_OPT_FACTOR times as many passes and
    an envelope RETRY_ENVELOPE_FACTOR ** k times the case's (each retry logged on
    the ``swg.mesh`` logger) before the MeshQualityError is passed on.  The
    element sizes stay those asked for.  ``tetwild_s`` counts every run.
    """
    log = Progress("mesh")
    t0 = time.perf_counter()
    try:
        return _attempt(outline, opts, opts.num_opt_iter, opts.envelope_um, t0)
    except MeshQualityError as err:
        passes = RETRY_OPT_FACTOR * opts.num_opt_iter
        for retry in range(1, RETRIES + 1):
            envelope_um = opts.envelope_um * RETRY_ENVELOPE_FACTOR ** retry
            log.say(f"{err}; retry {retry}/{RETRIES} with {passes} optimisation passes, "
                    f"envelope {envelope_um:.3g} um")
            try:
                return _attempt(outline, opts, passes, envelope_um, t0)
            except MeshQualityError as again:
                err = again
        raise err


def _attempt(outline: HalfPitchOutline, opts: ResolvedOptions, num_opt_iter: int, envelope_um: float,
             t_start: float) -> Piece:
    """One pytetwild run (envelope in um), snapped, lifted and checked; ``t_start``: when the
    first run began."""
    from .tetwild import tetrahedralize_piece  # imports pyvista: only needed on a cache miss

    points, cells = tetrahedralize_piece(outline, opts.width_mm, opts.size_tooth_mm,
                                         opts.size_rim_mm, 1e-3 * envelope_um, num_opt_iter)
    tetwild_s = time.perf_counter() - t_start
    used = np.unique(cells)
    if len(used) != len(points):  # drop vertices no tetrahedron uses
        remap = np.full(len(points), -1, dtype=np.int64)
        remap[used] = np.arange(len(used))
        points, cells = points[used], remap[cells]
    faces = boundary_faces(cells)
    code = classify_faces(points, faces, outline, opts.width_mm)
    points = snap_points(points, faces, code, outline, opts.width_mm)
    check_quality(points, cells, opts.min_scaled_jacobian, "half-pitch piece after snapping")
    points, cells, faces = to_quadratic(points, cells, faces, code, outline)
    points = straighten_folded(points, cells)
    check_quality(points, cells, opts.min_scaled_jacobian, "half-pitch piece with P2 nodes")
    elem, local = locate_faces(cells, faces)
    return Piece(points, cells, faces, elem, local, code, tetwild_s)
