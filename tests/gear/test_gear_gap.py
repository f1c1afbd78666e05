"""Rigid-geometry gap model: independent checks, symmetry, the seed article's numbers."""
from __future__ import annotations

import numpy as np
import pytest

from gear.correction import correct_for_min_clearance, correct_for_negative_fraction
from gear.errors import InputError
from gear.gap import full_profile_clearance, gap_analysis
from gear.kinematics import CosineWave, DoubleEccentricCam, EllipticalCam

ARTICLE_H_MIN_MM = -0.005626
ARTICLE_DELTA = 0.1066


def _point_polyline_distance(points, polyline):
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    ap = points[:, None, :] - a[None]
    t = np.clip((ap * ab).sum(-1) / (ab * ab).sum(-1), 0, 1)
    return np.sqrt(((ap - t[..., None] * ab) ** 2).sum(-1).min(1))


def test_corner_clearance_equals_polygon_distance_to_the_flank(seed_pair):
    """Independent check: Euclidean distance of the placed tip corners to a dense polyline
    of the circular-spline flanks (chord error < 1e-8 mm), at several positions."""
    phi = np.radians([0.0, 3.0, 6.0, 15.0, 25.0, 35.0])
    corners = seed_pair.tip_corners(phi)
    formula = seed_pair.corner_clearance_mm(phi)
    flank = seed_pair.circular.half_pitch_curves[1]
    left = flank.evaluate(np.linspace(0, 1, 20001))
    right = left * np.array([1.0, -1.0])
    for k in range(phi.size):
        d_left = _point_polyline_distance(corners[k, :1], left)[0]
        d_right = _point_polyline_distance(corners[k, 1:], right)[0]
        assert abs(d_left) == pytest.approx(abs(formula[k, 0]), abs=1e-5 * 1e-3)
        assert abs(d_right) == pytest.approx(abs(formula[k, 1]), abs=1e-5 * 1e-3)


def test_full_profile_agrees_with_tip_corner_model_where_the_corner_is_critical(seed_design):
    gap = gap_analysis(seed_design, 60)
    full = full_profile_clearance(seed_design, gap.phi_rad, spacing_mm=0.0005)
    at_corner = np.array([loc == "flexspline tip corner" for loc in full.location])
    assert at_corner.sum() >= 10
    assert np.max(np.abs(full.clearance_mm[at_corner] - gap.clearance_mm[at_corner])) < 1e-5
    # the polygon model never reports more clearance than the corners have, up to the chord
    # sag of the 0.03 mm tip rounding, (0.5 um)^2 / (8 x 0.03 mm) = 1e-6 mm
    assert np.all(full.clearance_mm[at_corner] <= gap.clearance_mm[at_corner] + 2e-6)


def test_clearance_is_symmetric_about_the_major_axis(seed_pair):
    phi = np.radians(np.linspace(0.5, 50, 25))
    plus = seed_pair.corner_clearance_mm(phi)
    minus = seed_pair.corner_clearance_mm(-phi)
    assert np.allclose(plus[:, 0], minus[:, 1], atol=1e-12)
    assert np.allclose(plus[:, 1], minus[:, 0], atol=1e-12)


def test_positions_run_from_major_axis_to_exit(seed_design, seed_pair):
    gap = gap_analysis(seed_design, 210, seed_pair)
    assert gap.n_positions == 210 and gap.phi_rad[0] == 0.0
    assert gap.phi_rad[-1] == pytest.approx(gap.exit_angle_rad)
    corners = seed_pair.tip_corners(np.array([gap.exit_angle_rad]))[0]
    assert np.max(np.hypot(corners[:, 0], corners[:, 1])) == pytest.approx(seed_pair.circular.r_tip_mm, abs=1e-9)


def test_seed_reproduces_article_minimum_clearance(seed_design):
    gap = gap_analysis(seed_design, 210)
    assert abs(gap.h_min_mm - ARTICLE_H_MIN_MM) < 1.5e-3
    assert 2.0 < np.degrees(gap.phi_at_min_rad) < 8.0          # the dip near the major axis
    found = correct_for_min_clearance(seed_design, ARTICLE_H_MIN_MM)
    assert abs(found.shift_correction - ARTICLE_DELTA) < 0.015
    assert found.gap.h_min_mm == pytest.approx(ARTICLE_H_MIN_MM, abs=1e-8)


def test_correction_has_a_monotonic_effect(seed_design):
    deltas = np.linspace(0.0, 0.2, 9)
    h_min = [gap_analysis(seed_design.with_shift_correction(d), 210).h_min_mm for d in deltas]
    negatives = [gap_analysis(seed_design.with_shift_correction(d), 210).n_negative for d in deltas]
    assert np.all(np.diff(h_min) < 0)
    assert np.all(np.diff(negatives) >= 0)


def test_negative_fraction_target(seed_design):
    found = correct_for_negative_fraction(seed_design, (0.30, 0.40))
    assert 0.30 <= found.gap.n_negative / 210 <= 0.40


def test_unreachable_target_is_a_clear_error(seed_design):
    with pytest.raises(InputError, match="not reachable"):
        correct_for_min_clearance(seed_design, -1.0)


@pytest.mark.parametrize("shape", [CosineWave, EllipticalCam, DoubleEccentricCam])
def test_tooth_axis_is_normal_to_the_deformed_neutral_line(shape):
    line = shape(25.8375, 0.3)
    phi = np.linspace(0.05, 3.0, 40)
    h = 1e-6
    p_plus, _ = line.pose(phi + h)
    p_minus, _ = line.pose(phi - h)
    tangent = (p_plus - p_minus) / (2 * h)
    _, axis = line.pose(phi)
    normal = np.column_stack([np.cos(axis), np.sin(axis)])
    assert np.max(np.abs((normal * tangent).sum(1)) / np.linalg.norm(tangent, axis=1)) < 1e-7
    p, _ = line.pose(phi)
    assert np.all((normal * p).sum(1) > 0)                     # outward


@pytest.mark.parametrize("shape", [EllipticalCam, DoubleEccentricCam])
def test_cam_neutral_lines_keep_their_length_and_major_axis(shape):
    r_m, w0 = 25.8375, 0.3
    line = shape(r_m, w0)
    phi = np.linspace(0, 2 * np.pi, 200001)
    p, _ = line.pose(phi)
    length = np.linalg.norm(np.diff(p, axis=0), axis=1).sum()
    assert length == pytest.approx(2 * np.pi * r_m, rel=1e-8)
    assert line.radial_displacement_mm(np.array([0.0]))[0] == pytest.approx(w0, abs=1e-12)
    # material points keep their arc-length spacing (inextensible)
    seg = np.linalg.norm(np.diff(p[:2001], axis=0), axis=1)
    assert np.allclose(seg, r_m * (phi[1] - phi[0]), rtol=1e-6)


def test_elliptical_cam_close_to_the_cosine_wave():
    r_m, w0 = 25.8375, 0.3
    phi = np.linspace(0, np.pi / 2, 50)
    w_ell = EllipticalCam(r_m, w0).radial_displacement_mm(phi)
    w_cos = CosineWave(r_m, w0).radial_displacement_mm(phi)
    assert np.max(np.abs(w_ell - w_cos)) < 0.02 * w0
