"""The FE model of a design: flexspline rim, wave-generator loading, rigid circular spline.

Frame: the flexspline's. At wave-generator angle psi the cam's major axis points at psi and
the circular spline is turned by psi (Z_c - Z_f) / Z_c (gear.kinematics), so tooth k at
2 pi k / Z_f meets the rigid model's tooth at phi = 2 pi k / Z_f - psi.

Width: a thin slice has zero normal displacement on both end faces (plane strain, the state
in the middle of a wide face); the full face width keeps only the end face z0 (the diaphragm
side) axially held and leaves the open end z1 free. Extents and their boundary conditions:
- quarter ring (0..pi/2), psi = 0 only: symmetry planes on both cuts; exact at psi = 0,
  where zero output torque holds by symmetry;
- half ring (0..pi), any psi: cyclic symmetry u(theta + pi) = R(pi) u(theta) (exact for two
  waves and even tooth numbers) and the rigid rotation removed by zero mean rotation of a
  ring of bore nodes (`fe.Constraints.zero_mean_rotation`): the flexspline is held in the
  kinematic position of the rigid model, and the torque it needs is reported.
Loading, as the case's [verify] wave_generator says:
- "bearing" (default): the wave generator as it is built (gear.bearing). The cam with its
  rigid inner race is the raceway contour: the deformed bore of the rigid kinematics offset
  inward by the outer race thickness along its normal (the surface on which the inside of the
  outer race sits when the balls carry no load). The balls are nonlinear point springs
  between that contour and the raceway nodes of the outer race, compression only, with the
  free play P_d / 2 of the radial clearance: Q = K delta^1.5 (Hamrock-Brewe, inner and outer
  contact in series). The outer race is an elastic body (mesh.race, P2, its own material) in
  frictionless contact with the flexspline bore (`fe.contact.SurfacePair`, bore = slave).
  Balls at the wave-generator angle psi: ball j at psi_c + 2 pi j / N with the cage angle
  psi_c = psi (1 - D / d_m) / 2 (ball 0 on the major axis at psi = 0; `BearingSpec.cage_angle_rad`).
  Slice: the model is a slice of width w of the face; a ball acts over the bearing width B,
  so the slice carries w / B of each ball's load: its spring is K w / B, spread over the
  raceway nodes of the elements on either side of the ball's node line with the consistent
  weights of a uniform pressure (node i: K (w / B) int N_i dA / A, A the window area
  2 step r_o w), and reported ball loads are slice forces x B / w (x 2 for a ball on a cut,
  whose other half is its image). Race boundary conditions: the slice's end faces as the
  flexspline's; on the quarter ring symmetry planes on its cuts (its rigid motions are then
  removed); on the half ring (sector psi_c .. psi_c + pi, so that every ball is on a node
  line) the cyclic constraint and a zero mean rotation of 48 of its outer nodes: frictionless
  balls and bore contact cannot hold its rotation, which in the real bearing friction with
  the bore does (the holding torque is tiny); the race mesh turns with the cage, so the model
  is rebuilt and factored at each angle.
A graded ring (mesh.assemble.graded_zones: fine teeth around the major axes, coarse ones
elsewhere) ties the fine side's nodes of each zone interface to the coarse side's faces
by the mortar projection (`fe.Constraints.mortar_tie`; it passes the patch test).
- "rigid_cam": the deformed bore contour of the rigid kinematics (gear.contours.deformed_bore)
  is a rigid cam in frictionless contact with the bore;
- "winkler": that cam carrying a Winkler layer of [verify] bearing_modulus_mpa_per_mm;
- "prescribed": the bore nodes get the displacement of the rigid kinematics.
With the bearing the mesh is the merge of the flexspline and the race (`fe.Bodies`, tags
"flexspline/<tag>" and "race/<tag>", flexspline nodes first, so that its node numbers are
those of its own mesh).
The circular spline is a rigid prismatic obstacle of its exact internal outline (polyline
with exact refinement of the foot points); every tooth surface of the model may touch it. Its
tip roundings, smaller than the tooth faces, also carry rows of their own ([verify]
rounding_rows, `verify.tip_indentation.rounding_rows`): points held outside the deformed
flexspline faces, so that no rounding presses into a face between its nodes; the flexspline
nodes whose foot lies on a rounding leave it to them (`verify.tip_indentation.RoundingCover`).
Stages: the model is solved in named stages, each a contact solve with its own pairs and
options that starts from the result of another stage (`Stage`, `FEModel.solve_stage`):
"wave_generator" (the wave generator alone: the reference without the circular spline, and
the start of the next stage, because the unloaded rim overlaps the circular-spline teeth)
and "circular_spline" (wave generator and circular spline together, the rim squeezed
between them; its pairs begin with the wave generator's, so it also starts from that stage's
compliance columns when both are given the same `fe.contact.ColumnStore`). Either can be run
on its own.
Units: mm, N, MPa.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import fe
from common.rotation import rotate_xy
from fe.contact import ColumnStore, ContactOptions, ContactPair, ContactResult, CurvaturePolicy, Obstacle, Pair, \
    PowerLaw, PrismaticCurve, SpringPair, SurfacePair, Transformed, solve_contact, \
    transferred_start
from fe.surface import surface_mass_matrix
from gear.bearing import BearingSpec
from gear.contours import bore_displacement, circular_spline_foot, circular_spline_pattern, deformed_bore
from gear.errors import InputError
from gear.gap import MeshingPair
from gear.kinematics import circular_spline_rotation_rad
from mesh import BORE_FACE_TAG, CUT_FACE_TAGS, END_FACE_TAGS, TIE_FACE_TAGS, TOOTH_FACE_TAGS, ExtentKind, build_race_mesh, \
    race_angular_step_rad
from mesh.topology import locate_faces

from .settings import VerifySettings, WaveGeneratorModel
from .tip_indentation import rounding_rows

ROTATION_NODES = 48
"""Bore nodes (spread in angle) that carry the zero-mean-rotation constraint of a half ring."""
WAVE_GENERATOR_STAGE = "wave_generator"
CIRCULAR_SPLINE_STAGE = "circular_spline"
BALLS_PAIR = "balls"
"""The pair of the ball springs (bearing model); WAVE_GENERATOR_STAGE names the bore contact."""
FLEXSPLINE_BODY = "flexspline"
RACE_BODY = "race"
RACE_TAGS = {"inner": "race/inner", "outer": "race/outer", "ends": ("race/zmin", "race/zmax"),
             "cuts": ("race/theta0", "race/theta1")}
"""The race's tags in the merged mesh (mesh.race)."""
EXTENT_SPAN_RAD = {ExtentKind.QUARTER: 0.5 * np.pi, ExtentKind.HALF: np.pi}


