"""A ring graded along its circumference: fine teeth around the major axes, coarse elsewhere,
the two meshes tied by the mortar projection on the radial planes where they meet."""

from __future__ import annotations

import numpy as np
import pytest

import fe
from mesh import TIE_FACE_TAGS
from mesh.assemble import Extent, graded_zones, interface_angles_rad
from mesh.options import ExtentKind, MeshOptions


@pytest.mark.parametrize("kind", [ExtentKind.FULL, ExtentKind.HALF, ExtentKind.QUARTER, ExtentKind.SECTOR])
def test_fine_zone_is_centred_on_the_major_axes_and_ends_between_teeth(kind):
    teeth, fine_deg = 170, 51.0
    extent = Extent.from_options(kind, 120.0, teeth)
    zones = graded_zones(extent, fine_deg)
    j = extent.pieces
    fine = j[zones == 0]
    n = np.count_nonzero((fine >= 0) & (fine < teeth // 2))      # fine half pitches after theta = 0
    assert n % 2 == 1 and abs(n * 180.0 / teeth - fine_deg / 2) <= 180.0 / teeth
    folded = np.minimum(np.mod(j, teeth), teeth - 1 - np.mod(j, teeth))   # half pitches from a major axis
    assert np.array_equal(zones == 0, folded < n)
    # every interface is a space-centre plane (odd multiple of h): whole teeth on each side
    h = np.pi / teeth
    for angle in interface_angles_rad(extent, zones):
        assert round(angle / h) % 2 == 1 and abs(angle / h - round(angle / h)) < 1e-9
    assert not graded_zones(extent, None).any() and not graded_zones(extent, 360.0).any()


def test_graded_sector_tags_and_zones(sector):
    mesh, report, plan = sector
    assert plan.graded and report.coarse_half_pitches == 4 and report.fine_sector_deg == 2.2
    zone = mesh.cell_data["coarse_zone"]
    assert set(np.unique(mesh.cell_data["half_pitch"][zone == 0])) == {-1, 0}
    fine_nodes = np.unique(mesh.cells[zone == 0])
    coarse_nodes = np.unique(mesh.cells[zone == 1])
    assert np.intersect1d(fine_nodes, coarse_nodes).size == 0      # not merged: tied
    fine_tag, coarse_tag = TIE_FACE_TAGS
    assert np.isin(mesh.tag_nodes(fine_tag), fine_nodes).all()
    assert np.isin(mesh.tag_nodes(coarse_tag), coarse_nodes).all()
    # both sides of each interface plane cover the same area
    for tag in TIE_FACE_TAGS:
        assert report.surface_distance_um[tag] < 1e-6
    area = {tag: fe.tag_area(mesh, tag) for tag in TIE_FACE_TAGS}
    assert area[fine_tag] == pytest.approx(area[coarse_tag], rel=1e-10)
    assert report.volume_error_rel == pytest.approx(0.0, abs=5e-4)


def test_graded_sector_passes_the_patch_test_with_the_mortar_tie(sector):
    """Constant stress on the graded sector: tractions sigma n on every outer face, three nodes
    held; the mortar tie reproduces the linear field to round-off across both interfaces."""
    mesh, _, _ = sector
    material = fe.Material(206000.0, 0.3)
    grad = np.array([[1e-3, 2e-4, 0.0], [-1e-4, -5e-4, 3e-4], [2e-4, 1e-4, 4e-4]])
    sigma = material.stress(0.5 * (grad + grad.T))
    exact = (mesh.points - mesh.points.mean(axis=0)) @ grad.T
    f = sum(fe.stress_load(mesh, tag, sigma) for tag in set(mesh.face_tags) - set(TIE_FACE_TAGS))
    coarse = np.setdiff1d(np.unique(mesh.cells[mesh.cell_data["coarse_zone"] == 1]), mesh.tag_nodes(TIE_FACE_TAGS[0]))
    held = coarse[[np.argmin(mesh.points[coarse, 1]), np.argmax(mesh.points[coarse, 1]),
                   np.argmax(mesh.points[coarse, 0] + mesh.points[coarse, 2])]]
    cons = fe.Constraints(mesh).prescribe(held, exact[held]).mortar_tie(*TIE_FACE_TAGS)
    u = fe.LinearSystem(fe.assemble_stiffness(mesh, material), cons).solve(f).reshape(-1, 3)
    error = np.max(np.abs(u - exact)) / np.max(np.abs(exact))
    print(f"graded sector patch test: {error:.1e}")
    assert error < 1e-9


def test_coarse_tooth_size_is_checked():
    from common.errors import InputError
    with pytest.raises(InputError, match="size_coarse_tooth_mm"):
        MeshOptions(size_tooth_mm=0.06, size_coarse_tooth_mm=0.05).resolved(0.3, 5.0)
