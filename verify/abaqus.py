"""The verification model as an Abaqus input deck that CalculiX (ccx) runs unchanged.

What the deck holds (units mm, N, MPa; node i of the mesh is node i + 1, element j is j + 1):
- the body: nodes and C3D10 elements. Abaqus numbers the 10-node tetrahedron as VTK does
  (corners 1-4, then the midsides of the edges 1-2, 2-3, 3-1, 1-4, 2-4, 3-4; VTK's edge
  0-2 is Abaqus' 3-1), so the connectivity is written as it is; element faces S1..S4 are
  the corner triples 1-2-3, 1-4-2, 2-4-3, 3-4-1, i.e. the rows of `fe.mesh.TET_FACES`;
- per face tag an element set, a node set and an element-face surface;
- the material (*ELASTIC) and *SOLID SECTION of each body (the bearing model's race has
  its own steel);
- the boundary conditions exactly as the solver eliminates them: `fe.Constraints.build`
  gives u = T q + g; a prescribed DOF, or a dependent one without terms, becomes a
  *BOUNDARY line (its value in the first step), every other dependent DOF an *EQUATION
  u_s - sum_j T_sj u_j = 0 over the free DOFs (symmetry planes of any orientation, cyclic
  pairs, the zero-mean-rotation row, ties); an inhomogeneous one (g_s != 0) gets the term
  -g_s u_x of an extra node whose u_x is held at 1;
- every rigid obstacle of a `ContactPair` or `SpringPair` (a `PrismaticCurve`, a z-axis
  `Cylinder`, turned or shifted by `Transformed`, or a `Union` of them) as one layer of C3D8
  elements behind its outline, extruded over the body's z range and a margin: the polyline
  is cropped to the part within `reach_mm` of the body's pair nodes and refined by the
  obstacle's own projection (its exact foot points) until no chord is farther than
  `chord_tol_mm` from the curve; the layer is a *RIGID BODY whose reference and rotation
  nodes are held fixed;
- contact: each `ContactPair` (optionally split into one pair per group of elements, e.g.
  per tooth, so that ccx prints the force on each) and each `SurfacePair` as a frictionless
  *CONTACT PAIR of TYPE=SURFACE TO SURFACE (ccx's face-to-face penalty contact; its
  node-to-face variant is not recommended for quadratic faces) with a linear
  pressure-overclosure law: the slope is the Winkler modulus of a pair on a compliant layer
  (then it is the physics) or the penalty stiffness `penalty_mpa_per_mm`, by default
  `penalty_factor` x E / h with h the median edge of the slave faces (PENALTY_FACTOR = 50): a
  pressure E delta / h that presses a face into an obstacle by delta then leaves a
  penetration delta / factor (2 % at 50), written in a comment. That holds for a face pressed
  evenly; at a contact narrower than the faces (a tip rounding) ccx holds its integration
  points and lets nodes sink deeper whatever the slope (0.1-0.6 um measured at 50 to
  2000 E / h on the small case), which `swg crosscheck` measures and reports;
- or, with contact="nodes", each hard `ContactPair` on a rigid obstacle as GAPUNI gap
  elements on its slave nodes and obstacle points, the obstacle linearised at a given
  displacement (`verify.abaqus_gaps`: the same discretisation as our solver's nodal rows),
  and each `SurfacePair` as node-to-face gap elements from its slave nodes to their feet on
  the master faces (a Winkler pair keeps its face-to-face law); the
  material then carries a *PLASTIC card whose yield stress is never reached, because ccx
  iterates a *STATIC step without NLGEOM only for a model it deems nonlinear, and the
  force of each group of gaps is the reaction at its ground node (*NODE PRINT RF);
- each `SpringPair` node as a SPRINGA element to a fixed node placed along the obstacle
  normal (at the linearisation state of a gap-element deck), with the law's force-deflection table (*SPRING, NONLINEAR; zero force in tension
  and within the clearance);
- one *STEP per stage (*STATIC; a gap-element deck: the last stage only, which the
  frictionless elastic end state depends on alone), in the order of the model's stages; a stage's contact
  pairs that the previous step did not have are added, the others removed, by
  *MODEL CHANGE, TYPE=CONTACT PAIR; output: U to the .frd, S at the integration points of
  `print_elements` and the total force of every contact pair to the .dat.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from fe.contact import Cylinder, Obstacle, PrismaticCurve, SpringPair, SurfacePair, Transformed, Union
from fe.mesh import TET_FACES, TetMesh
from gear.errors import InputError

from .abaqus_gaps import GAP_STIFFNESS_FACTOR, gap_lines, surface_gap_lines
from .model import FEModel

PENALTY_FACTOR = 50.0
"""Default penalty slope = PENALTY_FACTOR x E / h (module docstring)."""
CONTACT_KINDS = ("surface", "nodes")
"""Contact formulations of the deck: ccx's face-to-face penalty contact, or gap elements on
the slave nodes (`verify.abaqus_gaps`)."""
NEVER_YIELDS_MPA = 1e12
"""Yield stress of the *PLASTIC card of a gap-element deck (module docstring)."""
SPRING_ARM_MM = 1000.0
"""Length (mm) of a spring element from its node to its fixed end behind the obstacle
(`_spring_lines`): a node sliding by 0.15 mm across it lengthens it by 0.01 um."""
SPRING_TABLE_POINTS = 80
"""Points of the force-deflection table of a nonlinear spring law: zero, then deflections in
geometric progression from SPRING_TABLE_FIRST x the range to the range (ratio 1.09), so that
ccx's piecewise-linear reading of a Hertz law F = K delta^1.5 errs by 0.09 (q - 1)^2 = 8e-4
of the force above the first point (measured on one spring: <= 6e-4 at 1, 5 and 13.6 um of
0.05 mm; 24 even points erred by 47 % at 1 um, in the first interval, where the bearing's
lightly loaded balls sit; ccx misreads a table of 200 pairs)."""
SPRING_TABLE_FIRST = 1e-3
_PER_LINE = 8


@dataclass(frozen=True)
class DeckPair:
    """One *CONTACT PAIR of the deck: the model's pair name, the group label (None when not
    split), and the deck's slave and master surface names."""

    pair: str
    group: int | None
    slave: str
    master: str


