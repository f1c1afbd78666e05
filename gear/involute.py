"""Involute function and its inverse (angles in radians, lengths in mm)."""
from __future__ import annotations

import numpy as np


def inv(alpha: np.ndarray | float) -> np.ndarray:
    """inv(alpha) = tan(alpha) - alpha."""
    return np.tan(alpha) - alpha


def pressure_angle_at(radius_mm: np.ndarray | float, base_radius_mm: float) -> np.ndarray:
    """Profile angle alpha_R = arccos(r_b / R) of the involute at radius R >= r_b."""
    ratio = np.clip(base_radius_mm / np.asarray(radius_mm, dtype=float), -1.0, 1.0)
    return np.arccos(ratio)


def inv_at(radius_mm: np.ndarray | float, base_radius_mm: float) -> np.ndarray:
    """inv(alpha_R) at radius R: the polar angle of the involute point at R from its start."""
    return inv(pressure_angle_at(radius_mm, base_radius_mm))


def half_angle(radius_mm: np.ndarray | float, base_radius_mm: float,
               half_angle_at_base_rad: float) -> np.ndarray:
    """Half tooth (or space) angle at radius R for a flank pair of one base circle.

    psi(R) = psi_b - inv(alpha_R), where psi_b is the half angle at the base circle
    (psi_b = s / (2 r) + inv(alpha) for a thickness s on the reference circle r).
    """
    return half_angle_at_base_rad - inv_at(radius_mm, base_radius_mm)
