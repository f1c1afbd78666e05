"""Contact verification cases shared by tests/contact and bench/contact.py.

Hertz: a quarter of a cylinder slice (radius R, with a small central hole r_hole) pressed by a
prescribed displacement of its flat top face onto a rigid plane y = 0. Polar mesh graded
towards the contact point, built by mapping `fe.primitives.box` on the unit cube:
r = r(s) and theta = theta(t) in [-pi/2, 0], z in [0, thickness]. Tags: xmax (the arc,
contact candidate), ymin (the symmetry plane x = 0), ymax (the loaded face y = R), zmin and
zmax (plane strain: zero axial displacement), xmin (the hole, free).

Cam: a quarter ring (symmetry on theta0, theta1, zmin, zmax) pushed from its bore by a
rigid elliptical cam (semi-axes r_inner + push and r_inner - relief), given as a dense
polyline or with the exact ellipse projection as refine callback.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import fe
from fe.contact import ContactOptions, ContactPair, solve_contact
from fe.contact.obstacles import Plane, PrismaticCurve

RADIUS = 10.0
HOLE = 0.5
THICKNESS = 0.1
MATERIAL = fe.Material(200000.0, 0.3)
E_STAR = MATERIAL.youngs_modulus_mpa / (1.0 - MATERIAL.poisson_ratio ** 2)


def graded(length: float, h: float, fine_length: float, growth: float) -> np.ndarray:
    """Node distances from 0: uniform steps h over fine_length, then geometric to length."""
    x = list(np.arange(int(np.ceil(fine_length / h)) + 1) * h)
    n_fine = len(x) - 1
    step = h
    while x[-1] < length:
        step *= growth
        x.append(x[-1] + step)
    x = np.asarray(x)
    x[n_fine:] = x[n_fine] + (x[n_fine:] - x[n_fine]) * (length - x[n_fine]) / (x[-1] - x[n_fine])
    return x


def hertz_mesh(h: float, fine_length: float, growth: float = 1.3, order: int = 2) -> fe.TetMesh:
    """Graded quarter-cylinder slice; element size h near the contact point (mm)."""
    r_nodes = RADIUS - graded(RADIUS - HOLE, h, fine_length, growth)[::-1]
    s_nodes = graded(0.5 * np.pi * RADIUS, h, fine_length, growth)
    mesh = fe.primitives.box((1.0, 1.0, 1.0), (r_nodes.size - 1, s_nodes.size - 1, 1), order=order)
    p = mesh.points
    r = np.interp(p[:, 0], np.linspace(0.0, 1.0, r_nodes.size), r_nodes)
    theta = -0.5 * np.pi + np.interp(p[:, 1], np.linspace(0.0, 1.0, s_nodes.size), s_nodes) / RADIUS
    mesh.points = np.column_stack([r * np.cos(theta), RADIUS + r * np.sin(theta), THICKNESS * p[:, 2]])
    return mesh


@dataclass
class HertzOutcome:
    force_per_length: float     # N/mm, full cylinder
    half_width: float           # mm, from the second moment of the contact forces
    peak_pressure: float        # MPa, at the contact point
    half_width_theory: float
    peak_pressure_theory: float
    result: object
    n_dofs: int


def run_hertz(h: float, approach: float, fine_length: float, system_out: list | None = None,
              options: ContactOptions | None = None, pair: ContactPair | None = None) -> HertzOutcome:
    """Solve the case with top displacement -approach (mm); compare with Hertz. `pair`: the
    cylinder's face "xmax" against the plane y = 0 unless given."""
    mesh = hertz_mesh(h, fine_length)
    K = fe.assemble_stiffness(mesh, MATERIAL)
    cons = (fe.Constraints(mesh).symmetry("ymin").symmetry("zmin").symmetry("zmax")
            .fix("ymax", [1], -approach))
    system = fe.LinearSystem(K, cons)
    if system_out is not None:
        system_out.append(system)
    pair = ContactPair(Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0)), "xmax") if pair is None else pair
    result = solve_contact(mesh, system, np.zeros(mesh.n_dofs), pair, options)
    surface = result.surfaces["xmax"]
    f_y = surface.nodal_forces[:, 1]
    x = mesh.points[:, 0] + result.u[0::3]
    force = 2.0 * f_y.sum() / THICKNESS
    half_width = 2.0 * np.sqrt(np.sum(f_y * x ** 2) / f_y.sum())
    at_origin = surface.row_nodes[np.abs(mesh.points[surface.row_nodes, 0]) < 1e-12]
    peak = float(np.mean(surface.pressure[at_origin]))
    a_theory = 2.0 * np.sqrt(RADIUS * force / (np.pi * E_STAR))
    return HertzOutcome(force, half_width, peak, a_theory, 2.0 * force / (np.pi * a_theory),
                        result, mesh.n_dofs)


RING_INNER = 24.0
RING_OUTER = 25.0
RING_LENGTH = 1.0
RING_MATERIAL = fe.Material(206000.0, 0.3)
CAM_PUSH = 0.3
CAM_RELIEF = 0.5


def ellipse_projection(a: float, b: float):
    """Exact closest-point callback of the ellipse x^2/a^2 + y^2/b^2 = 1 for PrismaticCurve.

    Newton on f(t) = (P(t) - X) . P'(t) = 0 from the polyline foot's parameter; returns
    the foot points and outward unit normals (b cos t, a sin t) / |.|.
    """
    def refine(xy: np.ndarray, foot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = np.arctan2(foot[:, 1] / b, foot[:, 0] / a)
        for _ in range(8):
            c, s = np.cos(t), np.sin(t)
            px, py = a * c - xy[:, 0], b * s - xy[:, 1]
            f = -px * a * s + py * b * c
            df = (a * s) ** 2 + (b * c) ** 2 - px * a * c - py * b * s
            t = t - f / df
        c, s = np.cos(t), np.sin(t)
        normal = np.column_stack([b * c, a * s])
        return np.column_stack([a * c, b * s]), normal / np.linalg.norm(normal, axis=1)[:, None]
    return refine


def cam_obstacle(n_points: int = 8000, exact: bool = False) -> PrismaticCurve:
    """The rigid elliptical cam, body outside it."""
    a, b = RING_INNER + CAM_PUSH, RING_INNER - CAM_RELIEF
    t = np.linspace(0.0, 2.0 * np.pi, n_points, endpoint=False)
    return PrismaticCurve(np.column_stack([a * np.cos(t), b * np.sin(t)]), body="outside",
                          refine=ellipse_projection(a, b) if exact else None)


def ring_case(divisions: tuple[int, int, int] = (2, 48, 1), order: int = 2):
    """(mesh, K, Constraints) of the quarter ring with symmetry on its four cut faces."""
    mesh = fe.primitives.cylinder_sector(RING_INNER, RING_OUTER, 0.5 * np.pi, RING_LENGTH,
                                         divisions, order)
    K = fe.assemble_stiffness(mesh, RING_MATERIAL)
    cons = fe.Constraints(mesh)
    for tag in ("theta0", "theta1", "zmin", "zmax"):
        cons.symmetry(tag)
    return mesh, K, cons