@dataclass(kw_only=True)
class DeckLayout:
    """What was written, for reading the results back.

    n_nodes, n_cells: the body's (node i is deck node i + 1, element j deck element j + 1);
    steps: stage names in step order; pairs: every contact pair; pairs_of_step: the pairs
    active in each step (in a gap-element deck, a pair's slave is the node set of a ground
    node and its master is empty); penalty_mpa_per_mm: the slope of each model pair (face
    contact), gap_stiffness_n_per_mm: the gap stiffness of each model pair (gap elements);
    contact: the formulation (CONTACT_KINDS); rigid_nodes:
    deck nodes of the rigid layers; print_elements, print_nodes: body elements and nodes
    (0-based) whose integration-point stresses and displacements go to the .dat; lines: of
    the deck; notes: one line per rigid outline.
    """

    n_nodes: int
    n_cells: int
    steps: list[str]
    pairs: list[DeckPair]
    pairs_of_step: dict[str, list[DeckPair]]
    penalty_mpa_per_mm: dict[str, float]
    rigid_nodes: int
    print_elements: np.ndarray
    print_nodes: np.ndarray
    lines: int = 0
    notes: list[str] = field(default_factory=list)
    contact: str = "surface"
    gap_stiffness_n_per_mm: dict[str, float] = field(default_factory=dict)


# -- small writers ---------------------------------------------------------------------------
def _rows(values: Iterable[int | str], per_line: int = _PER_LINE) -> list[str]:
    items = [str(v) for v in values]
    return [", ".join(items[i:i + per_line]) for i in range(0, len(items), per_line)]


def _set(keyword: str, name: str, ids: np.ndarray) -> list[str]:
    return [f"*{keyword}, {'NSET' if keyword == 'NSET' else 'ELSET'}={name}", *_rows(np.asarray(ids) + 1)]


def _name(text: str) -> str:
    """A deck name from a label (letters, digits, underscores; ccx reads names up to 80)."""
    out = "".join(c if c.isalnum() else "_" for c in text.upper())
    return out[:80]


