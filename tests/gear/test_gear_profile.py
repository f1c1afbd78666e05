"""Tooth geometry: involute identities, rack generation, internal-gear conventions."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from matplotlib.path import Path as PolygonPath

from gear.design import GearDesign, ToothSpec
from gear.errors import DesignError
from gear.involute import inv, pressure_angle_at
from gear.curves import InvoluteCurve
from gear.profile import circular_spline_section, flexspline_section


def test_involute_function_identities():
    alpha = np.radians(20.0)
    assert inv(alpha) == pytest.approx(0.014904383867336446, rel=1e-12)
    assert pressure_angle_at(10.0 / np.cos(alpha), 10.0) == pytest.approx(alpha, rel=1e-12)


def test_flexspline_reference_thickness_and_radii(seed_design):
    fs = flexspline_section(seed_design)
    m, x, a = 0.3, seed_design.xi_f, np.radians(20.0)
    assert fs.tooth_thickness_mm(fs.pitch_radius_mm) == pytest.approx(m * (np.pi / 2 + 2 * x * np.tan(a)), rel=1e-12)
    assert fs.r_tip_mm == pytest.approx(25.5 + (0.408 + x) * m, abs=1e-12)
    assert fs.r_root_mm == pytest.approx(25.5 + (x - 1.25) * m, abs=1e-12)
    assert fs.r_bore_mm == pytest.approx(fs.r_root_mm - 0.6)
    # thickness on the base circle: s_b = r_b (s / r + 2 inv alpha)
    s = fs.tooth_thickness_mm(fs.pitch_radius_mm)
    assert 2 * fs.base_radius_mm * fs.half_angle_base_rad == pytest.approx(
        fs.base_radius_mm * (s / fs.pitch_radius_mm + 2 * inv(a)), rel=1e-12)
    # thickness plus space width is one pitch on any circle
    for r in (fs.r_form_mm, 0.5 * (fs.r_form_mm + fs.r_tip_mm), fs.r_tip_mm):
        assert fs.tooth_thickness_mm(r) + fs.space_width_mm(r) == pytest.approx(r * 2 * np.pi / 170)


def _assert_tangent_chain(curves):
    """Consecutive curves meet (1e-12 mm) with the same tangent direction (1e-9 rad)."""
    for a, b in zip(curves[:-1], curves[1:]):
        assert np.allclose(a.evaluate(1.0), b.evaluate(0.0), atol=1e-12)
        ta, tb = a.tangent(1.0)[0], b.tangent(0.0)[0]
        assert abs(ta[0] * tb[1] - ta[1] * tb[0]) / np.linalg.norm(ta) / np.linalg.norm(tb) < 1e-9
        assert ta @ tb > 0.0


def test_outline_is_continuous_and_smooth_at_joints(seed_design):
    """Tip arc, tip rounding (0.1 m), involute, trochoid fillet, root arc: all tangent."""
    fs = flexspline_section(seed_design)
    curves = fs.half_pitch_curves
    assert [c.kind for c in curves] == ["tip", "tip", "flank", "fillet", "root"]
    _assert_tangent_chain(curves)
    assert np.hypot(*curves[3].evaluate(1.0)[0]) == pytest.approx(fs.r_root_mm, abs=1e-12)
    assert np.hypot(*curves[4].evaluate(1.0)[0]) == pytest.approx(fs.r_root_mm, abs=1e-12)
    end = curves[4].evaluate(1.0)[0]
    assert np.arctan2(end[1], end[0]) == pytest.approx(np.pi / 170, abs=1e-14)


def test_flexspline_tip_rounding_is_tangent_to_tip_circle_and_flank(seed_design):
    """Independent of the construction: the rounding circle (0.1 m) has its centre at
    r_tip - rho, touches the tip circle, and its distance to the (extended) involute is rho,
    attained at the flank's end; the tip land keeps its 2 r_tip theta_c."""
    fs = flexspline_section(seed_design)
    rounding = fs.tip_rounding
    centre, rho = fs.tip_edge_circle
    assert rho == pytest.approx(0.1 * 0.3) and rounding is fs.half_pitch_curves[1]
    assert np.hypot(*centre) == pytest.approx(fs.r_tip_mm - rho, abs=1e-12)
    extended = InvoluteCurve("flank", fs.base_radius_mm, fs.half_angle_base_rad, fs.r_tip_mm, fs.r_form_mm)
    dense = extended.evaluate(np.linspace(0.0, 1.0, 400001))
    gaps = np.linalg.norm(dense - centre, axis=1)
    assert gaps.min() == pytest.approx(rho, abs=1e-10)
    assert np.linalg.norm(dense[np.argmin(gaps)] - rounding.evaluate(1.0)[0]) < 1e-5
    assert fs.flank_end_radius_mm < fs.r_tip_mm
    assert np.arctan2(centre[1], centre[0]) == pytest.approx(fs.tip_land_half_angle_rad, abs=1e-15)
    # theta_c = psi(r_tip - rho) - rho / r_b
    psi = fs.half_thickness_angle_rad(fs.r_tip_mm - rho)
    assert fs.tip_land_half_angle_rad == pytest.approx(psi - rho / fs.base_radius_mm, abs=1e-15)


