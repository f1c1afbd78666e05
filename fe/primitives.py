"""Structured tetrahedral meshes of simple solids for verification.

Every hexahedral cell of a structured grid is split into six tetrahedra along its main
diagonal (Kuhn split); the split is the same in every cell, so neighbouring cells conform.
Meshes are built in a unit parameter cube and mapped to the solid; for P2 the midside nodes
are placed at the parameter midpoints before the mapping, so that on a cylinder they lie on
the exact arcs (isoparametric geometry).
"""
from __future__ import annotations

from itertools import permutations
from typing import Callable, Sequence

import numpy as np

from .errors import FEInputError
from .mesh import TetMesh, boundary_faces

_SIDES = ("xmin", "xmax", "ymin", "ymax", "zmin", "zmax")


def _check_divisions(divisions: Sequence[int]) -> tuple[int, int, int]:
    try:
        d = tuple(int(v) for v in divisions)
        ok = len(d) == 3 and all(v >= 1 for v in d) and all(float(v) == float(w) for v, w in zip(d, divisions))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise FEInputError("divisions", divisions, "three integers >= 1")
    return d


def _check_order(order: int) -> int:
    if order not in (1, 2):
        raise FEInputError("order", order, "1 or 2")
    return int(order)


def _kuhn_tets() -> np.ndarray:
    """Six positively oriented tets of the unit cube (vertex id = i + 2 j + 4 k)."""
    corner = np.array([[i, j, k] for k in (0, 1) for j in (0, 1) for i in (0, 1)], dtype=float)
    tets = []
    for p in permutations(range(3)):
        path = [0]
        bits = 0
        for axis in p:
            bits |= 1 << axis
            path.append(bits)
        x = corner[path]
        if np.linalg.det(x[1:] - x[0]) < 0:
            path[1], path[2] = path[2], path[1]
        tets.append(path)
    return np.array(tets, dtype=np.int64)


def _unit_grid(divisions: tuple[int, int, int]) -> tuple[np.ndarray, np.ndarray]:
    """P1 tetrahedral mesh of the unit cube: parameter points (n, 3) and cells (m, 4)."""
    nx, ny, nz = divisions
    axes = [np.linspace(0.0, 1.0, d + 1) for d in divisions]
    gz, gy, gx = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
    pts = np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()])
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    base = (i + (nx + 1) * (j + (ny + 1) * k)).ravel()
    offs = np.array([di + (nx + 1) * (dj + (ny + 1) * dk)
                     for dk in (0, 1) for dj in (0, 1) for di in (0, 1)], dtype=np.int64)
    cells = (base[:, None, None] + offs[_kuhn_tets()][None]).reshape(-1, 4)
    return pts, cells


def _param_mesh(divisions: tuple[int, int, int], order: int) -> TetMesh:
    """Unit-cube parameter mesh with the six side tags (P1 or straight P2)."""
    pts, cells = _unit_grid(divisions)
    mesh = TetMesh(pts, cells)
    if order == 2:
        mesh = mesh.to_p2()
    faces = boundary_faces(mesh.cells)
    corner_par = mesh.points[faces[:, :3]]
    tags = {}
    for axis in range(3):
        for side, value in ((0, 0.0), (1, 1.0)):
            on = np.all(np.abs(corner_par[:, :, axis] - value) < 1e-12, axis=1)
            tags[_SIDES[2 * axis + side]] = faces[on]
    mesh.face_tags = tags
    return mesh


def box(lengths_mm: Sequence[float], divisions: Sequence[int], order: int = 2,
        distort: float = 0.0, seed: int = 0) -> TetMesh:
    """Box [0, Lx] x [0, Ly] x [0, Lz] (mm) with face tags xmin, xmax, ymin, ymax, zmin, zmax.

    ``distort`` moves every interior corner node by a uniform random offset of up to
    ``distort`` times the local cell size per axis (and, for P2, interior midside nodes by a
    tenth of that, giving curved isoparametric elements); boundary nodes stay put.
    """
    try:
        lengths = np.asarray(lengths_mm, dtype=float).reshape(3)
        ok = bool(np.all(lengths > 0) and np.all(np.isfinite(lengths)))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise FEInputError("lengths_mm", lengths_mm, "three positive lengths in mm")
    div = _check_divisions(divisions)
    order = _check_order(order)
    if not (0.0 <= float(distort) <= 0.25):
        raise FEInputError("distort", distort, "a fraction of the cell size in [0, 0.25]")
    p1 = _param_mesh(div, 1)
    rng = np.random.default_rng(seed)
    h = 1.0 / np.asarray(div, dtype=float)
    _jitter(p1, float(distort) * h, rng)
    mesh = p1.to_p2() if order == 2 else p1
    if order == 2:
        _jitter(mesh, 0.1 * float(distort) * h, rng, only=np.arange(p1.n_nodes, mesh.n_nodes))
    mesh.points = mesh.points * lengths
    return mesh


