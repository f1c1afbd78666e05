"""Linear complementarity problem of frictionless contact, by block principal pivoting.

    w = q + C lam,   w >= 0,  lam >= 0,  w . lam = 0,

with C (m, m) symmetric positive definite (the contact compliance, mm/N), q (m,) mm and
lam (m,) N. Equivalent to the QP min 1/2 lam^T C lam + q^T lam subject to lam >= 0.

Two active-set methods:

* Block principal pivoting (Judice & Pires 1994; Kim & Park 2011): with the active set F,
  solve C_FF lam_F = -q_F, set lam = 0 elsewhere, and exchange at once every index with
  lam_i < 0 (in F) or w_i < 0 (outside F). Anti-cycling: when the number of infeasible
  indices has not decreased for `backup` consecutive exchanges, only the infeasible index
  of largest number is exchanged (Murty's rule), which terminates finitely. Very fast from
  a good guess (the previous outer iteration's contact set), but from a poor guess on a
  compliance matrix (dense, positive off-diagonal, far from an M-matrix) it can need
  hundreds of exchanges.
* Lawson-Hanson NNLS (scipy.optimize.nnls, monotone, finite) on the Cholesky form
  C = L L^T: min |L^T lam + L^-1 q|^2 subject to lam >= 0 is the same QP.

`solve_lcp` tries pivoting from the given guess with a small budget, otherwise (or without a
guess, or when the guess leads to a singular block) takes the NNLS active set (on a working set
of rows grown from the guess and the penetrating rows, `_nnls_active`), then polishes it with
pivoting (normally one step). The budget of 20 steps: from the seed squeeze's contact set,
after 971 new candidate rows joined, the pivoting needed 12 steps (0.07 s), the NNLS route 1.5 s.

The pivoting's block systems C_FF lam_F = -q_F are solved by Cholesky; an indefinite block (a
Newton step's coupled compliance) by the symmetric indefinite factorization (LAPACK sysv,
Bunch-Kaufman), a (nearly) singular one in least squares (the SVD costs 10-20 times the
factorization; with it for every indefinite block, the seed's squeeze spent 2.9 s in it).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.optimize import nnls

from ..errors import FEError

__all__ = ["FEContactError", "LCPSolution", "solve_lcp"]


class FEContactError(FEError, RuntimeError):
    """The contact problem did not converge; `residuals` holds the last residuals."""

    def __init__(self, message: str, residuals: dict[str, float] | None = None) -> None:
        self.residuals = dict(residuals or {})
        text = ", ".join(f"{k} {v:.3g}" for k, v in self.residuals.items())
        super().__init__(f"{message}" + (f" (last residuals: {text})" if text else ""))


@dataclass(frozen=True)
class LCPSolution:
    """lam (m,) N, w (m,) mm, active (m,) bool, iterations (pivot steps)."""

    lam: np.ndarray
    w: np.ndarray
    active: np.ndarray
    iterations: int


def _solve_active(c: np.ndarray, q: np.ndarray, active: np.ndarray, singular_ok: bool) -> np.ndarray:
    """lam_F = -C_FF^-1 q_F on the active set F, 0 elsewhere (module docstring); a (nearly)
    singular block raises FEContactError unless `singular_ok`."""
    lam = np.zeros_like(q)
    idx = np.flatnonzero(active)
    if idx.size:
        block = c[np.ix_(idx, idx)]
        try:
            lam[idx] = sla.cho_solve(sla.cho_factor(block, check_finite=False), -q[idx],
                                     check_finite=False)
        except np.linalg.LinAlgError:      # indefinite (a Newton step's coupled compliance)
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("error", sla.LinAlgWarning)
                    lam[idx] = sla.solve(block, -q[idx], assume_a="sym", check_finite=False)
            except (np.linalg.LinAlgError, sla.LinAlgWarning):      # (nearly) singular
                if not singular_ok:
                    raise FEContactError("singular active block") from None
                lam[idx] = np.linalg.lstsq(block, -q[idx], rcond=None)[0]
    return lam


def _pivoting(c: np.ndarray, q: np.ndarray, act: np.ndarray, tol_w: float, tol_lam: float,
              max_iter: int, backup: int, singular_ok: bool = True) -> LCPSolution:
    """Block principal pivoting from the guess `act`; FEContactError after max_iter (or at a
    singular active block unless `singular_ok`)."""
    act = act.copy()
    best = q.size + 1
    budget = backup
    lam, w, bad = np.zeros_like(q), q, np.flatnonzero(q < -tol_w)
    for it in range(1, max_iter + 1):
        lam = _solve_active(c, q, act, singular_ok)
        w = q + c @ lam
        w[act] = 0.0
        bad = np.flatnonzero((act & (lam < -tol_lam)) | (~act & (w < -tol_w)))
        if bad.size == 0:
            lam = np.maximum(lam, 0.0)
            return LCPSolution(lam, q + c @ lam, act, it)
        if bad.size < best:
            best, budget = bad.size, backup
            act[bad] = ~act[bad]
        elif budget > 0:
            budget -= 1
            act[bad] = ~act[bad]
        else:
            act[bad[-1]] = ~act[bad[-1]]
    raise FEContactError(f"LCP not solved in {max_iter} pivot steps",
                         {"infeasible indices": float(bad.size),
                          "min w [mm]": float(w.min()), "min lam [N]": float(lam.min())})


def _nnls(c: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The QP's minimiser lam >= 0 by Lawson-Hanson NNLS on C = L L^T."""
    jitter = 0.0
    for _ in range(4):
        try:
            low = sla.cholesky(c + jitter * np.eye(q.size), lower=True, check_finite=False)
            break
        except np.linalg.LinAlgError:
            jitter = max(10.0 * jitter, 1e-13 * float(np.max(np.diag(c))))
    else:
        raise FEContactError("compliance matrix is not positive definite")
    rhs = -sla.solve_triangular(low, q, lower=True, check_finite=False)
    lam, _ = nnls(low.T, rhs, maxiter=max(50, 10 * q.size))
    return lam