@dataclass(frozen=True, kw_only=True)
class BearingState:
    """The bearing at one solved state (full bearing width, full balls).

    angles_deg (n,): the model's balls (the race sector, balls on its cuts included);
    loads_n (n,) N; deflections_mm (n,): the balls' Hertz approach (Q / K)^(2/3);
    smeared_modulus_mpa_per_mm (n,): the Winkler modulus that carries the same load at the
    same compression, secant Q / (delta s B) with the ball spacing s = 2 pi r_o / N at the
    raceway; race_mesh, race_u (race nodes, mm) for output.
    """

    angles_deg: np.ndarray
    loads_n: np.ndarray
    deflections_mm: np.ndarray
    smeared_modulus_mpa_per_mm: np.ndarray
    race_mesh: fe.TetMesh
    race_u: np.ndarray


@dataclass(frozen=True, kw_only=True)
class BallSprings:
    """The ball springs of the bearing model (module docstring): the spring nodes (merged
    mesh) and their coefficients K (w / B) int N_i dA / A (N/mm^1.5), the ball of each node
    (index into `angles_rad`), the completion A / A_in of each ball (2 on a cut) and the
    width factor B / w."""

    spec: BearingSpec
    bore_radius_mm: float
    angles_rad: np.ndarray
    nodes: np.ndarray
    coefficients: np.ndarray
    ball_of_node: np.ndarray
    completion: np.ndarray
    width_factor: float
    bodies: fe.Bodies

    def state(self, result: ContactResult) -> BearingState:
        """Ball loads and deflections, smeared modulus and the race displacement of a solve."""
        lam = result.surfaces[BALLS_PAIR].multipliers
        loads = np.bincount(self.ball_of_node, lam, minlength=self.angles_rad.size) * self.completion \
            * self.width_factor
        deflection = self.spec.ball_deflection_mm(loads, self.bore_radius_mm)
        spacing = 2.0 * np.pi * self.spec.raceway_radius_mm(self.bore_radius_mm) / self.spec.ball_count
        with np.errstate(invalid="ignore", divide="ignore"):
            modulus = np.where(deflection > 0.0, loads / (deflection * spacing * self.spec.width_mm), np.nan)
        race = self.bodies.nodes(RACE_BODY)
        return BearingState(angles_deg=np.degrees(self.angles_rad), loads_n=loads, deflections_mm=deflection,
                            smeared_modulus_mpa_per_mm=modulus, race_mesh=self.bodies.bodies[1].mesh,
                            race_u=result.u.reshape(-1, 3)[race])