def _jitter(mesh: TetMesh, amplitude: np.ndarray, rng: np.random.Generator,
            only: np.ndarray | None = None) -> None:
    """Move interior nodes (optionally restricted to ``only``) by uniform random offsets."""
    if not np.any(amplitude > 0):
        return
    interior = np.ones(mesh.n_nodes, dtype=bool)
    interior[boundary_faces(mesh.cells)] = False
    if only is not None:
        mask = np.zeros(mesh.n_nodes, dtype=bool)
        mask[only] = True
        interior &= mask
    idx = np.flatnonzero(interior)
    mesh.points[idx] += rng.uniform(-1.0, 1.0, (idx.size, 3)) * amplitude


def cylinder_sector(r_inner: float, r_outer: float, angle_rad: float | None, length: float,
                    divisions: Sequence[int], order: int = 2) -> TetMesh:
    """Hollow cylinder sector r_inner <= r <= r_outer, 0 <= theta <= angle, 0 <= z <= length.

    ``angle_rad=None`` (or >= 2 pi) gives the full ring. ``divisions`` = (radial, tangential,
    axial). Face tags: inner, outer, zmin, zmax and, for a sector, theta0 and theta1.
    P2 nodes lie on the exact circles.
    """
    try:
        ri, ro, ln = float(r_inner), float(r_outer), float(length)
    except (TypeError, ValueError) as exc:
        raise FEInputError("r_inner/r_outer/length", (r_inner, r_outer, length), "numbers in mm") from exc
    if not (0.0 < ri < ro):
        raise FEInputError("r_inner, r_outer", (r_inner, r_outer), "0 < r_inner < r_outer")
    if not ln > 0.0:
        raise FEInputError("length", length, "a positive length in mm")
    full = angle_rad is None or float(angle_rad) >= 2.0 * np.pi - 1e-12
    if not full and not float(angle_rad) > 0.0:
        raise FEInputError("angle_rad", angle_rad, "an angle in (0, 2 pi], or None for the full ring")
    angle = 2.0 * np.pi if full else float(angle_rad)
    div = _check_divisions(divisions)
    order = _check_order(order)
    if full and div[1] < 3:
        raise FEInputError("divisions[1]", div[1], ">= 3 tangential divisions for a full ring")
    par = _param_mesh(div, order)
    names = {"xmin": "inner", "xmax": "outer", "ymin": "theta0", "ymax": "theta1",
             "zmin": "zmin", "zmax": "zmax"}
    tags = {names[k]: v for k, v in par.face_tags.items()}
    mesh = _map(par, lambda p: _polar(p, ri, ro, angle, ln))
    mesh.face_tags = tags
    if full:
        mesh = _close_ring(mesh, par.points, div)
    return mesh


def _polar(p: np.ndarray, ri: float, ro: float, angle: float, ln: float) -> np.ndarray:
    r = ri + p[:, 0] * (ro - ri)
    t = p[:, 1] * angle
    return np.column_stack([r * np.cos(t), r * np.sin(t), p[:, 2] * ln])


def _map(par: TetMesh, fn: Callable[[np.ndarray], np.ndarray]) -> TetMesh:
    return TetMesh(fn(par.points), par.cells, dict(par.face_tags))


def _close_ring(mesh: TetMesh, par_points: np.ndarray, div: tuple[int, int, int]) -> TetMesh:
    """Merge the theta = 2 pi nodes into the theta = 0 nodes and drop theta0/theta1."""
    key = np.rint(par_points * 2.0 * np.asarray(div)).astype(np.int64)
    key[:, 1] %= 2 * div[1]
    # sorted by (z, theta, r): neighbouring nodes get close numbers (cache locality)
    _, first, inverse = np.unique(key[:, ::-1], axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    tags = {k: inverse[v] for k, v in mesh.face_tags.items() if k not in ("theta0", "theta1")}
    return TetMesh(mesh.points[first], inverse[mesh.cells], tags)
