"""Quadrature rules on the reference tetrahedron and triangle.

Reference tetrahedron: vertices (0,0,0), (1,0,0), (0,1,0), (0,0,1), volume 1/6.
Reference triangle: vertices (0,0), (1,0), (0,1), area 1/2.

Degrees 1 and 2 use the classical symmetric rules (1 and 4 points on the tetrahedron,
1 and 3 points on the triangle). Higher degrees use the Stroud conical product rule
(collapsed Gauss-Jacobi), exact for polynomials of total degree ``degree`` with
``ceil((degree + 1) / 2)`` points per direction; all weights are positive.
Weights sum to the reference measure.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.special import roots_jacobi

from .errors import FEInputError


def _check_degree(degree: int) -> int:
    if not isinstance(degree, (int, np.integer)) or degree < 0 or degree > 30:
        raise FEInputError("quadrature_order", degree, "an integer from 0 to 30")
    return int(max(degree, 1))


def _gauss_jacobi01(n: int, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Jacobi points/weights on [0, 1] for the weight (1 - s)^alpha."""
    x, w = roots_jacobi(n, alpha, 0.0)
    return (x + 1.0) / 2.0, w / 2.0 ** (alpha + 1.0)


@lru_cache(maxsize=None)
def tet_rule(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Points (q, 3) and weights (q,) on the reference tetrahedron, exact to ``degree``."""
    degree = _check_degree(degree)
    if degree == 1:
        return np.full((1, 3), 0.25), np.array([1.0 / 6.0])
    if degree == 2:
        a, b = 0.5854101966249685, 0.1381966011250105
        pts = np.array([[b, b, b], [a, b, b], [b, a, b], [b, b, a]])
        return pts, np.full(4, 1.0 / 24.0)
    n = (degree + 2) // 2
    s1, w1 = _gauss_jacobi01(n, 2.0)
    s2, w2 = _gauss_jacobi01(n, 1.0)
    s3, w3 = _gauss_jacobi01(n, 0.0)
    a, b, c = np.meshgrid(s1, s2, s3, indexing="ij")
    wa, wb, wc = np.meshgrid(w1, w2, w3, indexing="ij")
    x = a
    y = b * (1.0 - a)
    z = c * (1.0 - a) * (1.0 - b)
    pts = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    return pts, (wa * wb * wc).ravel()


@lru_cache(maxsize=None)
def tri_rule(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Points (q, 2) and weights (q,) on the reference triangle, exact to ``degree``."""
    degree = _check_degree(degree)
    if degree == 1:
        return np.full((1, 2), 1.0 / 3.0), np.array([0.5])
    if degree == 2:
        pts = np.array([[1 / 6, 1 / 6], [2 / 3, 1 / 6], [1 / 6, 2 / 3]])
        return pts, np.full(3, 1.0 / 6.0)
    n = (degree + 2) // 2
    s1, w1 = _gauss_jacobi01(n, 1.0)
    s2, w2 = _gauss_jacobi01(n, 0.0)
    a, b = np.meshgrid(s1, s2, indexing="ij")
    wa, wb = np.meshgrid(w1, w2, indexing="ij")
    pts = np.column_stack([a.ravel(), (b * (1.0 - a)).ravel()])
    return pts, (wa * wb).ravel()