@dataclass(frozen=True, kw_only=True)
class Stage:
    """One contact solve of the model: its pairs, options and the stage it starts from
    (None: from the unconstrained solution, or from a result passed to `solve_stage`)."""

    name: str
    pairs: tuple[Pair, ...]
    options: ContactOptions
    start_from: str | None = None


@dataclass(kw_only=True)
class FEModel:
    """Mesh, material, constraints and the stages of one verification run at one angle."""

    mesh: fe.TetMesh
    material: fe.Material
    constraints: fe.Constraints
    extent: ExtentKind
    wg_angle_rad: float
    stages: tuple[Stage, ...]
    n_flexspline_nodes: int
    balls: BallSprings | None = None

    @property
    def per_angle(self) -> bool:
        """Whether the stiffness or constraints change with the angle (prescribed bore, the
        race turning with the cage on a half ring): then each angle is factored anew."""
        return self.balls is not None and self.extent is ExtentKind.HALF or any(
            s.name == WAVE_GENERATOR_STAGE and not s.pairs for s in self.stages)

    def stiffness(self):
        """The stiffness (N/mm) of the model's mesh: the block diagonal of its bodies."""
        if self.balls is not None:
            return self.balls.bodies.stiffness
        return fe.assemble_stiffness(self.mesh, self.material)

    def stage(self, name: str) -> Stage:
        """The stage called `name`."""
        found = next((s for s in self.stages if s.name == name), None)
        if found is None:
            raise InputError("stage", name, f"one of {[s.name for s in self.stages]}")
        return found

    def solve_stage(self, system: fe.LinearSystem, name: str, initial: ContactResult | None = None,
                    columns: ColumnStore | None = None) -> ContactResult | None:
        """Solve stage `name` with the factored system, starting from `initial` (typically
        the result of the stage it starts from) and from the compliance columns of the previous
        stage in `columns` (its pairs come first); None for a stage without contact pairs (the
        bore prescribed, no wave-generator contact)."""
        stage = self.stage(name)
        if not stage.pairs:
            return None
        return solve_contact(self.mesh, system, np.zeros(self.mesh.n_dofs), list(stage.pairs), stage.options,
                             initial=initial, columns=columns)

    def carried_start(self, name: str, previous: ContactResult, previous_mesh: fe.TetMesh,
                      width_ratio: float) -> ContactResult | None:
        """A start for stage `name` on this model's mesh from the converged result `previous`
        of the same stage on `previous_mesh`, another mesh of the model whose slice is
        1 / `width_ratio` times as wide (`fe.contact.transferred_start`: its axial coordinates
        and forces scaled by the ratio); None for a stage without contact pairs."""
        stage = self.stage(name)
        if not stage.pairs:
            return None
        return transferred_start(previous, previous_mesh, self.mesh, list(stage.pairs), stage.options.rows,
                                 force_scale=width_ratio, point_scale=(1.0, 1.0, width_ratio))


