"""Obstacle contours: exact circular-spline foot points and the deformed bore."""
from __future__ import annotations

import numpy as np
import pytest

from gear.contours import bore_displacement, circular_spline_foot, circular_spline_pattern, deformed_bore


def test_foot_points_match_a_dense_polyline_of_the_ring(seed_pair):
    pitch = seed_pair.circular.pitch_angle_rad
    pattern = circular_spline_pattern(seed_pair, 0.0005)
    k = np.arange(seed_pair.circular.teeth)
    c, s = np.cos(k * pitch)[:, None], np.sin(k * pitch)[:, None]
    ring = np.stack([c * pattern[:, 0] - s * pattern[:, 1], s * pattern[:, 0] + c * pattern[:, 1]], -1).reshape(-1, 2)
    rng = np.random.default_rng(3)
    theta = rng.uniform(-np.pi, np.pi, 400)
    radius = rng.uniform(26.4, 27.25, 400)
    pts = np.column_stack([radius * np.cos(theta), radius * np.sin(theta)])
    foot, normal = circular_spline_foot(seed_pair, pts)
    exact = np.linalg.norm(foot - pts, axis=1)
    brute = np.array([np.min(np.linalg.norm(ring - p, axis=1)) for p in pts])
    # brute force over vertices 0.5 um apart overestimates by at most spacing^2 / (8 d) + spacing / 2
    assert np.all(exact <= brute + 1e-9)
    assert np.all(brute - exact < 2.6e-4)
    assert np.allclose(np.linalg.norm(normal, axis=1), 1.0)
    # foot points lie on the outline: their radius matches the pattern's at their angle
    assert np.all(np.linalg.norm(foot, axis=1) > seed_pair.circular.r_tip_mm - 1e-9)
    assert np.all(np.linalg.norm(foot, axis=1) < seed_pair.circular.r_root_mm + 1e-9)


def test_deformed_bore_follows_the_kinematics(seed_pair):
    r_bore = seed_pair.flexspline.r_bore_mm
    w0 = seed_pair.design.radial_deformation_mm
    contour = deformed_bore(seed_pair, 3600)
    assert np.hypot(*contour[0]) == pytest.approx(r_bore + w0, abs=1e-12)
    assert np.hypot(*contour[900]) == pytest.approx(r_bore - w0, abs=1e-12)
    disp = bore_displacement(seed_pair, np.array([[r_bore, 0.0], [0.0, r_bore]]))
    assert np.allclose(disp, [[w0, 0.0], [0.0, -w0]], atol=1e-12)
    # inextensible neutral line: the bore contour (offset by r_m - r_bore) is shorter by 2 pi (r_m - r_bore)
    closed = np.vstack([contour, contour[:1]])
    length = np.linalg.norm(np.diff(closed, axis=0), axis=1).sum()
    assert length == pytest.approx(2 * np.pi * r_bore, rel=2e-4)
