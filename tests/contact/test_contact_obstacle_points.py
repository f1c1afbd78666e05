"""Obstacle points (two-pass contact): a rigid rounding smaller than the faces held outside them.

A rigid cylinder of radius 0.03 mm is pressed 2 um into the top of a block meshed with 0.09 mm
P2 faces (node spacing 0.045 mm), its axis over a node or between nodes. With node rows only,
a cylinder between nodes passes through the face and carries nothing; with points on the
cylinder as rows, no point of it (checked on a denser set, independent of the rows) lies
inside the deformed faces and it carries a load wherever it sits. Handing the node rows whose
foot lies on the points' arc over to the points (`obstacle_point_cover`) leaves the load and
the penetration as they are.
"""
from __future__ import annotations

import numpy as np
import pytest

import fe
from fe.contact import ContactOptions, ContactPair, RowKind, solve_contact, solve_contact_penalty
from fe.contact.master import MasterSurface
from fe.contact.surface import IDLE_GAP_MM, ContactSurfaces
from fe.contact.obstacles import Cylinder

RADIUS = 0.03
BLOCK = (0.9, 0.45, 0.09)
APPROACH = 0.002
OFFSETS = (0.0, 0.01125, 0.0225, 0.03375)      # of the axis from a corner node, mm (midside at 0.045)
MATERIAL = fe.Material(200000.0, 0.3)


HALF_ARC_RAD = 0.6


def _arc(x_axis: float, n_angle: int, n_z: int) -> np.ndarray:
    angle = np.linspace(-0.5 * np.pi - HALF_ARC_RAD, -0.5 * np.pi + HALF_ARC_RAD, n_angle)
    return np.array([[x_axis + RADIUS * np.cos(a), BLOCK[1] + RADIUS + RADIUS * np.sin(a), z]
                     for z in np.linspace(0.0, BLOCK[2], n_z) for a in angle])


def _on_arc(x_axis: float):
    """Feet (k, 3) on the cylinder -> True on the points' arc."""
    def cover(feet: np.ndarray) -> np.ndarray:
        angle = np.arctan2(feet[:, 1] - BLOCK[1] - RADIUS, feet[:, 0] - x_axis)
        return np.abs(angle + 0.5 * np.pi) <= HALF_ARC_RAD
    return cover


def _pair(offset: float, with_points: bool, cover: bool = False) -> ContactPair:
    x_axis = 0.45 + offset
    return ContactPair(Cylinder(RADIUS, (x_axis, BLOCK[1] + RADIUS, 0.0)), "ymax", rows="nodal",
                       obstacle_points_mm=_arc(x_axis, 121, 5) if with_points else None,
                       obstacle_point_area_mm2=RADIUS * 0.01 * BLOCK[2] / 4,
                       obstacle_point_cover=_on_arc(x_axis) if cover else None)


def _block() -> tuple[fe.TetMesh, fe.LinearSystem]:
    mesh = fe.primitives.box(BLOCK, (10, 5, 1), order=2)
    held = (fe.Constraints(mesh).symmetry("zmin").symmetry("zmax").fix("ymin", [1], APPROACH)
            .fix("xmin", [0], 0.0))
    return mesh, fe.LinearSystem(fe.assemble_stiffness(mesh, MATERIAL), held)


def _press(offset: float, with_points: bool, penalty_mpa_per_mm: float | None = None,
           cover: bool = False) -> tuple[float, float]:
    """(line load N/mm on the block, deepest cylinder point inside the deformed top face, mm),
    by the dual method or, with `penalty_mpa_per_mm`, by the penalty method; `cover`: the node
    rows on the points' arc handed over to the points."""
    mesh, system = _block()
    x_axis = 0.45 + offset
    pair = _pair(offset, with_points, cover)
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