def check_extent(extent: ExtentKind, wave_number: int, teeth_flexspline: int, teeth_circular: int,
                 wg_angle_rad: float) -> None:
    """InputError unless the extent is a quarter ring at angle 0 or a cyclic half ring."""
    if extent not in (ExtentKind.QUARTER, ExtentKind.HALF):
        raise InputError("mesh.extent", str(extent), "quarter or half for the verification")
    if extent is ExtentKind.HALF and (wave_number != 2 or teeth_flexspline % 2 or teeth_circular % 2):
        raise InputError("gear.wave_number", wave_number,
                         "2, with even tooth numbers, for the cyclic half-ring model")
    if extent is ExtentKind.QUARTER and wg_angle_rad != 0.0:
        raise InputError("wave_generator_angle_rad", wg_angle_rad, "0 for the quarter ring (use a half ring)")


def _rotated(obstacle: Obstacle, angle_rad: float) -> Obstacle:
    return obstacle if angle_rad == 0.0 else Transformed(obstacle, angle_rad)


#: Flexspline nodes within this distance (mm) of the circular spline's outline polyline get the
#: exact foot point and normal (`gear.contours.circular_spline_foot`); farther ones the
#: polyline's, off by its sagitta (0.1 um at the 0.03 mm roundings, 5 um spacing, 0.1 % of such
#: a gap): 50 times the squeeze's candidate gap.
EXACT_FOOT_WITHIN_MM = 0.1


def circular_spline_obstacle(pair: MeshingPair, spacing_mm: float, wg_angle_rad: float = 0.0) -> Obstacle:
    """The rigid internal outline (Z_c copies of one pitch, exact foot-point refinement within
    `EXACT_FOOT_WITHIN_MM` of it), turned as the circular spline is at wave-generator angle
    `wg_angle_rad` (rad)."""
    outline = PrismaticCurve.rotational(circular_spline_pattern(pair, spacing_mm), pair.circular.teeth,
                                        body="inside", refine=lambda xy, _foot: circular_spline_foot(pair, xy),
                                        refine_within_mm=EXACT_FOOT_WITHIN_MM)
    return _rotated(outline, circular_spline_rotation_rad(pair.design, wg_angle_rad))


def wave_generator_obstacle(pair: MeshingPair, wg_angle_rad: float = 0.0) -> Obstacle:
    """The rigid cam: the deformed bore contour of the rigid kinematics, major axis at
    `wg_angle_rad` (rad)."""
    return _rotated(PrismaticCurve(deformed_bore(pair), body="outside"), wg_angle_rad)


def rotation_nodes(mesh: fe.TetMesh, count: int = ROTATION_NODES, surface: str = BORE_FACE_TAG,
                   end: str = END_FACE_TAGS[0], cuts: tuple[str, ...] = CUT_FACE_TAGS) -> np.ndarray:
    """Up to `count` nodes of the face `surface` (the bore) on the end face `end`, evenly
    spread in angle, off the `cuts` and off a graded ring's tied faces (whose DOFs the mortar
    tie claims)."""
    nodes = np.intersect1d(mesh.tag_nodes(surface), mesh.tag_nodes(end))
    prefix = surface[:surface.rfind("/") + 1]
    off = [*cuts, *(t for t in _prefixed(prefix, TIE_FACE_TAGS) if t in mesh.face_tags)]
    nodes = np.setdiff1d(nodes, np.concatenate([mesh.tag_nodes(t) for t in off]))
    theta = np.arctan2(mesh.points[nodes, 1], mesh.points[nodes, 0])
    nodes = nodes[np.argsort(theta)]
    return nodes[np.unique(np.linspace(0, nodes.size - 1, min(count, nodes.size)).round().astype(int))]


def _hold_body(constraints: fe.Constraints, ends: tuple[str, ...], cuts: tuple[str, ...], surface: str,
               extent: ExtentKind, plane_strain: bool) -> None:
    """End faces (both for a slice, the first one for the full width), symmetry planes on
    the cuts of a quarter ring, or the cyclic pair and a zero mean rotation of `surface`
    nodes on a half ring."""
    mesh = constraints.mesh
    for tag in ends if plane_strain else ends[:1]:
        constraints.symmetry(tag)
    if extent is ExtentKind.QUARTER:
        for tag in cuts:
            constraints.symmetry(tag)
    else:
        constraints.periodic((cuts[1], cuts[0]), np.pi)
        constraints.zero_mean_rotation(rotation_nodes(mesh, surface=surface, end=ends[0], cuts=cuts))


