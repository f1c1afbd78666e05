"""Tooth-by-tooth comparison of the FE contact state with the rigid-geometry gap model.

For each flexspline tooth k of the model (angle phi_k = 2 pi k / Z_f - psi from the
wave-generator axis at angle psi): the rigid clearance H(phi_k) of the gap model (None beyond the exit angle,
where the tooth is out of engagement), the FE gap after loading (smallest signed distance
of the tooth's surface nodes to the circular spline, deformed positions), the smallest
constraint-row gap (the gap the contact solver enforces: the node's own with the default nodal
rows; with `contact_constraint = "weighted"` a mean over the faces around a face corner, so a
sharp tip corner node may sit inside by up to about a micrometre while its row gap is 0), the
contact force on the tooth (N, full face width),
the elastic accommodation FE gap - H of an interference, and how deep a circular-spline tip
rounding reaches into the tooth's deformed faces (`verify.tip_indentation`, 0 when the contact
is held). Lengths in mm.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import fe
from common.rotation import rotation_2d
from fe.contact.result import SurfaceResult
from gear.gap import MeshingPair
from mesh import TOOTH_FACE_TAGS


@dataclass(frozen=True)
class ToothRow:
    tooth: int
    phi_deg: float
    rigid_clearance_mm: float | None
    fe_gap_mm: float
    fe_row_gap_mm: float
    contact_force_n: float
    in_contact_fe: bool
    accommodation_mm: float | None
    tip_indentation_mm: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def node_tooth_index(mesh: fe.TetMesh) -> np.ndarray:
    """Tooth index (n_nodes,) of every node on a tooth surface, -1 elsewhere (signed, so
    that tooth k sits at angle 2 pi k / Z_f as in the mesh's tooth_angle_deg)."""
    teeth = np.full(mesh.n_nodes, -1, dtype=np.int64)
    surface = np.zeros(mesh.n_nodes, dtype=bool)
    for tag in TOOTH_FACE_TAGS:
        if tag in mesh.face_tags:
            surface[mesh.tag_nodes(tag)] = True
    tooth = np.asarray(mesh.cell_data["tooth"], dtype=np.int64)
    owner = np.repeat(tooth, mesh.cells.shape[1])
    nodes = mesh.cells.ravel()
    teeth[nodes] = owner
    teeth[~surface] = -1
    return teeth


def tooth_labels(indices: np.ndarray, teeth: int, wg_angle_rad: float, extent: str
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row label, angle phi from the major axis (rad, wrapped to (-pi/2, pi/2]) and the
    rotation (rad) that carries each model tooth into its row's frame.

    On the half ring a tooth beyond a quarter turn from the wave-generator axis is the cyclic
    image (turned by pi) of tooth k - Z_f / 2 on the other side of the axis, so the rows
    cover the engagement zone on both sides; the half teeth at the two cuts join in one row.
    """
    phi = np.angle(np.exp(1j * (2.0 * np.pi * indices / teeth - wg_angle_rad)))
    far = (np.abs(phi) > 0.5 * np.pi) if extent == "half" else np.zeros(indices.size, dtype=bool)
    labels = np.where(far, indices - teeth // 2, indices)
    phi = np.where(far, np.angle(np.exp(1j * (phi - np.pi))), phi)
    return labels, phi, np.where(far, -np.pi, 0.0)


def node_tooth_label(mesh: fe.TetMesh, node: int, teeth: int, wg_angle_rad: float, extent: str) -> int | None:
    """The row label (as in `tooth_labels`) of the tooth whose element holds `node`; None if
    no element does."""
    owner = np.flatnonzero((mesh.cells == node).any(axis=1))
    if owner.size == 0:
        return None
    k = np.array([int(mesh.cell_data["tooth"][owner[0]])])
    return int(tooth_labels(k, teeth, wg_angle_rad, extent)[0][0])


def mirror_completion(force: np.ndarray, tooth_angle_rad: float, cut_angles_rad: tuple[float, ...]) -> np.ndarray:
    """Force (3,) on a whole tooth from the half that a symmetry plane through its centre cuts
    off: F + M F with M the mirror about that plane (unchanged if no cut passes through it)."""
    for cut in cut_angles_rad:
        if abs(np.angle(np.exp(1j * (tooth_angle_rad - cut)))) < 1e-9:
            n = np.array([-np.sin(cut), np.cos(cut), 0.0])
            return 2.0 * force - 2.0 * n * (n @ force)
    return force


def row_forces(tooth_forces: dict[int, np.ndarray], teeth: int, wg_angle_rad: float, extent: str
               ) -> dict[int, tuple[float, np.ndarray]]:
    """Per row label: (phi (rad), whole-tooth force (3,) N) from the forces (3,) on each model
    tooth `k` (the keys): each turned into its row's frame (`tooth_labels`) and completed by its
    mirror image where a symmetry cut halves it (quarter ring)."""
    indices = np.array(sorted(tooth_forces))
    labels, phis, turns = tooth_labels(indices, teeth, wg_angle_rad, extent)
    cuts = (0.0, 0.5 * np.pi) if extent == "quarter" else ()
    rows: dict[int, tuple[float, np.ndarray]] = {}
    for k, label, phi, turn in zip(indices, labels, phis, turns):
        part = np.array(tooth_forces[int(k)], dtype=float)
        part[:2] = rotation_2d(turn) @ part[:2]
        phi0, total = rows.get(int(label), (float(phi), np.zeros(3)))
        rows[int(label)] = (phi0, total + mirror_completion(part, 2.0 * np.pi * k / teeth, cuts))
    return rows


def compare_teeth(pair: MeshingPair, mesh: fe.TetMesh, surface: SurfaceResult, width_scale: float,
                  wg_angle_rad: float = 0.0, extent: str = "quarter",
                  indentation_mm: dict[int, float] | None = None) -> list[ToothRow]:
    """Rows for every tooth of the model at wave-generator angle `wg_angle_rad` (rad);
    `width_scale` = face width / modelled width; extent "quarter" (symmetry planes at 0 and
    pi/2) or "half" (cyclic); `indentation_mm`: the tip indentation per model tooth (mm)."""
    teeth_f = pair.design.teeth_flexspline
    teeth = node_tooth_index(mesh)
    row_tooth = teeth[surface.row_nodes]
    indices = np.unique(teeth[teeth >= 0])
    labels, phis, _ = tooth_labels(indices, teeth_f, wg_angle_rad, extent)
    unique_labels, first = np.unique(labels, return_index=True)
    row_phis = phis[first]
    engaged = np.abs(row_phis) <= pair.exit_angle_rad()
    clearance = pair.corner_clearance_mm(row_phis).min(axis=1)        # one batch for all rows
    forces = row_forces({int(k): surface.nodal_forces[teeth == k].sum(axis=0) for k in indices}, teeth_f,
                        wg_angle_rad, extent)
    rows = []
    for label, phi, in_window, h in zip(unique_labels, row_phis, engaged, clearance):
        members = np.flatnonzero(labels == label)
        force = forces[int(label)][1]
        nodes = np.isin(teeth, indices[members])
        gaps = surface.gap[nodes]
        fe_gap = float(np.nanmin(gaps)) if np.isfinite(gaps).any() else float("nan")
        own = np.isin(row_tooth, indices[members])
        row_gap = float(surface.row_gap[own].min()) if own.any() else float("nan")
        contact = bool(np.any(surface.multipliers[own] > 0.0))
        rigid = float(h) if in_window else None
        accommodation = None if rigid is None or rigid >= 0.0 else fe_gap - rigid
        depth = max((indentation_mm or {}).get(int(k), 0.0) for k in indices[members])
        rows.append(ToothRow(int(label), float(np.degrees(phi)), rigid, fe_gap, row_gap,
                             float(np.linalg.norm(force)) * width_scale, contact, accommodation, depth))
    return rows
