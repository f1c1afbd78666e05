"""Flexspline neutral-line kinematics under the wave generator (rigid-geometry model).

A flexspline material point at undeformed angle phi (rad, from the major axis, in the
wave-generator frame) on the neutral circle of radius r_m moves to a point P(phi) of the
deformed neutral line; its tooth stays rigid and turns with the normal of the deformed
neutral line (`axis_angle_rad`). Lengths in mm.

- ``cosine``: linear ring theory with w = w0 cos(n phi) (n = wave number), inextensible
  neutral line v' = -w, so v = -(w0 / n) sin(n phi); P = (r_m + w) e_r + v e_theta, and
  the tangent dP/dphi = (w' - v) e_r + r_m e_theta gives the axis turned by
  mu = atan((n - 1/n) w0 sin(n phi) / r_m) from e_r.
- ``elliptical``: the neutral line is an ellipse with semi-major axis r_m + w0 and the
  semi-minor axis that keeps its perimeter 2 pi r_m; the material point at arc length
  r_m phi from the major axis sits on the ellipse at that arc length (exact inextensibility).
- ``double_eccentric``: the neutral line is two circular arcs of radius rho centred at
  (+-e, 0) (the double-eccentric cam offset by the rim), meeting on the minor axis; e + rho =
  r_m + w0 and rho (pi/2 + asin(e/rho)) = pi r_m / 2 keep its length. The arcs meet with a
  kink on the minor axis, far from the engagement zone.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipeinc, ellipe

from .design import GearDesign
from .errors import DesignError


def default_neutral_radius_mm(design: GearDesign, root_radius_mm: float) -> float:
    """r_m: the case's neutral_radius_mm, or root radius minus half the rim thickness."""
    if design.neutral_radius_mm is not None:
        return design.neutral_radius_mm
    return root_radius_mm - 0.5 * design.rim_thickness_mm


