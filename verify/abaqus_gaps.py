"""Node-to-rigid contact as CalculiX gap elements, linearised at a given displacement.

The alternative to the deck's face-to-face penalty contact (`verify.abaqus`), with the same
discretisation as our solver's nodal rows: every node of a pair's slave faces within
`reach_mm` of the rigid obstacle gets one GAPUNI element to a fixed ground node, whose gap
is the node's signed distance to the obstacle linearised at the displacement u* of the
linearisation state:

    g(u) = d* + n* . (u - u*) >= 0,    d* = d(x + u*),  n* = grad d(x + u*),

d the obstacle's exact signed distance (mm, positive outside) and n* its unit normal there
(towards the body). ccx's gap condition between its nodes 1 and 2 is c + n . (u2 - u1) >= 0,
so node 1 is the ground (u = 0), node 2 the body node, the direction is n* and the clearance
c = d* - n* . u*. ccx holds it with a stiff nonlinear spring (stiffness k N/mm, tension
f_inf N once open), so a node carrying the force F sinks by F / k.

The obstacle is replaced by its tangent planes at x + u*, which holds to second order in
the distance s from there: the gap errs by about s^2 / (2 R) at a radius of curvature R.
A run linearised at a good estimate (our solution, or ccx's previous run) and repeated from
its own result converges to ccx's solution of the exact obstacle (`swg crosscheck`).

A pair's obstacle points (`fe.contact.ContactPair.obstacle_points_mm`, points of a rounding
sharper than the faces) are held outside the deformed faces as our solver holds them: each
point within reach gets an auxiliary node at its foot on the faces, tied to the face's nodes
by the face's shape functions (*EQUATION), and a gap element on that node (`point_gaps`);
the nodes whose obstacle foot lies on the part the points stand for get none, as our solver
hands their rows over to the points.

One ground node per group of the pair's elements (e.g. per tooth): ccx's reaction force at
it (*NODE PRINT RF) is the contact force of the group on the body (N).

A two-body pair (`fe.contact.SurfacePair`, e.g. the bearing's outer race against the bore)
gets node-to-face gaps the same way: each slave node's foot on the deformed master faces
is an auxiliary node tied to them, and a gap element between the two keeps the node outside
(`surface_gap_lines`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fe.contact import ContactPair, SurfacePair
from fe.contact.master import MasterSurface
from fe.mesh import TetMesh

GAP_STIFFNESS_FACTOR = 1000.0
"""Default gap stiffness k = GAP_STIFFNESS_FACTOR x E x h (N/mm), h the median slave-face
edge: a node carrying F sinks by F / k (0.002 um for 20 N on the small case's 0.045 mm faces)."""
GAP_TENSION_N = 1e-6
"""ccx's tensile force f_inf (N) of an open gap element (its default 1e-3 N, summed over
thousands of open nodes, would pull by about a newton)."""


@dataclass(frozen=True)
class GapGroup:
    """The gap elements of one group: its label (None when the pair is not split), the
    deck name of the node set holding its ground node, and how many gap elements it has."""

    group: int | None
    ground_set: str
    gaps: int


@dataclass(frozen=True)
class _Gaps:
    """Gap elements to write: the deck node each holds (k,), clearance (k,) mm, direction
    (k, 3) and group label (k,); the lines that define the auxiliary nodes."""

    deck_nodes: np.ndarray
    clearance_mm: np.ndarray
    direction: np.ndarray
    group: np.ndarray
    lines: list[str]


def _slave_faces(pair: ContactPair | SurfacePair, mesh: TetMesh) -> np.ndarray:
    return np.vstack([mesh.faces(t) for t in _tag_tuple(pair.tags)])


def _face_groups(mesh: TetMesh, faces: np.ndarray, labels: np.ndarray | None) -> np.ndarray:
    """The group label of the element owning each face (0 when the pair is not split)."""
    if labels is None:
        return np.zeros(faces.shape[0], dtype=np.int64)
    from .abaqus import face_owners

    return np.asarray(labels, dtype=np.int64)[face_owners(mesh, faces)[0]]


def node_gaps(pair: ContactPair, mesh: TetMesh, u_mm: np.ndarray, labels: np.ndarray | None,
              reach_mm: float) -> _Gaps:
    """One gap per node of the pair's slave faces within `reach_mm` of the obstacle at x + u*:
    clearance d* - n* . u*, direction n* (module docstring); none on a node whose obstacle foot
    x + u* - d* n* lies where the pair's obstacle points stand for the obstacle
    (`ContactPair.obstacle_point_cover`): our solver hands such rows over to the points."""
    faces = _slave_faces(pair, mesh)
    of_node = np.full(mesh.n_nodes, -1, dtype=np.int64)
    of_node[faces.ravel()] = np.repeat(_face_groups(mesh, faces, labels), faces.shape[1])
    nodes = np.unique(faces)
    x = mesh.points[nodes] + u_mm[nodes]
    d, n = pair.obstacle.evaluate(x)
    near = d < reach_mm
    if pair.obstacle_point_cover is not None:          # rows handed over to the obstacle points
        near &= ~np.asarray(pair.obstacle_point_cover(x - d[:, None] * n), dtype=bool)
    nodes, d, n = nodes[near], d[near], n[near]
    return _Gaps(nodes + 1, d - np.einsum("ij,ij->i", n, u_mm[nodes]), n, of_node[nodes], [])


@dataclass(frozen=True)
class _Feet:
    """Auxiliary deck nodes (k,) at feet on deformed faces, tied to the faces' nodes: the
    projection's distance (k,) mm and outward normal (k, 3) there, the foot's displacement
    u_c* (k, 3) mm, the face index (k,) and the *NODE / *EQUATION lines."""

    aux: np.ndarray
    distance_mm: np.ndarray
    normal: np.ndarray
    u_c_mm: np.ndarray
    face: np.ndarray
    lines: list[str]


def _feet(mesh: TetMesh, tags: tuple[str, ...], points_mm: np.ndarray, u_mm: np.ndarray, reach_mm: float,
          next_node: int) -> tuple[_Feet, np.ndarray]:
    """Project the points (k, 3) mm onto the faces of `tags` deformed by u*; the points within
    `reach_mm` get an auxiliary node c at their foot x_m, tied to the face's nodes b by
    *EQUATION u_c = sum_b N_b(xi) u_b. Returns the feet and which points got one."""
    foot = MasterSurface(mesh, tags).project(points_mm, u_mm)
    near = np.abs(foot.distance) < reach_mm
    shape, nodes = foot.shape[near], foot.face_nodes[near]
    aux = next_node + np.arange(shape.shape[0])
    x_c = np.einsum("ka,kai->ki", shape, mesh.points[nodes])
    lines = ["*NODE", *(f"{c}, {a:.12e}, {b:.12e}, {w:.12e}" for c, (a, b, w) in zip(aux, x_c)), "*EQUATION"]
    for c, row, weights in zip(aux, nodes, shape):
        keep = np.abs(weights) > 1e-14
        for dof in (1, 2, 3):
            entries = [f"{c}, {dof}, 1.0"] + [f"{b + 1}, {dof}, {-w:.12e}" for b, w in zip(row[keep], weights[keep])]
            lines += [str(len(entries)), *(", ".join(entries[i:i + 4]) for i in range(0, len(entries), 4))]
    feet = _Feet(aux, foot.distance[near], foot.normal[near], np.einsum("ka,kai->ki", shape, u_mm[nodes]),
                 foot.face[near], lines if aux.size else [])
    return feet, near


def _tag_tuple(tags: tuple[str, ...] | str) -> tuple[str, ...]:
    return (tags,) if isinstance(tags, str) else tuple(tags)


def point_gaps(pair: ContactPair, mesh: TetMesh, u_mm: np.ndarray, labels: np.ndarray | None, reach_mm: float,
               next_node: int) -> _Gaps:
    """One gap per obstacle point p of the pair (`ContactPair.obstacle_points_mm`) within
    `reach_mm` of the deformed slave faces, on the auxiliary node c at its foot (`_feet`),
    against the ground. The point is held outside the faces: (p - x_m(u)) . n_m >= 0 with n_m
    the faces' outward (smoothed) normal at the foot, linearised at u*: clearance
    g* + n_m . u_c*, direction -n_m (so that c moving out of the body towards p closes the gap)."""
    points = pair.obstacle_points_mm
    if points is None or points.shape[0] == 0:
        return _Gaps(np.zeros(0, np.int64), np.zeros(0), np.zeros((0, 3)), np.zeros(0, np.int64), [])
    feet, _ = _feet(mesh, _tag_tuple(pair.tags), points, u_mm, reach_mm, next_node)
    return _Gaps(feet.aux, feet.distance_mm + np.einsum("ij,ij->i", feet.normal, feet.u_c_mm), -feet.normal,
                 _face_groups(mesh, _slave_faces(pair, mesh)[feet.face], labels), feet.lines)


def surface_gap_lines(pair: SurfacePair, mesh: TetMesh, label: str, *, u_mm: np.ndarray, stiffness_n_per_mm: float,
                      reach_mm: float, next_node: int, next_element: int) -> tuple[list[str], int, int, int]:
    """Deck lines of a two-body pair as node-to-face gap elements: each slave node s within
    `reach_mm` of the master faces at x + u* gets an auxiliary node c at its foot on them
    (`_feet`) and a gap (c, s) that keeps it outside, (x_s + u_s - x_m(u)) . n_m >= 0,
    linearised at u*: clearance g* - n_m . (u_s* - u_c*), direction n_m. Returns the lines,
    the number of gaps, and the next free node and element numbers."""
    nodes = np.unique(_slave_faces(pair, mesh))
    feet, near = _feet(mesh, _tag_tuple(pair.master_tags), mesh.points[nodes] + u_mm[nodes], u_mm, reach_mm,
                       next_node)
    slave = nodes[near]
    clearance = feet.distance_mm - np.einsum("ij,ij->i", feet.normal, u_mm[slave] - feet.u_c_mm)
    lines = [f"** {pair.name}: node-to-face contact of two bodies, GAPUNI elements from {slave.size} slave nodes "
             f"within {reach_mm:g} mm to their feet on the master faces at the linearisation state; stiffness "
             f"{stiffness_n_per_mm:.6g} N/mm", *feet.lines]
    lines += ["*ELEMENT, TYPE=GAPUNI"]
    lines += [f"{next_element + k}, {c}, {s + 1}" for k, (c, s) in enumerate(zip(feet.aux, slave))]
    lines += _gap_cards(f"Q_{label}", next_element, clearance, feet.normal, stiffness_n_per_mm)
    return lines, int(slave.size), next_node + feet.aux.size, next_element + slave.size


def _gap_cards(elset_stem: str, first_element: int, clearance_mm: np.ndarray, direction: np.ndarray,
               stiffness_n_per_mm: float) -> list[str]:
    """One one-element ELSET and *GAP card per gap element (ccx reads at most 20 characters a
    number: 13 significant digits)."""
    lines = []
    for k, (c, n) in enumerate(zip(clearance_mm, direction)):
        elset = f"{elset_stem}_{first_element + k}"
        lines += [f"*ELSET, ELSET={elset}", str(first_element + k), f"*GAP, ELSET={elset}",
                  f"{c:.12e}, {n[0]:.12e}, {n[1]:.12e}, {n[2]:.12e}, , {stiffness_n_per_mm:.10e}, "
                  f"{GAP_TENSION_N:.3e}"]
    return lines


def gap_lines(pair: ContactPair, mesh: TetMesh, label: str, *, u_mm: np.ndarray, labels: np.ndarray | None,
              stiffness_n_per_mm: float, reach_mm: float, next_node: int, next_element: int
              ) -> tuple[list[str], list[GapGroup], int, int]:
    """Deck lines of the pair's gap elements (`node_gaps`, `point_gaps`) and ground nodes.

    Parameters
    ----------
    pair : ContactPair
        A hard (no Winkler layer) pair on a rigid obstacle.
    mesh : TetMesh
        The model mesh (node i is deck node i + 1).
    label : str
        Deck name stem of the pair.
    u_mm : ndarray
        Displacement (n_nodes, 3) mm of the linearisation state.
    labels : ndarray or None
        A group label per element (one ground node per label), or None for one group.
    stiffness_n_per_mm, reach_mm : float
        Gap stiffness k (N/mm); nodes and points farther than reach_mm from the other side
        get no gap.
    next_node, next_element : int
        First free deck node and element numbers.

    Returns
    -------
    lines, groups, next_node, next_element
    """
    at_nodes = node_gaps(pair, mesh, u_mm, labels, reach_mm)
    at_points = point_gaps(pair, mesh, u_mm, labels, reach_mm, next_node)
    next_node += at_points.deck_nodes.size
    held = np.r_[at_nodes.deck_nodes, at_points.deck_nodes]
    clearance = np.r_[at_nodes.clearance_mm, at_points.clearance_mm]
    direction = np.vstack([at_nodes.direction, at_points.direction])
    group_of = np.r_[at_nodes.group, at_points.group]
    lines = [f"** {pair.name}: node-to-rigid contact, GAPUNI elements on {at_nodes.deck_nodes.size} slave nodes and "
             f"{at_points.deck_nodes.size} obstacle points within {reach_mm:g} mm, the obstacle's tangent planes at "
             f"the linearisation state; stiffness {stiffness_n_per_mm:.6g} N/mm, open tension {GAP_TENSION_N:g} N",
             *at_points.lines]
    groups: list[GapGroup] = []
    for group in np.unique(group_of):
        pick = np.flatnonzero(group_of == group)
        suffix = "" if labels is None else ("_M" if group < 0 else "_") + str(abs(int(group)))
        ground_set = f"G_{label}{suffix}"
        lines += ["*NODE", f"{next_node}, 0.0, 0.0, 0.0", f"*NSET, NSET={ground_set}", str(next_node)]
        elements = next_element + np.arange(pick.size)
        lines += ["*ELEMENT, TYPE=GAPUNI"]
        lines += [f"{e}, {next_node}, {held[k]}" for e, k in zip(elements, pick)]
        lines += _gap_cards(f"Q_{label}", next_element, clearance[pick], direction[pick], stiffness_n_per_mm)
        next_element += pick.size
        groups.append(GapGroup(None if labels is None else int(group), ground_set, int(pick.size)))
        next_node += 1
    return lines, groups, next_node, next_element
