"""Linear solvers for the constrained elastic system K u = f with u = T q + g.

The reduced system K_r q = T^T (f - K g), K_r = T^T K T (SPD), is factored once and reused
for any number of right-hand sides. Backends:

* ``pardiso``: MKL PARDISO through pypardiso's library handle, SPD mode (mtype 2, upper
  triangle, iparm(1) = 1) with the METIS nested-dissection ordering of
  `fe.sparse_forward.nested_dissection` given as its user permutation (iparm(5) = 1, perm the
  new-to-old order, one-based), the one the half solves' factor takes too: on a 140k-unknown
  block its analysis took 0.5 s instead of 1.2-1.5 s with PARDISO's own METIS, for 4 % fewer
  factor nonzeros; the memory need is read from the symbolic analysis before factoring.
* ``cholmod``: scikit-sparse, if installed.
* ``splu``: SciPy SuperLU (MMD_AT_PLUS_A ordering), for small systems.
* ``amg-cg``: pyamg smoothed aggregation with the six rigid-body modes (from the node
  coordinates) as near-null space, coarse solver splu, as a CG preconditioner.

``auto`` takes PARDISO when available (falling back to AMG-CG when its symbolic analysis
shows that the factor would not fit), else CHOLMOD, else SuperLU below 150k unknowns, else
AMG-CG. A solve that would not fit in memory raises :class:`~fe.errors.FEMemoryError` with
the estimate and advice. Before factoring, the constraints are checked for rigid-body modes
left free (a singular K_r), which raises :class:`~fe.errors.FESolverError`.

Compliance columns of many load patterns on a few unknowns each (contact rows) come from
sparse half solves of a second Cholesky factor of K_r (`fe.sparse_forward`), made at the first
:meth:`LinearSystem.forward_columns` for any direct backend with memory for it.
"""
from __future__ import annotations

import ctypes
import glob
import logging
import os
import sys
from dataclasses import dataclass, field
from enum import StrEnum
from functools import cache, cached_property

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from common.progress import Progress

from .constraints import Constraints, ConstraintSet
from .errors import FEInputError, FEMemoryError, FESolverError
from .sparse_forward import SparseCholesky, gram, matrix_fingerprint, nested_dissection



class Solver(StrEnum):
    """Linear-solver backend; AUTO chooses by availability, size and memory (module docstring)."""

    AUTO = "auto"
    PARDISO = "pardiso"
    CHOLMOD = "cholmod"
    SPLU = "splu"
    AMG_CG = "amg-cg"

#: Direct-factor bytes per n^1.5 (measured: P2 elasticity, 1.44M DOF -> 19 GB in PARDISO).
_DIRECT_BYTES_PER_N15 = 11.0
#: SuperLU is several times denser than a nested-dissection Cholesky factor.
_SPLU_FACTOR = 6.0


