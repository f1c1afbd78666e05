"""Assemble an extent of the rim from copies of the half-pitch piece.

Half pitch j (theta in [j h, (j + 1) h], h = pi / Zf) is

    j even:  R(j h) X            (the piece itself, rotated)
    j odd:   R((j + 1) h) M X    (its mirror image M: y -> -y, rotated)

so the copies alternate between the tooth-centre planes (theta = even
multiples of h) and the space-centre planes (odd multiples).  Two
neighbours meet with the *same* local face of the piece: pieces j and j + 1
share the piece's cut1 face if j is even and its cut0 face if j is odd.  The
shared nodes are therefore merged by index, node for node, with no geometric
search, and a closed ring closes the same way (piece 2 Zf - 1 meets piece 0
on cut0).  Mirrored copies get their element and face node order reversed
to keep positive volumes and outward normals.

Half pitch j belongs to tooth k = floor((j + 1) / 2) (centred at
theta = 2 pi k / Zf): the piece's flank is that tooth's left
(counter-clockwise) flank for even j and its right flank for odd j.

A graded ring (:func:`graded_zones`) uses two pieces: the fine one for the half pitches
near the major axes, where the teeth engage, and a coarse one elsewhere. Both are snapped
onto the same exact outline, so where they meet their cut faces cover the same planar
region with different triangles; those faces are tagged for a tie constraint instead of
being merged.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from common.rotation import rotation_2d
from fe.mesh import TetMesh
from gear.errors import InputError

from .options import ExtentKind
from .outline import END0, END1, PATCH_KINDS
from .piece import Piece
from .topology import element_faces

MIRROR_CELL = np.array([0, 2, 1, 3, 6, 5, 4, 7, 9, 8])
"""tetra10 node order of a mirrored element (corners 1 and 2 swapped)."""
MIRROR_LOCAL_FACE = np.array([0, 3, 2, 1])
"""Local face index (fe.mesh.TET_FACES) of each face after MIRROR_CELL."""

BORE_FACE_TAG = "bore"
"""The bore (inner cylinder) of the rim."""
END_FACE_TAGS = ("end_z0", "end_z1")
"""The end faces z = 0 and z = w."""
CUT_FACE_TAGS = ("cut_theta0", "cut_theta1")
"""The cut planes at the start and end angle of an extent that is not the full ring."""
TOOTH_FACE_TAGS = ("tip", "flank_left", "flank_right", "root_fillet")
"""The tooth surface: tip, the two flanks and the root fillet (with the root arc)."""
TIE_FACE_TAGS = ("tie_fine", "tie_coarse")
"""The two sides of a radial plane where a graded ring's fine and coarse teeth meet (their
meshes do not match there)."""
FACE_TAGS = (BORE_FACE_TAG, *END_FACE_TAGS, *CUT_FACE_TAGS, *TOOTH_FACE_TAGS, *TIE_FACE_TAGS)
"""Face tag names; every boundary face carries exactly one of them (the index in this
tuple is the face_tag code stored in meshes and caches)."""
TIP, FLANK_LEFT, FLANK_RIGHT, ROOT_FILLET = TOOTH_FACE_TAGS
"""The tooth face tags one by one."""

CUT0, CUT1 = PATCH_KINDS.index("cut0"), PATCH_KINDS.index("cut1")
_CODE_TAG = {PATCH_KINDS.index("tip"): TIP, PATCH_KINDS.index("fillet"): ROOT_FILLET,
             PATCH_KINDS.index("root"): ROOT_FILLET, PATCH_KINDS.index("bore"): BORE_FACE_TAG,
             **dict(zip((END0, END1), END_FACE_TAGS))}
FLANK = PATCH_KINDS.index("flank")


@dataclass(frozen=True)
class Extent:
    """Half pitches j0 <= j < j1 of a rim with ``teeth`` teeth; ``closed`` for the full ring;
    ``kind`` the [mesh] extent it was made for (None for a bare range of half pitches)."""

    j0: int
    j1: int
    teeth: int
    closed: bool
    kind: ExtentKind | None = None

    @property
    def theta_range_rad(self) -> tuple[float, float]:
        h = np.pi / self.teeth
        return self.j0 * h, self.j1 * h

    @property
    def pieces(self) -> np.ndarray:
        return np.arange(self.j0, self.j1)

    def to_dict(self) -> dict[str, int | bool | str | None]:
        """JSON-ready fields (the kind as its string)."""
        return {"j0": self.j0, "j1": self.j1, "teeth": self.teeth, "closed": self.closed,
                "kind": None if self.kind is None else str(self.kind)}

    @classmethod
    def from_dict(cls, d: dict[str, int | bool | str | None]) -> "Extent":
        """Inverse of :meth:`to_dict`."""
        kind = d.get("kind")
        return cls(int(d["j0"]), int(d["j1"]), int(d["teeth"]), bool(d["closed"]),
                   None if kind is None else ExtentKind(kind))

    @classmethod
    def from_options(cls, extent: ExtentKind, sector_deg: float, teeth: int) -> "Extent":
        """full: 0..2 pi; half: 0..pi; quarter: 0..pi/2 (needs even Zf); sector: -a..a.

        A sector's half angle a = n h with n = max(1, round(sector_deg / 2 / h)).
        """
        kind = ExtentKind(extent)
        if kind == ExtentKind.FULL:
            return cls(0, 2 * teeth, teeth, True, kind)
        if kind == ExtentKind.HALF:
            return cls(0, teeth, teeth, False, kind)
        if kind == ExtentKind.QUARTER:
            if teeth % 2:
                raise InputError("mesh.extent", str(kind),
                                 f"needs an even tooth count for the minor-axis plane (Zf = {teeth})")
            return cls(0, teeth // 2, teeth, False, kind)
        n = max(1, int(round(np.radians(sector_deg) / 2.0 / (np.pi / teeth))))
        if n >= teeth:
            raise InputError("mesh.sector_deg", sector_deg,
                             'less than 360 degrees (use extent = "full" for the whole ring)')
        return cls(-n, n, teeth, False, kind)


def piece_transform(j: int, teeth: int) -> tuple[np.ndarray, bool]:
    """2x2 matrix (rotation, times the mirror for odd j) and the mirror flag of half pitch j."""
    odd = bool(j % 2)
    rot = rotation_2d((j + odd) * np.pi / teeth)
    return (rot @ np.diag([1.0, -1.0]) if odd else rot), odd


def tooth_of_piece(j: np.ndarray | int) -> np.ndarray:
    """Signed tooth index k = floor((j + 1) / 2) of half pitch j."""
    return (np.asarray(j) + 1) // 2


def graded_zones(extent: Extent, fine_sector_deg: float | None) -> np.ndarray:
    """Zone of each half pitch of the extent: 0 fine, 1 coarse.

    The fine zone is centred on each major axis (theta = 0 and pi) and spans n half pitches
    on each side of it, h = pi / Zf, n the odd number nearest to fine_sector_deg / 2 / h (at
    least 1), so that the zones meet on space-centre planes, between whole teeth (half pitch j
    is fine when j mod Zf < n or >= Zf - n); None: every half pitch is fine.
    """
    zones = np.zeros(extent.j1 - extent.j0, dtype=np.int64)
    if fine_sector_deg is None:
        return zones
    n = max(1, 2 * int(round((np.radians(fine_sector_deg) / 2.0 / (np.pi / extent.teeth) - 1.0) / 2.0)) + 1)
    j = np.mod(extent.pieces, extent.teeth)
    zones[(j >= n) & (j < extent.teeth - n)] = 1
    return zones


def interface_angles_rad(extent: Extent, zones: np.ndarray) -> tuple[float, ...]:
    """Angles (rad) of the radial planes where the zone changes between neighbouring half
    pitches (the start of each half pitch whose zone differs from the one before)."""
    h = np.pi / extent.teeth
    change = np.flatnonzero(np.diff(zones)) + 1
    angles = [(extent.j0 + int(q)) * h for q in change]
    if extent.closed and zones.size and zones[0] != zones[-1]:
        angles.append(extent.j0 * h)
    return tuple(angles)


def assemble(pieces: Sequence[Piece], extent: Extent, zones: np.ndarray | None = None) -> TetMesh:
    """TetMesh of the extent: merged nodes, face tags, point tags and per-cell data.

    Half pitch q of the extent is a copy of ``pieces[zones[q]]`` (zones from
    :func:`graded_zones`; None: all copies of ``pieces[0]``). Neighbours of the same zone
    share their nodes; where the zone changes (a graded ring) the two meshes do not match:
    the fine side's face there is tagged ``tie_fine``, the coarse side's ``tie_coarse``, for
    the mortar tie of the fine side to the coarse one (fe.Constraints.mortar_tie).

    cell_data: "tooth" (index in [0, Zf)), "tooth_angle_deg" (its centre
    angle, signed as in the extent), "half_pitch" (j), "coarse_zone" (1 for the copies of
    the coarse piece) and "face_tag" (m, 4):
    the index into :data:`FACE_TAGS` of each local face (fe.mesh.TET_FACES
    order) of each element, -1 for interior faces.  The tooth of a boundary
    face is the "tooth" of its element.  point_tags: the nodes of each face tag.
    """
    js = extent.pieces
    zones = np.zeros(js.size, dtype=np.int64) if zones is None else np.asarray(zones, dtype=np.int64)
    on = [{c: np.unique(p.faces[p.face_code == c]) for c in (CUT0, CUT1)} for p in pieces]
    gids, points, cells, face_tag = [], [], [], []
    count = 0
    for q, j in enumerate(js):
        zone = int(zones[q])
        piece = pieces[zone]
        mat, odd = piece_transform(int(j), extent.teeth)
        start, end = (CUT1, CUT0) if odd else (CUT0, CUT1)       # local faces toward j - 1 and j + 1
        before = zones[q - 1] if q > 0 or extent.closed else None
        after = zones[q + 1] if q < js.size - 1 else (zones[0] if extent.closed else None)
        g = np.full(len(piece.points), -1, dtype=np.int64)
        if q > 0 and before == zone:
            g[on[zone][start]] = gids[q - 1][on[zone][start]]
        if extent.closed and q == js.size - 1 and after == zone:
            g[on[zone][end]] = gids[0][on[zone][end]]
        new = g < 0
        g[new] = count + np.arange(int(new.sum()))
        count += int(new.sum())
        gids.append(g)
        local = piece.points[new]
        points.append(np.column_stack([local[:, :2] @ mat.T, local[:, 2]]))
        cells.append(g[piece.cells[:, MIRROR_CELL] if odd else piece.cells])
        tags = np.full((len(piece.cells), 4), -1, dtype=np.int8)
        face_local = MIRROR_LOCAL_FACE[piece.face_local] if odd else piece.face_local
        tags[piece.face_elem, face_local] = _face_tag_codes(
            piece.face_code, odd, {start: _side_tag(zone, before, CUT_FACE_TAGS[0]),
                                   end: _side_tag(zone, after, CUT_FACE_TAGS[1])})
        face_tag.append(tags)
    cells_all, face_tag_all = np.concatenate(cells), np.concatenate(face_tag)
    face_tags = {}
    for code, name in enumerate(FACE_TAGS):
        elem, loc = np.nonzero(face_tag_all == code)
        if elem.size:
            face_tags[name] = element_faces(cells_all, elem, loc)
    per_cell = np.array([len(c) for c in cells])
    k = np.repeat(tooth_of_piece(js), per_cell)
    cell_data = {"tooth": np.mod(k, extent.teeth),
                 "tooth_angle_deg": np.degrees(2.0 * np.pi * k / extent.teeth),
                 "half_pitch": np.repeat(js, per_cell), "coarse_zone": np.repeat(zones, per_cell).astype(np.int8),
                 "face_tag": face_tag_all}
    point_tags = {t: np.unique(f) for t, f in face_tags.items()}
    return TetMesh(np.concatenate(points), cells_all, face_tags, point_tags, cell_data)


def _side_tag(zone: int, neighbour: int | None, cut_tag: str) -> str | None:
    """The tag of a copy's face toward a neighbour: the cut plane's without one, the tie tag of
    its zone toward a neighbour of the other zone, None (shared, untagged) toward one of its own."""
    if neighbour is None:
        return cut_tag
    return None if neighbour == zone else TIE_FACE_TAGS[zone]


def _face_tag_codes(code: np.ndarray, odd: bool, cut_sides: dict[int, str | None]) -> np.ndarray:
    """FACE_TAGS index per piece face of a copy (-1: shared with a neighbour); `cut_sides`:
    the tag (or None) of the piece's cut0 and cut1 faces in this copy."""
    names = np.full(len(code), -1, dtype=np.int8)
    for c, tag in _CODE_TAG.items():
        names[code == c] = FACE_TAGS.index(tag)
    names[code == FLANK] = FACE_TAGS.index(FLANK_RIGHT if odd else FLANK_LEFT)
    for c, tag in cut_sides.items():
        if tag is not None:
            names[code == c] = FACE_TAGS.index(tag)
    return names
