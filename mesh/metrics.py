"""Measurements of a finished mesh against the exact geometry.

* Distance of boundary nodes (corners and midside nodes) from their exact
  surface, per face tag.  Tooth tags (tip, flanks, root_fillet) are measured
  against the whole exact tooth surface (tip arc, tip rounding, flank, fillet
  and root; the rounding's faces are tagged "tip"): at a tangent junction a face tagged "root_fillet" may have a node on the flank
  within one element of the junction, which is exact but not "fillet".  Tooth
  nodes are first folded into the fundamental half pitch,
  theta' = min(t, 2h - t) with t = theta mod 2h.
* Elements across a line: L / l_mean, the line's length inside the material
  over the mean edge length of the tetrahedra it passes through.  (The raw
  count of pierced tetrahedra is about 3.7 L / l, the mean chord of a
  regular tetrahedron being 0.27 l, so it is not a layer count.)
"""

from __future__ import annotations

import numpy as np

from fe.elements import TET_EDGES
from fe.mesh import TetMesh

from .assemble import BORE_FACE_TAG, CUT_FACE_TAGS, END_FACE_TAGS, TIE_FACE_TAGS
from .outline import HalfPitchOutline

TOOTH_KINDS = ("tip", "flank", "fillet", "root")


def surface_distances_mm(mesh: TetMesh, outline: HalfPitchOutline, width_mm: float,
                         theta_range_rad: tuple[float, float],
                         interface_angles_rad: tuple[float, ...] = ()) -> dict[str, float]:
    """Max distance (mm) of the nodes of each face tag from that tag's exact surface; the tie
    faces of a graded ring from the nearest of its radial interface planes (angles in rad)."""
    out = {}
    h = outline.half_pitch_rad
    for tag, faces in mesh.face_tags.items():
        p = mesh.points[np.unique(faces)]
        r = np.hypot(p[:, 0], p[:, 1])
        theta = np.arctan2(p[:, 1], p[:, 0])
        if tag == BORE_FACE_TAG:
            d = np.abs(r - outline.r_bore_mm)
        elif tag == END_FACE_TAGS[0]:
            d = np.abs(p[:, 2])
        elif tag == END_FACE_TAGS[1]:
            d = np.abs(p[:, 2] - width_mm)
        elif tag in CUT_FACE_TAGS:
            a = theta_range_rad[CUT_FACE_TAGS.index(tag)]
            d = np.abs(-p[:, 0] * np.sin(a) + p[:, 1] * np.cos(a))
        elif tag in TIE_FACE_TAGS:
            a = np.asarray(interface_angles_rad)[:, None]
            d = np.abs(-p[:, 0] * np.sin(a) + p[:, 1] * np.cos(a)).min(axis=0)
        else:
            t = np.mod(theta, 2.0 * h)
            t = np.minimum(t, 2.0 * h - t)
            xy = np.column_stack([r * np.cos(t), r * np.sin(t)])
            dist = outline.distances(xy)
            cols = [i for i, c in enumerate(outline.curves) if c.kind in TOOTH_KINDS]
            d = dist[:, outline.patch_codes[cols]].min(axis=1)
        out[tag] = float(d.max())
    return out


def elements_across(points: np.ndarray, cells: np.ndarray, line: np.ndarray) -> float:
    """L / l_mean along the polyline samples ``line`` (s, 3), uniformly spaced (mm)."""
    corners = points[cells[:, :4]]
    near = np.all((corners.min(axis=1) <= line.max(axis=0) + 1e-9)
                  & (corners.max(axis=1) >= line.min(axis=0) - 1e-9), axis=1)
    cells = cells[near]  # only elements whose bounding box meets the line's
    p0 = points[cells[:, 0]]
    edges = np.stack([points[cells[:, k]] - p0 for k in (1, 2, 3)], axis=2)  # (m, 3, 3)
    inv = np.linalg.inv(edges)
    hit = np.zeros(len(cells), dtype=bool)
    inside_any = np.zeros(len(line), dtype=bool)
    for idx in np.array_split(np.arange(len(line)), max(1, len(line) // 256)):
        lam = np.einsum("mij,msj->msi", inv, line[idx][None, :, :] - p0[:, None, :])
        inside = np.all(lam >= -1e-12, axis=2) & (lam.sum(axis=2) <= 1.0 + 1e-12)
        hit |= inside.any(axis=1)
        inside_any[idx] = inside.any(axis=0)
    if not hit.any():
        return 0.0
    step = np.linalg.norm(line[1] - line[0])
    corners = points[cells[hit, :4]]
    length = np.linalg.norm(corners[:, TET_EDGES[:, 1]] - corners[:, TET_EDGES[:, 0]], axis=2)
    return float(inside_any.sum() * step / length.mean())


def tooth_and_rim_counts(points: np.ndarray, cells: np.ndarray, outline: HalfPitchOutline,
                         width_mm: float, samples: int = 500) -> tuple[float, float]:
    """(elements across the tooth, elements through the rim) of the half-pitch piece.

    Across the tooth: twice the value along the arc at 10, 50 and 90 % of the
    tooth height below the tip from theta = 0 to h (samples in the space are
    outside the material), minimum over the three radii.  Through the rim:
    the radial line r_bore..r_root at theta = h / 2.  All lines at z = w / 2.
    """
    h, z = outline.half_pitch_rad, 0.5 * width_mm
    theta = np.linspace(0.0, h, samples)
    across = []
    for f in (0.1, 0.5, 0.9):
        r = outline.r_tip_mm - f * (outline.r_tip_mm - outline.r_root_mm)
        arc = np.column_stack([r * np.cos(theta), r * np.sin(theta), np.full(samples, z)])
        across.append(2.0 * elements_across(points, cells, arc))
    a = 0.5 * h
    r = np.linspace(outline.r_bore_mm, outline.r_root_mm, samples)
    radial = np.column_stack([r * np.cos(a), r * np.sin(a), np.full(samples, z)])
    return min(across), elements_across(points, cells, radial)
