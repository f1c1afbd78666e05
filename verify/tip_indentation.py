"""How deep the circular-spline tip roundings reach into the deformed flexspline faces.

The flexspline's contact rows sit on its surface nodes (or, with `contact_constraint =
"weighted"`, on mean gaps per face corner). A tip rounding of the circular spline smaller than
those faces (radius 0.03 mm under 0.09 mm faces on the seed) can press into a face between its
nodes while every such row's gap is still positive: the gap grows as s^2 / (2 rho) away from the
rounding, s the distance along the face. The rounding rows (below) hold the roundings; this
check looks from the other side and measures what is left. Points on every
tip rounding of the circular spline in the mesh's angular extent (`POINTS_PER_ROUNDING` along
each arc, at `HEIGHTS` heights through the slice) are projected on the deformed flexspline tooth faces (`fe.contact.
MasterSurface`: the closest point on the curved P2 faces, signed distance d positive outside the
flexspline); the indentation of a flexspline tooth is max(0, -d) over the points whose foot lies
on its faces (mm). A resolved contact has no indentation; the rows' tolerance is 1e-7 mm.

`rounding_rows` gives the contact model ([verify] rounding_rows) points on the same arcs,
`ROW_SPACING_MM` apart along each and at heights half a tooth-face edge apart through the
model's width (both ends included), to hold outside the faces as contact rows: the check's
points (other spacing, other heights) then test those rows rather than repeat them. The
roundings are theirs (`RoundingCover`): a flexspline node whose foot on the circular spline
lies on a rounding leaves it to them once they take part.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

import fe
from common.rotation import rotate_xy
from fe.contact.master import MasterSurface
from gear.gap import MeshingPair
from gear.kinematics import circular_spline_rotation_rad
from mesh import TOOTH_FACE_TAGS

POINTS_PER_ROUNDING = 61
HEIGHTS = 3
#: Spacing of the contact rows' points along a rounding (mm): the sagitta of a rounding of
#: radius rho between two of them, ROW_SPACING_MM^2 / (8 rho), is 0.03 um for rho = 0.03 mm.
ROW_SPACING_MM = 0.0025
#: Points farther than this outside the flexspline faces (mm) are not near any contact (points
#: inside count at any depth).
NEAR_MM = 0.02


def rounding_points(pair: MeshingPair, wg_angle_rad: float, theta_range_rad: tuple[float, float],
                    per_rounding: int = POINTS_PER_ROUNDING) -> np.ndarray:
    """Points (k, 2) in mm on the circular-spline tip roundings at polar angles in
    `theta_range_rad` (the mesh's extent: a rounding beyond a symmetry cut belongs to the mirror
    image, which is not meshed), `per_rounding` evenly along each arc, turned as at
    wave-generator angle `wg_angle_rad`; none for sharp tips (tip_rounding_coef = 0)."""
    circular = pair.circular
    rounding = circular.tip_rounding
    if rounding is None:
        return np.zeros((0, 2))
    arc = rounding.evaluate(np.linspace(0.0, 1.0, per_rounding))
    edges = np.vstack([arc, arc * [1.0, -1.0]])              # both sides of space 0 (mirror about x)
    pitch = circular.pitch_angle_rad
    turn = circular_spline_rotation_rad(pair.design, wg_angle_rad)
    lo, hi = theta_range_rad
    spaces = np.arange(np.floor((lo - turn) / pitch) - 1, np.ceil((hi - turn) / pitch) + 2)
    points = np.vstack([rotate_xy(edges, k * pitch + turn) for k in spaces])
    theta = np.arctan2(points[:, 1], points[:, 0])
    return points[(theta >= lo) & (theta <= hi)]


def tip_indentation_mm(pair: MeshingPair, mesh: fe.TetMesh, u: np.ndarray, wg_angle_rad: float) -> dict[int, float]:
    """Deepest indentation (mm, >= 0) of a circular-spline tip rounding into each flexspline
    tooth of the mesh (keys: the mesh's `tooth` index), at displacement `u` (n_dofs,) mm."""
    tags = tuple(t for t in TOOTH_FACE_TAGS if t in mesh.face_tags)
    theta = np.arctan2(mesh.points[:, 1], mesh.points[:, 0])
    points_xy = rounding_points(pair, wg_angle_rad, (float(theta.min()), float(theta.max())))
    out = {int(k): 0.0 for k in np.unique(np.asarray(mesh.cell_data["tooth"], dtype=int))}
    if points_xy.size == 0:
        return out
    z = mesh.points[:, 2]
    heights = np.linspace(z.min(), z.max(), HEIGHTS + 2)[1:-1]
    points = np.vstack([np.column_stack([points_xy, np.full(len(points_xy), h)]) for h in heights])
    projection = MasterSurface(mesh, tags).project(points, u)
    near = projection.distance <= NEAR_MM
    foot_rest = np.einsum("kb,kbi->ki", projection.shape[near], mesh.points[projection.face_nodes[near]])
    pitch_f = 2.0 * np.pi / pair.design.teeth_flexspline
    tooth = np.round(np.arctan2(foot_rest[:, 1], foot_rest[:, 0]) / pitch_f).astype(int)
    depth = np.maximum(0.0, -projection.distance[near])
    for k, d in zip(tooth, depth):
        if int(k) in out:
            out[int(k)] = max(out[int(k)], float(d))
    return out


class RoundingCover:
    """Whether feet (k, 3) mm on the circular spline lie on one of its tip roundings: within
    one row spacing, in the section plane, of the rows' points `points_xy` (k, 2) mm (the
    circular spline is prismatic along z)."""

    def __init__(self, points_xy: np.ndarray) -> None:
        self._tree = cKDTree(points_xy)

    def __call__(self, feet_mm: np.ndarray) -> np.ndarray:
        return self._tree.query(np.asarray(feet_mm)[:, :2])[0] <= ROW_SPACING_MM


@dataclass(frozen=True)
class RoundingRows:
    """The contact rows on the circular-spline tip roundings (`fe.contact.ContactPair`'s
    obstacle_points_mm, obstacle_point_area_mm2, obstacle_point_cover)."""

    points_mm: np.ndarray           # (k, 3)
    point_area_mm2: float           # the share of the rounding surface each point stands for
    cover: RoundingCover


def rounding_rows(pair: MeshingPair, mesh: fe.TetMesh, tags: tuple[str, ...], wg_angle_rad: float
                  ) -> RoundingRows | None:
    """Contact-row points on the circular-spline tip roundings over the extent of the faces
    `tags` of `mesh`, the share of the rounding surface each stands for, and the roundings
    they hold; None for sharp tips or no rounding in the extent."""
    faces = np.vstack([mesh.faces(t) for t in tags])
    x = mesh.points[np.unique(faces)]
    theta = np.arctan2(x[:, 1], x[:, 0])
    rounding = pair.circular.tip_rounding
    if rounding is None:
        return None
    per_rounding = int(np.ceil(rounding.length_mm / ROW_SPACING_MM)) + 1
    xy = rounding_points(pair, wg_angle_rad, (float(theta.min()), float(theta.max())), per_rounding)
    if len(xy) == 0:
        return None
    corners = mesh.points[faces[:, :3]]
    edge = float(np.median(np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2)))
    z0, z1 = float(x[:, 2].min()), float(x[:, 2].max())
    heights = np.linspace(z0, z1, max(2, int(np.ceil((z1 - z0) / (0.5 * edge))) + 1))
    points = np.vstack([np.column_stack([xy, np.full(len(xy), h)]) for h in heights])
    step_z = (z1 - z0) / (heights.size - 1)
    return RoundingRows(points, rounding.length_mm / (per_rounding - 1) * step_z, RoundingCover(xy))