class NeutralLine:
    """Deformed neutral line: `pose(phi)` -> (points (k,2) mm, tooth-axis angles (k,) rad)."""

    radius_mm: float

    def pose(self, phi_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def radial_displacement_mm(self, phi_rad: np.ndarray) -> np.ndarray:
        """w(phi): radial distance of the deformed point from the undeformed circle."""
        p, _ = self.pose(np.asarray(phi_rad, dtype=float))
        return np.hypot(p[:, 0], p[:, 1]) - self.radius_mm


@dataclass(frozen=True)
class CosineWave(NeutralLine):
    radius_mm: float
    w0_mm: float
    waves: int = 2

    def pose(self, phi_rad):
        phi = np.atleast_1d(np.asarray(phi_rad, dtype=float))
        n, r = self.waves, self.radius_mm
        w = self.w0_mm * np.cos(n * phi)
        v = -(self.w0_mm / n) * np.sin(n * phi)
        dw_minus_v = -(n - 1.0 / n) * self.w0_mm * np.sin(n * phi)
        er = np.column_stack([np.cos(phi), np.sin(phi)])
        et = np.column_stack([-np.sin(phi), np.cos(phi)])
        points = (r + w)[:, None] * er + v[:, None] * et
        return points, phi + np.arctan2(-dw_minus_v, r)


class _QuadrantSymmetric(NeutralLine):
    """A neutral line symmetric about both axes; subclasses give the first quadrant."""

    def _first_quadrant(self, s_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Point (k,2) and outward normal (k,2) at arc length s in [0, pi r_m / 2]."""
        raise NotImplementedError

    def pose(self, phi_rad):
        phi = np.mod(np.atleast_1d(np.asarray(phi_rad, dtype=float)), 2.0 * np.pi)
        quadrant = np.minimum((phi // (0.5 * np.pi)).astype(int), 3)
        reduced = np.choose(quadrant, [phi, np.pi - phi, phi - np.pi, 2.0 * np.pi - phi])
        sx = np.where((quadrant == 1) | (quadrant == 2), -1.0, 1.0)
        sy = np.where(quadrant >= 2, -1.0, 1.0)
        p, nrm = self._first_quadrant(self.radius_mm * reduced)
        points = np.column_stack([sx * p[:, 0], sy * p[:, 1]])
        return points, np.arctan2(sy * nrm[:, 1], sx * nrm[:, 0])


@dataclass(frozen=True)
class EllipticalCam(_QuadrantSymmetric):
    radius_mm: float
    w0_mm: float

    @property
    def semi_axes_mm(self) -> tuple[float, float]:
        """(a, b) with a = r_m + w0 and perimeter 4 a E(1 - b^2/a^2) = 2 pi r_m."""
        a, r = self.radius_mm + self.w0_mm, self.radius_mm
        b = brentq(lambda b: 4.0 * a * ellipe(1.0 - (b / a) ** 2) - 2.0 * np.pi * r,
                   1e-9 * a, a, xtol=1e-14)
        return a, b

    def _first_quadrant(self, s_mm):
        a, b = self.semi_axes_mm
        m = 1.0 - (a / b) ** 2                    # arc length s(t) = b E(t | m), x = a cos t
        t = s_mm / self.radius_mm                 # start near the circle's angle
        for _ in range(40):
            ds = b * np.sqrt(1.0 - m * np.sin(t) ** 2)
            step = (b * ellipeinc(t, m) - s_mm) / ds
            t = t - step
            if np.max(np.abs(step)) < 1e-15:
                break
        points = np.column_stack([a * np.cos(t), b * np.sin(t)])
        normals = np.column_stack([b * np.cos(t), a * np.sin(t)])
        return points, normals


@dataclass(frozen=True)
class DoubleEccentricCam(_QuadrantSymmetric):
    radius_mm: float
    w0_mm: float

    @property
    def arc_radius_and_offset_mm(self) -> tuple[float, float]:
        """(rho, e) with e + rho = r_m + w0 and rho (pi/2 + asin(e/rho)) = pi r_m / 2.

        The quarter length falls from (r_m + w0) pi/2 at e = 0 (slope -(pi/2 - 1)); the root
        is searched for e in [0, (r_m + w0)/3], where it is unique.
        """
        big = self.radius_mm + self.w0_mm

        def excess(e: float) -> float:
            rho = big - e
            return rho * (0.5 * np.pi + np.arcsin(e / rho)) - 0.5 * np.pi * self.radius_mm

        e = brentq(excess, 0.0, big / 3.0, xtol=1e-14)
        return big - e, e

    def _first_quadrant(self, s_mm):
        rho, e = self.arc_radius_and_offset_mm
        beta = s_mm / rho
        normals = np.column_stack([np.cos(beta), np.sin(beta)])
        return np.column_stack([e + rho * np.cos(beta), rho * np.sin(beta)]), normals


def neutral_line(design: GearDesign, root_radius_mm: float) -> NeutralLine:
    """The deformed neutral line of the design's wave-generator shape."""
    r_m = default_neutral_radius_mm(design, root_radius_mm)
    w0 = design.radial_deformation_mm
    if w0 >= r_m:
        raise DesignError(f"radial deformation {w0} mm must be smaller than the neutral radius {r_m:.4f} mm")
    if design.wave_shape == "cosine":
        return CosineWave(r_m, w0, design.wave_number)
    if design.wave_number != 2:
        raise DesignError(f"wave generator shape {design.wave_shape!r} needs wave_number = 2")
    if design.wave_shape == "elliptical":
        return EllipticalCam(r_m, w0)
    return DoubleEccentricCam(r_m, w0)


def circular_spline_rotation_rad(design: GearDesign, wg_angle_rad: float) -> float:
    """Rotation of the circular spline relative to the flexspline (rad) after the wave
    generator has turned by `wg_angle_rad` relative to the flexspline: psi (Z_c - Z_f) / Z_c.

    With the flexspline held, the circular spline follows the wave generator at 1 / i, i =
    Z_c / (Z_c - Z_f); after one flexspline pitch 2 pi / Z_f the configuration repeats,
    rotated by that pitch, with the circular spline one of its own pitches back.
    """
    zf, zc = design.teeth_flexspline, design.teeth_circular
    return float(wg_angle_rad) * (zc - zf) / zc