# -- faces --------------------------------------------------------------------------------------
def face_owners(mesh: TetMesh, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Element (k,) and Abaqus face number 1..4 (k,) of boundary face rows (k, 3 or 6)."""
    corners = np.sort(mesh.cells[:, TET_FACES], axis=2).reshape(-1, 3)
    n = np.int64(mesh.n_nodes)
    keys = (corners[:, 0] * n + corners[:, 1]) * n + corners[:, 2]
    order = np.argsort(keys)
    want = np.sort(faces[:, :3], axis=1)
    wkeys = (want[:, 0] * n + want[:, 1]) * n + want[:, 2]
    pos = np.searchsorted(keys[order], wkeys)
    pos = np.minimum(pos, keys.size - 1)
    found = order[pos]
    if np.any(keys[found] != wkeys):
        raise InputError("face_tags", "faces that are no element faces", "element faces of the mesh")
    return found // 4, found % 4 + 1


def _surface(name: str, elements: np.ndarray, sides: np.ndarray) -> list[str]:
    return [f"*SURFACE, NAME={name}, TYPE=ELEMENT", *(f"{e + 1}, S{s}" for e, s in zip(elements, sides))]


# -- rigid outlines --------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Outline:
    vertices: np.ndarray     # (n, 2) closed polyline, global frame, mm


def _outlines(obstacle: Obstacle, chord_tol_mm: float) -> list[_Outline]:
    """Closed polylines of an obstacle in the global frame."""
    if isinstance(obstacle, PrismaticCurve):
        return [_Outline(obstacle.vertices.copy())]
    if isinstance(obstacle, Transformed):
        c, s = np.cos(obstacle.rotation_angle_rad), np.sin(obstacle.rotation_angle_rad)
        rot = np.array([[c, -s], [s, c]])
        return [_Outline(o.vertices @ rot.T + obstacle.translation[:2])
                for o in _outlines(obstacle.obstacle, chord_tol_mm)]
    if isinstance(obstacle, Union):
        return [o for part in obstacle.obstacles for o in _outlines(part, chord_tol_mm)]
    if isinstance(obstacle, Cylinder) and abs(abs(obstacle.axis[2]) - 1.0) < 1e-12:
        count = int(np.ceil(np.pi / np.arccos(1.0 - min(chord_tol_mm / obstacle.radius, 1.0))))
        angle = 2.0 * np.pi * np.arange(max(count, 8)) / max(count, 8)
        return [_Outline(obstacle.center[:2] + obstacle.radius * np.column_stack([np.cos(angle), np.sin(angle)]))]
    raise InputError("obstacle", type(obstacle).__name__,
                     "a PrismaticCurve, a Cylinder along z, or Transformed/Union of them for the Abaqus export")


def _foot(obstacle: Obstacle, xy: np.ndarray, z_mm: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Foot points (k, 2) on the obstacle surface, the unit normals there (k, 2; towards the
    body) and the distances (k,) mm of the query points."""
    pts = np.column_stack([xy, np.full(len(xy), z_mm)])
    d, n = obstacle.evaluate(pts)
    foot = xy - d[:, None] * n[:, :2]
    _, n_foot = obstacle.evaluate(np.column_stack([foot, np.full(len(xy), z_mm)]))
    return foot, n_foot[:, :2], d


def _chains(vertices: np.ndarray, keep: np.ndarray) -> list[np.ndarray]:
    """Runs of consecutive kept vertices of a closed polyline (as index arrays, in order)."""
    n = len(vertices)
    if keep.all():
        return [np.r_[np.arange(n), 0]]
    start = int(np.flatnonzero(~keep)[0])
    order = np.roll(np.arange(n), -start)
    runs, current = [], []
    for i in order:
        if keep[i]:
            current.append(i)
        elif current:
            runs.append(np.array(current))
            current = []
    if current:
        runs.append(np.array(current))
    return [r for r in runs if r.size >= 2]


def _refine_chain(obstacle: Obstacle, xy: np.ndarray, z_mm: float, chord_tol_mm: float,
                  rounds: int = 10) -> np.ndarray:
    """Insert exact curve points at chord midpoints farther than chord_tol_mm from the curve."""
    for _ in range(rounds):
        mid = 0.5 * (xy[1:] + xy[:-1])
        foot, _, d = _foot(obstacle, mid, z_mm)
        far = np.abs(d) > chord_tol_mm
        if not far.any():
            break
        out = np.empty((len(xy) + int(far.sum()), 2))
        slot = np.arange(len(xy)) + np.r_[0, np.cumsum(far)]
        out[slot] = xy
        out[slot[:-1][far] + 1] = foot[far]
        xy = out
    return xy


@dataclass
class _RigidLayer:
    points: np.ndarray       # (p, 3)
    hexes: np.ndarray        # (e, 8) 0-based into points
    sides: np.ndarray        # (e,) face number of the face on the outline
    segments: int


def _rigid_layer(obstacle: Obstacle, near_xy: np.ndarray, z_range: tuple[float, float], reach_mm: float,
                 chord_tol_mm: float) -> _RigidLayer:
    """One layer of hexahedra behind the obstacle outline, near the points near_xy (k, 2)."""
    z_lo, z_hi = z_range
    z_mid = 0.5 * (z_lo + z_hi)
    tree = cKDTree(near_xy)
    points, hexes, sides, segments = [], [], [], 0
    offset = 0
    for outline in _outlines(obstacle, chord_tol_mm):
        keep = tree.query(outline.vertices, distance_upper_bound=reach_mm)[0] < np.inf
        for chain in _chains(outline.vertices, keep):
            xy = _refine_chain(obstacle, outline.vertices[chain], z_mid, chord_tol_mm)
            xy, normal, _ = _foot(obstacle, xy, z_mid)
            seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
            thickness = 0.5 * float(np.median(seg))
            back = xy - thickness * normal
            m = len(xy)
            layer = np.vstack([np.column_stack([xy, np.full(m, z_lo)]), np.column_stack([back, np.full(m, z_lo)]),
                               np.column_stack([xy, np.full(m, z_hi)]), np.column_stack([back, np.full(m, z_hi)])])
            i = np.arange(m - 1)
            a, b, c, d = i, i + 1, m + i + 1, m + i                   # front a-b, back d-c at z_lo
            edge_ab = xy[i + 1] - xy[i]
            edge_ad = back[i] - xy[i]
            positive = edge_ab[:, 0] * edge_ad[:, 1] - edge_ab[:, 1] * edge_ad[:, 0] > 0.0
            bottom = np.where(positive[:, None], np.column_stack([a, b, c, d]), np.column_stack([a, d, c, b]))
            hexes.append(offset + np.hstack([bottom, bottom + 2 * m]))
            sides.append(np.where(positive, 3, 6))
            points.append(layer)
            offset += 4 * m
            segments += m - 1
    if not points:
        raise InputError("obstacle", "an outline farther than reach_mm from the body",
                         "an obstacle within reach of the pair's nodes")
    return _RigidLayer(np.vstack(points), np.vstack(hexes), np.concatenate(sides), segments)


# -- constraints ------------------------------------------------------------------------------------
def _constraint_lines(model: FEModel, g_node: int) -> tuple[list[str], list[str], list[str], bool]:
    """*BOUNDARY lines of zero values, *BOUNDARY lines with values, *EQUATION lines, and
    whether the unit node `g_node` of inhomogeneous equations is used."""
    cs = model.constraints.build()
    T = sp.csr_matrix(cs.T)
    fixed_zero, fixed_value, equations = [], [], []
    used_unit = False
    free = cs.free_dofs
    for dof in cs.prescribed_dofs:
        value = cs.g[dof]
        line = f"{dof // 3 + 1}, {dof % 3 + 1}, {dof % 3 + 1}"
        (fixed_value.append(f"{line}, {value:.12e}") if value != 0.0 else fixed_zero.append(line))
    for dof in cs.dependent_dofs:
        start, end = T.indptr[dof], T.indptr[dof + 1]
        cols, coef = T.indices[start:end], T.data[start:end]
        value = cs.g[dof]
        if cols.size == 0:
            line = f"{dof // 3 + 1}, {dof % 3 + 1}, {dof % 3 + 1}"
            (fixed_value.append(f"{line}, {value:.12e}") if value != 0.0 else fixed_zero.append(line))
            continue
        terms = [(dof, 1.0)] + [(int(free[c]), -float(k)) for c, k in zip(cols, coef)]
        entries = [f"{d // 3 + 1}, {d % 3 + 1}, {k:.12e}" for d, k in terms]
        if value != 0.0:
            entries.append(f"{g_node}, 1, {-value:.12e}")
            used_unit = True
        equations.append(str(len(entries)))
        equations += [", ".join(entries[i:i + 4]) for i in range(0, len(entries), 4)]
    return fixed_zero, fixed_value, equations, used_unit


# -- the deck -------------------------------------------------------------------------------------
def slave_face_size_mm(mesh: TetMesh, tags: tuple[str, ...]) -> float:
    """Median corner edge length (mm) of the faces of `tags`."""
    faces = np.vstack([mesh.faces(t)[:, :3] for t in tags])
    p = mesh.points[faces]
    return float(np.median(np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2)))


