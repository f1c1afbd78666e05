"""Obstacle points (two-pass contact): a rigid rounding smaller than the faces held outside them.

A rigid cylinder of radius 0.03 mm is pressed 2 um into the top of a block meshed with 0.09 mm
P2 faces (node spacing 0.045 mm), its axis over a node or between nodes. With node rows only,
a cylinder between nodes passes through the face and carries nothing; with points on the
cylinder as rows, no point of it (checked on a denser set, independent of the rows) lies
inside the deformed faces and it carries a load wherever it sits.
"""
from __future__ import annotations

import numpy as np
import pytest

import fe
from fe.contact import ContactOptions, ContactPair, RowKind, solve_contact, solve_contact_penalty
from fe.contact.master import MasterSurface
from fe.contact.obstacles import Cylinder

RADIUS = 0.03
BLOCK = (0.9, 0.45, 0.09)
APPROACH = 0.002
OFFSETS = (0.0, 0.01125, 0.0225, 0.03375)      # of the axis from a corner node, mm (midside at 0.045)
MATERIAL = fe.Material(200000.0, 0.3)


def _arc(x_axis: float, n_angle: int, n_z: int) -> np.ndarray:
    angle = np.linspace(-0.5 * np.pi - 0.6, -0.5 * np.pi + 0.6, n_angle)
    return np.array([[x_axis + RADIUS * np.cos(a), BLOCK[1] + RADIUS + RADIUS * np.sin(a), z]
                     for z in np.linspace(0.0, BLOCK[2], n_z) for a in angle])


def _press(offset: float, with_points: bool, penalty_mpa_per_mm: float | None = None) -> tuple[float, float]:
    """(line load N/mm on the block, deepest cylinder point inside the deformed top face, mm),
    by the dual method or, with `penalty_mpa_per_mm`, by the penalty method."""
    mesh = fe.primitives.box(BLOCK, (10, 5, 1), order=2)
    held = (fe.Constraints(mesh).symmetry("zmin").symmetry("zmax").fix("ymin", [1], APPROACH)
            .fix("xmin", [0], 0.0))
    system = fe.LinearSystem(fe.assemble_stiffness(mesh, MATERIAL), held)
    x_axis = 0.45 + offset
    points = _arc(x_axis, 121, 5) if with_points else None
    pair = ContactPair(Cylinder(RADIUS, (x_axis, BLOCK[1] + RADIUS, 0.0)), "ymax", rows="nodal",
                       obstacle_points_mm=points, obstacle_point_area_mm2=RADIUS * 0.01 * BLOCK[2] / 4)
    if penalty_mpa_per_mm is None:
        result = solve_contact(mesh, system, np.zeros(mesh.n_dofs), pair, ContactOptions(rows="nodal"))
        assert result.residuals.max_penetration <= 1e-8
    else:
        result = solve_contact_penalty(mesh, system, np.zeros(mesh.n_dofs), pair, penalty_mpa_per_mm,
                                       rows=RowKind.NODAL)
    inside = MasterSurface(mesh, ("ymax",)).project(_arc(x_axis, 1001, 7), result.u).distance
    return -float(result.surfaces["ymax"].force[1]) / BLOCK[2], max(0.0, -float(inside.min()))


def test_node_rows_let_a_small_rounding_through_a_face():
    load, depth = _press(OFFSETS[2], with_points=False)
    assert load == 0.0 and depth == pytest.approx(APPROACH, rel=1e-6)


def test_obstacle_points_hold_the_rounding_outside_the_faces():
    over_node, _ = _press(0.0, with_points=False)
    loads = []
    for offset in OFFSETS:
        load, depth = _press(offset, with_points=True)
        assert depth < 1e-5                              # 0.01 um: the points' sagitta and tolerance
        loads.append(load)
    assert loads[0] == pytest.approx(over_node, rel=0.03)  # over a node the node row held it already
    assert min(loads) > 0.0 and max(loads) / min(loads) < 1.3   # a point load on 0.09 mm faces


def test_obstacle_points_agree_with_the_penalty_method():
    """The same rows solved by the penalty method (points as rows from its start): the load
    converges to the dual method's as the penalty stiffens (penetration p / eps; measured 14 % off at
    1e8 and 0.8 % at 1e10 MPa/mm)."""
    exact, _ = _press(OFFSETS[2], with_points=True)
    soft, _ = _press(OFFSETS[2], with_points=True, penalty_mpa_per_mm=1e8)
    stiff, _ = _press(OFFSETS[2], with_points=True, penalty_mpa_per_mm=1e10)
    assert abs(stiff / exact - 1.0) < 0.1 * abs(soft / exact - 1.0) and stiff == pytest.approx(exact, rel=0.01)


@pytest.mark.parametrize("kwargs, field", [
    ({"obstacle_points_mm": np.zeros((3, 2))}, "obstacle_points_mm"),
    ({"obstacle_points_mm": np.full((1, 3), np.nan)}, "obstacle_points_mm"),
    ({"obstacle_points_mm": np.zeros((1, 3)), "foundation_modulus_mpa_per_mm": 1.0}, "obstacle_points_mm"),
    ({"obstacle_point_area_mm2": 0.0}, "obstacle_point_area_mm2"),
])
def test_bad_obstacle_points_are_refused(kwargs, field):
    with pytest.raises(fe.FEInputError, match=f"ContactPair.{field}"):
        ContactPair(Cylinder(RADIUS), "ymax", **kwargs)