def test_node_rows_on_the_points_arc_are_handed_over():
    """At the start (u = 0) the top-face nodes within the arc's span of the cylinder axis,
    |x - x_axis| <= R sin(0.6), have their foot on the arc; only they are handed over."""
    mesh, _ = _block()
    surfaces = ContactSurfaces(mesh, _pair(0.0, with_points=True, cover=True), RowKind.NODAL)
    top = np.unique(mesh.faces("ymax"))
    expected = int(np.sum(np.abs(mesh.points[top, 0] - 0.45) <= RADIUS * np.sin(HALF_ARC_RAD)))
    woken, handed = surfaces.wake_points(np.zeros(mesh.n_dofs), np.inf)
    assert expected > 0 and handed == expected and woken == surfaces.point_rows.size
    assert np.all(surfaces.row_gaps(surfaces.evaluate(np.zeros(mesh.n_dofs))[0])[surfaces.row_handed] == IDLE_GAP_MM)


def test_handed_over_rows_leave_the_load_and_the_penetration():
    """With the node rows on the arc left to the points, the load is the points' own (1 %) over
    a node and between nodes, no point of the cylinder is inside the faces, and the penalty method
    with the same hand-over converges to it."""
    for offset in (0.0, OFFSETS[2]):
        load, depth = _press(offset, with_points=True)
        handed, handed_depth = _press(offset, with_points=True, cover=True)
        assert handed_depth < 1e-5 and handed == pytest.approx(load, rel=0.01)
    stiff, _ = _press(OFFSETS[2], with_points=True, penalty_mpa_per_mm=1e10, cover=True)
    assert stiff == pytest.approx(handed, rel=0.01)


@pytest.mark.parametrize("kwargs, field", [
    ({"obstacle_points_mm": np.zeros((3, 2))}, "obstacle_points_mm"),
    ({"obstacle_points_mm": np.full((1, 3), np.nan)}, "obstacle_points_mm"),
    ({"obstacle_points_mm": np.zeros((1, 3)), "foundation_modulus_mpa_per_mm": 1.0}, "obstacle_points_mm"),
    ({"obstacle_point_area_mm2": 0.0}, "obstacle_point_area_mm2"),
    ({"obstacle_points_mm": np.zeros((1, 3)), "obstacle_point_cover": "rounding"}, "obstacle_point_cover"),
    ({"obstacle_point_cover": lambda feet: np.ones(len(feet), dtype=bool)}, "obstacle_point_cover"),
])
def test_bad_obstacle_points_are_refused(kwargs, field):
    with pytest.raises(fe.FEInputError, match=f"ContactPair.{field}"):
        ContactPair(Cylinder(RADIUS), "ymax", **kwargs)


def test_released_rows_get_columns_of_their_present_normals():
    """The loaded node rows handed over when the points join (over a node they carry the load)
    are the rows whose forces the next step releases: that step recomputes their compliance
    columns with the present normals, so that the release is modelled along the directions the
    forces act in (on the seed's soft ring a column 4e-4 off turned a release of 1-3.6 N into
    7 um of the bore inside the bearing race)."""
    from fe.contact.compliance import unit_rows
    from fe.contact.solver import _DualIteration

    mesh, system = _block()
    surfaces = ContactSurfaces(mesh, _pair(0.0, with_points=True, cover=True), RowKind.NODAL)
    state = _DualIteration(surfaces, system, np.zeros(mesh.n_dofs), ContactOptions(rows="nodal"), None, None)
    for iteration in range(20):
        state.evaluate_gaps(iteration)
        if state.within_tolerance() and state.wake_points():
            break
        state.linearize(first=iteration == 0)
        state.solve_lcp()
        state.update_displacement()
    released = state.released
    assert not state.points_idle and released.size > 0
    assert np.all(surfaces.row_handed[released]) and np.all(state.lam[released] > 0.0)
    state.evaluate_gaps(iteration + 1)
    state.compliance.column_normal[released] = 0.0              # as if computed with other normals
    state.linearize(first=False)
    now = unit_rows(surfaces.row_normals(state.force_normal))[released]
    assert np.allclose(state.compliance.column_normal[released], now, atol=1e-12)
    assert state.released.size == 0