def default_penalty_mpa_per_mm(model: FEModel, tags: tuple[str, ...], factor: float = PENALTY_FACTOR) -> float:
    """`factor` x E / h (MPa/mm), h the median edge of the faces of `tags`."""
    return factor * model.material.youngs_modulus_mpa / slave_face_size_mm(model.mesh, tags)


def _model_pairs(model: FEModel) -> list:
    seen: dict[str, object] = {}
    for stage in model.stages:
        for pair in stage.pairs:
            seen.setdefault(pair.name, pair)
    return list(seen.values())


def write_deck(model: FEModel, path: str | Path, *, title: str = "", groups: Mapping[str, np.ndarray] | None = None,
               print_elements: np.ndarray | None = None, print_nodes: np.ndarray | None = None,
               penalty_mpa_per_mm: float | None = None, penalty_factor: float = PENALTY_FACTOR,
               chord_tol_mm: float = 2e-5, reach_mm: float = 1.0, z_margin_mm: float | None = None,
               iterations: int = 200, spring_range_mm: float = 0.05, contact: str = "surface",
               linearized_at_mm: np.ndarray | None = None, gap_stiffness_factor: float = GAP_STIFFNESS_FACTOR,
               gap_reach_mm: float = 0.02) -> DeckLayout:
    """Write `model` as an Abaqus/CalculiX input deck (module docstring).

    Parameters
    ----------
    model : FEModel
        Mesh (10-node tetrahedra), material, constraints and stages.
    path : str or Path
        The .inp file to write.
    title : str
        *HEADING text.
    groups : mapping of str to ndarray, optional
        Per model pair name, an integer label per element (m,): the pair is written as one
        contact pair per label of the elements that own its slave faces (e.g. per tooth).
    print_elements : ndarray, optional
        Body elements (0-based) whose integration-point stresses are printed to the .dat.
    print_nodes : ndarray, optional
        Body nodes (0-based) whose displacements are printed to the .dat (7 digits; the
        .frd holds 6).
    penalty_mpa_per_mm : float, optional
        Penalty slope of the rigid contacts (MPa/mm); default `penalty_factor` x E / h.
    penalty_factor : float
        The default slope's multiple of E / h (dimensionless, > 0).
    chord_tol_mm : float
        Largest distance (mm) of a rigid outline chord from the exact obstacle surface.
    reach_mm : float
        Rigid outlines are kept where they are within this distance (mm) of the pair's nodes.
    z_margin_mm : float, optional
        Axial overhang (mm) of the rigid layers beyond the body (default half its z extent).
    iterations : int
        Maximum equilibrium iterations per increment (*CONTROLS).
    spring_range_mm : float
        Deflection range (mm) of the force tables of spring pairs.
    contact : {"surface", "nodes"}
        The contacts as ccx's face-to-face penalty contact, one step per stage; or as gap
        elements on the slave nodes (`verify.abaqus_gaps`; Winkler pairs stay face-to-face),
        one step: the last stage.
    linearized_at_mm : ndarray, optional
        Displacement (n_nodes, 3) mm at which the gap elements and the springs linearise
        the obstacles (default zero); a gap-element deck also starts ccx's iterations there
        (*INITIAL CONDITIONS, TYPE=DISPLACEMENT).
    gap_stiffness_factor : float
        Gap stiffness = factor x E x h (N/mm), h the median slave-face edge.
    gap_reach_mm : float
        Slave nodes farther than this (mm) from their obstacle at the linearisation state
        get no gap element.

    Returns
    -------
    DeckLayout
    """
    mesh = model.mesh
    if mesh.order != 2:
        raise InputError("mesh", "4-node tetrahedra", "10-node tetrahedra (C3D10) for the Abaqus export")
    if not (np.isfinite(penalty_factor) and penalty_factor > 0.0):
        raise InputError("penalty_factor", penalty_factor, "a finite number > 0")
    if contact not in CONTACT_KINDS:
        raise InputError("contact", contact, " or ".join(CONTACT_KINDS))
    gaps = contact == "nodes"
    u_lin = np.zeros((mesh.n_nodes, 3)) if linearized_at_mm is None else np.asarray(linearized_at_mm, float)
    if u_lin.shape != (mesh.n_nodes, 3):
        raise InputError("linearized_at_mm", f"shape {u_lin.shape}", f"({mesh.n_nodes}, 3), one row per mesh node")
    groups = dict(groups or {})
    print_elements = np.zeros(0, dtype=np.int64) if print_elements is None else np.asarray(print_elements, np.int64)
    print_nodes = np.zeros(0, dtype=np.int64) if print_nodes is None else np.asarray(print_nodes, np.int64)
    z = mesh.points[:, 2]
    margin = 0.5 * float(np.ptp(z)) if z_margin_mm is None else z_margin_mm
    z_range = (float(z.min()) - margin, float(z.max()) + margin)
    E = model.material.youngs_modulus_mpa

    out: list[str] = [f"*HEADING\n{title or 'verification model'} (units mm, N, MPa; written by verify.abaqus)"]
    out.append("*NODE, NSET=NALL")
    out += [f"{i + 1}, {x:.12e}, {y:.12e}, {w:.12e}" for i, (x, y, w) in enumerate(mesh.points)]
    out.append("*ELEMENT, TYPE=C3D10, ELSET=EALL")
    out += [f"{j + 1}, " + ", ".join(str(v + 1) for v in row) for j, row in enumerate(mesh.cells)]
    for tag, faces in mesh.face_tags.items():
        if faces.shape[0] == 0:
            continue
        elements, sides = face_owners(mesh, faces)
        out += _set("NSET", f"N_{_name(tag)}", np.unique(faces))
        out += _set("ELSET", f"E_{_name(tag)}", np.unique(elements))
        out += _surface(f"S_{_name(tag)}", elements, sides)
    if print_elements.size:
        out += _set("ELSET", "E_PRINT", print_elements)
    if print_nodes.size:
        out += _set("NSET", "N_PRINT", print_nodes)
    out += _material_lines(model, gaps)

    next_node = mesh.n_nodes + 1
    next_element = mesh.n_cells + 1
    unit_node = next_node
    next_node += 1
    fixed_zero, fixed_value, equations, used_unit = _constraint_lines(model, unit_node)
    extra_nodes: list[str] = []
    if used_unit:
        extra_nodes.append(f"{unit_node}, 0.0, 0.0, 0.0")
        fixed_value.append(f"{unit_node}, 1, 1, 1.0")

    pairs = _model_pairs(model)
    deck_pairs: dict[str, list[DeckPair]] = {}
    penalties: dict[str, float] = {}
    gap_stiffness: dict[str, float] = {}
    rigid_count = 0
    rigid_fixed: list[str] = []
    notes: list[str] = []
    body_lines: list[str] = []
    for pair in pairs:
        label = _name(pair.name)
        if isinstance(pair, SpringPair):
            lines, next_node, next_element = _spring_lines(pair, mesh, label, next_node, next_element,
                                                           spring_range_mm, u_lin)
            body_lines += lines
            deck_pairs[pair.name] = []
            continue
        if gaps and (isinstance(pair, SurfacePair) or pair.foundation_modulus_mpa_per_mm is None):
            k = gap_stiffness_factor * E * slave_face_size_mm(mesh, pair.tags)
            gap_stiffness[pair.name] = k
            where = dict(u_mm=u_lin, stiffness_n_per_mm=k, reach_mm=gap_reach_mm, next_node=next_node,
                         next_element=next_element)
            if isinstance(pair, SurfacePair):
                lines, count, next_node, next_element = surface_gap_lines(pair, mesh, label, **where)
                deck_pairs[pair.name] = []
                notes.append(f"{pair.name}: {count} node-to-face gap elements within {gap_reach_mm} mm")
            else:
                lines, groups_of_pair, next_node, next_element = gap_lines(pair, mesh, label, labels=groups.get(
                    pair.name), **where)
                rigid_fixed += [f"{g.ground_set}, 1, 3" for g in groups_of_pair]
                deck_pairs[pair.name] = [DeckPair(pair.name, g.group, g.ground_set, "") for g in groups_of_pair]
                notes.append(f"{pair.name}: {sum(g.gaps for g in groups_of_pair)} gap elements within "
                             f"{gap_reach_mm} mm")
            body_lines += lines
            continue
        slave_faces = np.vstack([mesh.faces(t) for t in pair.tags])
        elements, sides = face_owners(mesh, slave_faces)
        if isinstance(pair, SurfacePair):
            master_faces = np.vstack([mesh.faces(t) for t in pair.master_tags])
            m_el, m_sides = face_owners(mesh, master_faces)
            master = f"M_{label}"
            body_lines += _surface(master, m_el, m_sides)
            slope = penalty_mpa_per_mm or default_penalty_mpa_per_mm(model, pair.tags, penalty_factor)
            comment = f"penalty slope {slope:.6g} MPa/mm ({penalty_factor:g} x E / h unless given)"
        else:
            layer = _rigid_layer(pair.obstacle, mesh.points[np.unique(slave_faces), :2], z_range, reach_mm,
                                 chord_tol_mm)
            ids = np.arange(layer.points.shape[0]) + next_node
            extra_nodes += [f"{i}, {x:.12e}, {y:.12e}, {w:.12e}" for i, (x, y, w) in zip(ids, layer.points)]
            eids = np.arange(layer.hexes.shape[0]) + next_element
            body_lines.append(f"*ELEMENT, TYPE=C3D8, ELSET=R_{label}")
            body_lines += [f"{e}, " + ", ".join(str(ids[0] + v) for v in row) for e, row in zip(eids, layer.hexes)]
            body_lines += [f"*NSET, NSET=R_{label}", *_rows(ids)]
            ref, rot = ids[-1] + 1, ids[-1] + 2
            extra_nodes += [f"{ref}, 0.0, 0.0, 0.0", f"{rot}, 0.0, 0.0, 0.0"]
            body_lines += [f"*SOLID SECTION, ELSET=R_{label}, MATERIAL=BODY",
                           f"*RIGID BODY, NSET=R_{label}, REF NODE={ref}, ROT NODE={rot}"]
            rigid_fixed += [f"{ref}, 1, 3", f"{rot}, 1, 3"]
            master = f"M_{label}"
            body_lines.append(f"*SURFACE, NAME={master}, TYPE=ELEMENT")
            body_lines += [f"{e}, S{s}" for e, s in zip(eids, layer.sides)]
            rigid_count += ids.size
            next_node = rot + 1
            next_element = eids[-1] + 1
            notes.append(f"{pair.name}: {layer.segments} outline segments within {reach_mm} mm, chords within "
                         f"{chord_tol_mm * 1e3:.3g} um of the exact surface")
            k = pair.foundation_modulus_mpa_per_mm
            if k is not None:
                slope = float(k)
                comment = f"Winkler layer modulus {slope:.6g} MPa/mm (the compliant interface itself)"
            else:
                slope = penalty_mpa_per_mm or default_penalty_mpa_per_mm(model, pair.tags, penalty_factor)
                h = slave_face_size_mm(mesh, pair.tags)
                comment = (f"rigid contact, penalty slope {slope:.6g} MPa/mm = {slope * h / E:.3g} E / h "
                           f"(h = {h:.4g} mm): a pressure E delta / h leaves a penetration "
                           f"{100.0 * E / (h * slope):.2g} % of delta")
        penalties[pair.name] = slope
        interaction = f"I_{label}"
        body_lines += [f"** {pair.name}: frictionless face-to-face penalty contact (ccx SURFACE TO SURFACE); {comment}",
                       f"*SURFACE INTERACTION, NAME={interaction}",
                       "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR", f"{slope:.10g}"]
        labels = groups.get(pair.name)
        split = [None] if labels is None else list(np.unique(np.asarray(labels)[elements]))
        deck_pairs[pair.name] = []
        for group in split:
            pick = np.ones(elements.size, dtype=bool) if group is None else np.asarray(labels)[elements] == group
            suffix = "" if group is None else ("_M" if group < 0 else "_") + str(abs(int(group)))
            slave = f"S_{label}{suffix}"
            body_lines += _surface(slave, elements[pick], sides[pick])
            deck_pairs[pair.name].append(DeckPair(pair.name, None if group is None else int(group), slave, master))

    if extra_nodes:
        out += ["*NODE", *extra_nodes]
    out += body_lines
    if equations:
        out += ["*EQUATION", *equations]
    out += ["*BOUNDARY", *fixed_zero, *rigid_fixed]
    if gaps and linearized_at_mm is not None:       # Newton starts from the linearisation state
        out += ["*INITIAL CONDITIONS, TYPE=DISPLACEMENT"]
        out += [f"{i + 1}, {k + 1}, {w:.12e}" for i, row in enumerate(u_lin) for k, w in enumerate(row) if w != 0.0]

    every_pair = [p for ps in deck_pairs.values() for p in ps]
    for p in every_pair:
        if p.master:                                      # a gap-element pair has no master surface
            out += [f"*CONTACT PAIR, INTERACTION=I_{_name(p.pair)}, TYPE=SURFACE TO SURFACE", f"{p.slave}, {p.master}"]
    pairs_of_step: dict[str, list[DeckPair]] = {}
    active = {p.slave for p in every_pair}
    for index, stage in enumerate(model.stages[-1:] if gaps else model.stages):
        wanted = [p for pair in stage.pairs for p in deck_pairs[pair.name] if not isinstance(pair, SpringPair)]
        pairs_of_step[stage.name] = wanted
        out += [f"** stage {stage.name!r}" + (f", starting from {stage.start_from!r}" if stage.start_from else ""),
                "*STEP, INC=1000", "*STATIC", "1.0, 1.0, 1e-6, 1.0"]
        remove = [p for p in every_pair if p.slave in active and p not in wanted]
        add = [p for p in wanted if p.slave not in active]
        for change, chosen in (("REMOVE", remove), ("ADD", add)):          # ccx: one pair per card
            for p in (p for p in chosen if p.master):
                out += [f"*MODEL CHANGE, TYPE=CONTACT PAIR, {change}", f"{p.slave}, {p.master}"]
        active = {p.slave for p in wanted}
        out += ["*CONTROLS, PARAMETERS=TIME INCREMENTATION", f"{iterations}, {iterations + 50}"]
        if index == 0 and fixed_value:
            out += ["*BOUNDARY", *fixed_value]
        out += ["*NODE FILE", "U", "*EL FILE", "S"]
        if print_elements.size:
            out += ["*EL PRINT, ELSET=E_PRINT", "S"]
        if print_nodes.size:
            out += ["*NODE PRINT, NSET=N_PRINT", "U"]
        for p in wanted:
            out += [f"*CONTACT PRINT, SLAVE={p.slave}, MASTER={p.master}", "CF"] if p.master else \
                [f"*NODE PRINT, NSET={p.slave}", "RF"]
        out += ["*END STEP"]
    Path(path).write_text("\n".join(out) + "\n", encoding="ascii")
    return DeckLayout(n_nodes=mesh.n_nodes, n_cells=mesh.n_cells, steps=list(pairs_of_step),
                      pairs=every_pair, pairs_of_step=pairs_of_step, penalty_mpa_per_mm=penalties,
                      rigid_nodes=rigid_count, print_elements=print_elements, print_nodes=print_nodes, lines=len(out),
                      notes=notes, contact=contact, gap_stiffness_n_per_mm=gap_stiffness)


