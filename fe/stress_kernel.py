"""The per-element pass of the stress recovery in one numba kernel.

For each element e of an isotropic linear-elastic body (Lame constants lam, mu in MPa), with
its nodal displacements u_a (mm) and the physical shape-function gradients G_a (1/mm) at the
quadrature points and at its own nodes:

    H_jk = sum_a u_aj G_ak,   eps = (H + H^T) / 2,   sigma = lam tr(eps) I + 2 mu eps   (MPa)

and from sigma at the points and nodes, in the same pass: the element's weighted mean, the
largest von Mises stress over its points and nodes,

    sigma_vm^2 = ((s_xx - s_yy)^2 + (s_yy - s_zz)^2 + (s_zz - s_xx)^2) / 2 + 3 (s_xy^2 + s_yz^2 + s_xz^2),

the largest principal stress over its nodes (`largest_eigenvalue`) and its share of the L2
projection's right-hand side, b_ac = sum_q w_q N_a(xi_q) sigma_c(xi_q) (N mm, c in VTK's
order xx, yy, zz, xy, yz, xz). The elements are split between numba's threads; the numpy form
of the same pass (strain, `Material.stress`, `fe.stress.von_mises`, ``numpy.linalg.eigvalsh``
on (m, 27, 3, 3) arrays) took 1.7 s of a 2.7 s recovery on the seed's level-3 mesh (65k P2
elements) on one thread.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from .assembly import nodal_gradient

__all__ = ["element_pass", "largest_eigenvalue"]

@numba.njit(cache=True, inline="always")
def _point_stress(u: np.ndarray, cell: np.ndarray, grad: np.ndarray, lam: float, mu: float,
                  out: np.ndarray) -> None:
    """sigma (6,) in VTK's order at one point of an element: gradients grad (nn, 3)."""
    h00, h01, h02, h10, h11, h12, h20, h21, h22 = nodal_gradient(u, cell, grad)
    volumetric = lam * (h00 + h11 + h22)
    out[0] = volumetric + 2.0 * mu * h00
    out[1] = volumetric + 2.0 * mu * h11
    out[2] = volumetric + 2.0 * mu * h22
    out[3] = mu * (h01 + h10)
    out[4] = mu * (h12 + h21)
    out[5] = mu * (h02 + h20)


@numba.njit(cache=True, inline="always")
def _store(s: np.ndarray, out: np.ndarray) -> None:
    """A tensor in VTK's order (6,) into the symmetric (3, 3) `out`."""
    out[0, 0], out[1, 1], out[2, 2] = s[0], s[1], s[2]
    out[0, 1] = out[1, 0] = s[3]
    out[1, 2] = out[2, 1] = s[4]
    out[0, 2] = out[2, 0] = s[5]


@numba.njit(cache=True, inline="always")
def _von_mises(s: np.ndarray) -> float:
    """Von Mises stress of a tensor in VTK's order (6,)."""
    d01, d12, d20 = s[0] - s[1], s[1] - s[2], s[2] - s[0]
    return math.sqrt(0.5 * (d01 * d01 + d12 * d12 + d20 * d20) + 3.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5]))


@numba.njit(cache=True, inline="always")
def largest_eigenvalue(s: np.ndarray) -> float:
    """The largest eigenvalue of a symmetric 3 x 3 tensor in VTK's order (6,), in closed form.

    With q = tr(s) / 3, p = sqrt(|s - q I|^2 / 6) and r = det((s - q I) / p) / 2 in [-1, 1],
    the eigenvalues are q + 2 p cos(acos(r) / 3 + 2 pi k / 3), k = 0, 1, 2, the largest at k = 0
    (Smith, Comm. ACM 4 (1961) 168). Its error is about 1e-16 |s| except where the two largest
    eigenvalues nearly coincide (r near -1, where acos is steep): about 1e-8 p there.
    """
    q = (s[0] + s[1] + s[2]) / 3.0
    b0, b1, b2 = s[0] - q, s[1] - q, s[2] - q
    off = s[3] * s[3] + s[4] * s[4] + s[5] * s[5]
    p2 = (b0 * b0 + b1 * b1 + b2 * b2 + 2.0 * off) / 6.0
    if p2 <= 0.0:
        return q
    p = math.sqrt(p2)
    det = (b0 * (b1 * b2 - s[4] * s[4]) - s[3] * (s[3] * b2 - s[4] * s[5])
           + s[5] * (s[3] * s[4] - b1 * s[5]))
    r = min(1.0, max(-1.0, 0.5 * det / (p2 * p)))
    return q + 2.0 * p * math.cos(math.acos(r) / 3.0)


@numba.njit(parallel=True, cache=True)
def element_pass(u: np.ndarray, cells: np.ndarray, grads: np.ndarray, node_grads: np.ndarray,
                 weights: np.ndarray, shape: np.ndarray, lam: float, mu: float, sig_q: np.ndarray,
                 mean: np.ndarray, sig_nodes: np.ndarray, vm_max: np.ndarray, p_max: np.ndarray,
                 rhs_e: np.ndarray) -> None:
    """The module's pass into the output arrays.

    Inputs: nodal displacements u (n, 3) mm, cells (m, nn), gradients at the quadrature points
    grads (m, q, nn, 3) and at the element nodes node_grads (m, nn, nn, 3) (1/mm), weights
    (m, q) = w det J (mm^3), shape values N (q, nn). Outputs (MPa; rhs_e N mm): the tensors
    sig_q (m, q, 3, 3), sig_nodes (m, nn, 3, 3) and mean (m, 3, 3); vm_max (m,), p_max (m,);
    rhs_e (m, nn, 6) in VTK's order.
    """
    m, nq, nn = grads.shape[0], grads.shape[1], grads.shape[2]
    for e in numba.prange(m):
        cell = cells[e]
        s = np.empty(6)
        acc = np.zeros(6)
        volume = 0.0
        vm = 0.0
        for a in range(nn):
            for c in range(6):
                rhs_e[e, a, c] = 0.0
        for q in range(nq):
            _point_stress(u, cell, grads[e, q], lam, mu, s)
            w = weights[e, q]
            volume += w
            _store(s, sig_q[e, q])
            for c in range(6):
                acc[c] += w * s[c]
            for a in range(nn):
                wn = w * shape[q, a]
                for c in range(6):
                    rhs_e[e, a, c] += wn * s[c]
            vm = max(vm, _von_mises(s))
        principal = -np.inf
        for a in range(nn):
            _point_stress(u, cell, node_grads[e, a], lam, mu, s)
            _store(s, sig_nodes[e, a])
            vm = max(vm, _von_mises(s))
            principal = max(principal, largest_eigenvalue(s))
        for c in range(6):
            acc[c] /= volume
        _store(acc, mean[e])
        vm_max[e] = vm
        p_max[e] = principal