def test_sharp_flexspline_tip_and_roundings_that_do_not_fit(seed_design):
    sharp = flexspline_section(_with_fs_rounding(seed_design, 0.0))
    assert sharp.curve_kinds == ("tip", "flank", "fillet", "root") and sharp.tip_rounding is None
    corner, rho = sharp.tip_edge_circle
    assert rho == 0.0 and np.hypot(*corner) == pytest.approx(sharp.r_tip_mm)
    with pytest.raises(DesignError, match=r"gear\.flexspline\.tip_rounding_coef = 0\.8\).*at most 0\.71"):
        flexspline_section(_with_fs_rounding(seed_design, 0.8))
    largest = flexspline_section(_with_fs_rounding(seed_design, 0.715))
    assert largest.tip_land_half_angle_rad > 0.0 and largest.flank_end_radius_mm > largest.r_form_mm


def _with_fs_rounding(design: GearDesign, coef: float) -> GearDesign:
    return dataclasses.replace(design, flexspline=dataclasses.replace(design.flexspline, tip_rounding_coef=coef))


def _rack_tool_polygon(design: GearDesign) -> np.ndarray:
    """One rack tool tooth (rack frame: u along the rolling line, y = distance from the gear
    centre), centred at u = p/2, dense polygon of flank lines, tip roundings and tip line."""
    m, a = design.module_mm, design.pressure_angle_rad
    spec, x = design.flexspline, design.xi_f
    r = 0.5 * m * design.teeth_flexspline
    h, rho, p = (spec.addendum_coef + spec.tip_clearance_coef) * m, spec.tool_tip_radius_coef * m, np.pi * m
    y_ref = r + x * m
    d0 = h - rho * (1 - np.sin(a))
    u_c = p / 4 + d0 * np.tan(a) + rho * np.cos(a)
    y_c = y_ref - h + rho
    top = y_ref + 2 * m
    flank = np.array([[p / 4 - 2 * m * np.tan(a), top], [p / 4 + d0 * np.tan(a), y_ref - d0]])
    beta = np.linspace(np.pi / 2 - a, 0.0, 120)          # rounding from the flank to the tip line
    arc = np.column_stack([u_c - rho * np.sin(beta), y_c - rho * np.cos(beta)])
    left = np.vstack([flank, arc])
    right = np.column_stack([p - left[::-1, 0], left[::-1, 1]])
    poly = np.vstack([left, right])
    keep = np.r_[True, np.linalg.norm(np.diff(poly, axis=0), axis=1) > 1e-12]
    return poly[keep]


