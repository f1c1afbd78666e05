"""Displacement constraints by elimination: u = T q + g.

Every DOF ends up in one of three classes:

* prescribed: u_d = value (``fix``, ``prescribe``); these always take precedence;
* dependent ("slave"): u_s = sum_m c_sm u_m (``symmetry``, ``tie``, ``mortar_tie``, ``periodic``), claimed
  by the first rule (in call order) that names it;
* free: the unknowns q.

:meth:`Constraints.build` substitutes chains of dependencies (by repeated composition of the
affine map u -> A u + b until it references free DOFs only) and returns a
:class:`ConstraintSet` holding the sparse T (n_dofs x n_free) and g (n_dofs,). The reduced
matrix T^T K T stays symmetric positive definite when the constraints remove the rigid-body
modes. Units: mm.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from common.rotation import rotation_z

from .elements import tri_shape
from .errors import FEInputError
from .mesh import TetMesh
from .mortar import mortar_coefficients, plane_groups
from .projection import project_on_faces
from .surface import face_quadrature


@dataclass
class ConstraintSet:
    """Result of :meth:`Constraints.build`: u = T q + g.

    T: (n_dofs, n_free) CSR; g: (n_dofs,) mm; free_dofs: (n_free,) the DOFs that are their
    own unknown; is_selection: True when T only selects the free DOFs (no dependencies).
    """

    T: sp.csr_matrix
    g: np.ndarray
    free_dofs: np.ndarray
    prescribed_dofs: np.ndarray
    dependent_dofs: np.ndarray
    is_selection: bool

    @property
    def n_dofs(self) -> int:
        return int(self.T.shape[0])

    @property
    def n_free(self) -> int:
        return int(self.T.shape[1])

    def reduce_matrix(self, K: sp.spmatrix) -> sp.csr_matrix:
        """T^T K T (n_free, n_free), CSR."""
        K = sp.csr_matrix(K)
        if self.is_selection:
            return K[self.free_dofs][:, self.free_dofs].tocsr()
        TT = self.T.T.tocsr()
        return (TT @ (K @ self.T)).tocsr()

    def reduce_vector(self, f: np.ndarray | sp.spmatrix) -> np.ndarray | sp.spmatrix:
        """T^T f for f (n_dofs,) or (n_dofs, k), dense or sparse."""
        if self.is_selection:
            return f[self.free_dofs] if sp.issparse(f) else np.asarray(f)[self.free_dofs]
        return self.T.T @ f

    def expand(self, q: np.ndarray, homogeneous: bool = False, dofs: np.ndarray | None = None) -> np.ndarray:
        """Full displacement T q + g (or T q when ``homogeneous``), (n_dofs,) or (n_dofs, k);
        only the rows ``dofs`` when given."""
        if dofs is None:
            T, g = self.T, self.g
            u = T @ q
        else:                   # gather the referenced free DOFs first (q may be (n_free, k), F order)
            T, g = self.T[dofs], self.g[dofs]
            used = np.unique(T.indices)
            u = T[:, used] @ np.ascontiguousarray(q[used])
        if homogeneous:
            return u
        return u + (g if u.ndim == 1 else g[:, None])


class Constraints:
    """Builder of displacement constraints on a :class:`~fe.mesh.TetMesh`.

    Rules are collected by chained calls (:meth:`fix`, :meth:`prescribe`, :meth:`symmetry`,
    :meth:`tie`, :meth:`periodic`, :meth:`zero_mean_rotation`) and resolved by
    :meth:`build` into u = T q + g (module docstring: prescribed DOFs take precedence, a
    dependent DOF belongs to the first rule naming it). Nodes are given as a tag name or an
    array of node indices; lengths in mm.

    Parameters
    ----------
    mesh : TetMesh
        The mesh whose DOFs (node-major, dof = 3 node + component) are constrained.

    Raises
    ------
    FEInputError
        `mesh` is not a TetMesh (each rule also checks its own arguments).

    Examples
    --------
    A unit cube on rollers (symmetry planes x = 0, y = 0, z = 0; E = 1000 MPa, nu = 0.3)
    pressed by 2 MPa on its top: uniaxial stress, so the top moves by -p / E = -0.002 mm and
    the side x = 1 by nu p / E = 0.0006 mm.

    >>> import fe
    >>> mesh = fe.primitives.box((1.0, 1.0, 1.0), (2, 2, 2), order=1)
    >>> rollers = fe.Constraints(mesh).symmetry("xmin").symmetry("ymin").fix("zmin", (2,))
    >>> built = rollers.build()
    >>> print(built.n_dofs, built.n_free, built.prescribed_dofs.size, built.dependent_dofs.size)
    81 54 9 18
    >>> K = fe.assemble_stiffness(mesh, fe.Material(1000.0, 0.3))
    >>> u = fe.LinearSystem(K, rollers).solve(fe.pressure_load(mesh, "zmax", 2.0)).reshape(-1, 3)
    >>> print(f"{u[mesh.tag_nodes('zmax'), 2].mean():.6f} {u[mesh.tag_nodes('xmax'), 0].mean():.6f}")
    -0.002000 0.000600
    """

    def __init__(self, mesh: TetMesh) -> None:
        if not isinstance(mesh, TetMesh):
            raise FEInputError("mesh", type(mesh).__name__, "a fe.TetMesh")
        self.mesh = mesh
        self._prescribed: list[tuple[np.ndarray, np.ndarray]] = []
        self._rules: list[tuple[str, tuple]] = []

    # -- input helpers --------------------------------------------------------
    def _nodes(self, nodes, field: str = "nodes") -> np.ndarray:
        if isinstance(nodes, str):
            return self.mesh.tag_nodes(nodes)
        arr = np.atleast_1d(np.asarray(nodes))
        if arr.ndim != 1 or (arr.size and not np.issubdtype(arr.dtype, np.integer)):
            raise FEInputError(field, nodes, "a tag name or a 1-D integer array of node indices")
        if arr.size and (arr.min() < 0 or arr.max() >= self.mesh.n_nodes):
            raise FEInputError(field, f"indices in [{arr.min()}, {arr.max()}]",
                               f"node indices in [0, {self.mesh.n_nodes - 1}]")
        return arr.astype(np.int64)

    @staticmethod
    def _components(components) -> np.ndarray:
        comp = np.atleast_1d(np.asarray(components))
        if comp.ndim != 1 or comp.size == 0 or not np.issubdtype(comp.dtype, np.integer) \
                or comp.min() < 0 or comp.max() > 2 or np.unique(comp).size != comp.size:
            raise FEInputError("components", components, "distinct integers from {0, 1, 2}")
        return comp.astype(np.int64)

    # -- prescribed DOFs ---------------------------------------------------------
    def fix(self, nodes, components: Sequence[int] = (0, 1, 2), values_mm=0.0) -> "Constraints":
        """Prescribe u[node, component] = value (mm).

        ``values_mm``: a scalar, one value per node (k,), one per component
        (len(components),), or (k, len(components)).
        """
        nodes = self._nodes(nodes)
        comp = self._components(components)
        allowed = f"a scalar, ({nodes.size},), ({comp.size},) or ({nodes.size}, {comp.size})"
        try:
            vals = np.asarray(values_mm, dtype=float)
        except (TypeError, ValueError) as exc:
            raise FEInputError("values_mm", values_mm, allowed) from exc
        if vals.ndim == 1:
            vals = vals[:, None] if vals.size == nodes.size else vals[None, :]
        try:
            vals = np.broadcast_to(vals, (nodes.size, comp.size))
        except ValueError as exc:
            raise FEInputError("values_mm", f"shape {np.shape(values_mm)}", allowed) from exc
        if not np.all(np.isfinite(vals)):
            raise FEInputError("values_mm", "non-finite values", "finite displacements in mm")
        self._prescribed.append(((3 * nodes[:, None] + comp[None, :]).ravel(), vals.ravel().copy()))
        return self

    def prescribe(self, nodes, displacement_mm, components: Sequence[int] = (0, 1, 2)) -> "Constraints":
        """Prescribe the listed components of a displacement array (k, 3) at nodes (k,)."""
        nodes = self._nodes(nodes)
        disp = np.asarray(displacement_mm, dtype=float)
        if disp.shape != (nodes.size, 3):
            raise FEInputError("displacement_mm", f"shape {disp.shape}", f"shape ({nodes.size}, 3)")
        comp = self._components(components)
        return self.fix(nodes, comp, disp[:, comp])

    # -- dependent DOFs ------------------------------------------------------------
    def symmetry(self, tag: str, tol: float = 1e-6) -> "Constraints":
        """Zero normal displacement n . u = 0 on a flat face tag of any orientation."""
        fq = face_quadrature(self.mesh, tag, 1)
        normals = fq.normals.reshape(-1, 3)
        if normals.shape[0] == 0:
            raise FEInputError("tag", tag, "a non-empty face tag")
        n = normals.mean(axis=0)
        n /= np.linalg.norm(n)
        spread = np.max(np.linalg.norm(normals - n, axis=1))
        nodes = self.mesh.tag_nodes(tag)
        offset = (self.mesh.points[nodes] - self.mesh.points[nodes].mean(axis=0)) @ n
        size = np.ptp(self.mesh.points[nodes], axis=0).max()
        if spread > tol or np.max(np.abs(offset)) > tol * max(size, 1.0):
            raise FEInputError("tag", tag, f"a flat face (normal spread {spread:.2e}, allowed tol {tol})")
        self._rules.append(("symmetry", (nodes, n)))
        return self

    def tie(self, slave_tag: str, master_tag: str, tol: float | None = None) -> "Constraints":
        """Tie the nodes of ``slave_tag`` to the faces of ``master_tag`` (non-matching meshes).

        Each slave node is projected on the closest master face, u_slave = sum_a N_a(xi)
        u_a. Slave nodes that are nodes of the master faces are skipped. ``tol`` (mm,
        default 10 % of the mean master edge) bounds the projection distance.
        """
        faces = self.mesh.faces(master_tag)
        slaves = self.mesh.tag_nodes(slave_tag)
        slaves = slaves[~np.isin(slaves, faces)]
        if slaves.size == 0:
            return self
        xi, fidx, dist = project_on_faces(self.mesh.points, faces, self.mesh.points[slaves])
        if tol is None:
            p = self.mesh.points[faces[:, :3]]
            tol = 0.1 * np.mean(np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2))
        if np.max(dist) > tol:
            raise FEInputError("slave_tag", slave_tag,
                               f"nodes within {tol:.3g} mm of {master_tag!r} (max distance {np.max(dist):.3g} mm)")
        nvals, _ = tri_shape(xi, 1 if faces.shape[1] == 3 else 2)
        masters = faces[fidx]
        sdofs = (3 * slaves[:, None] + np.arange(3)).ravel()
        mdofs = (3 * np.repeat(masters, 3, axis=0) + np.tile(np.arange(3), slaves.size)[:, None])
        self._rules.append(("mpc", (sdofs, mdofs, np.repeat(nvals, 3, axis=0))))
        return self

    def mortar_tie(self, slave_tag: str, master_tag: str, tol: float | None = None) -> "Constraints":
        """Tie the faces of ``slave_tag`` to those of ``master_tag`` on a flat interface by the
        mortar projection u_slave = M_ss^-1 M_sm u_master (fe.mortar; passes the patch test,
        unlike :meth:`tie`). Each slave node's DOF depends on the master nodes of the whole
        interface; make the finer side the slave. ``tol`` (mm, default 1e-6 of the interface
        size) bounds flatness, straight edges and the area mismatch of the two sides.
        """
        slave, master = self.mesh.faces(slave_tag), self.mesh.faces(master_tag)
        if tol is None:
            both = self.mesh.points[np.unique(np.concatenate([slave.ravel(), master.ravel()]))]
            tol = 1e-6 * max(np.ptp(both, axis=0).max(), 1.0)
        s_label, s_planes = plane_groups(self.mesh.points, slave, tol)
        m_label, m_planes = plane_groups(self.mesh.points, master, tol)
        for g, plane in enumerate(s_planes):
            match = np.flatnonzero((np.linalg.norm(m_planes[:, :3] - plane[:3], axis=1) < 1e-6)
                                   & (np.abs(m_planes[:, 3] - plane[3]) < tol))
            if match.size != 1:
                raise FEInputError("master_tag", master_tag, f"faces on the plane of each part of {slave_tag!r} "
                                                             f"(n = {np.round(plane[:3], 6).tolist()})")
            self._mortar_rules(*mortar_coefficients(self.mesh.points, slave[s_label == g],
                                                    master[m_label == match[0]], tol))
        return self

    def _mortar_rules(self, slaves: np.ndarray, masters: np.ndarray, C: np.ndarray) -> None:
        """One rule per component: u_s,k = sum_m C_sm u_m,k."""
        rows, cols = np.nonzero(C)
        width = np.bincount(rows, minlength=slaves.size).max()
        slot = np.arange(rows.size) - np.searchsorted(rows, rows)      # place in its slave's list
        c = np.zeros((slaves.size, width))                              # padded with zero coefficients
        c[rows, slot] = C[rows, cols]
        for k in range(3):
            m = np.zeros((slaves.size, width), dtype=np.int64)
            m[rows, slot] = 3 * masters[cols] + k
            self._rules.append(("mpc", (3 * slaves + k, m, c)))

    def periodic(self, pairs_or_tags, rotation, tol: float | None = None) -> "Constraints":
        """Cyclic constraint u_slave = R u_master.

        ``pairs_or_tags`` is a (k, 2) array of (slave, master) node pairs, or a pair of tag
        names (slave_tag, master_tag) matched geometrically by x_slave = R x_master within
        ``tol`` (mm, default 1e-6 of the mesh size). ``rotation`` is a (3, 3) matrix or an
        angle in radians about the z axis.
        """
        R = _rotation(rotation)
        if isinstance(pairs_or_tags, (tuple, list)) and len(pairs_or_tags) == 2 \
                and all(isinstance(t, str) for t in pairs_or_tags):
            pairs = self._match(pairs_or_tags[0], pairs_or_tags[1], R, tol)
        else:
            pairs = np.asarray(pairs_or_tags)
            if pairs.ndim != 2 or pairs.shape[1] != 2 or not np.issubdtype(pairs.dtype, np.integer):
                raise FEInputError("pairs_or_tags", pairs_or_tags,
                                   "a (k, 2) integer array of (slave, master) nodes or two tag names")
            self._nodes(pairs.ravel(), "pairs_or_tags")
        pairs = pairs[pairs[:, 0] != pairs[:, 1]].astype(np.int64)
        sdofs = (3 * pairs[:, :1] + np.arange(3)).ravel()
        mdofs = np.repeat(3 * pairs[:, 1:2] + np.arange(3), 3, axis=0)
        coef = np.tile(R, (pairs.shape[0], 1))
        self._rules.append(("mpc", (sdofs, mdofs, coef)))
        return self

    def zero_mean_rotation(self, nodes) -> "Constraints":
        """Remove the rigid rotation about the z axis: sum_i (x_i u_y,i - y_i u_x,i) = 0.

        One dependent DOF (the unclaimed in-plane DOF of ``nodes`` with the largest lever
        arm, chosen at :meth:`build`) is expressed through the others, so the reaction is a
        torque spread over ``nodes`` as tangential forces proportional to their distance
        from the axis. Keep ``nodes`` to a few dozen: the rule couples all their DOFs.
        """
        nodes = np.unique(self._nodes(nodes))
        if nodes.size < 2:
            raise FEInputError("nodes", nodes, "at least two nodes off the z axis")
        xy = self.mesh.points[nodes, :2]
        coef = np.column_stack([-xy[:, 1], xy[:, 0]]).ravel()     # d(sum x u_y - y u_x)/du
        if np.max(np.abs(coef)) <= 0.0:
            raise FEInputError("nodes", "nodes on the z axis", "nodes with a lever arm about z")
        dofs = (3 * nodes[:, None] + np.arange(2)).ravel()
        self._rules.append(("rotation", (dofs, coef)))
        return self

    def _match(self, slave_tag: str, master_tag: str, R: np.ndarray, tol: float | None) -> np.ndarray:
        slaves = self.mesh.tag_nodes(slave_tag)
        masters = self.mesh.tag_nodes(master_tag)
        if tol is None:
            tol = 1e-6 * max(np.ptp(self.mesh.points, axis=0).max(), 1.0)
        dist, idx = cKDTree(self.mesh.points[slaves]).query(self.mesh.points[masters] @ R.T)
        if masters.size != slaves.size or np.max(dist) > tol or np.unique(idx).size != idx.size:
            raise FEInputError("pairs_or_tags", (slave_tag, master_tag),
                               f"tags whose nodes match one to one under the rotation within {tol:.3g} mm "
                               f"(max distance {np.max(dist):.3g} mm, {slaves.size} vs {masters.size} nodes)")
        return np.column_stack([slaves[idx], masters])

    # -- build -------------------------------------------------------------------
    def build(self) -> ConstraintSet:
        """Resolve all constraints into u = T q + g."""
        n = self.mesh.n_dofs
        prescribed = np.zeros(n, dtype=bool)
        values = np.zeros(n)
        for dofs, vals in self._prescribed:
            prescribed[dofs] = True
            values[dofs] = vals
        claimed = prescribed.copy()
        rows, cols, data = [], [], []
        for kind, args in self._rules:
            if kind == "symmetry":
                s, m, c = _symmetry_rows(*args, claimed)
            elif kind == "rotation":
                s, m, c = _rotation_row(*args, claimed)
            else:
                s, m, c = args
                keep = ~claimed[s]
                _, first = np.unique(s, return_index=True)
                once = np.zeros(s.size, dtype=bool)
                once[first] = True
                keep &= once
                s, m, c = s[keep], m[keep], c[keep]
                selfref = np.any((m == s[:, None]) & (np.abs(c) > 1e-12), axis=1)
                s, m, c = s[~selfref], m[~selfref], c[~selfref]
            claimed[s] = True
            rows.append(np.repeat(s, m.shape[1]))
            cols.append(m.ravel())
            data.append(c.ravel())
        dependent = np.zeros(n, dtype=bool)
        if rows:
            dependent[np.concatenate(rows)] = True
        free = ~(prescribed | dependent)
        free_dofs = np.flatnonzero(free)
        if not rows:
            T = sp.csr_matrix((np.ones(free_dofs.size), (free_dofs, np.arange(free_dofs.size))),
                              shape=(n, free_dofs.size))
            return ConstraintSet(T, values, free_dofs, np.flatnonzero(prescribed),
                                 np.zeros(0, dtype=np.int64), True)
        A = sp.csr_matrix((np.concatenate(data + [np.ones(free_dofs.size)]),
                           (np.concatenate(rows + [free_dofs]), np.concatenate(cols + [free_dofs]))),
                          shape=(n, n))
        A.sum_duplicates()
        A = _resolve(A, values, free)
        b = A[1]
        T = A[0][:, free_dofs].tocsr()
        T.eliminate_zeros()
        selection = T.nnz == free_dofs.size and bool(np.all(T.data == 1.0))
        return ConstraintSet(T, b, free_dofs, np.flatnonzero(prescribed), np.flatnonzero(dependent), selection)


def _resolve(A: sp.csr_matrix, b: np.ndarray, free: np.ndarray, max_iter: int = 40
             ) -> tuple[sp.csr_matrix, np.ndarray]:
    """Compose u -> A u + b with itself until A references free DOFs only."""
    not_free = (~free).astype(float)
    for _ in range(max_iter):
        coo = A.tocoo()
        if not np.any(not_free[coo.col] * (coo.data != 0)):
            return A, b
        b = A @ b + b
        A = (A @ A).tocsr()
        A.data[np.abs(A.data) < 1e-14] = 0.0
        A.eliminate_zeros()
    raise FEInputError("constraints", "cyclic dependencies between tie/periodic/symmetry rules",
                       "dependency chains that end at free or prescribed DOFs")


def _symmetry_rows(nodes: np.ndarray, normal: np.ndarray, claimed: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """u_k = -sum_{j != k} n_j / n_k u_j with k the largest |n_k| among unclaimed components."""
    dofs = 3 * nodes[:, None] + np.arange(3)
    score = np.abs(normal)[None, :] * ~claimed[dofs]
    k = np.argmax(score, axis=1)
    ok = score[np.arange(nodes.size), k] > 1e-6
    nodes, k, dofs = nodes[ok], k[ok], dofs[ok]
    others = np.array([[1, 2], [0, 2], [0, 1]])[k]
    s = dofs[np.arange(nodes.size), k]
    m = 3 * nodes[:, None] + others
    c = -normal[others] / normal[k][:, None]
    return s, m, c


def _rotation_row(dofs: np.ndarray, coef: np.ndarray, claimed: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """u_k = -sum_{j != k} c_j / c_k u_j for the unclaimed DOF k with the largest |c_k|."""
    score = np.abs(coef) * ~claimed[dofs]
    k = int(np.argmax(score))
    if score[k] <= 1e-12 * np.max(np.abs(coef)):
        raise FEInputError("zero_mean_rotation.nodes", "nodes whose in-plane DOFs are all constrained",
                           "at least one node with a free in-plane DOF")
    others = np.delete(np.arange(dofs.size), k)
    return dofs[k:k + 1], dofs[others][None, :], (-coef[others] / coef[k])[None, :]


def _rotation(rotation) -> np.ndarray:
    """The (3, 3) matrix of a rotation given as a matrix or as an angle about z (rad)."""
    if np.ndim(rotation) == 0:
        try:
            angle = float(rotation)
        except (TypeError, ValueError) as exc:
            raise FEInputError("rotation", rotation, "a (3, 3) rotation matrix or an angle about z (rad)") from exc
        return rotation_z(angle)
    R = np.asarray(rotation, dtype=float)
    if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-9):
        raise FEInputError("rotation", rotation, "an orthogonal (3, 3) matrix or an angle about z (rad)")
    return R