def available_memory_bytes() -> float:
    """MemAvailable from /proc/meminfo (bytes); 8 GiB if it cannot be read."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:  # pragma: no cover
        pass
    return 8.0 * 2**30


def rigid_body_modes(points: np.ndarray) -> np.ndarray:
    """Six rigid-body modes (3 n, 6) of nodes (n, 3): translations x, y, z, rotations x, y, z."""
    x = points - points.mean(axis=0)
    n = x.shape[0]
    B = np.zeros((n, 3, 6))
    B[:, [0, 1, 2], [0, 1, 2]] = 1.0
    B[:, 1, 3], B[:, 2, 3] = -x[:, 2], x[:, 1]
    B[:, 0, 4], B[:, 2, 4] = x[:, 2], -x[:, 0]
    B[:, 0, 5], B[:, 1, 5] = -x[:, 1], x[:, 0]
    return B.reshape(3 * n, 6)


class _Backend:
    name = ""
    memory_estimate_bytes = 0.0
    #: A direct factor (a second one for the sparse half solves costs about as much memory).
    direct = True

    def solve(self, b: np.ndarray) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def release(self) -> None:
        """Free the factor (no-op by default)."""


class _Pardiso(_Backend):
    """MKL PARDISO, real SPD (mtype 2) on the upper triangle, phases 11 / 22 / 33."""

    name = "pardiso"

    def __init__(self, A: sp.csr_matrix, progress: Progress, limit: float, ordering: np.ndarray):
        self._lib = _mkl_pardiso()
        U = sp.triu(A, format="csr")
        U.sort_indices()
        self.n = U.shape[0]
        self.data = np.ascontiguousarray(U.data, dtype=np.float64)
        self.ia = (U.indptr + 1).astype(np.int32)
        self.ja = (U.indices + 1).astype(np.int32)
        self.pt = np.zeros(64, dtype=np.int64)
        self.iparm = np.zeros(64, dtype=np.int32)
        # iparm (1-based): 1 non-default values, 5 the user's ordering `perm`, 10 pivot perturbation 1e-8,
        # 11/13 no scaling/matching (SPD), 18 report factor nonzeros, 21 Bunch-Kaufman
        # fallback, 24 = 0 classic factorization (the two-level one, 24 = 10, factors as fast
        # but its solves with blocks of 64 right-hand sides took 12.3 instead of 5.4 ms per
        # right-hand side on 212k unknowns and 2 cores; contact is dominated by such solves),
        # 35 one-based indices
        self.iparm[[0, 4, 9, 10, 12, 17, 20, 23, 34]] = [1, 1, 8, 0, 0, -1, 1, 0, 0]
        self.perm = (np.asarray(ordering) + 1).astype(np.int32)
        self._alive = False
        with progress.step(f"pardiso: symbolic analysis of {self.n:,} unknowns", "analyse"):
            self._call(11, np.zeros((self.n, 1), order="F"))
        self._alive = True
        kb = max(int(self.iparm[14]), int(self.iparm[15]) + int(self.iparm[16]))
        self.memory_estimate_bytes = 1024.0 * kb
        progress.say(f"factor: {int(self.iparm[17]):,} nonzeros, peak memory "
                     f"{self.memory_estimate_bytes / 2**30:.2f} GiB")
        if self.memory_estimate_bytes > limit:
            self.release()
            raise FEMemoryError(self.memory_estimate_bytes, limit,
                                "use solver='amg-cg', a coarser mesh or a sub-model")
        with progress.step("pardiso: numerical Cholesky factorization", "factor"):
            self._call(22, np.zeros((self.n, 1), order="F"))

    def _call(self, phase: int, b: np.ndarray) -> np.ndarray:
        x = np.empty_like(b)                     # PARDISO writes every entry of the solution
        err = ctypes.c_int32(0)
        i32 = ctypes.POINTER(ctypes.c_int32)
        f64 = ctypes.POINTER(ctypes.c_double)
        self._lib(self.pt.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)),
                  ctypes.byref(ctypes.c_int32(1)), ctypes.byref(ctypes.c_int32(1)),
                  ctypes.byref(ctypes.c_int32(2)), ctypes.byref(ctypes.c_int32(phase)),
                  ctypes.byref(ctypes.c_int32(self.n)), self.data.ctypes.data_as(f64),
                  self.ia.ctypes.data_as(i32), self.ja.ctypes.data_as(i32), self.perm.ctypes.data_as(i32),
                  ctypes.byref(ctypes.c_int32(b.shape[1])), self.iparm.ctypes.data_as(i32),
                  ctypes.byref(ctypes.c_int32(0)), b.ctypes.data_as(f64), x.ctypes.data_as(f64),
                  ctypes.byref(err))
        if err.value != 0:
            hint = {-4: "zero pivot: the matrix is not positive definite (rigid-body modes "
                        "left free by the constraints?)",
                    -2: "not enough memory", -3: "reordering problem"}.get(err.value, "see MKL docs")
            raise FESolverError(f"PARDISO phase {phase} failed with error {err.value}: {hint}")
        return x

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self._call(33, np.asfortranarray(b.reshape(self.n, -1)))

    def release(self) -> None:
        if self._alive:
            self._alive = False
            self._call(-1, np.zeros((self.n, 1), order="F"))

    def __del__(self) -> None:
        try:
            self.release()
        except Exception:  # pragma: no cover - interpreter shutdown
            pass


class _Cholmod(_Backend):
    name = "cholmod"

    def __init__(self, A: sp.csr_matrix, progress: Progress, limit: float):
        from sksparse.cholmod import cholesky

        with progress.step(f"cholmod: Cholesky factorization of {A.shape[0]:,} unknowns", "factor"):
            self.factor = cholesky(A.tocsc())

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self.factor(b)


class _Splu(_Backend):
    name = "splu"

    def __init__(self, A: sp.csr_matrix, progress: Progress, limit: float):
        with progress.step(f"splu: LU factorization of {A.shape[0]:,} unknowns", "factor"):
            try:
                self.lu = spla.splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A")
            except RuntimeError as exc:
                raise FESolverError(f"SuperLU failed: {exc} (singular matrix? rigid-body modes "
                                    "left free by the constraints?)") from exc
        self.memory_estimate_bytes = 12.0 * (self.lu.L.nnz + self.lu.U.nnz)

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self.lu.solve(b)


class _AmgCg(_Backend):
    name = "amg-cg"
    direct = False

    def __init__(self, A: sp.csr_matrix, near_null: np.ndarray, progress: Progress, limit: float,
                 tol: float, maxiter: int):
        import pyamg

        self.A, self.tol, self.maxiter, self.progress = A, tol, maxiter, progress
        with progress.step(f"amg-cg: smoothed aggregation hierarchy for {A.shape[0]:,} unknowns", "setup"):
            self.ml = pyamg.smoothed_aggregation_solver(A, B=near_null, symmetry="hermitian",
                                                        coarse_solver="splu", max_coarse=3000)
        self.memory_estimate_bytes = 12.0 * A.nnz * self.ml.operator_complexity()
        self.iterations: list[int] = []

    def solve(self, b: np.ndarray) -> np.ndarray:
        cols = b.reshape(b.shape[0], -1)
        out = np.zeros_like(cols)
        for k in range(cols.shape[1]):
            res: list[float] = []
            out[:, k] = self.ml.solve(cols[:, k], tol=self.tol, accel="cg", maxiter=self.maxiter,
                                      residuals=res)
            self.iterations.append(len(res) - 1)
            bn = max(np.linalg.norm(cols[:, k]), 1e-300)
            if res and res[-1] > 10.0 * self.tol * bn and np.linalg.norm(cols[:, k]) > 0:
                raise FESolverError(f"AMG-CG did not converge in {self.maxiter} iterations "
                                    f"(relative residual {res[-1] / bn:.2e})")
        if cols.shape[1] <= 3 or k % 10 == 0:
            self.progress.say(f"amg-cg: {self.iterations[-1]} iterations")
        return out.reshape(b.shape)


@cache
def _mkl_pardiso() -> ctypes._CFuncPtr:
    """MKL's ``pardiso`` entry point, looked up once per process.

    pypardiso finds ``libmkl_rt`` with a recursive search of the environment's whole tree each time
    it makes a solver (0.2-0.7 s each, several per run); its module-level solver has found it on
    import, so that one's handle is kept. When the library sits in ``sys.prefix/lib`` (a pip
    install of mkl), it is named to pypardiso (``PYPARDISO_MKL_RT``, unless set already) before
    the import, which skips even that search.
    """
    if "PYPARDISO_MKL_RT" not in os.environ:
        found = sorted(glob.glob(os.path.join(sys.prefix, "lib", "libmkl_rt.so*")), key=len)
        if found:
            os.environ["PYPARDISO_MKL_RT"] = found[0]
    import pypardiso

    return pypardiso.ps._mkl_pardiso


def _pardiso_available() -> bool:
    try:
        _mkl_pardiso()
        return True
    except Exception:
        return False


def _cholmod_available() -> bool:
    try:
        import sksparse.cholmod  # noqa: F401

        return True
    except Exception:
        return False


def available_solvers() -> list[str]:
    """Backends usable on this machine."""
    out = ["pardiso"] if _pardiso_available() else []
    if _cholmod_available():
        out.append("cholmod")
    return out + ["splu", "amg-cg"]


def direct_memory_estimate(n: int, solver: str = "pardiso") -> float:
    """Rough a-priori factor memory (bytes) of a 3-D elasticity system with n unknowns."""
    return _DIRECT_BYTES_PER_N15 * float(n) ** 1.5 * (_SPLU_FACTOR if solver == "splu" else 1.0)


def _check_rigid_modes(constraints: ConstraintSet, points: np.ndarray) -> None:
    """Raise FESolverError if a rigid-body motion satisfies the homogeneous constraints.

    A combination B c of the six modes is admissible when T (B c)[free] = B c; the smallest
    singular value of T B[free] - B (n_dofs x 6) measures how far the constraints are from
    admitting one.
    """
    if points.shape != (constraints.n_dofs // 3, 3):
        raise FEInputError("points", f"shape {points.shape}", f"({constraints.n_dofs // 3}, 3)")
    B = rigid_body_modes(points)
    R = constraints.T @ B[constraints.free_dofs] - B
    sv = np.linalg.svd(R, compute_uv=False)
    scale = np.linalg.norm(B, axis=0).max()
    if sv[-1] < 1e-8 * scale:
        raise FESolverError(f"the constraints leave {int(np.sum(sv < 1e-8 * scale))} rigid-body "
                            "mode(s) free: the stiffness is singular; fix more DOFs")


@dataclass(frozen=True)
class PreparedFactor:
    """The METIS ordering of a system's reduced stiffness K_r and its sparse half solves' factor,
    made ahead of the `LinearSystem` (e.g. in another process, `prepare_factor`), which then
    skips both; ``fingerprint`` is K_r's `fe.sparse_forward.matrix_fingerprint` (the system
    checks it against its own). ``timings`` (s): "reduce", "ordering", "half_factor" as they were
    spent."""

    ordering: np.ndarray
    half_factor: SparseCholesky
    fingerprint: tuple[int, int, float, float]
    timings: dict[str, float] = field(default_factory=dict)


def prepare_factor(K: sp.spmatrix, constraints: Constraints | ConstraintSet) -> PreparedFactor:
    """The ordering and the half solves' factor that ``LinearSystem(K, constraints)`` would make
    (the same reduction K_r = T^T K T, `fe.sparse_forward.nested_dissection`,
    `fe.sparse_forward.SparseCholesky`), for ``LinearSystem(..., prepared=...)``."""
    built = constraints.build() if isinstance(constraints, Constraints) else constraints
    timings: dict[str, float] = {}
    progress = Progress("fe.solvers", timings)
    with progress.step(f"reducing {built.n_dofs:,} DOF to {built.n_free:,} unknowns", "reduce"):
        Kr = built.reduce_matrix(sp.csr_matrix(K))
    with progress.step(f"METIS ordering of {Kr.shape[0]:,} unknowns", "ordering"):
        ordering = nested_dissection(Kr)
    return PreparedFactor(ordering, SparseCholesky(Kr, progress, ordering), matrix_fingerprint(Kr), timings)


class LinearSystem:
    """Constrained linear-elastic system, factored once, solved for many right-hand sides.

    The constraints u = T q + g reduce K to K_r = T^T K T, which is factored by the chosen
    backend (module docstring) on construction; :meth:`solve`, :meth:`solve_columns`,
    :meth:`forward_columns` (the half solves of a Cholesky factor) and :meth:`compliance`
    reuse the factor. Progress (each step and its duration) is logged at
    INFO level on the ``swg.fe.solvers`` logger (see :mod:`common.progress`).

    Parameters
    ----------
    K : scipy.sparse matrix
        Full stiffness (n_dofs, n_dofs), N/mm.
    constraints : Constraints or ConstraintSet
        A :class:`~fe.constraints.Constraints` builder or its built ConstraintSet.
    solver : str, default "auto"
        One of "auto", "pardiso", "cholmod", "splu", "amg-cg" (:class:`Solver`).
    memory_limit_bytes : float, optional
        Refuse factorizations above this (default: 90 % of MemAvailable).
    points : ndarray, optional
        Node coordinates (n, 3) for the rigid-body check and the AMG near-null space
        (taken from the Constraints' mesh when omitted).
    amg_tol, amg_maxiter : float, int
        CG stopping rule (relative residual, iterations) for "amg-cg".
    prepared : PreparedFactor, optional
        The ordering and half solves' factor of this K_r made ahead (`prepare_factor`): used
        instead of making them (FEInputError if they were made from another matrix).

    Attributes
    ----------
    solver : str
        The backend in use.
    n_free : int
        Number of unknowns q.
    memory_estimate_bytes : float
        Memory of the factor (or AMG hierarchy).
    timings : dict of str to float
        Seconds spent in "reduce", "ordering" (METIS, for PARDISO and the half solves),
        "analyse" (PARDISO), "factor" (direct backends), "setup" (AMG), "solve" (summed over
        all solves), "half_factor" and "half_solves" (the sparse half solves' factor, with its
        own ordering where the backend had none, and their substitutions).

    Raises
    ------
    FEInputError
        Bad arguments (unknown solver, shapes, every DOF constrained).
    FEMemoryError
        The factorization would not fit in ``memory_limit_bytes``.
    FESolverError
        The constraints leave rigid-body modes free, or the backend fails.

    Examples
    --------
    A unit cube (E = 1000 MPa, nu = 0) fixed at its bottom and pressed by 2 MPa on its top
    shortens by p L / E = 0.002 mm:

    >>> import fe
    >>> mesh = fe.primitives.box((1.0, 1.0, 1.0), (2, 2, 2), order=1)
    >>> K = fe.assemble_stiffness(mesh, fe.Material(1000.0, 0.0))
    >>> system = fe.LinearSystem(K, fe.Constraints(mesh).fix("zmin"), solver="splu")
    >>> u = system.solve(fe.pressure_load(mesh, "zmax", 2.0)).reshape(-1, 3)
    >>> print(f"{u[mesh.tag_nodes('zmax'), 2].mean():.6f} mm")
    -0.002000 mm
    >>> print(system.solver, system.n_free, sorted(system.timings))
    splu 54 ['factor', 'reduce', 'solve']

    The factor is reused: twice the load gives twice the displacement.

    >>> u2 = system.solve(fe.pressure_load(mesh, "zmax", 4.0)).reshape(-1, 3)
    >>> print(f"{u2[mesh.tag_nodes('zmax'), 2].mean():.6f} mm")
    -0.004000 mm
    """

    def __init__(self, K: sp.spmatrix, constraints: Constraints | ConstraintSet, solver: str = "auto",
                 memory_limit_bytes: float | None = None, points: np.ndarray | None = None,
                 amg_tol: float = 1e-10, amg_maxiter: int = 500, prepared: PreparedFactor | None = None) -> None:
        if solver not in tuple(Solver):
            raise FEInputError("solver", solver, f"one of {[k.value for k in Solver]}")
        solver = Solver(solver)
        if isinstance(constraints, Constraints):
            points = constraints.mesh.points if points is None else points
            constraints = constraints.build()
        if not isinstance(constraints, ConstraintSet):
            raise FEInputError("constraints", type(constraints).__name__, "fe.Constraints or its build()")
        if not sp.issparse(K) or K.shape != (constraints.n_dofs, constraints.n_dofs):
            raise FEInputError("K", getattr(K, "shape", type(K).__name__),
                               f"a sparse matrix of shape ({constraints.n_dofs}, {constraints.n_dofs})")
        if constraints.n_free == 0:
            raise FEInputError("constraints", "every DOF is constrained", "at least one free DOF")
        self.constraints = constraints
        self.K = sp.csr_matrix(K)
        self.timings: dict[str, float] = {}
        self._progress = Progress("fe.solvers", self.timings)
        limit = 0.9 * available_memory_bytes() if memory_limit_bytes is None else float(memory_limit_bytes)
        with self._progress.step(f"reducing {constraints.n_dofs:,} DOF to {constraints.n_free:,} unknowns", "reduce"):
            Kr = constraints.reduce_matrix(self.K)
        self.n_free = constraints.n_free
        if points is not None:
            _check_rigid_modes(constraints, np.asarray(points, dtype=float))
        candidates = self._choose(solver, limit)
        self._ordering: np.ndarray | None = None
        self._half_factor: SparseCholesky | None = None
        if prepared is not None:
            if prepared.fingerprint != matrix_fingerprint(Kr):
                raise FEInputError("prepared", "a factor of another matrix", "one made by prepare_factor "
                                   "from this system's K and constraints")
            self._ordering, self._half_factor = prepared.ordering, prepared.half_factor
            self._progress.say(f"METIS ordering and half-solve factor made ahead ({prepared.half_factor.nnz:,} "
                               "nonzeros)")
        for k, name in enumerate(candidates):
            self._progress.say(f"solver {name} for {self.n_free:,} unknowns")
            try:
                self.backend: _Backend = self._make_backend(name, Kr, limit, points, amg_tol, amg_maxiter)
                break
            except FEMemoryError as exc:
                if k == len(candidates) - 1:
                    raise
                self._progress.say(f"{exc}; falling back to {candidates[k + 1]}")
        self.solver = name
        self.memory_estimate_bytes = float(self.backend.memory_estimate_bytes)
        self._Kr = Kr if self.backend.direct else None     # for the sparse half solves' factor
        self._limit = limit
        self.half_solves = True

    def _choose(self, solver: str, limit: float) -> list[str]:
        """Backends to try in order (auto: a direct one, then AMG-CG if it does not fit)."""
        n = self.n_free
        if solver in ("pardiso", "cholmod") and solver not in available_solvers():
            raise FEInputError("solver", solver, f"an installed backend: {available_solvers()}")
        if solver in ("splu", "cholmod") and direct_memory_estimate(n, solver) > limit:
            raise FEMemoryError(direct_memory_estimate(n, solver), limit,
                                "use solver='pardiso' or 'amg-cg', or a coarser mesh")
        if solver != "auto":
            return [solver]
        amg_bytes = 40.0 * self.K.nnz
        amg = ["amg-cg"] if amg_bytes <= limit else []
        if _pardiso_available():  # its symbolic analysis measures the factor before factoring
            return ["pardiso"] + amg
        if _cholmod_available() and direct_memory_estimate(n) <= limit:
            return ["cholmod"]
        if n <= 150_000 and direct_memory_estimate(n, "splu") <= limit:
            return ["splu"]
        if not amg:
            raise FEMemoryError(amg_bytes, limit, "use a coarser mesh or a sub-model")
        return amg

    def _make_backend(self, name: str, Kr: sp.csr_matrix, limit: float, points: np.ndarray | None,
                      amg_tol: float, amg_maxiter: int) -> _Backend:
        if name == "pardiso":
            return _Pardiso(Kr, self._progress, limit, self._nested_dissection(Kr))
        if name == "cholmod":
            return _Cholmod(Kr, self._progress, limit)
        if name == "splu":
            return _Splu(Kr, self._progress, limit)
        if points is None:
            raise FEInputError("points", None, "node coordinates (n, 3) for amg-cg (or pass fe.Constraints)")
        near_null = rigid_body_modes(np.asarray(points, dtype=float))[self.constraints.free_dofs]
        return _AmgCg(Kr, near_null, self._progress, limit, amg_tol, amg_maxiter)

    @cached_property
    def stiffness_diagonal(self) -> np.ndarray:
        """diag(K) (n_dofs,), N/mm, of the full (unconstrained) stiffness."""
        return np.asarray(self.K.diagonal())

    def _nested_dissection(self, Kr: sp.csr_matrix) -> np.ndarray:
        """The METIS ordering of K_r (new-to-old), made once for PARDISO and the half solves."""
        if self._ordering is None:
            with self._progress.step(f"METIS ordering of {Kr.shape[0]:,} unknowns", "ordering"):
                self._ordering = nested_dissection(Kr)
        return self._ordering

    def solve(self, f: np.ndarray | sp.spmatrix, homogeneous: bool = False,
              dofs: np.ndarray | None = None) -> np.ndarray:
        """Full-space displacements (mm) for loads f (n_dofs,) or (n_dofs, k) in N.

        Returns T K_r^-1 T^T (f - K g) + g, or T K_r^-1 T^T f with ``homogeneous=True`` (no
        prescribed part: compliance columns). A sparse f (n_dofs, k) stays sparse until it
        is reduced; ``dofs`` returns only those rows of the result (cheaper for many
        right-hand sides when only a surface is observed).
        """
        n = self.constraints.n_dofs
        if sp.issparse(f):
            if f.shape[0] != n or not homogeneous:
                raise FEInputError("f", f"sparse, shape {f.shape}", f"({n}, k) with homogeneous=True")
            rhs = self.constraints.reduce_vector(sp.csc_matrix(f, dtype=float)).toarray(order="F")
        else:
            f = np.asarray(f, dtype=float)
            if f.shape[:1] != (n,) or f.ndim > 2:
                raise FEInputError("f", f"shape {f.shape}", f"({n},) or ({n}, k)")
            if not homogeneous:
                f = f - (self.K @ self.constraints.g if f.ndim == 1 else (self.K @ self.constraints.g)[:, None])
            rhs = self.constraints.reduce_vector(f)
        k = 1 if rhs.ndim == 1 else rhs.shape[1]
        with self._progress.step(f"{self.solver}: solving for {k} right-hand side(s)", "solve", logging.DEBUG):
            q = self.backend.solve(rhs)
            q = q.reshape((self.n_free,) if rhs.ndim == 1 else (self.n_free, k), order="A")
        return self.constraints.expand(q, homogeneous=homogeneous, dofs=dofs)

    def solve_columns(self, loads: sp.spmatrix | np.ndarray, dofs: np.ndarray,
                      block_bytes: float = 4.0e8) -> np.ndarray:
        """Rows ``dofs`` of the homogeneous solutions T K_r^-1 T^T loads (len(dofs), k), mm,
        for load columns (n_dofs, k) in N, solved in blocks of at most ``block_bytes`` of
        dense right-hand sides (so that k can be in the thousands)."""
        L = sp.csc_matrix(loads)
        if L.shape[0] != self.constraints.n_dofs:
            raise FEInputError("loads", f"shape {L.shape}", f"({self.constraints.n_dofs}, k)")
        block = int(np.clip(block_bytes // (16 * max(self.n_free, 1)), 8, 128))
        blocks = [slice(start, min(start + block, L.shape[1])) for start in range(0, L.shape[1], block)]
        dofs = np.asarray(dofs, dtype=np.int64)
        out = np.zeros((dofs.size, L.shape[1]))
        for cols in blocks:
            out[:, cols] = self.solve(L[:, cols], homogeneous=True, dofs=dofs)
        return out

    @property
    def has_cholesky_forward(self) -> bool:
        """Whether :meth:`forward_columns` is available: a direct backend, with room for a second
        factor of about its size (`fe.sparse_forward`), unless switched off by setting
        ``half_solves = False`` (the full-solve path, for comparisons)."""
        return self.half_solves and self.backend.direct and 2.0 * self.memory_estimate_bytes <= self._limit

    def forward_columns(self, loads: sp.spmatrix | np.ndarray) -> sp.csc_matrix:
        """Half solves Y = L^-1 P T^T loads (n_free, k) of a Cholesky factor P K_r P^T = L L^T,
        for load columns (n_dofs, k), N per unit multiplier.

        The compliance of two load patterns is the dot product of their half solves,
        a_i^T T K_r^-1 T^T a_j = Y_i . Y_j (mm/N). Y is sparse: a load on a few nodes is nonzero
        only on their ancestors in the elimination tree, about 0.4 % of the unknowns for a
        surface node of the seed's ring slice, and the sparse substitution
        (`fe.sparse_forward.SparseCholesky`, factored at the first call from K_r with a
        METIS ordering) touches only those. Only where `has_cholesky_forward`.
        """
        if not self.has_cholesky_forward:
            raise FEInputError("solver", self.solver, "a direct backend with memory for a second factor "
                                                      "(forward_columns)")
        L = sp.csc_matrix(loads)
        if L.shape[0] != self.constraints.n_dofs:
            raise FEInputError("loads", f"shape {L.shape}", f"({self.constraints.n_dofs}, k)")
        if self._half_factor is None:
            self._half_factor = SparseCholesky(self._Kr, self._progress, self._nested_dissection(self._Kr))
        with self._progress.step(f"sparse half solves of {L.shape[1]} load column(s)", "half_solves",
                                 logging.DEBUG):
            return self._half_factor.forward(self.constraints.reduce_vector(L))

    def compliance(self, loads: sp.spmatrix | np.ndarray, observe: sp.spmatrix | np.ndarray | None = None
                   ) -> np.ndarray:
        """Dense compliance observe^T T K_r^-1 T^T loads (k_obs, k), mm/N.

        ``loads`` (n_dofs, k) are unit load patterns (sparse or dense), ``observe``
        (n_dofs, k_obs) the displacement functionals (default: ``loads``, then the Gram matrix
        Y^T Y of the half solves when the factor is a Cholesky one); otherwise only the
        observed DOFs of each solution are kept.
        """
        L = sp.csc_matrix(loads)
        observed = L if observe is None else sp.csc_matrix(observe)
        if L.shape[0] != self.constraints.n_dofs or observed.shape[0] != self.constraints.n_dofs:
            raise FEInputError("loads/observe", (L.shape, observed.shape), f"({self.constraints.n_dofs}, k) arrays")
        if observe is None and self.has_cholesky_forward:
            half = self.forward_columns(L)
            return gram(half, half)
        support = np.unique(observed.indices)
        return np.asarray(observed[support].T @ self.solve_columns(L, support))

    def release_half_factor(self) -> None:
        """Free the sparse half solves' factor (made again at the next :meth:`forward_columns`)."""
        self._half_factor = None

    def release(self) -> None:
        """Free the factorization memory (and the half solves' factor)."""
        self.backend.release()
        self.release_half_factor()