def _prefixed(prefix: str, tags: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(prefix + t for t in tags)


def build_constraints(pair: MeshingPair, mesh: fe.TetMesh, settings: VerifySettings, extent: ExtentKind,
                      wg_angle_rad: float, plane_strain: bool = True) -> fe.Constraints:
    """Boundary conditions of the extent and width (module docstring) and a prescribed bore
    if asked; with the bearing (a merged mesh) those of the flexspline and of the race."""
    constraints = fe.Constraints(mesh)
    bearing = settings.wave_generator is WaveGeneratorModel.BEARING
    prefix = f"{FLEXSPLINE_BODY}/" if bearing else ""
    _hold_body(constraints, _prefixed(prefix, END_FACE_TAGS), _prefixed(prefix, CUT_FACE_TAGS),
               prefix + BORE_FACE_TAG, extent, plane_strain)
    fine, coarse = _prefixed(prefix, TIE_FACE_TAGS)
    if fine in mesh.face_tags:         # a graded ring; after the end faces, which keep their own DOFs
        constraints.mortar_tie(fine, coarse)
    if bearing:
        _hold_body(constraints, RACE_TAGS["ends"], RACE_TAGS["cuts"], RACE_TAGS["outer"], extent, plane_strain)
    if settings.wave_generator is WaveGeneratorModel.PRESCRIBED:
        nodes = mesh.tag_nodes(BORE_FACE_TAG)
        disp = np.zeros((nodes.size, 3))
        local = rotate_xy(mesh.points[nodes, :2], -wg_angle_rad)
        disp[:, :2] = rotate_xy(bore_displacement(pair, local), wg_angle_rad)
        constraints.prescribe(nodes, disp, components=(0, 1))
    return constraints


def contact_options(settings: VerifySettings) -> ContactOptions:
    """The contact options of the case's [verify] settings. Their rows (weighted) are those of
    the wave generator's pairs; the circular-spline pair sets its own
    (``contact_constraint``, `build_stages`)."""
    return ContactOptions(tol_gap_mm=settings.contact_tolerance_mm)


def raceway_obstacle(pair: MeshingPair, spec: BearingSpec, wg_angle_rad: float = 0.0) -> Obstacle:
    """The cam with its rigid inner race and unloaded balls, seen from the outer race: the
    deformed bore offset inward by the race thickness, major axis at `wg_angle_rad` (rad)."""
    contour = deformed_bore(pair, depth_mm=spec.outer_race_thickness_mm)
    return _rotated(PrismaticCurve(contour, body="outside"), wg_angle_rad)


def _face_size_mm(mesh: fe.TetMesh, tag: str) -> float:
    """Median corner-edge length of the faces of a tag (mm); on a graded ring of those in its
    fine zone (the coarse piece's bore faces differ in size from the fine one's either way)."""
    faces = mesh.faces(tag)
    zone = mesh.cell_data.get("coarse_zone")
    if zone is not None and np.any(zone == 0):
        owner, _ = locate_faces(mesh.cells, faces)
        faces = faces[zone[owner] == 0]
    p = mesh.points[faces[:, :3]]
    return float(np.median(np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2)))


def bearing_bodies(pair: MeshingPair, flexspline: fe.TetMesh, material: fe.Material, extent: ExtentKind,
                   wg_angle_rad: float) -> fe.Bodies:
    """The flexspline and the outer race (mesh.race: the sector of the extent starting at the
    cage angle on a half ring, at 0 on a quarter; the flexspline's width; its bore mesh size)."""
    spec, r_bore = pair.design.bearing_spec, pair.flexspline.r_bore_mm
    size = _face_size_mm(flexspline, BORE_FACE_TAG)
    start = spec.cage_angle_rad(wg_angle_rad, r_bore) if extent is ExtentKind.HALF else 0.0
    race = build_race_mesh(spec.raceway_radius_mm(r_bore), r_bore, float(np.ptp(flexspline.points[:, 2])), start,
                           EXTENT_SPAN_RAD[extent], race_angular_step_rad(spec.ball_count, r_bore, size), size)
    steel = fe.Material(spec.youngs_modulus_mpa, spec.poisson_ratio)
    return fe.Bodies([fe.Body(FLEXSPLINE_BODY, flexspline, material), fe.Body(RACE_BODY, race, steel)])


