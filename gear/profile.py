"""Tooth outlines of the flexspline (external, rack-generated) and circular spline (internal).

Flexspline: the tooth is the envelope of a generating rack with profile shift xi m,
addendum (h_a* + c*) m and a tip rounding of radius rho* m. The straight rack flank
generates the involute, the rounding the trochoidal root fillet (gear.curves).
Circular spline: documented rack-equivalent construction. Its tooth space is the
"tooth" of an external gear with the same shift (space width on the reference circle
m (pi/2 + 2 xi tan alpha)), bounded by the tip circle r + (xi - h_a*) m and the root circle
r + (h_a* + c* + xi) m; the involute runs from tip to root circle with a sharp root corner
(a shaper-cut internal gear has a small root rounding there, where the flexspline tip
never reaches; `checks` verifies that radial clearance).

Conventions: tooth 0 of the flexspline and tooth space 0 of the circular spline are
centred on +x; "left" = counter-clockwise side (+theta), "right" = clockwise side.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from .curves import ArcCurve, InvoluteCurve, ProfileCurve, RoundingArcCurve, TrochoidFilletCurve
from .design import GearDesign
from .errors import DesignError
from .involute import half_angle, inv


def mirror(curve: ProfileCurve) -> ProfileCurve:
    """The curve mirrored about the x axis (the other flank of a symmetric tooth)."""
    if isinstance(curve, ArcCurve):
        return replace(curve, theta0_rad=-curve.theta0_rad, theta1_rad=-curve.theta1_rad)
    if isinstance(curve, RoundingArcCurve):
        return replace(curve, centre_y_mm=-curve.centre_y_mm, angle0_rad=-curve.angle0_rad,
                       angle1_rad=-curve.angle1_rad)
    return replace(curve, side=-curve.side)


def chain_polyline(curves: list[ProfileCurve], spacing_mm: float) -> np.ndarray:
    """Concatenate curve polylines (k, 2) without duplicating shared end points."""
    parts = [c.polyline(spacing_mm) for c in curves]
    return np.vstack([parts[0]] + [p[1:] for p in parts[1:]])


def _symmetric_outline(half: list[ProfileCurve], spacing_mm: float) -> np.ndarray:
    """Whole outline from angle -pitch/2 to +pitch/2 for a half chain starting on +x."""
    right = chain_polyline([mirror(c) for c in half], spacing_mm)[::-1]
    left = chain_polyline(half, spacing_mm)
    return np.vstack([right, left[1:]])


@dataclass(frozen=True)
class FlexsplineSection:
    """Cross-section of the flexspline rim: tooth outline, radii (mm) and angles (rad)."""

    teeth: int
    module_mm: float
    pressure_angle_rad: float
    profile_shift: float
    pitch_radius_mm: float
    base_radius_mm: float
    r_tip_mm: float
    r_root_mm: float
    r_bore_mm: float
    r_form_mm: float
    face_width_mm: float
    half_angle_base_rad: float
    half_pitch_curves: tuple[ProfileCurve, ...]

    @property
    def pitch_angle_rad(self) -> float:
        return 2.0 * np.pi / self.teeth

    @property
    def tip_half_angle_rad(self) -> float:
        """Polar angle of the left tip corner (where flank meets tip circle)."""
        return float(half_angle(self.r_tip_mm, self.base_radius_mm, self.half_angle_base_rad))

    @property
    def tip_corner_mm(self) -> np.ndarray:
        """Left tip corner (x, y) of tooth 0; the right one is its mirror image."""
        a = self.tip_half_angle_rad
        return self.r_tip_mm * np.array([np.cos(a), np.sin(a)])

    def half_thickness_angle_rad(self, radius_mm: np.ndarray | float) -> np.ndarray:
        """Half tooth angle psi(R) on the involute part (r_form <= R <= r_tip)."""
        return half_angle(radius_mm, self.base_radius_mm, self.half_angle_base_rad)

    def tooth_thickness_mm(self, radius_mm: float) -> float:
        """Arc tooth thickness 2 R psi(R) on the circle of radius R (involute part)."""
        return float(2.0 * radius_mm * self.half_thickness_angle_rad(radius_mm))

    def space_width_mm(self, radius_mm: float) -> float:
        """Arc space width R (2 pi / Z) - thickness on the circle of radius R."""
        return float(radius_mm * self.pitch_angle_rad - self.tooth_thickness_mm(radius_mm))

    def outline(self, spacing_mm: float) -> np.ndarray:
        """Polyline (k, 2) of tooth 0 from the space centre at -pitch/2 to the one at +pitch/2."""
        return _symmetric_outline(list(self.half_pitch_curves), spacing_mm)

    @cached_property
    def curve_kinds(self) -> tuple[str, ...]:
        return tuple(c.kind for c in self.half_pitch_curves)


@dataclass(frozen=True)
class CircularSplineSection:
    """Cross-section of the circular spline (internal teeth), radii in mm, angles in rad."""

    teeth: int
    module_mm: float
    profile_shift: float
    pitch_radius_mm: float
    base_radius_mm: float
    r_tip_mm: float       # smallest radius (internal tooth tips)
    r_root_mm: float      # largest radius (space bottom)
    half_angle_base_rad: float
    half_pitch_curves: tuple[ProfileCurve, ...]   # space centre (+x, r_root) ccw to tooth centre

    @property
    def pitch_angle_rad(self) -> float:
        return 2.0 * np.pi / self.teeth

    @property
    def flank_end_radius_mm(self) -> float:
        """Radius where the involute flank ends toward the tip (r_tip, or above it when rounded)."""
        return float(self.half_pitch_curves[1].r1_mm)

    @property
    def tip_rounding(self) -> RoundingArcCurve | None:
        """The rounding of the left tip edge of tooth space 0, if any."""
        curve = self.half_pitch_curves[2]
        return curve if isinstance(curve, RoundingArcCurve) else None

    def half_space_angle_rad(self, radius_mm: np.ndarray | float) -> np.ndarray:
        """Half space angle psi_c(R) = psi_cb - inv(alpha_R) on the involute flank."""
        return half_angle(radius_mm, self.base_radius_mm, self.half_angle_base_rad)

    def space_width_mm(self, radius_mm: float) -> float:
        return float(2.0 * radius_mm * self.half_space_angle_rad(radius_mm))

    def tooth_thickness_mm(self, radius_mm: float) -> float:
        return float(radius_mm * self.pitch_angle_rad - self.space_width_mm(radius_mm))

    def outline(self, spacing_mm: float) -> np.ndarray:
        """Polyline (k, 2) of space 0 from the tooth centre at -pitch/2 to the one at +pitch/2."""
        return _symmetric_outline(list(self.half_pitch_curves), spacing_mm)


def _half_angle_base(module_mm: float, teeth: int, shift: float, alpha: float) -> float:
    """psi_b = s / (2 r) + inv(alpha) with s = m (pi/2 + 2 xi tan alpha) on r = m Z / 2."""
    s = module_mm * (0.5 * np.pi + 2.0 * shift * np.tan(alpha))
    return s / (module_mm * teeth) + float(inv(alpha))


def flexspline_section(design: GearDesign) -> FlexsplineSection:
    """Rack-generated flexspline tooth (tooth 0 on +x) and rim radii; DesignError if impossible."""
    m, alpha, z = design.module_mm, design.pressure_angle_rad, design.teeth_flexspline
    spec, x = design.flexspline, design.xi_f
    r = 0.5 * m * z
    r_b = r * np.cos(alpha)
    h_tool = (spec.addendum_coef + spec.tip_clearance_coef) * m
    rho = spec.tool_tip_radius_coef * m
    pitch = np.pi * m
    r_tip = r + (spec.addendum_coef + x) * m
    r_root = r + (x - spec.addendum_coef - spec.tip_clearance_coef) * m
    r_bore = r_root - design.rim_thickness_mm

    # Rack tip rounding: straight flank ends at depth d0 below the reference line.
    d0 = h_tool - rho * (1.0 - np.sin(alpha))
    u_c = 0.25 * pitch + d0 * np.tan(alpha) + rho * np.cos(alpha)
    y_c = r + x * m - h_tool + rho
    if u_c > 0.5 * pitch + 1e-12:
        raise DesignError(
            f"flexspline tool tip radius {rho:.4g} mm too large: the rack tip roundings overlap "
            f"(tool_tip_radius_coef must be smaller)")
    depth_below_rolling = d0 - x * m
    along_action = r * np.sin(alpha) - depth_below_rolling / np.sin(alpha)
    if along_action < 0.0:
        raise DesignError(f"flexspline undercut: the rack flank cuts below the base circle "
                          f"(profile shift {x:.4f} too small)")
    r_form = float(np.hypot(r_b, along_action))
    psi_b = _half_angle_base(m, z, x, alpha)
    if r_tip <= r_form:
        raise DesignError(f"flexspline tip radius {r_tip:.4f} mm lies below the form radius "
                          f"{r_form:.4f} mm: no involute flank")
    psi_tip = float(half_angle(r_tip, r_b, psi_b))
    if psi_tip <= 0.0:
        raise DesignError(f"flexspline tooth is pointed below its tip circle {r_tip:.4f} mm")
    phi_root = u_c / r
    curves: list[ProfileCurve] = [
        ArcCurve("tip", r_tip, 0.0, psi_tip),
        InvoluteCurve("flank", r_b, psi_b, r_tip, r_form, side=1),
        TrochoidFilletCurve("fillet", r, u_c, y_c, rho, 0.5 * np.pi - alpha, side=1),
    ]
    if phi_root < np.pi / z - 1e-12:
        curves.append(ArcCurve("root", r_root, phi_root, np.pi / z))
    return FlexsplineSection(
        teeth=z, module_mm=m, pressure_angle_rad=alpha, profile_shift=x,
        pitch_radius_mm=r, base_radius_mm=r_b, r_tip_mm=r_tip, r_root_mm=r_root,
        r_bore_mm=r_bore, r_form_mm=r_form, face_width_mm=design.face_width_mm,
        half_angle_base_rad=psi_b, half_pitch_curves=tuple(curves))


def _rounded_internal_tip(r_b: float, psi_b: float, r_root: float, r_tip: float, rho: float,
                          teeth: int) -> tuple[InvoluteCurve, tuple[ProfileCurve, ...]]:
    """Flank, tip rounding and tip arc of an internal tooth whose tip edge is rounded by rho.

    The rounding circle lies in the tooth, tangent to the tip circle (centre at radius
    r_tip + rho) and to the flank: points at normal distance rho from an involute lie on the
    involute of the same base circle turned by rho / r_b, so the centre's polar angle is
    psi(r_tip + rho) + rho / r_b. The flank ends at the centre's projection onto it.
    """
    r_c = r_tip + rho
    theta_c = float(half_angle(r_c, r_b, psi_b)) + rho / r_b
    centre = r_c * np.array([np.cos(theta_c), np.sin(theta_c)])
    if theta_c >= np.pi / teeth:
        raise DesignError(f"circular spline tip rounding {rho:.4g} mm is wider than the tooth tip")
    extended = InvoluteCurve("flank", r_b, psi_b, r_root, r_tip, side=1)
    foot, _ = extended.project(centre[None, :])
    r_foot = float(np.hypot(*foot[0]))
    flank = InvoluteCurve("flank", r_b, psi_b, r_root, r_foot, side=1)
    a0 = float(np.arctan2(*(foot[0] - centre)[::-1]))
    a1 = theta_c + np.pi                     # the tip-circle tangency, towards the axis
    a1 = a0 + np.angle(np.exp(1j * (a1 - a0)))
    rounding = RoundingArcCurve("tip", float(centre[0]), float(centre[1]), rho, a0, a1)
    return flank, (rounding, ArcCurve("tip", r_tip, theta_c, np.pi / teeth))


def circular_spline_section(design: GearDesign) -> CircularSplineSection:
    """Internal circular-spline space 0 on +x (rack-equivalent construction, see module doc)."""
    m, alpha, z = design.module_mm, design.pressure_angle_rad, design.teeth_circular
    spec, x = design.circular_spline, design.xi_c
    r = 0.5 * m * z
    r_b = r * np.cos(alpha)
    r_tip = r + (x - spec.addendum_coef) * m
    r_root = r + (spec.addendum_coef + spec.tip_clearance_coef + x) * m
    psi_b = _half_angle_base(m, z, x, alpha)
    if r_tip <= r_b:
        raise DesignError(f"circular spline tip radius {r_tip:.4f} mm lies inside its base "
                          f"circle {r_b:.4f} mm: no involute flank at the tips")
    psi_root = float(half_angle(r_root, r_b, psi_b))
    psi_tip = float(half_angle(r_tip, r_b, psi_b))
    if psi_root <= 0.0:
        raise DesignError("circular spline tooth space closes below its root circle")
    if psi_tip >= np.pi / z:
        raise DesignError("circular spline teeth are pointed at their tip circle")
    rho = spec.tip_rounding_coef * m
    flank = InvoluteCurve("flank", r_b, psi_b, r_root, r_tip, side=1)
    if rho > 0.0:
        flank, tip_curves = _rounded_internal_tip(r_b, psi_b, r_root, r_tip, rho, z)
    else:
        tip_curves = (ArcCurve("tip", r_tip, psi_tip, np.pi / z),)
    curves = (ArcCurve("root", r_root, 0.0, psi_root), flank, *tip_curves)
    return CircularSplineSection(
        teeth=z, module_mm=m, profile_shift=x, pitch_radius_mm=r, base_radius_mm=r_b,
        r_tip_mm=r_tip, r_root_mm=r_root, half_angle_base_rad=psi_b, half_pitch_curves=curves)