def _nnls_active(c: np.ndarray, q: np.ndarray, tol_w: float, guess: np.ndarray | None) -> np.ndarray:
    """Contact set {lam > 0} of the QP by NNLS on a working set W of rows, grown until it holds it.

    W starts as the guess and the rows with q_i < 0; the NNLS on W satisfies the conditions on
    W (lam_W >= 0, w_W >= 0, complementary), and a row outside W with lam_i = 0 satisfies them
    when w_i = q_i + C_iW lam_W >= -tol_w. The rows that do not are added to W and the NNLS is
    repeated until none is left: then lam is the LCP's solution, at the cost of NNLS on W
    instead of on all rows (the seed gear's 2169 candidate rows when the circular spline's
    points join: W 350 -> 1270 rows, 0.75 s instead of 2.3 s, the same contact set).
    """
    work = q < 0.0 if guess is None else guess | (q < 0.0)
    while True:
        rows = np.flatnonzero(work)
        lam = _nnls(c[np.ix_(rows, rows)], q[rows])
        outside = ~work & (q + c[:, rows] @ lam < -tol_w)
        if not outside.any():
            active = np.zeros(q.size, dtype=bool)
            active[rows] = lam > 0.0
            return active
        work |= outside


def solve_lcp(c: np.ndarray, q: np.ndarray, active: np.ndarray | None = None,
              tol_w: float = 0.0, tol_lam: float = 0.0, max_iter: int = 200,
              warm_iter: int = 20, backup: int = 3) -> LCPSolution:
    """Solve w = q + C lam >= 0, lam >= 0, w . lam = 0 (see module docstring).

    active: a guess of {lam > 0}, tried first with `warm_iter` pivot steps; tol_w (mm) and
    tol_lam (N): an index counts as infeasible when w_i < -tol_w or lam_i < -tol_lam.
    Raises FEContactError if the polishing pivots do not finish in max_iter steps.
    """
    c = np.asarray(c, dtype=float)
    q = np.asarray(q, dtype=float)
    if c.shape != (q.size, q.size):
        raise FEContactError(f"compliance shape {c.shape} does not match q of size {q.size}")
    if q.size == 0:
        return LCPSolution(np.zeros(0), np.zeros(0), np.zeros(0, dtype=bool), 0)
    guess = None if active is None or not np.any(active) else np.asarray(active, dtype=bool)
    if guess is not None:
        try:
            return _pivoting(c, q, guess, tol_w, tol_lam, warm_iter, backup, singular_ok=False)
        except FEContactError:
            pass
    return _pivoting(c, q, _nnls_active(c, q, tol_w, guess), tol_w, tol_lam, max_iter, backup)
