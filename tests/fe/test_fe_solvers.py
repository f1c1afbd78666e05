"""Linear solver backends, factor reuse, homogeneous solves and memory refusal."""
import logging

import numpy as np
import pytest
import scipy.sparse as sp

import fe
from fe.errors import FEInputError


@pytest.fixture(scope="module")
def problem():
    mesh = fe.primitives.box((6.0, 1.0, 1.0), (12, 2, 2), order=2)
    K = fe.assemble_stiffness(mesh, fe.Material(210e3, 0.3))
    tip = mesh.tag_nodes("xmax")
    cons = fe.Constraints(mesh).fix("xmin").fix(tip[:1], (0,), 1e-3)
    f = fe.traction_load(mesh, "xmax", (0.0, 0.0, 1.0))
    return mesh, K, cons, f


def test_rigid_body_modes_are_null_space(problem):
    mesh, K, _, _ = problem
    B = fe.rigid_body_modes(mesh.points)
    assert np.max(np.abs(K @ B)) < 1e-9 * abs(K).max()


def test_backends_agree(problem):
    _, K, cons, f = problem
    ref = fe.LinearSystem(K, cons, solver="splu").solve(f)
    for name in fe.available_solvers():
        u = fe.LinearSystem(K, cons, solver=name).solve(f)
        assert np.max(np.abs(u - ref)) < 1e-7 * np.max(np.abs(ref)), name
    built = cons.build()
    assert np.allclose(ref[built.prescribed_dofs], built.g[built.prescribed_dofs])
    # equilibrium on the free DOFs
    r = K @ ref - f
    assert np.max(np.abs(r[built.free_dofs])) < 1e-8 * np.max(np.abs(f))


def test_multiple_rhs_and_homogeneous(problem, caplog, monkeypatch):
    _, K, cons, f = problem
    monkeypatch.setattr(logging.getLogger("swg"), "propagate", True)   # even after progress.configure
    with caplog.at_level(logging.INFO, logger="swg.fe.solvers"):
        system = fe.LinearSystem(K, cons)
    assert caplog.records and {r.name for r in caplog.records} == {"swg.fe.solvers"}
    F = np.column_stack([f, 2 * f, np.roll(f, 3)])
    U = system.solve(F)
    assert U.shape == F.shape
    assert np.allclose(U[:, 0], system.solve(f))
    H = system.solve(F, homogeneous=True)
    g = cons.build().g
    # homogeneous columns: compliance T Kr^-1 T^T f, linear in f, zero on prescribed DOFs
    assert np.allclose(H[:, 1], 2 * H[:, 0])
    assert np.allclose(H[cons.build().prescribed_dofs], 0.0)
    assert np.allclose(U[:, 0], system.solve(np.zeros_like(f)) + H[:, 0])
    assert system.n_free == cons.build().n_free and system.memory_estimate_bytes > 0
    assert {"reduce", "factor", "solve"} <= set(system.timings)
    assert np.allclose(g[g != 0], 1e-3)


def test_memory_refusal_and_bad_solver(problem):
    _, K, cons, _ = problem
    with pytest.raises(fe.FEMemoryError, match="GiB"):
        fe.LinearSystem(K, cons, solver="splu", memory_limit_bytes=1e3)
    with pytest.raises(fe.FEMemoryError):
        fe.LinearSystem(K, cons, solver="auto", memory_limit_bytes=1e3)
    with pytest.raises(fe.FEInputError, match="solver"):
        fe.LinearSystem(K, cons, solver="mumps")
    with pytest.raises(fe.FEInputError, match="f"):
        fe.LinearSystem(K, cons).solve(np.zeros(5))


def test_unconstrained_body_is_reported(problem):
    mesh, K, _, _ = problem
    with pytest.raises(fe.FESolverError):
        fe.LinearSystem(K, fe.Constraints(mesh).fix([0]), solver="splu")
    with pytest.raises(fe.FESolverError, match="rigid-body"):
        fe.LinearSystem(K, fe.Constraints(mesh).fix(mesh.tag_nodes("xmin"), (2,)))


def test_compliance_matches_columns(problem):
    mesh, K, cons, _ = problem
    system = fe.LinearSystem(K, cons)
    dofs = 3 * mesh.tag_nodes("xmax")[:5] + 2
    L = sp.csc_matrix((np.ones(dofs.size), (dofs, np.arange(dofs.size))), shape=(mesh.n_dofs, dofs.size))
    C = system.compliance(L)
    full = system.solve(L.toarray(), homogeneous=True)[dofs]
    assert np.allclose(C, full) and np.allclose(C, C.T, rtol=1e-8)
    # sparse loads, observed rows only, in blocks of 8 columns: the same numbers
    many = sp.hstack([L] * 5).tocsc()
    part = system.solve_columns(many, dofs, block_bytes=1.0)
    assert np.allclose(part, np.hstack([full] * 5), rtol=1e-12, atol=0.0)
    assert np.allclose(system.solve(many, homogeneous=True, dofs=dofs), part, rtol=1e-12, atol=0.0)
    assert np.all(np.linalg.eigvalsh(0.5 * (C + C.T)) > 0)


