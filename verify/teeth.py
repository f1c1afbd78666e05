"""Tooth-by-tooth comparison of the FE contact state with the rigid-geometry gap model.

For each flexspline tooth k of the model (undeformed angle phi_k = 2 pi k / Z_f from the
major axis): the rigid clearance H(phi_k) of the gap model (None beyond the exit angle,
where the tooth is out of engagement), the FE gap after loading (smallest signed distance
of the tooth's surface nodes to the circular spline, deformed positions), the smallest
constraint-row gap (the gap the contact solver enforces: weighted over the faces around a
face corner by default, so a sharp tip corner node may sit inside by up to about a
micrometre while its row gap is 0), the contact force on the tooth (N, full face width),
and the elastic accommodation FE gap - H of an interference. Lengths in mm.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import fe
from fe.contact_result import SurfaceResult
from gear.gap import MeshingPair

from .model import TOOTH_TAGS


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

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def node_tooth_index(mesh: fe.TetMesh) -> np.ndarray:
    """Tooth index (n_nodes,) of every node on a tooth surface, -1 elsewhere (signed, so
    that tooth k sits at angle 2 pi k / Z_f as in the mesh's tooth_angle_deg)."""
    teeth = np.full(mesh.n_nodes, -1, dtype=np.int64)
    surface = np.zeros(mesh.n_nodes, dtype=bool)
    for tag in TOOTH_TAGS:
        if tag in mesh.face_tags:
            surface[mesh.tag_nodes(tag)] = True
    tooth = np.asarray(mesh.cell_data["tooth"], dtype=np.int64)
    owner = np.repeat(tooth, mesh.cells.shape[1])
    nodes = mesh.cells.ravel()
    teeth[nodes] = owner
    teeth[~surface] = -1
    return teeth


def compare_teeth(pair: MeshingPair, mesh: fe.TetMesh, surface: SurfaceResult,
                  width_scale: float) -> list[ToothRow]:
    """Rows for every tooth of the model; `width_scale` = face width / modelled width."""
    teeth = node_tooth_index(mesh)
    row_tooth = teeth[surface.row_nodes]
    indices = np.unique(teeth[teeth >= 0])
    phis = np.angle(np.exp(2j * np.pi * indices / pair.design.teeth_flexspline))    # wrapped to (-pi, pi]
    engaged = np.abs(phis) <= pair.exit_angle_rad()
    clearance = pair.corner_clearance_mm(phis).min(axis=1)
    rows = []
    for k, phi_wrapped, in_window, h in zip(indices, phis, engaged, clearance):
        nodes = np.flatnonzero(teeth == k)
        rigid = float(h) if in_window else None
        gaps = surface.gap[nodes]
        fe_gap = float(np.nanmin(gaps)) if np.isfinite(gaps).any() else float("nan")
        own_rows = surface.row_gap[row_tooth == k]
        row_gap = float(own_rows.min()) if own_rows.size else float("nan")
        force = float(np.linalg.norm(surface.nodal_forces[nodes].sum(axis=0))) * width_scale
        contact = bool(np.any(surface.multipliers[row_tooth == k] > 0.0))
        accommodation = None if rigid is None or rigid >= 0.0 else fe_gap - rigid
        rows.append(ToothRow(int(k), float(np.degrees(phi_wrapped)), rigid, fe_gap, row_gap, force, contact,
                             accommodation))
    return rows