def _material_lines(model: FEModel, gaps: bool) -> list[str]:
    """One *MATERIAL and *SOLID SECTION per body: the model's material on every element, or
    with the bearing each body's own (the flexspline's first, named BODY, which the rigid
    layers use too; the race's the bearing steel). A gap-element deck's materials carry the
    *PLASTIC card of a yield stress never reached (module docstring)."""
    if model.balls is None:
        bodies = [("EALL", model.material)]
    else:
        part = np.asarray(model.mesh.cell_data["part"])
        bodies = [(f"B_{_name(b.name)}", b.material) for b in model.balls.bodies.bodies]
    lines = []
    for k, (elset, material) in enumerate(bodies):
        name = "BODY" if k == 0 else f"M_{elset}"
        if elset != "EALL":
            lines += _set("ELSET", elset, np.flatnonzero(part == k))
        lines += [f"*MATERIAL, NAME={name}", "*ELASTIC", f"{material.youngs_modulus_mpa:.10g}, {material.poisson_ratio:.10g}"]
        if gaps:
            lines += ["** ccx iterates a *STATIC step without NLGEOM only for a nonlinear model: a yield stress",
                      "** never reached makes the material formally so, for the gap elements; it stays linear elastic",
                      "*PLASTIC", f"{NEVER_YIELDS_MPA:.3e}, 0.0"]
        lines += [f"*SOLID SECTION, ELSET={elset}, MATERIAL={name}"]
    return lines


