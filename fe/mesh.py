"""Tetrahedral mesh container with tagged boundary faces.

Node order is VTK's: corners 0-3, then the midside nodes of the edges 01, 12, 02, 03, 13,
23 for 10-node tetrahedra. Face rows hold 3 corners, or 3 corners followed by the midside
nodes of the edges 01, 12, 20 for 6-node faces, ordered so that the right-hand rule gives
the outward normal. Units: mm.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .elements import TET_EDGES, TRI_EDGES
from .errors import FEInputError

#: Outward-oriented corner triples of the four faces of a positively oriented tetrahedron.
TET_FACES = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]], dtype=np.int64)


def _int_array(name: str, value, ncols: tuple[int, ...]) -> np.ndarray:
    try:
        arr = np.asarray(value)
    except Exception as exc:  # pragma: no cover - exotic inputs
        raise FEInputError(name, type(value), "an integer array") from exc
    if arr.size == 0 and arr.ndim <= 2:
        return np.zeros((0, ncols[0]), dtype=np.int64)
    if arr.ndim != 2 or arr.shape[1] not in ncols or not np.issubdtype(arr.dtype, np.integer):
        raise FEInputError(name, f"array of shape {arr.shape} dtype {arr.dtype}",
                           f"an integer array of shape (k, {' or '.join(map(str, ncols))})")
    return arr.astype(np.int64, copy=False)


@dataclass
class TetMesh:
    """Linear (4-node) or quadratic (10-node) tetrahedral mesh.

    Attributes:
        points: (n, 3) node coordinates in mm.
        cells: (m, 4) or (m, 10) node indices per element, VTK order, positive volume.
        face_tags: boundary triangles per name, (k, 3) for P1 or (k, 6) for P2 meshes,
            outward normal by the right-hand rule (3-node rows given for a P2 mesh get their
            midside nodes from the elements).
        point_tags: optional named node sets (1-D index arrays).
        cell_data: optional per-element arrays (first axis m).
    """

    points: np.ndarray
    cells: np.ndarray
    face_tags: dict[str, np.ndarray] = field(default_factory=dict)
    point_tags: dict[str, np.ndarray] = field(default_factory=dict)
    cell_data: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=float) if _is_numeric(self.points) else None
        if pts is None or pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts)):
            raise FEInputError("points", _describe(self.points), "a finite float array of shape (n, 3) in mm")
        self.points = np.ascontiguousarray(pts)
        cells = _int_array("cells", self.cells, (4, 10))
        if cells.shape[0] == 0:
            raise FEInputError("cells", "empty array", "at least one tetrahedron")
        n = self.points.shape[0]
        if cells.min() < 0 or cells.max() >= n:
            raise FEInputError("cells", f"node index range [{cells.min()}, {cells.max()}]",
                               f"indices in [0, {n - 1}]")
        self.cells = np.ascontiguousarray(cells)
        nf = 3 if self.order == 1 else 6
        tags = {}
        for name, faces in dict(self.face_tags).items():
            arr = _int_array(f"face_tags[{name!r}]", faces, (nf, 3))
            if arr.size and (arr.min() < 0 or arr.max() >= n):
                raise FEInputError(f"face_tags[{name!r}]", f"node index range [{arr.min()}, {arr.max()}]",
                                   f"indices in [0, {n - 1}]")
            tags[str(name)] = add_face_midsides(self.cells, arr) if arr.shape[1] < nf else arr
        self.face_tags = tags
        ptags = {}
        for name, nodes in dict(self.point_tags).items():
            arr = np.asarray(nodes)
            if arr.ndim != 1 or (arr.size and (not np.issubdtype(arr.dtype, np.integer)
                                                or arr.min() < 0 or arr.max() >= n)):
                raise FEInputError(f"point_tags[{name!r}]", _describe(nodes),
                                   f"a 1-D integer array of node indices in [0, {n - 1}]")
            ptags[str(name)] = arr.astype(np.int64)
        self.point_tags = ptags
        cdata = {}
        for name, values in dict(self.cell_data).items():
            arr = np.asarray(values)
            if arr.shape[:1] != (self.n_cells,):
                raise FEInputError(f"cell_data[{name!r}]", f"shape {arr.shape}",
                                   f"an array with first dimension {self.n_cells}")
            cdata[str(name)] = arr
        self.cell_data = cdata

    # -- sizes -------------------------------------------------------------
    @property
    def order(self) -> int:
        """Polynomial order: 1 for 4-node, 2 for 10-node tetrahedra."""
        return 1 if self.cells.shape[1] == 4 else 2

    @property
    def n_nodes(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_cells(self) -> int:
        return int(self.cells.shape[0])

    @property
    def n_dofs(self) -> int:
        """Number of displacement DOFs, 3 per node, numbered dof = 3 node + component."""
        return 3 * self.n_nodes

    # -- tags ---------------------------------------------------------------
    def faces(self, name: str) -> np.ndarray:
        """Face rows of a tag; raises FEInputError for an unknown name."""
        if name not in self.face_tags:
            raise FEInputError("tag", name, f"one of the face tags {sorted(self.face_tags)}")
        return self.face_tags[name]

    def tag_nodes(self, name: str) -> np.ndarray:
        """Sorted unique node indices of a face tag or point tag."""
        if name in self.face_tags:
            return np.unique(self.face_tags[name])
        if name in self.point_tags:
            return np.unique(self.point_tags[name])
        raise FEInputError("tag", name, f"one of {sorted(self.face_tags) + sorted(self.point_tags)}")

    # -- geometry -------------------------------------------------------------
    def corner_volumes(self) -> np.ndarray:
        """Signed volumes (m,) of the straight tetrahedra spanned by the corners, mm^3."""
        p = self.points[self.cells[:, :4]]
        a, b, c = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
        return np.einsum("ij,ij->i", np.cross(a, b), c) / 6.0

    def check_orientation(self) -> None:
        """Raise FEInputError if any element has a non-positive corner volume."""
        vol = self.corner_volumes()
        bad = np.flatnonzero(vol <= 0.0)
        if bad.size:
            raise FEInputError("cells", f"{bad.size} elements with volume <= 0 (first: {bad[0]})",
                               "positively oriented tetrahedra (VTK order)")

    def boundary_faces(self) -> np.ndarray:
        """All boundary faces, outward oriented, (k, 3) or (k, 6) like the face tags."""
        return boundary_faces(self.cells)

    # -- conversion -----------------------------------------------------------
    def to_p2(self) -> "TetMesh":
        """Quadratic copy of a linear mesh with midside nodes at the straight-edge midpoints.

        Face tags get their midside nodes; a point tag gains the midside nodes of the edges
        whose two ends are both in the tag.
        """
        if self.order == 2:
            return self
        edges, inverse = unique_edges(self.cells)
        n = self.n_nodes
        points = np.vstack([self.points, 0.5 * (self.points[edges[:, 0]] + self.points[edges[:, 1]])])
        cells = np.hstack([self.cells, n + inverse.reshape(-1, 6)])
        face_tags = {name: add_face_midsides(cells, f) for name, f in self.face_tags.items()}
        point_tags = {}
        for name, nodes in self.point_tags.items():
            inside = np.zeros(n, dtype=bool)
            inside[nodes] = True
            extra = n + np.flatnonzero(inside[edges[:, 0]] & inside[edges[:, 1]])
            point_tags[name] = np.concatenate([nodes, extra])
        return TetMesh(points, cells, face_tags, point_tags, dict(self.cell_data))


def _is_numeric(value) -> bool:
    try:
        return np.asarray(value).dtype.kind in "iuf"
    except Exception:  # pragma: no cover
        return False


def _describe(value) -> str:
    try:
        arr = np.asarray(value)
        return f"array of shape {arr.shape} dtype {arr.dtype}"
    except Exception:  # pragma: no cover
        return type(value).__name__


def unique_edges(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique corner edges (e, 2) (sorted pairs) and, per element edge, its index (m*6,)."""
    a = cells[:, TET_EDGES[:, 0]].ravel()
    b = cells[:, TET_EDGES[:, 1]].ravel()
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    keys = lo * (int(cells[:, :4].max()) + 1) + hi
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    return np.column_stack([lo[first], hi[first]]), inverse.ravel()


