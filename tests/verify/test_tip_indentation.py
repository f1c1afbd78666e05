"""The circular-spline tip indentation check (verify.tip_indentation) on the shipped small mesh.

The end-to-end test compares it with VTK's implicit distance on a loaded state; here: the
undeformed rim overlaps the circular-spline teeth where its teeth face them (its tip circle is
outside theirs) and is free at the major axis, a circular spline with sharp tips has none; tooth 0 placed by the rigid kinematics of the major
axis reaches into the roundings as far as the gap model's outline polylines say; the rounding
rows' cover holds the rounding arcs and not the flanks beyond them.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from gear.gap import MeshingPair
from gear.profile import flexspline_section
from mesh import TOOTH_FACE_TAGS, build_flexspline_mesh
from verify.case import read_case
from verify.run import verification_mesh_options
from verify.tip_indentation import ROW_SPACING_MM, rounding_points, rounding_rows, tip_indentation_mm

SMALL = Path(__file__).resolve().parents[2] / "cases" / "small_m03_z100.toml"


@pytest.fixture(scope="module")
def small(tmp_path_factory, seed_cache):
    out = tmp_path_factory.mktemp("indent")
    seed_cache(out)
    case = read_case(SMALL)
    # every tooth fine: the overlap bound below holds to round-off on the fine piece's faces (the
    # coarse teeth of the graded ring exceed it by their faces' geometric error, 0.09 um)
    options = dataclasses.replace(verification_mesh_options(case, 1, None), fine_sector_deg=360.0)
    mesh, _ = build_flexspline_mesh(flexspline_section(case.design), options, name=case.name,
                                    cache_dir=out / ".cache")
    return case, MeshingPair.from_design(case.design), mesh


def test_unloaded_rim_indentation_where_the_tips_overlap(small):
    """The undeformed rim (not a state of the gear: its tip circle lies 0.13 mm outside the
    circular spline's): the teeth at the major axis sit in the spaces and are free; where a
    tooth faces a circular-spline tooth the rounding lies inside it, at most by the overlap of
    the two tip circles."""
    _, pair, mesh = small
    depth = tip_indentation_mm(pair, mesh, np.zeros(mesh.n_dofs), 0.0)
    assert set(depth) == set(np.unique(mesh.cell_data["tooth"]).tolist())
    assert depth[0] == depth[1] == 0.0
    overlap = pair.flexspline.r_tip_mm - pair.circular.r_tip_mm
    assert 0.5 * overlap < max(depth.values()) <= overlap + 1e-9


def test_sharp_circular_spline_tips_have_no_roundings(small):
    case, _, mesh = small
    circular = dataclasses.replace(case.design.circular_spline, tip_rounding_coef=0.0)
    pair = MeshingPair.from_design(dataclasses.replace(case.design, circular_spline=circular))
    assert rounding_points(pair, 0.0, (0.0, 1.0)).shape == (0, 2)
    assert max(tip_indentation_mm(pair, mesh, np.zeros(mesh.n_dofs), 0.0).values()) == 0.0


def test_rigid_kinematics_at_the_major_axis_against_the_outline_polylines(small):
    """Tooth 0 moved as the rigid kinematics place it at the major axis (a translation by w0
    along x): its indentation equals the overlap of the same rounding points with the
    flexspline outline polyline of the gap model (`gear.gap.signed_distance_to_outline`,
    0.5 um chords), within 0.02 um."""
    from gear.gap import signed_distance_to_outline

    case, pair, mesh = small
    w0 = case.design.radial_deformation_mm
    u = np.tile([w0, 0.0, 0.0], mesh.n_nodes)
    ours = tip_indentation_mm(pair, mesh, u, 0.0)[0]
    points = rounding_points(pair, 0.0, (0.0, 0.5 * pair.flexspline.pitch_angle_rad))
    outline = pair.flexspline.outline(0.0005) + [w0, 0.0]
    reference = max(0.0, -float(signed_distance_to_outline(points, outline, material_outside=False).min()))
    print(f"tooth 0 at the major axis: {ours * 1e3:.4f} um, outline polylines {reference * 1e3:.4f} um")
    assert reference > 1e-4 and ours == pytest.approx(reference, abs=2e-5)


def test_rounding_rows_cover_the_arcs_and_not_the_flanks(small):
    """Feet on the tip rounding of the circular-spline tooth at the major axis (its own arc,
    evaluated densely) are covered; feet on the tangent lines beyond its two ends, three row
    spacings out (the flank and the tip circle next to the rounding), are not."""
    _, pair, mesh = small
    rows = rounding_rows(pair, mesh, tuple(t for t in TOOTH_FACE_TAGS if t in mesh.face_tags), 0.0)
    rounding = pair.circular.tip_rounding
    side = np.array([1.0, 1.0 if rounding.evaluate(np.array([0.5]))[0, 1] > 0.0 else -1.0])  # the meshed side
    arc = rounding.evaluate(np.linspace(0.0, 1.0, 401)) * side
    ends = rounding.evaluate(np.array([0.0, 1.0])) * side
    step = np.diff(rounding.evaluate(np.array([0.0, 1e-6, 1.0 - 1e-6, 1.0])) * side, axis=0)[[0, 2]]
    outward = np.array([-1.0, 1.0])[:, None] * step / np.linalg.norm(step, axis=1)[:, None]
    beyond = ends + 3.0 * ROW_SPACING_MM * outward
    z = np.full((len(arc), 1), 0.5 * (mesh.points[:, 2].min() + mesh.points[:, 2].max()))
    assert rows.cover(np.hstack([arc, z])).all()
    assert not rows.cover(np.hstack([beyond, z[:2]])).any()
    assert rows.points_mm.shape[0] > 0 and rows.point_area_mm2 > 0.0