def ball_springs(pair: MeshingPair, bodies: fe.Bodies, extent: ExtentKind, wg_angle_rad: float) -> BallSprings:
    """The spring nodes and laws of the balls in the race sector (module docstring)."""
    spec, r_bore = pair.design.bearing_spec, pair.flexspline.r_bore_mm
    race = bodies.bodies[1].mesh
    r_o = spec.raceway_radius_mm(r_bore)
    step = race_angular_step_rad(spec.ball_count, r_bore, _face_size_mm(bodies.bodies[0].mesh, BORE_FACE_TAG))
    width = float(np.ptp(race.points[:, 2]))
    faces = race.faces("inner")
    centre = race.points[faces[:, :3]].mean(axis=1)
    face_angle = np.arctan2(centre[:, 1], centre[:, 0])
    coefficient = spec.ball_coefficient(r_bore) * width / spec.width_mm        # K w / B, N/mm^1.5
    window_area = 2.0 * step * r_o * width
    angles, nodes, weights, owner = [], [], [], []
    for alpha in spec.ball_angles_rad(wg_angle_rad, r_bore):
        near = np.abs(np.angle(np.exp(1j * (face_angle - alpha)))) < step
        if not near.any():
            continue
        weight = np.asarray(surface_mass_matrix(fe.TetMesh(race.points, race.cells, {"w": faces[near]}), "w")
                            .sum(axis=1)).ravel()                                  # int N_i dA, mm^2
        mine = np.flatnonzero(weight > 1e-12 * window_area)      # P2 face corners carry no pressure
        owner.append(np.full(mine.size, len(angles)))
        angles.append(np.angle(np.exp(1j * alpha)))
        nodes.append(mine)
        weights.append(weight[mine])
    weight = np.concatenate(weights)
    owner_all = np.concatenate(owner)
    return BallSprings(spec=spec, bore_radius_mm=r_bore, angles_rad=np.array(angles),
                       nodes=bodies.nodes(RACE_BODY)[np.concatenate(nodes)],
                       coefficients=coefficient * weight / window_area, ball_of_node=owner_all,
                       completion=window_area / np.bincount(owner_all, weight), width_factor=spec.width_mm / width,
                       bodies=bodies)


#: The trust region (rad) of the circular-spline stage on a compliant wave generator.
SQUEEZE_TRUST_ANGLE_RAD = 0.1
#: Rows of the circular-spline stage get compliance columns once their gap is below this (mm),
#: instead of the solver's 0.01 mm: each iteration adds the rows that came near, and a column
#: costs a forward substitution. Measured (same meshes, same results to 7 digits): the seed's
#: squeeze on the bearing, level 1, 1831 instead of 2438 candidates, 78 against 91 s; the small
#: case with the bore prescribed, 438 instead of 743, 7.3 against 12.5 s. (The wave generator's
#: own stage, which probes its rows, gained nothing from it.)
SQUEEZE_CANDIDATE_GAP_MM = 0.002