def _spring_lines(pair: SpringPair, mesh: TetMesh, label: str, next_node: int, next_element: int,
                  range_mm: float, u_mm: np.ndarray) -> tuple[list[str], int, int]:
    """SPRINGA elements from the pair's nodes to fixed nodes SPRING_ARM_MM behind their obstacle
    foot points (so the spring acts along the obstacle normal; ccx takes a spring's elongation
    from its deformed length, which a node sliding by t across a short arm L lengthens by
    t^2 / (2 L), 11 um for the bearing race's 0.15 mm at 1 mm), one element set and
    force-elongation table per node: zero force while the node's gap d + clearance is open
    (elongation above -(d + clearance)), then the law's force F(delta) in compression over
    deflections 0..range_mm. The obstacle is linearised at the displacement u* (`u_mm`,
    zero for the undeformed body) as a gap element's (`verify.abaqus_gaps`): the spring acts
    along the normal n* at x + u* and d = d(x + u*) - n* . u*, so that its deflection is
    the node's exact one at u* and errs by s^2 / (2 R) a distance s from there."""
    x = mesh.points[pair.nodes]
    d, n = pair.obstacle.evaluate(x + u_mm[pair.nodes])
    d = d - np.einsum("ij,ij->i", n, u_mm[pair.nodes])
    ground = x - (d + SPRING_ARM_MM)[:, None] * n
    ids = np.arange(pair.nodes.size) + next_node
    eids = np.arange(pair.nodes.size) + next_element
    delta = np.r_[0.0, range_mm * np.geomspace(SPRING_TABLE_FIRST, 1.0, SPRING_TABLE_POINTS - 1)]
    force = np.array([np.broadcast_to(pair.law.force_n(np.full(pair.nodes.size, s)), (pair.nodes.size,))
                      for s in delta])                                       # (points, nodes) N
    open_mm = d + pair.clearance_mm
    lines = ["*NODE", *(f"{i}, {a:.12e}, {b:.12e}, {c:.12e}" for i, (a, b, c) in zip(ids, ground)),
             "*BOUNDARY", *(f"{g}, 1, 3" for g in ids)]
    for k, (e, node, g) in enumerate(zip(eids, pair.nodes, ids)):
        elset = f"P_{label}_{k + 1}"
        lines += [f"*ELEMENT, TYPE=SPRINGA, ELSET={elset}", f"{e}, {node + 1}, {g}", f"*SPRING, ELSET={elset}, NONLINEAR"]
        table = [(-force[j, k], -open_mm[k] - delta[j]) for j in range(delta.size)][::-1]
        lines += [f"{f:.10e}, {el:.10e}" for f, el in table] + [f"0.0, {max(1.0, -open_mm[k] + 1.0):.10e}"]
    return lines, int(ids[-1]) + 1, int(eids[-1]) + 1
