"""Plane-strain Hertz contact of a cylinder on a rigid plane, graded P2 meshes."""
from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest

import fe
from fe.contact import ContactOptions, ContactPair, ContactSurfaces, RowKind
from fe.contact.obstacles import Plane

sys.path.insert(0, str(Path(__file__).parent))
from contact_cases import hertz_mesh, run_hertz  # noqa: E402

APPROACH = 0.02     # mm; gives a half-width a of about 0.3 mm on R = 10 mm (a/R = 0.03)


def test_hertz_half_width_and_peak_pressure_converge():
    errors = []
    for h in (0.15, 0.075, 0.0375):            # a/2, a/4, a/8 at the contact point
        out = run_hertz(h, APPROACH, fine_length=1.0)
        err_a = abs(out.half_width / out.half_width_theory - 1.0)
        err_p = abs(out.peak_pressure / out.peak_pressure_theory - 1.0)
        errors.append((err_a, err_p))
        r = out.result.residuals
        assert r.max_penetration <= 1e-8 and r.max_active_gap <= 1e-8
    worst = [max(e) for e in errors]
    assert worst[0] > worst[1] > worst[2]
    assert errors[-1][0] < 0.02 and errors[-1][1] < 0.01     # finest: a 1.0 %, p0 0.3 %


def test_hertz_nodal_constraints():
    """Every surface node constrained: no nodal penetration, same Hertz accuracy."""
    errors = []
    for h in (0.075, 0.0375):
        out = run_hertz(h, APPROACH, fine_length=1.0, options=ContactOptions(rows="nodal"))
        errors.append((abs(out.half_width / out.half_width_theory - 1.0),
                       abs(out.peak_pressure / out.peak_pressure_theory - 1.0)))
        assert out.result.residuals.max_nodal_penetration <= 1e-8
    assert errors[1][1] < errors[0][1]
    assert errors[-1][0] < 0.02 and errors[-1][1] < 0.01     # finest: a 0.7 %, p0 0.1 %


def test_a_pair_sets_its_own_rows():
    """`ContactPair(rows="nodal")` in a solve whose options keep weighted rows: one row per
    surface node, the same multipliers as the all-nodal solve; an unknown kind is refused."""
    mesh = hertz_mesh(0.15, 1.0)
    pair = ContactPair(Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0)), "xmax")
    nodal = dataclasses.replace(pair, rows=RowKind.NODAL)
    faces = mesh.faces("xmax")
    assert ContactSurfaces(mesh, pair).n_rows == np.unique(faces[:, :3]).size
    assert ContactSurfaces(mesh, nodal).n_rows == np.unique(faces).size
    assert ContactSurfaces(mesh, pair, RowKind.NODAL).n_rows == np.unique(faces).size
    own = run_hertz(0.15, APPROACH, fine_length=1.0, pair=nodal)
    everywhere = run_hertz(0.15, APPROACH, fine_length=1.0, options=ContactOptions(rows="nodal"))
    lam = own.result.surfaces["xmax"].multipliers
    assert lam.shape == everywhere.result.surfaces["xmax"].multipliers.shape
    assert np.allclose(lam, everywhere.result.surfaces["xmax"].multipliers, rtol=1e-9, atol=1e-9 * lam.max())
    with pytest.raises(fe.FEInputError, match="ContactPair.rows"):
        ContactPair(Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0)), "xmax", rows="everywhere")
