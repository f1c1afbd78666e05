"""Compliance columns: forward substitutions (PARDISO) against full solves (SuperLU) on one model."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

sys.path.insert(0, str(Path(__file__).parent))
import fe  # noqa: E402
from contact_cases import MATERIAL, hertz_mesh  # noqa: E402
from fe.contact import ContactOptions, ContactPair  # noqa: E402
from fe.contact.compliance import Compliance, with_columns  # noqa: E402
from fe.contact.obstacles import Plane  # noqa: E402
from fe.contact.surface import ContactSurfaces  # noqa: E402
from fe.errors import FEInputError  # noqa: E402


def test_with_columns_widens_and_replaces():
    rng = np.random.default_rng(3)
    old = sp.random(7, 4, density=0.5, random_state=4, format="csc")
    new = sp.random(7, 3, density=0.5, random_state=5, format="csc")
    at = np.array([1, 4, 5])                     # column 1 replaced, 4 and 5 new
    out = with_columns(old, new, at, 6).toarray()
    expected = np.zeros((7, 6))
    expected[:, :4] = old.toarray()
    expected[:, at] = new.toarray()
    assert np.array_equal(out, expected)
    assert with_columns(sp.csc_matrix((7, 0)), new, rng.permutation(3), 3).shape == (7, 3)


def test_forward_columns_give_the_compliance_of_full_solves():
    """The candidate rows of a Hertz slice: C = Y^T Y from the sparse forward substitutions
    equals B^T K^-1 B from full solves to round-off, also after a refresh with turned normals."""
    mesh = hertz_mesh(0.5, fine_length=1.0, growth=1.6)
    K = fe.assemble_stiffness(mesh, MATERIAL)
    cons = fe.Constraints(mesh).symmetry("ymin").symmetry("zmin").symmetry("zmax").fix("ymax", [1], -0.02)
    surfaces = ContactSurfaces(mesh, ContactPair(Plane((0, 0, 0), (0, 1, 0)), "xmax"))
    _, normal = surfaces.evaluate(np.zeros(mesh.n_dofs))
    rows = np.argsort(surfaces.row_node)[:12]
    tilted = normal + 0.1 * np.array([1.0, 0.0, 0.0])
    matrices = []
    for half_solves in (True, False):
        system = fe.LinearSystem(K, cons, solver="splu")
        system.half_solves = half_solves
        compliance = Compliance(surfaces, system)
        assert (compliance.halves is not None) == half_solves
        compliance.update(rows[:8], np.zeros(0, dtype=np.int64), normal)
        compliance.update(rows[8:], rows[2:5], tilted)            # 4 new rows, 3 refreshed
        matrices.append(compliance.matrix)
    forward, full = matrices
    print(f"max |C_forward - C_full| / max |C| = {np.abs(forward - full).max() / np.abs(full).max():.1e}")
    assert np.abs(forward - full).max() <= 1e-10 * np.abs(full).max()
    assert np.all(np.linalg.eigvalsh(forward) > 0.0)


def test_slow_refresh_angle_must_be_positive():
    with pytest.raises(FEInputError, match="slow_refresh_angle_rad"):
        ContactOptions(slow_refresh_angle_rad=0.0)


def test_column_store_hands_the_first_stage_columns_to_the_second():
    """A quarter ring pushed by a cam, then squeezed into a bore (the verification's two stages):
    the second stage started from the first stage's columns gives the same solution with fewer
    new columns; a stage whose pairs do not begin with the stored ones starts afresh."""
    from contact_cases import CAM_PUSH, RING_OUTER, cam_obstacle, ring_case
    from fe.contact import ColumnStore, Cylinder, solve_contact

    mesh, K, cons = ring_case((2, 96, 1))
    system = fe.LinearSystem(K, cons)
    cam = ContactPair(cam_obstacle(), "inner", name="cam")
    bore = ContactPair(Cylinder(RING_OUTER + CAM_PUSH - 0.005, body="inside"), "outer", name="bore")
    load = np.zeros(mesh.n_dofs)
    options = ContactOptions(candidate_gap_mm=0.0)
    first = solve_contact(mesh, system, load, cam, options)
    plain = solve_contact(mesh, system, load, [cam, bore], options, initial=first)
    store = ColumnStore()
    stored_first = solve_contact(mesh, system, load, cam, options, columns=store)
    handed = solve_contact(mesh, system, load, [cam, bore], options, initial=stored_first, columns=store)
    assert store.compliance is not None and store.compliance.rows.size == handed.n_candidates
    print(f"second stage: {plain.n_compliance_solves} columns afresh, {handed.n_compliance_solves} handed on")
    assert handed.n_compliance_solves < plain.n_compliance_solves
    for name in ("cam", "bore"):
        force = plain.surfaces[name].force
        assert np.linalg.norm(handed.surfaces[name].force - force) <= 1e-6 * np.linalg.norm(force)
    assert np.abs(handed.u - plain.u).max() <= 1e-7             # mm, the contact tolerance's order
    fresh = store.take(ContactSurfaces(mesh, [bore, cam]), system)   # another order: no columns
    assert fresh.rows.size == 0