def build_stages(pair: MeshingPair, mesh: fe.TetMesh, settings: VerifySettings, wg_angle_rad: float,
                 balls: BallSprings | None = None) -> tuple[Stage, ...]:
    """The wave-generator stage and the circular-spline stage (module docstring).

    The rim is squeezed between the wave generator and the rigid circular spline: the
    contact forces are far larger than what bends the ring, so every step of the second
    stage includes the curvature stiffness of the loaded nodes, and all near rows get columns
    at once (starting it from the previous angle's squeezed state diverged in a trial). Its
    compliance columns are recomputed once a row's normal turned by 1 mrad: on the bearing the
    ring is soft (a slice's rim bends by about 1 mm per N), the flexspline nodes slide over the
    0.03 mm circular-spline tip rounding and their normals turn by tenths of a radian; with
    columns 0.05 rad old (the default) the small case diverged on a mesh on which it now
    converges (tests/verify/test_bearing_model.py keeps it). On a compliant wave generator
    (bearing, Winkler layer) its steps keep a trust region of `SQUEEZE_TRUST_ANGLE_RAD` on the
    normals (`fe.contact.ContactOptions.trust_angle_rad`): the soft ring slides over the tip
    rounding by tens of micrometres per full step and the plain iteration diverged on some
    meshes; on the rigid cam the pinched rim converges with full steps and diverged with halved
    ones (the seed, measured), so there it is off."""
    options = contact_options(settings)
    model = settings.wave_generator
    prefix = f"{FLEXSPLINE_BODY}/" if balls is not None else ""
    wave_generator: tuple[Pair, ...] = ()
    if model in (WaveGeneratorModel.RIGID_CAM, WaveGeneratorModel.WINKLER):
        wave_generator = (ContactPair(wave_generator_obstacle(pair, wg_angle_rad), BORE_FACE_TAG,
                                      name=WAVE_GENERATOR_STAGE,
                                      foundation_modulus_mpa_per_mm=settings.bearing_modulus_mpa_per_mm),)
    elif balls is not None:
        spec = balls.spec
        wave_generator = (SpringPair(raceway_obstacle(pair, spec, wg_angle_rad), balls.nodes,
                                     PowerLaw(balls.coefficients, 1.5), name=BALLS_PAIR,
                                     clearance_mm=0.5 * spec.radial_clearance_mm),
                          SurfacePair(prefix + BORE_FACE_TAG, RACE_TAGS["outer"], name=WAVE_GENERATOR_STAGE))
    tooth_tags = tuple(prefix + t for t in TOOTH_FACE_TAGS if prefix + t in mesh.face_tags)
    rows = rounding_rows(pair, mesh, tooth_tags, wg_angle_rad) if settings.rounding_rows else None
    points = {} if rows is None else {"obstacle_points_mm": rows.points_mm, "obstacle_point_area_mm2": rows.point_area_mm2,
                                      "obstacle_point_cover": rows.cover}
    circular_spline = ContactPair(circular_spline_obstacle(pair, settings.obstacle_spacing_mm, wg_angle_rad),
                                  tooth_tags, name=CIRCULAR_SPLINE_STAGE, rows=settings.contact_constraint, **points)
    compliant = model in (WaveGeneratorModel.BEARING, WaveGeneratorModel.WINKLER)
    squeeze = ContactOptions(tol_gap_mm=options.tol_gap_mm,
                             curvature=CurvaturePolicy.ALWAYS, probe_spacing=0.0, refresh_angle_rad=1e-3,
                             trust_angle_rad=SQUEEZE_TRUST_ANGLE_RAD if compliant else np.inf,
                             candidate_gap_mm=SQUEEZE_CANDIDATE_GAP_MM)
    return (Stage(name=WAVE_GENERATOR_STAGE, pairs=wave_generator, options=options),
            Stage(name=CIRCULAR_SPLINE_STAGE, pairs=(*wave_generator, circular_spline), options=squeeze,
                  start_from=WAVE_GENERATOR_STAGE))


def build_model(pair: MeshingPair, mesh: fe.TetMesh, settings: VerifySettings, extent: ExtentKind,
                wg_angle_rad: float = 0.0, plane_strain: bool = True) -> FEModel:
    """Constraints and stages at wave-generator angle `wg_angle_rad` (rad) of a slice
    (`plane_strain`) or of the full face width (module docstring), on the mesh's extent."""
    design = pair.design
    check_extent(extent, design.wave_number, design.teeth_flexspline, design.teeth_circular, wg_angle_rad)
    mat = settings.material
    material = fe.Material(mat.youngs_modulus_mpa, mat.poisson_ratio)
    balls, model_mesh = None, mesh
    if settings.wave_generator is WaveGeneratorModel.BEARING:
        bodies = bearing_bodies(pair, mesh, material, extent, wg_angle_rad)
        balls, model_mesh = ball_springs(pair, bodies, extent, wg_angle_rad), bodies.mesh
    return FEModel(mesh=model_mesh, material=material,
                   constraints=build_constraints(pair, model_mesh, settings, extent, wg_angle_rad, plane_strain),
                   extent=extent, wg_angle_rad=float(wg_angle_rad),
                   stages=build_stages(pair, model_mesh, settings, wg_angle_rad, balls),
                   n_flexspline_nodes=mesh.n_nodes, balls=balls)
