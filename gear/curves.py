"""Exact plane curves of a tooth outline, with evaluation and closest-point projection.

Every curve is a map t in [0, 1] -> (x, y) in mm. `project` finds the closest point on
the curve (clamped to its ends) by dense sampling followed by Newton iterations on
f(t) = (C(t) - P) . C'(t) = 0, which converges to well below 1e-9 mm, a point stopping once its
step is below 1e-15; the arcs and the involute project in closed form.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .involute import inv

_SAMPLES = 64          # initial guesses per curve for the projection
_NEWTON_STEPS = 30
_FD_STEP = 1e-6        # parameter step for the second derivative (central difference)


class ProfileCurve:
    """Base class: subclasses define `_point(t)`, `_tangent(t)` (d point / dt) and a
    `kind` field ("tip", "flank", "fillet" or "root")."""


    def _point(self, t: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _tangent(self, t: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def evaluate(self, t: np.ndarray | float) -> np.ndarray:
        """Points (k, 2) in mm at parameters t (k,) in [0, 1]."""
        return self._point(np.atleast_1d(np.asarray(t, dtype=float)))

    def tangent(self, t: np.ndarray | float) -> np.ndarray:
        """Derivative d point / dt (k, 2) in mm."""
        return self._tangent(np.atleast_1d(np.asarray(t, dtype=float)))

    @property
    def length_mm(self) -> float:
        """Arc length by 64-point Gauss-Legendre quadrature of |C'(t)|."""
        nodes, weights = np.polynomial.legendre.leggauss(64)
        t = 0.5 * (nodes + 1.0)
        return float(0.5 * np.sum(weights * np.linalg.norm(self._tangent(t), axis=1)))

    def polyline(self, spacing_mm: float) -> np.ndarray:
        """Points (k, 2) along the curve, ends included, at most `spacing_mm` apart (chord)."""
        n = max(2, int(np.ceil(self.length_mm / spacing_mm)) + 1)
        return self.evaluate(np.linspace(0.0, 1.0, n))

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Closest points on the curve (k, 2) mm and their parameters t (k,)."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        grid = np.linspace(0.0, 1.0, _SAMPLES)
        samples = self._point(grid)
        d2 = ((p[:, None, :] - samples[None, :, :]) ** 2).sum(axis=2)
        t = grid[np.argmin(d2, axis=1)]
        active = np.arange(len(p))          # the points still moving
        for _ in range(_NEWTON_STEPS):
            ta = t[active]
            c = self._point(ta)
            dc = self._tangent(ta)
            ddc = (self._tangent(ta + _FD_STEP) - self._tangent(ta - _FD_STEP)) / (2 * _FD_STEP)
            r = c - p[active]
            f = (r * dc).sum(axis=1)
            df = (dc * dc).sum(axis=1) + (r * ddc).sum(axis=1)
            step = -f / np.where(np.abs(df) > 0, df, 1.0)
            t_new = np.clip(ta + step, 0.0, 1.0)
            t[active] = t_new
            active = active[np.abs(t_new - ta) >= 1e-15]
            if not active.size:
                break
        return self._point(t), t


@dataclass(frozen=True)
class ArcCurve(ProfileCurve):
    """Circular arc about the origin: radius R, polar angle from theta0 to theta1 (rad)."""

    kind: str
    radius_mm: float
    theta0_rad: float
    theta1_rad: float

    def _angle(self, t: np.ndarray) -> np.ndarray:
        return self.theta0_rad + (self.theta1_rad - self.theta0_rad) * t

    def _point(self, t):
        a = self._angle(t)
        return self.radius_mm * np.column_stack([np.cos(a), np.sin(a)])

    def _tangent(self, t):
        a = self._angle(t)
        k = self.radius_mm * (self.theta1_rad - self.theta0_rad)
        return k * np.column_stack([-np.sin(a), np.cos(a)])

    def project(self, points):
        """Exact closest points: the polar angle of each point, clamped to the arc."""
        t = _arc_parameter(np.atleast_2d(np.asarray(points, dtype=float)), self.theta0_rad,
                           self.theta1_rad)
        return self._point(t), t


