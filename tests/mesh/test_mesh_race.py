"""The outer race mesh: two P2 layers bend as many do."""
from __future__ import annotations

import numpy as np

import fe
from fe.primitives import cylinder_sector
from mesh.race import RADIAL_LAYERS


def _ovalization_mm(layers: int) -> float:
    """Radial displacement at theta = 0 of the seed's race (quarter ring, plane strain) under
    an outer pressure cos(2 theta) MPa."""
    mesh = cylinder_sector(24.35, 25.5, 0.5 * np.pi, 0.15, (layers, 105, 2))
    load = fe.pressure_load(mesh, "outer", lambda x: np.cos(2.0 * np.arctan2(x[:, 1], x[:, 0])))
    cons = fe.Constraints(mesh).symmetry("theta0").symmetry("theta1").symmetry("zmin").symmetry("zmax")
    u = fe.LinearSystem(fe.assemble_stiffness(mesh, fe.Material(208000.0, 0.3)), cons).solve(load).reshape(-1, 3)
    nodes = mesh.tag_nodes("outer")
    return float(u[nodes[np.argmin(np.abs(mesh.points[nodes, 1]))], 0])


def test_two_quadratic_layers_bend_like_seven():
    ours, reference = _ovalization_mm(RADIAL_LAYERS), _ovalization_mm(7)
    print(f"race ovalization: {RADIAL_LAYERS} layers {ours:.6f} mm, 7 layers {reference:.6f} mm")
    assert RADIAL_LAYERS == 2 and abs(ours / reference - 1.0) < 1e-4