def test_outline_is_the_envelope_of_the_generating_rack(seed_design):
    """Independent brute force: sweep the rack tool over the gear and check that the exact
    outline is never cut into and is touched (distance -> 0) at some rack position."""
    design = seed_design
    fs = flexspline_section(design)
    poly = _rack_tool_polygon(design)
    path = PolygonPath(poly)
    r = fs.pitch_radius_mm
    ts = np.linspace(0.0, 1.0, 9)[1:-1]
    pts = np.vstack([c.evaluate(ts) for c in fs.half_pitch_curves[2:4]])   # flank and fillet
    gx, gy = pts[:, 1], pts[:, 0]          # back to the derivation frame (tooth on +y)
    phis = np.linspace(-0.3, 0.3, 12001)
    c, s = np.cos(phis)[:, None], np.sin(phis)[:, None]
    u = (c * gx - s * gy) + r * phis[:, None]       # stationary = Rot(phi) g, rack u = X + r phi
    y = s * gx + c * gy
    q = np.stack([u, y], -1).reshape(-1, 2)
    inside = path.contains_points(q).reshape(u.shape)
    seg_a, seg_b = poly[:-1], poly[1:]
    best = np.full(pts.shape[0], np.inf)
    for k in range(phis.size // 1000 + 1):
        blk = slice(k * 1000, (k + 1) * 1000)
        qq = np.stack([u[blk], y[blk]], -1).reshape(-1, 2)
        ab = seg_b - seg_a
        ap = qq[:, None, :] - seg_a[None]
        t = np.clip((ap * ab).sum(-1) / (ab * ab).sum(-1), 0, 1)
        d = np.sqrt(((ap - t[..., None] * ab) ** 2).sum(-1).min(1)).reshape(-1, pts.shape[0])
        d = np.where(inside[blk], -d, d)
        best = np.minimum(best, d.min(0))
    assert np.all(best > -2e-5), best.min()          # never cut (polygon chord tolerance)
    assert np.all(best < 2e-5), best.max()           # always touched


def test_circular_spline_internal_conventions(seed_design):
    cs = circular_spline_section(seed_design)
    m, x, a = 0.3, 3.335, np.radians(20.0)
    assert cs.r_tip_mm == pytest.approx(25.8 + (x - 1.0) * m)
    assert cs.r_root_mm == pytest.approx(25.8 + (1.0 + 0.2 + x) * m)
    assert cs.r_tip_mm < cs.r_root_mm
    assert cs.space_width_mm(cs.pitch_radius_mm) == pytest.approx(m * (np.pi / 2 + 2 * x * np.tan(a)), rel=1e-12)
    # the space narrows toward the root (it is an external "tooth")
    assert cs.space_width_mm(cs.r_root_mm) < cs.space_width_mm(cs.r_tip_mm)
    # positive shift deepens the root and widens the space at the reference circle
    deeper = dataclasses.replace(seed_design, circular_spline=dataclasses.replace(seed_design.circular_spline,
                                                                                  profile_shift=x + 0.1))
    cs2 = circular_spline_section(deeper)
    assert cs2.r_root_mm == pytest.approx(cs.r_root_mm + 0.1 * m)
    assert cs2.space_width_mm(25.8) > cs.space_width_mm(25.8)
    # outline: root arc, flank from the root, tip rounding (0.1 m) tangent to flank and tip
    # circle, tip arc to the tooth centre
    curves = cs.half_pitch_curves
    assert [c.kind for c in curves] == ["root", "flank", "tip", "tip"]
    ends = [c.evaluate(np.array([0.0, 1.0])) for c in curves]
    assert np.hypot(*ends[1][0]) == pytest.approx(cs.r_root_mm)
    assert cs.r_tip_mm < np.hypot(*ends[1][1]) == pytest.approx(cs.flank_end_radius_mm)
    assert np.hypot(*ends[2][1]) == pytest.approx(cs.r_tip_mm, abs=1e-12)
    assert np.arctan2(ends[3][1][1], ends[3][1][0]) == pytest.approx(np.pi / 172)
    _assert_tangent_chain(curves[1:])
    assert cs.tip_rounding.radius_mm == pytest.approx(0.1 * m)


def test_projection_onto_exact_curves_is_accurate(seed_design):
    fs, cs = flexspline_section(seed_design), circular_spline_section(seed_design)
    rng = np.random.default_rng(1)
    for curve in fs.half_pitch_curves + cs.half_pitch_curves:
        t = rng.uniform(0.05, 0.95, 20)
        pts = curve.evaluate(t)
        tan = curve.tangent(t)
        normal = np.column_stack([-tan[:, 1], tan[:, 0]]) / np.linalg.norm(tan, axis=1)[:, None]
        off = pts + 3e-4 * normal
        proj, t_back = curve.project(off)
        assert np.max(np.linalg.norm(proj - pts, axis=1)) < 1e-9
        assert np.allclose(t_back, t, atol=1e-8)


def test_involute_projection_from_the_base_circle_equals_the_newton_search(seed_design):
    """The involute's closed-form feet (its normals are the base circle's tangents) are those of
    the generic sampled Newton search, for points up to 0.15 mm off both flanks of either gear,
    beyond the flank's ends (clamped feet) and inside the base circle (the search itself)."""
    from gear.curves import ProfileCurve

    rng = np.random.default_rng(2)
    for section in (flexspline_section(seed_design), circular_spline_section(seed_design)):
        flank = section.flank
        for curve in (flank, dataclasses.replace(flank, side=-flank.side)):
            on = curve.evaluate(np.clip(rng.uniform(-0.3, 1.3, 3000), 0.0, 1.0))
            pts = on + rng.uniform(-0.15, 0.15, on.shape)
            pts[:100] *= 0.9 * curve.base_radius_mm / np.hypot(pts[:100, 0], pts[:100, 1])[:, None]
            foot, t = curve.project(pts)
            foot_search, t_search = ProfileCurve.project(curve, pts)
            assert np.max(np.linalg.norm(foot - foot_search, axis=1)) < 1e-12
            assert np.mean((t == 0.0) | (t == 1.0)) > 0.1          # clamped feet are tested too


def _small_gear(shift: float, teeth: int = 20) -> GearDesign:
    return GearDesign(module_mm=1.0, pressure_angle_rad=np.radians(20.0), teeth_flexspline=teeth,
                      teeth_circular=teeth + 2, wave_number=2,
                      flexspline=ToothSpec(shift, 1.0, 0.25, 0.38), circular_spline=ToothSpec(shift, 1.0, 0.25))


def test_undercut_and_pointed_teeth_are_rejected():
    flexspline_section(_small_gear(0.0))                      # x_min = 1 - 20 sin^2(20)/2 = -0.17
    with pytest.raises(DesignError, match="undercut"):
        flexspline_section(_small_gear(-0.5))
    with pytest.raises(DesignError, match="pointed"):
        flexspline_section(_small_gear(1.5))