@pytest.mark.skipif("pardiso" not in fe.available_solvers(), reason="PARDISO (pypardiso) not installed")
def test_forward_half_solves_give_the_compliance(problem):
    """Y^T Y of the sparse forward substitutions is the compliance of PARDISO's full solves, and
    Y is sparse: a load on one node only reaches that node's elimination-tree ancestors. The
    half solves are there for every direct backend, not for AMG-CG, and can be switched off."""
    mesh, K, cons, _ = problem
    system = fe.LinearSystem(K, cons, solver="pardiso")
    nodes = mesh.tag_nodes("xmax")[:4]
    dofs = np.concatenate([3 * nodes, 3 * nodes + 1])
    L = sp.csc_matrix((np.linspace(1.0, 2.0, dofs.size), (dofs, np.arange(dofs.size))),
                      shape=(mesh.n_dofs, dofs.size))
    full = L.T @ system.solve(L.toarray(), homogeneous=True)
    half = system.forward_columns(L)
    assert system.has_cholesky_forward and half.shape == (system.n_free, dofs.size)
    # two factorizations (PARDISO threaded, CHOLMOD) of a stiffness of condition ~1e7: round-off 1e-12
    assert np.allclose((half.T @ half).toarray(), full, rtol=1e-10, atol=1e-10 * np.abs(full).max())
    assert half.nnz < 0.9 * half.shape[0] * half.shape[1]
    assert fe.LinearSystem(K, cons, solver="splu").has_cholesky_forward
    assert not fe.LinearSystem(K, cons, solver="amg-cg", points=mesh.points).has_cholesky_forward
    system.half_solves = False
    assert not system.has_cholesky_forward
    with pytest.raises(FEInputError, match="forward_columns"):
        system.forward_columns(L)


@pytest.mark.skipif("pardiso" not in fe.available_solvers(), reason="PARDISO (pypardiso) not installed")
def test_a_prepared_factor_replaces_the_ordering_and_the_half_factor(problem, monkeypatch):
    """A factor made ahead by prepare_factor (and pickled, as it crosses processes) gives the
    system made with it the same solutions and half solves as one that makes its own, without
    ordering or factoring again; one of another matrix is refused."""
    import pickle

    import fe.solvers

    mesh, K, cons, f = problem
    own = fe.LinearSystem(K, cons, solver="pardiso")
    nodes = mesh.tag_nodes("xmax")[:3]
    L = sp.csc_matrix((np.ones(nodes.size), (3 * nodes + 2, np.arange(nodes.size))), shape=(mesh.n_dofs, nodes.size))
    u_own, half_own = own.solve(f), own.forward_columns(L).toarray()
    prepared = pickle.loads(pickle.dumps(fe.prepare_factor(K, cons)))
    assert set(prepared.timings) == {"reduce", "ordering", "half_factor"}

    def unexpected(*args, **kwargs):
        raise AssertionError("ordered or factored again")

    monkeypatch.setattr(fe.solvers, "nested_dissection", unexpected)
    monkeypatch.setattr(fe.solvers, "SparseCholesky", unexpected)
    system = fe.LinearSystem(K, cons, solver="pardiso", prepared=prepared)
    assert np.array_equal(system.solve(f), u_own)
    assert np.array_equal(system.forward_columns(L).toarray(), half_own)
    with pytest.raises(FEInputError, match="prepared"):
        fe.LinearSystem(2.0 * K, cons, solver="pardiso", prepared=prepared)


@pytest.mark.skipif("pardiso" not in fe.available_solvers(), reason="PARDISO (pypardiso) not installed")
def test_pardiso_and_the_half_solves_share_one_metis_ordering(problem, monkeypatch):
    """PARDISO factors with the METIS ordering given as its user permutation, and the half
    solves' factor takes the same one: one ordering per system, the same solution as SuperLU's."""
    import fe.solvers

    mesh, K, cons, f = problem
    calls = []
    real = fe.solvers.nested_dissection

    def counting(A):
        calls.append(A.shape[0])
        return real(A)

    monkeypatch.setattr(fe.solvers, "nested_dissection", counting)
    system = fe.LinearSystem(K, cons, solver="pardiso")
    u = system.solve(f)
    node = mesh.tag_nodes("xmax")[:1]
    system.forward_columns(sp.csc_matrix(([1.0], ([3 * node[0]], [0])), shape=(mesh.n_dofs, 1)))
    assert calls == [system.n_free]
    assert "ordering" in system.timings and "half_factor" in system.timings
    ref = fe.LinearSystem(K, cons, solver="splu").solve(f)
    assert np.max(np.abs(u - ref)) < 1e-9 * np.max(np.abs(ref))
    # the permutation is PARDISO's ordering: a random one fills the factor
    from common.progress import Progress

    Kr = cons.build().reduce_matrix(sp.csr_matrix(K))
    random = fe.solvers._Pardiso(Kr, Progress("test", {}), 1e12, np.random.default_rng(0).permutation(Kr.shape[0]))
    assert random.iparm[17] > 2 * system.backend.iparm[17]
    random.release()
