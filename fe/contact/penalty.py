"""Penalty solution of the same contact problem, as an independent cross-check only.

The row gaps g_a of `fe.contact.surface` are penalised: the pressure is
p_a = eps max(0, -g_a), the multiplier lambda_a = p_a A_a (N), eps in MPa/mm. Semismooth
Newton on the primal equilibrium K u = f + B(u) lambda(u): with the rows a in contact at
u_k (g_a < 0) and E = diag(eps A_a),

    (K + B E B^T) u_{k+1} = f - B E (g_k - B^T u_k),

refactored at every iteration (no compliance, no LCP), with a backtracking line search on
the potential energy 1/2 u.K u - f.u + sum_a eps A_a / 2 min(0, g_a)^2 (which stops the
contact set from cycling), until the contact set repeats and the displacement update is
below `tol_u_mm`. The penetration of the result is p/eps, so the
result approaches the exact one as eps grows. Obstacle points (`ContactPair.obstacle_points_mm`)
are rows from the start, and the node rows they cover (`ContactPair.obstacle_point_cover`) are
handed over to them anew at each Newton iteration (the first displacement is the unconstrained one).
"""
from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp

from .lcp import FEContactError
from .result import ContactResult, build_result, compute_residuals
from .surface import ContactSurfaces, Pair, RowKind
from ..errors import FEInputError
from ..mesh import TetMesh
from ..solvers import LinearSystem

__all__ = ["solve_contact_penalty"]


def _energy(system: LinearSystem, surfaces: ContactSurfaces, load: np.ndarray, eps: float):
    """Potential energy u -> 1/2 u.K u - f.u + sum_a eps A_a / 2 min(0, g_a(u))^2 (N mm)."""
    def energy(u: np.ndarray) -> float:
        g = surfaces.row_gaps(surfaces.evaluate(u)[0])
        pen = np.minimum(g, 0.0)
        return float(0.5 * u @ (system.K @ u) - load @ u
                     + 0.5 * eps * np.sum(surfaces.row_area * pen * pen))
    return energy


def solve_contact_penalty(mesh: TetMesh, system: LinearSystem, load: np.ndarray,
                          pairs: Sequence[Pair] | Pair, penalty_mpa_per_mm: float,
                          tol_u_mm: float = 1e-10, max_iterations: int = 50,
                          rows: RowKind = RowKind.WEIGHTED) -> ContactResult:
    """Penalty contact (cross-check of `fe.contact.solve_contact`); see module docstring.

    system supplies K, the constraints and the solver choice; it is not modified.
    """
    eps = float(penalty_mpa_per_mm)
    if not (np.isfinite(eps) and eps > 0.0):
        raise FEInputError("penalty_mpa_per_mm", penalty_mpa_per_mm, "a finite positive stiffness (MPa/mm)")
    load = np.asarray(load, dtype=float)
    if load.shape != (mesh.n_dofs,):
        raise FEInputError("load", f"shape {load.shape}", f"({mesh.n_dofs},) nodal forces in N")
    t_start = time.perf_counter()
    surfaces = ContactSurfaces(mesh, pairs, rows)
    u = system.solve(load)
    lam = np.zeros(surfaces.n_rows)
    previous: np.ndarray | None = None
    used_normal: np.ndarray | None = None
    energy = _energy(system, surfaces, load, eps)
    for iteration in range(1, max_iterations + 1):  # noqa: B007 (the count is reported)
        surfaces.wake_points(u, np.inf)         # obstacle points take part from the start here
        e_u = energy(u)                          # with the rows handed over at u
        slot_gap, slot_normal = surfaces.evaluate(u)
        g = surfaces.row_gaps(slot_gap)
        contact = np.flatnonzero(g < 0.0)
        b = surfaces.force_operator(slot_normal, contact)
        e = sp.diags(eps * surfaces.row_area[contact])
        penalised = LinearSystem(system.K + (b @ e @ b.T), system.constraints,
                                 solver=system.solver, points=mesh.points)
        direction = penalised.solve(load - b @ (e @ (g[contact] - b.T @ u))) - u
        penalised.release()
        alpha, e_new = 1.0, energy(u + direction)
        # a step below the displacement tolerance changes the energy by less than its round-off
        tiny = float(np.max(np.abs(direction))) <= tol_u_mm
        while not tiny and e_new > e_u + 1e-12 * abs(e_u) and alpha >= 1e-3:
            alpha *= 0.5
            e_new = energy(u + alpha * direction)
        u_new = u + alpha * direction
        lam = np.zeros(surfaces.n_rows)
        lam[contact] = -(e @ (g[contact] + b.T @ (u_new - u)))
        step = float(np.max(np.abs(u_new - u)))
        u, e_u, used_normal = u_new, e_new, slot_normal
        full_step = alpha == 1.0
        if previous is not None and np.array_equal(previous, contact) and full_step and step <= tol_u_mm:
            break
        previous = contact
    else:
        raise FEContactError(f"penalty contact not converged in {max_iterations} iterations",
                             {"last displacement update [mm]": step})
    slot_gap, slot_normal = surfaces.evaluate(u)
    residuals = compute_residuals(surfaces, lam, slot_gap, slot_normal, used_normal)
    return build_result(surfaces, u, lam, used_normal, slot_gap, residuals, iterations=iteration,
                        timings={"total": time.perf_counter() - t_start}, method="penalty")
