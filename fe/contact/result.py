"""Results of a contact solve: pressures, gaps, forces, moments and residuals.

Sign conventions: forces and moments are those the obstacle exerts ON the body (N, N mm);
moments are taken about each pair's `moment_origin` with the forces applied at the
deformed node positions x + u. Pressure is the P1 field p = sum_a p_a phi_a (MPa),
interpolated to midside nodes; gap is the nodal signed distance d(x + u) (mm).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .surface import ContactSurfaces
from ..errors import FEInputError
from .obstacles import Obstacle

__all__ = ["ContactResiduals", "SurfaceResult", "ContactResult", "build_result", "compute_residuals"]

STATUS_OFF_SURFACE = -1
STATUS_OPEN = 0
STATUS_CONTACT = 1


@dataclass(frozen=True)
class ContactResiduals:
    """Residuals of the discrete contact conditions.

    max_penetration: max(0, -min_a g_a) over the row gaps (mm) - the enforced constraint;
    max_nodal_penetration: max(0, -min_I d_I) over all surface nodes (mm);
    max_active_gap: max |g_a| where lambda_a > 0 (mm);
    max_tensile_multiplier: max(0, -min lambda_a) (N);
    complementarity: max |lambda_a g_a| (N mm);
    normal_change: max |n_I(x + u) - n_I used for the forces| over loaded nodes (-).
    """

    max_penetration: float
    max_nodal_penetration: float
    max_active_gap: float
    max_tensile_multiplier: float
    complementarity: float
    normal_change: float

    def as_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


@dataclass(kw_only=True)
class SurfaceResult:
    """Per contact pair: point data (n_nodes,) and totals (obstacle None for a two-body pair).

    pressure (MPa, 0 off the surface), gap (mm, NaN off the surface), status (-1 off the
    surface, 0 open, 1 in contact), nodal_forces (n_nodes, 3) N; force (3,) N and moment
    (3,) N mm, also split by tag (tag_forces, tag_moments); the constraint rows (face
    corners, or every surface node with constraint="nodal"): row_nodes, multipliers (N),
    row_gap (row gap g_a, mm), row_pressure (MPa), row_area (A_a, mm^2: the row's share of
    the surface; 1 for springs).
    """

    name: str
    tags: tuple[str, ...]
    obstacle: Obstacle | None
    pressure: np.ndarray
    gap: np.ndarray
    status: np.ndarray
    nodal_forces: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    tag_forces: dict[str, np.ndarray]
    tag_moments: dict[str, np.ndarray]
    row_nodes: np.ndarray
    multipliers: np.ndarray
    row_gap: np.ndarray
    row_pressure: np.ndarray
    row_area: np.ndarray

    def point_data(self) -> dict[str, np.ndarray]:
        """Arrays for a VTU writer, prefixed with the pair name."""
        return {f"{self.name}:contact_pressure": self.pressure,
                f"{self.name}:contact_gap": self.gap,
                f"{self.name}:contact_status": self.status.astype(np.int32),
                f"{self.name}:contact_force": self.nodal_forces}


@dataclass(kw_only=True)
class ContactResult:
    """Outcome of `solve_contact` / `solve_contact_penalty`.

    u (n_dofs,) mm; surfaces by pair name; nodal_forces (n_nodes, 3) N and contact_load
    (n_dofs,) N of all pairs; total_force (3,) N; residuals; iterations (outer geometric
    updates), lcp_iterations (pivot steps, summed), n_candidates (rows with compliance
    columns), n_compliance_solves (right-hand sides solved for compliance columns),
    n_curvature_solves (right-hand sides of the curvature stiffness, `fe.contact_curvature`);
    timings (s) by phase; method "dual" or "penalty".
    """

    u: np.ndarray
    surfaces: dict[str, SurfaceResult]
    nodal_forces: np.ndarray
    contact_load: np.ndarray
    total_force: np.ndarray
    residuals: ContactResiduals
    iterations: int
    lcp_iterations: int = 0
    n_candidates: int = 0
    n_compliance_solves: int = 0
    n_curvature_solves: int = 0
    timings: dict[str, float] = field(default_factory=dict)
    method: str = "dual"

    def obstacle_totals(self, obstacle: Obstacle) -> tuple[np.ndarray, np.ndarray]:
        """Force (3,) N and moment (3,) N mm of one obstacle on the body, summed over its
        pairs (moments about each pair's moment_origin: give them the same origin)."""
        found = [s for s in self.surfaces.values() if s.obstacle is obstacle]
        if not found:
            raise FEInputError("obstacle", obstacle, "an obstacle of one of the contact pairs")
        return sum(s.force for s in found), sum(s.moment for s in found)

    def point_data(self) -> dict[str, np.ndarray]:
        """Point data of every pair plus the displacement (n_nodes, 3)."""
        out: dict[str, np.ndarray] = {"displacement": self.u.reshape(-1, 3)}
        for s in self.surfaces.values():
            out.update(s.point_data())
        return out


def compute_residuals(surfaces: ContactSurfaces, lam: np.ndarray, slot_gap: np.ndarray,
                      slot_normal: np.ndarray, used_normal: np.ndarray) -> ContactResiduals:
    """Residuals of multipliers lam (n_rows,) N against gaps/normals at the current u (row
    gaps include the compression of Winkler layers; nodal penetration counts the hard pairs, without spring or layer;
    rows handed over to obstacle points count as unloaded: their load moves to the points in the next step)."""
    g = surfaces.effective_gaps(slot_gap, lam)
    lam = np.where(surfaces.row_handed, 0.0, lam)
    loaded = np.abs(surfaces.weights.T @ lam) > 0.0
    active = lam > 0.0
    hard_gap = slot_gap[surfaces.slot_hard & surfaces.slot_on_body]
    return ContactResiduals(
        max_penetration=float(max(0.0, -g.min())),
        max_nodal_penetration=float(max(0.0, -hard_gap.min())) if hard_gap.size else 0.0,
        max_active_gap=float(np.abs(g[active]).max()) if active.any() else 0.0,
        max_tensile_multiplier=float(max(0.0, -lam.min())),
        complementarity=float(np.abs(lam * g).max()),
        normal_change=float(np.linalg.norm(slot_normal - used_normal, axis=1)[loaded].max())
        if loaded.any() else 0.0,
    )


def build_result(surfaces: ContactSurfaces, u: np.ndarray, lam: np.ndarray, used_normal: np.ndarray,
                 slot_gap: np.ndarray, residuals: ContactResiduals, **info) -> ContactResult:
    """Assemble a ContactResult; forces use the normals `used_normal` of the last solve."""
    mesh = surfaces.mesh
    n = mesh.n_nodes
    disp = u.reshape(-1, 3)
    total_nodal = np.zeros((n, 3))
    results: dict[str, SurfaceResult] = {}
    for _, s, rows, slots in surfaces.iter_pairs():
        lam_k, normal_k, body = lam[rows], used_normal[slots], s.on_body
        nodes = s.nodes[body]
        origin = np.asarray(s.pair.moment_origin)
        arm = np.vstack([mesh.points[nodes] + disp[nodes], np.zeros((0, 3)) if s.points is None else s.points]) - origin
        f_slot = (s.weights.T @ lam_k)[:, None] * normal_k
        all_slots = np.zeros((surfaces.n_slots, 3))
        all_slots[slots] = f_slot
        nodal = surfaces.slot_reactions(all_slots)          # with the master reactions of two bodies
        tag_forces, tag_moments = {}, {}
        for tag, w in s.tag_weights.items():
            f_tag = (w.T @ lam_k)[:, None] * normal_k
            tag_forces[tag] = f_tag.sum(axis=0)
            tag_moments[tag] = np.cross(arm, f_tag).sum(axis=0)
        p_slots, p_rows = s.pressure(lam_k)
        pressure = np.zeros(n)
        pressure[nodes] = p_slots[body]
        gap = np.full(n, np.nan)
        gap[nodes] = slot_gap[slots][body]
        status = np.full(n, STATUS_OFF_SURFACE, dtype=np.int8)
        loaded = np.abs(s.weights.T @ lam_k) > 0.0
        status[nodes] = np.where(loaded | (p_slots > 0.0), STATUS_CONTACT, STATUS_OPEN)[body]
        if s.n_points:                                  # faces pressed by obstacle points between nodes
            pressed = np.flatnonzero(np.abs(nodal).sum(axis=1) > 0.0)
            status[pressed[status[pressed] == STATUS_OPEN]] = STATUS_CONTACT
        results[s.pair.name] = SurfaceResult(
            name=s.pair.name, tags=s.pair.tags, obstacle=getattr(s.pair, "obstacle", None), pressure=pressure,
            gap=gap, status=status, nodal_forces=nodal, force=f_slot.sum(axis=0),
            moment=np.cross(arm, f_slot).sum(axis=0), tag_forces=tag_forces, tag_moments=tag_moments,
            row_nodes=s.row_nodes, multipliers=lam_k, row_gap=s.weights @ slot_gap[slots], row_pressure=p_rows,
            row_area=s.area)
        total_nodal += nodal
    return ContactResult(u=u, surfaces=results, nodal_forces=total_nodal,
                         contact_load=total_nodal.ravel(), total_force=total_nodal.sum(axis=0),
                         residuals=residuals, **info)
