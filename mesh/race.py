"""The outer race of the wave-generator bearing: a structured P2 ring sector with exact arcs.

The race is a plain ring r_inner <= r <= r_outer (the groove is in the ball's contact law,
not in the mesh) over the extent of the flexspline mesh, one slice width long, built from
`fe.primitives.cylinder_sector` (Kuhn-split hexahedra, midside nodes on the exact arcs) and
turned to start at `theta_start_rad`. Its angular step divides the ball spacing 2 pi / N an
even number m >= 4 of times, so that every ball centre lies on a line of nodes, the
window of one element on either side of a ball holds no node of a neighbouring ball's
window, and the quarter (N m / 4 steps) and half ring (N m / 2 steps) close on nodes for an
even ball count. Face tags: inner (the raceway), outer (against the flexspline bore), zmin,
zmax, theta0, theta1. Units: mm, rad.
"""
from __future__ import annotations

import math

import numpy as np

import fe
from fe.primitives import cylinder_sector

#: Fewest angular steps per ball spacing (even, so that the windows of neighbouring balls
#: share no node).
MIN_STEPS_PER_BALL = 4
RADIAL_LAYERS = 2
"""P2 layers through the race: it works as a thin ring in bending, which two quadratic layers
represent (the seed race's ovalization under a cos 2 theta pressure moves by 5e-5 from 2 to 7
layers); its surfaces, not its thickness, follow the bore's mesh size."""


def race_angular_step_rad(ball_count: int, radius_mm: float, size_mm: float) -> float:
    """2 pi / (N m) with the smallest even m >= MIN_STEPS_PER_BALL whose arc at `radius_mm`
    is at most `size_mm`."""
    m = max(MIN_STEPS_PER_BALL, math.ceil(2.0 * math.pi * radius_mm / (ball_count * size_mm)))
    return 2.0 * math.pi / (ball_count * (m + m % 2))


def build_race_mesh(r_inner_mm: float, r_outer_mm: float, width_mm: float, theta_start_rad: float,
                    span_rad: float, step_rad: float, size_mm: float) -> fe.TetMesh:
    """The race sector theta_start .. theta_start + span (rad), z in [0, width] (mm).

    `step_rad` (from `race_angular_step_rad`) must divide the span; `RADIAL_LAYERS` radial
    layers, axial divisions ceil(width / size)."""
    steps = span_rad / step_rad
    if abs(steps - round(steps)) > 1e-6:
        raise ValueError(f"race: the angular step {step_rad:.6g} rad does not divide the span {span_rad:.6g} rad")
    axial = max(1, math.ceil(width_mm / size_mm - 1e-9))
    mesh = cylinder_sector(r_inner_mm, r_outer_mm, span_rad, width_mm, (RADIAL_LAYERS, int(round(steps)), axial))
    c, s = np.cos(theta_start_rad), np.sin(theta_start_rad)
    mesh.points[:, :2] = mesh.points[:, :2] @ np.array([[c, s], [-s, c]])
    return mesh