def add_face_midsides(cells: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """6-node face rows from 3-node rows of a 10-node mesh (midsides of edges 01, 12, 20)."""
    faces = np.asarray(faces, dtype=np.int64)
    if faces.shape[0] == 0:
        return np.zeros((0, 6), dtype=np.int64)
    pairs = cells[:, TET_EDGES]  # (m, 6, 2)
    base = np.int64(cells.max()) + 1
    keys = (pairs.min(axis=2) * base + pairs.max(axis=2)).ravel()
    order = np.argsort(keys)
    keys, mids = keys[order], cells[:, 4:].ravel()[order]
    a, b = faces[:, TRI_EDGES[:, 0]], faces[:, TRI_EDGES[:, 1]]
    fk = np.minimum(a, b) * base + np.maximum(a, b)
    pos = np.clip(np.searchsorted(keys, fk), 0, len(keys) - 1)
    if not np.all(keys[pos] == fk):
        raise FEInputError("face_tags", "a face edge that is not an element edge",
                           "triangles made of element corners")
    return np.hstack([faces, mids[pos]])


def boundary_faces(cells: np.ndarray) -> np.ndarray:
    """Faces that belong to exactly one element, outward oriented.

    Returns (k, 3) rows for 4-node cells, (k, 6) rows (corners + midsides 01, 12, 20) for
    10-node cells.
    """
    cells = np.asarray(cells, dtype=np.int64)
    tri = cells[:, TET_FACES].reshape(-1, 3)
    srt = np.sort(tri, axis=1)
    _, idx, counts = np.unique(srt, axis=0, return_index=True, return_counts=True)
    keep = idx[counts == 1]
    faces = tri[keep]
    if cells.shape[1] == 4:
        return faces
    elem = keep // 4
    local = TET_FACES[keep % 4]  # local corner ids of each face
    # local midside node id for a pair of local corners
    mid = np.full((4, 4), -1, dtype=np.int64)
    mid[TET_EDGES[:, 0], TET_EDGES[:, 1]] = np.arange(4, 10)
    mid[TET_EDGES[:, 1], TET_EDGES[:, 0]] = np.arange(4, 10)
    lm = mid[local[:, TRI_EDGES[:, 0]], local[:, TRI_EDGES[:, 1]]]
    return np.hstack([faces, cells[elem[:, None], lm]])


def merge_meshes(meshes: dict[str, TetMesh]) -> TetMesh:
    """Disjoint union of meshes of one order; tags become ``"<name>/<tag>"``.

    Nodes are not merged: the parts stay separate bodies (to be tied or put in contact).
    The cell data ``"part"`` holds the index of each element's part.
    """
    parts = list(meshes.items())
    if not parts or len({m.order for _, m in parts}) != 1:
        raise FEInputError("meshes", [f"{k}: P{m.order}" for k, m in parts], "one or more meshes of one order")
    offsets = np.cumsum([0] + [m.n_nodes for _, m in parts])
    points = np.vstack([m.points for _, m in parts])
    cells = np.vstack([m.cells + off for (_, m), off in zip(parts, offsets)])
    face_tags = {f"{k}/{t}": f + off for (k, m), off in zip(parts, offsets) for t, f in m.face_tags.items()}
    point_tags = {f"{k}/{t}": p + off for (k, m), off in zip(parts, offsets) for t, p in m.point_tags.items()}
    part = np.concatenate([np.full(m.n_cells, i) for i, (_, m) in enumerate(parts)])
    return TetMesh(points, cells, face_tags, point_tags, {"part": part})