@dataclass(frozen=True)
class RoundingArcCurve(ProfileCurve):
    """Circular arc of radius rho about (cx, cy), angle about its centre from a0 to a1 (rad):
    an edge rounding between two profile curves."""

    kind: str
    centre_x_mm: float
    centre_y_mm: float
    radius_mm: float
    angle0_rad: float
    angle1_rad: float

    def _angle(self, t):
        return self.angle0_rad + (self.angle1_rad - self.angle0_rad) * t

    def _point(self, t):
        a = self._angle(t)
        return np.column_stack([self.centre_x_mm + self.radius_mm * np.cos(a),
                                self.centre_y_mm + self.radius_mm * np.sin(a)])

    def _tangent(self, t):
        a = self._angle(t)
        k = self.radius_mm * (self.angle1_rad - self.angle0_rad)
        return k * np.column_stack([-np.sin(a), np.cos(a)])

    @property
    def centre_mm(self) -> np.ndarray:
        """Centre (x, y) of the rounding circle (mm)."""
        return np.array([self.centre_x_mm, self.centre_y_mm])

    def reversed(self) -> "RoundingArcCurve":
        """The same arc traversed from its end to its start."""
        return replace(self, angle0_rad=self.angle1_rad, angle1_rad=self.angle0_rad)

    def project(self, points):
        """Exact closest points: the angle of each point about the centre, clamped to the arc."""
        p = np.atleast_2d(np.asarray(points, dtype=float)) - self.centre_mm
        t = _arc_parameter(p, self.angle0_rad, self.angle1_rad)
        return self._point(t), t


def _arc_parameter(points: np.ndarray, angle0_rad: float, angle1_rad: float) -> np.ndarray:
    """Parameter t (k,) of the closest points on a circular arc, for points (k, 2) given
    relative to the arc's centre: their polar angle, unwrapped next to the arc's middle and
    clamped to [angle0, angle1] (the closest point of a circle lies on the ray through p)."""
    lo, hi = sorted((angle0_rad, angle1_rad))
    mid = 0.5 * (lo + hi)
    a = np.arctan2(points[:, 1], points[:, 0])
    a = np.clip(mid + np.angle(np.exp(1j * (a - mid))), lo, hi)
    return (a - angle0_rad) / (angle1_rad - angle0_rad)


@dataclass(frozen=True)
class InvoluteCurve(ProfileCurve):
    """Involute of the base circle r_b, as polar angle theta(R) = sign * (psi_b - inv alpha_R).

    Runs from radius r0 to r1 (t = 0 at r0). `half_angle_base_rad` is psi_b, the polar angle
    of the involute's start on the base circle measured from the symmetry axis (+x), and
    `side` = +1 puts the flank at positive angles (counter-clockwise of +x), -1 mirrors it.
    Parametrised by the roll angle u: R = r_b sqrt(1 + u^2), alpha_R = arctan(u).
    """

    kind: str
    base_radius_mm: float
    half_angle_base_rad: float
    r0_mm: float
    r1_mm: float
    side: int = 1

    def _roll(self, r):
        return np.sqrt(np.maximum((r / self.base_radius_mm) ** 2 - 1.0, 0.0))

    def _u(self, t):
        u0, u1 = self._roll(self.r0_mm), self._roll(self.r1_mm)
        return u0 + (u1 - u0) * t, u1 - u0

    def _point(self, t):
        u, _ = self._u(t)
        radius = self.base_radius_mm * np.sqrt(1.0 + u * u)
        theta = self.side * (self.half_angle_base_rad - inv(np.arctan(u)))
        return radius[:, None] * np.column_stack([np.cos(theta), np.sin(theta)])

    def _tangent(self, t):
        u, du = self._u(t)
        # d/du of r_b (cos theta + ...): radius' = r_b u / sqrt(1+u^2), theta' = -side u^2/(1+u^2)
        radius = self.base_radius_mm * np.sqrt(1.0 + u * u)
        theta = self.side * (self.half_angle_base_rad - inv(np.arctan(u)))
        dr = self.base_radius_mm * u / np.sqrt(1.0 + u * u)
        dth = -self.side * u * u / (1.0 + u * u)
        c, s = np.cos(theta), np.sin(theta)
        return du * np.column_stack([dr * c - radius * s * dth, dr * s + radius * c * dth])

    def project(self, points):
        """Closest points from the involute's normals, which are the tangents of its base
        circle: the point C(u) at roll angle u has its normal through the base-circle point at
        polar angle psi_b - u (side +1), so a point P at radius rho > r_b and polar angle phi
        lies on the normals at u = psi_b - phi +- arccos(r_b / rho) (the one nearest to the
        flank's roll range, modulo 2 pi). Of those two, clamped to the flank, and the flank's
        ends, the nearest is the closest point; points inside the base circle take the
        sampled Newton search of `ProfileCurve.project`."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        q = p * np.array([1.0, float(self.side)])              # mirrored onto the side +1 involute
        rho = np.hypot(q[:, 0], q[:, 1])
        outside = rho > self.base_radius_mm
        u0, u1 = self._roll(self.r0_mm), self._roll(self.r1_mm)
        reach = np.arccos(np.minimum(self.base_radius_mm / np.where(outside, rho, 1.0), 1.0))
        base = self.half_angle_base_rad - np.arctan2(q[:, 1], q[:, 0])
        candidates = [np.zeros(len(p)), np.ones(len(p))]
        for u in (base + reach, base - reach):
            u = u - 2.0 * np.pi * np.round((u - 0.5 * (u0 + u1)) / (2.0 * np.pi))
            candidates.append(np.clip((u - u0) / (u1 - u0), 0.0, 1.0))
        t_all = np.stack(candidates)                                          # (4, k)
        d2 = np.stack([((self._point(t) - p) ** 2).sum(axis=1) for t in t_all])
        t = t_all[np.argmin(d2, axis=0), np.arange(len(p))]
        if not outside.all():
            t[~outside] = super().project(p[~outside])[1]
        return self._point(t), t


@dataclass(frozen=True)
class TrochoidFilletCurve(ProfileCurve):
    """Root fillet cut by the rounded tip of a generating rack (envelope of the tip circle).

    Rack frame: rolling line y = r (pitch radius r), tool tip-circle centre at
    (u_c, y_c), radius rho. With the normal angle beta in [0, beta_max] (0 at the root,
    pi/2 - alpha where the fillet meets the straight rack flank), the gear roll angle is
    phi = (u_c - (y_c - r) tan beta) / r and the generated point, in the rack-stationary
    frame Q = ((y_c - r) tan beta - rho sin beta, y_c - rho cos beta), is Rot(-phi) Q in
    the gear frame (tooth centred on +y, this flank at clockwise angles). The result is
    finally mapped to the tooth-on-+x convention by the reflection (X, Y) -> (Y, side X).
    t = 0 at the flank end (beta_max), t = 1 at the root end (beta = 0).
    """

    kind: str
    pitch_radius_mm: float
    centre_u_mm: float
    centre_y_mm: float
    tip_radius_mm: float
    beta_max_rad: float
    side: int = 1

    def _beta(self, t):
        return self.beta_max_rad * (1.0 - t)

    def _point(self, t):
        b = self._beta(t)
        r, yc, rho = self.pitch_radius_mm, self.centre_y_mm, self.tip_radius_mm
        phi = (self.centre_u_mm - (yc - r) * np.tan(b)) / r
        qx = (yc - r) * np.tan(b) - rho * np.sin(b)
        qy = yc - rho * np.cos(b)
        gx = np.cos(phi) * qx + np.sin(phi) * qy        # Rot(-phi) Q
        gy = -np.sin(phi) * qx + np.cos(phi) * qy
        return np.column_stack([gy, self.side * gx])

    def _tangent(self, t):
        b = self._beta(t)
        db = -self.beta_max_rad
        r, yc, rho = self.pitch_radius_mm, self.centre_y_mm, self.tip_radius_mm
        sec2 = 1.0 / np.cos(b) ** 2
        phi = (self.centre_u_mm - (yc - r) * np.tan(b)) / r
        dphi = -(yc - r) * sec2 / r
        qx = (yc - r) * np.tan(b) - rho * np.sin(b)
        qy = yc - rho * np.cos(b)
        dqx = (yc - r) * sec2 - rho * np.cos(b)
        dqy = rho * np.sin(b)
        c, s = np.cos(phi), np.sin(phi)
        dgx = c * dqx + s * dqy + dphi * (-s * qx + c * qy)
        dgy = -s * dqx + c * dqy + dphi * (-c * qx - s * qy)
        return db * np.column_stack([dgy, self.side * dgx])
