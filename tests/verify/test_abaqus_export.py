"""The Abaqus/CalculiX export: deck round trip, and CalculiX against our solver on the same model."""
from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

import fe
from fe.contact import ContactOptions
from fe.primitives import box
from fe.stress import strain_at
from gear.bearing import BEARING_STEEL_MPA
from gear.errors import InputError
from mesh import ExtentKind
from verify.abaqus import face_owners, write_deck
from verify.ccx import CCX_C3D10_POINTS, read_dat, read_frd, run_ccx
from verify.model import FEModel, Stage

SMALL = Path(__file__).resolve().parents[2] / "cases" / "small_m03_z100.toml"

needs_ccx = pytest.mark.skipif(shutil.which("ccx") is None,
                               reason="CalculiX ccx not on PATH (apt-get install calculix-ccx)")


def _block_model() -> tuple[FEModel, np.ndarray]:
    """A 2 x 1 x 1 mm P2 block: symmetry planes x = 0, y = 0, z = 0 and a non-polynomial
    displacement prescribed on x = 2 (not in the P2 space, so the discrete solution is a
    real test of both assemblies); returns the model and our displacement (n, 3) mm."""
    mesh = box((2.0, 1.0, 1.0), (4, 2, 2), order=2)
    material = fe.Material(206000.0, 0.3)
    constraints = fe.Constraints(mesh)
    for tag in ("xmin", "ymin", "zmin"):
        constraints.symmetry(tag)
    nodes = mesh.tag_nodes("xmax")
    p = mesh.points[nodes]
    disp = np.zeros((nodes.size, 3))
    disp[:, 0] = 1e-3 * np.sin(2.0 * p[:, 1]) * np.cos(p[:, 2])
    disp[:, 1] = 2e-4 * p[:, 2] ** 2
    constraints.prescribe(nodes, disp)
    extra = {"n_flexspline_nodes": mesh.n_nodes} if "n_flexspline_nodes" in FEModel.__dataclass_fields__ else {}
    model = FEModel(mesh=mesh, material=material, constraints=constraints, extent=ExtentKind.QUARTER,
                    wg_angle_rad=0.0, stages=(Stage(name="load", pairs=(), options=ContactOptions()),), **extra)
    u = fe.LinearSystem(fe.assemble_stiffness(mesh, material), constraints).solve(np.zeros(mesh.n_dofs))
    return model, u.reshape(-1, 3)


def _read_deck(path: Path) -> dict[str, dict]:
    """A minimal independent reader: *NODE, *ELEMENT, *NSET, *ELSET and *SURFACE blocks."""
    data: dict[str, dict] = {"nodes": {}, "elements": {}, "nset": {}, "elset": {}, "surface": {}}
    kind, name = None, None
    for line in path.read_text().splitlines():
        if line.startswith("**"):
            continue
        if line.startswith("*"):
            head = line.upper()
            params = dict(re.findall(r"(\w+)=([^,\s]+)", head))
            kind = {"*NODE": "nodes", "*ELEMENT": "elements", "*NSET": "nset", "*ELSET": "elset",
                    "*SURFACE": "surface"}.get(head.split(",")[0].strip())
            name = params.get("NSET") or params.get("ELSET") or params.get("NAME")
            if kind == "nodes" and "NSET" in params:
                name = None
            if kind in ("nset", "elset", "surface"):
                data[kind][name] = []
            continue
        values = [v.strip() for v in line.split(",") if v.strip()]
        if kind == "nodes":
            data["nodes"][int(values[0])] = [float(v) for v in values[1:]]
        elif kind == "elements":
            data["elements"][int(values[0])] = [int(v) for v in values[1:]]
        elif kind in ("nset", "elset"):
            data[kind][name] += [int(v) for v in values]
        elif kind == "surface":
            data["surface"][name].append((int(values[0]), values[1]))
    return data


def test_deck_round_trip(tmp_path):
    model, _ = _block_model()
    mesh = model.mesh
    deck = tmp_path / "block.inp"
    write_deck(model, deck)
    data = _read_deck(deck)
    points = np.array([data["nodes"][i + 1] for i in range(mesh.n_nodes)])
    assert np.max(np.abs(points - mesh.points)) < 1e-12
    cells = np.array([data["elements"][j + 1] for j in range(mesh.n_cells)]) - 1
    assert np.array_equal(cells, mesh.cells)                  # C3D10 numbers nodes as VTK does
    for tag, faces in mesh.face_tags.items():
        assert sorted(data["nset"][f"N_{tag.upper()}"]) == list(np.unique(faces) + 1)
        elements, sides = face_owners(mesh, faces)
        assert sorted(data["elset"][f"E_{tag.upper()}"]) == list(np.unique(elements) + 1)
        surface = data["surface"][f"S_{tag.upper()}"]
        assert len(surface) == faces.shape[0]
        tet_faces = {"S1": (0, 2, 1), "S2": (0, 1, 3), "S3": (1, 2, 3), "S4": (0, 3, 2)}
        for (element, side), face in zip(surface, faces):
            corners = cells[element - 1][list(tet_faces[side])]
            assert set(corners) == set(face[:3])


@needs_ccx
def test_linear_block_against_ccx(tmp_path):
    """Same mesh, same element, same constraints: ccx's C3D10 (4-point rule, the degree-2 rule
    our straight P2 stiffness uses exactly) gives our displacement to 1e-6 and our stress at its
    integration points to 1e-4 (the .dat prints 7 digits). The deck's name has a dot in it, as
    a case name may."""
    model, u = _block_model()
    mesh = model.mesh
    deck = tmp_path / "block_v1.2.inp"
    write_deck(model, deck, print_elements=np.arange(mesh.n_cells), print_nodes=np.arange(mesh.n_nodes))
    run_ccx(deck)
    dat = read_dat(deck.with_suffix(".dat"))
    u_ccx = np.array([dat.disp[1][i + 1] for i in range(mesh.n_nodes)])
    assert np.max(np.abs(u_ccx - u)) <= 1e-6 * np.max(np.abs(u))
    frd = read_frd(deck.with_suffix(".frd"), mesh.n_nodes)
    assert np.max(np.abs(frd.disp[1] - u)) <= 1e-5 * np.max(np.abs(u))   # .frd: 6 digits
    eps, _ = strain_at(mesh, u.ravel(), CCX_C3D10_POINTS)
    ours = model.material.stress(eps)
    theirs = np.array([dat.ip_stress[1][j + 1] for j in range(mesh.n_cells)])
    assert np.max(np.abs(theirs - ours)) <= 1e-4 * np.max(np.abs(ours))


@needs_ccx
@pytest.mark.slow
def test_small_gear_against_ccx(tmp_path, seed_cache):
    """The small case, bore prescribed, circular-spline tip rounding 0.3 m = 0.09 mm, on a tooth
    mesh of 0.045 mm (half the case's; shipped pieces), ccx with gap elements on the slave nodes
    and the rounding's points (`swg crosscheck`'s default): every check of the cross-check
    passes, per-tooth force within 3 %, root-fillet von Mises away from the contact within 5 %,
    both codes' tooth-face nodes outside the circular spline to the 0.1 um limit, and the
    passes end with ccx's result within 0.1 um of its linearisation state.

    ccx's face-to-face penalty contact (``--contact surface``) is another discretisation of a
    contact narrower than the faces: it passes force and stress here too but lets the nodes
    sink 0.6 um (README, cross-check)."""
    from verify.case import read_case
    from verify.ccx_gap_passes import run_gap_passes
    from verify.crosscheck_command import compare, failures, model_displacement_mm, output_sets
    from verify.export_command import tooth_groups
    from verify.model import build_model
    from verify.run import run_verification

    case_file = tmp_path / "small_prescribed.toml"
    text = SMALL.read_text().replace("[gear.circular_spline]\n", "[gear.circular_spline]\ntip_rounding_coef = 0.3\n")
    text = text.replace("size_tooth_mm = 0.09", "size_tooth_mm = 0.045")
    case_file.write_text(text + '\n[verify]\nwave_generator = "prescribed"\n')
    seed_cache(tmp_path, case_file=case_file)
    v = run_verification(read_case(case_file), cache_dir=tmp_path / ".cache")
    model = build_model(v.pair, v.mesh, v.settings, v.extent, 0.0, v.mesh_report.plane_strain)
    nodes, elements = output_sets(v)
    run = run_gap_passes(model, tmp_path / "small.inp", model_displacement_mm(v), groups=tooth_groups(model),
                         print_elements=elements, print_nodes=nodes)
    rows = compare(v, model, run.layout, run.dat, run.u_ccx_mm)
    assert run.converged
    assert max(r.force_ours_n for r in rows) > 1000.0
    assert failures(rows, float(np.abs(v.angles[0].contact.u).max())) == []


@needs_ccx
def test_crosscheck_command_on_the_small_case(tmp_path, seed_cache):
    """`swg crosscheck` end to end on the small case (bore prescribed, tip rounding 0.3 m, the
    case's 0.09 mm mesh, shipped pieces) with its default gap-element contact: exit 0, every
    tolerance met (force 3 %, fillet 5 %, nodes outside to 0.1 um), ccx's passes converged, and
    the report's files written."""
    import json

    from verify.cli import main

    case_file = tmp_path / "small_prescribed.toml"
    text = SMALL.read_text().replace("[gear.circular_spline]\n", "[gear.circular_spline]\ntip_rounding_coef = 0.3\n")
    case_file.write_text(text + '\n[verify]\nwave_generator = "prescribed"\n')
    seed_cache(tmp_path, case_file=case_file)
    assert main(["crosscheck", str(case_file), "--out", str(tmp_path), "--quiet"]) == 0
    folder = tmp_path / "small_m03_z100"
    summary = json.loads((folder / "crosscheck.json").read_text())
    assert summary["contact"] == "nodes" and summary["ccx_converged"] and summary["passed"]
    assert summary["ccx_passes"][-1]["change_mm"] <= summary["change_tol_mm"]
    forces = [(t["force_ours_n"], t["force_ccx_n"]) for t in summary["teeth"]]
    assert max(f for f, _ in forces) > 1000.0
    assert all(abs(c - f) <= 0.01 * max(f, 100.0) for f, c in forces)       # measured: within 0.2 %
    for name in ("crosscheck.md", "crosscheck.png", "small_m03_z100.inp", "small_m03_z100.dat"):
        assert (folder / name).is_file()


def test_crosscheck_without_ccx_exits_2_and_writes_nothing(tmp_path, capsys, monkeypatch):
    """Without ccx on PATH, `swg crosscheck` says so in one line and exits 2 before running
    our solver, leaving no result folder."""
    from verify.cli import main

    monkeypatch.setattr("verify.crosscheck_command.ccx_executable", lambda: None)
    assert main(["crosscheck", str(SMALL), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "ccx not found" in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_export_command_on_the_bearing_model(tmp_path, seed_cache):
    """`swg export` on the small case as it stands (the default wave generator: the bearing,
    whose race is a second body of the merged mesh): exit 0, and the deck holds both bodies'
    elements, each body's material, the balls as spring elements, the race against the bore as
    a contact pair and the circular-spline contact split per tooth, one pair for each
    flexspline tooth that has tooth faces (the race's elements, which have none, in none)."""
    import json

    from verify.cli import main

    seed_cache(tmp_path)
    assert main(["export", str(SMALL), "--out", str(tmp_path), "--quiet"]) == 0
    folder = tmp_path / "small_m03_z100"
    data = _read_deck(folder / "small_m03_z100.inp")
    summary = json.loads((folder / "export.json").read_text())
    c3d10 = [e for e in data["elements"].values() if len(e) == 10]
    assert len(c3d10) == summary["elements"] and summary["nodes"] < len(data["nodes"])
    from gear.gap import MeshingPair
    from verify.case import read_case
    from verify.run import first_model, level_mesh

    case = read_case(SMALL)                                   # the mesh `swg verify` solves (graded ring)
    mesh, report = level_mesh(case, None, tmp_path / ".cache", 1)
    verified = first_model(case, MeshingPair.from_design(case.design), mesh, report, np.zeros(1))
    assert summary["nodes"] == verified.mesh.n_nodes and summary["elements"] == verified.mesh.n_cells
    pairs = summary["contact_pairs"]
    teeth = {p["group"] for p in pairs if p["pair"] == "circular_spline"}
    assert len(teeth) >= 20 and all(isinstance(t, int) and abs(t) < 100 for t in teeth)
    assert any(p["pair"] == "wave_generator" and p["master"] for p in pairs)
    text = (folder / "small_m03_z100.inp").read_text()
    assert "TYPE=SPRINGA" in text
    elastic = re.findall(r"\*ELASTIC\n([^,\n]+),", text)             # the race has its own steel
    assert sorted(float(e) for e in elastic) == sorted([206000.0, BEARING_STEEL_MPA])


def _tooth_block() -> fe.TetMesh:
    """A 1 mm P2 cube whose x = 1 face is a 'tip' face of tooth 0 (cell data)."""
    mesh = box((1.0, 1.0, 1.0), (2, 2, 2), order=2)
    return fe.TetMesh(mesh.points, mesh.cells, face_tags={"tip": mesh.faces("xmax")},
                      cell_data={"tooth": np.zeros(mesh.n_cells, dtype=np.int64)})


def test_node_penetration_against_a_plane():
    """Deepest tooth-face node behind a rigid plane, from the deformed positions: the face
    x = 1 moved by u_x = 3 um * y against a plane at x = 1 + 1 um is 2 um inside at y = 1;
    a displacement that keeps it clear gives 0."""
    from fe.contact import Plane
    from verify.crosscheck_command import node_penetration_mm

    mesh = _tooth_block()
    wall = Plane(point=(1.001, 0.0, 0.0), normal=(-1.0, 0.0, 0.0))      # the body lives at x < 1.001
    u = np.zeros((mesh.n_nodes, 3))
    u[:, 0] = 3e-3 * mesh.points[:, 1]
    assert node_penetration_mm(mesh, wall, u.ravel()) == {0: pytest.approx(2e-3, abs=1e-12)}
    assert node_penetration_mm(mesh, wall, np.zeros(mesh.n_dofs)) == {0: 0.0}


def test_crosscheck_failure_names_the_penalty():
    """A ccx penetration above 2 % of the interference is a failure that names the option to
    raise; the same depth within the limit is none."""
    from verify.crosscheck_command import PENETRATION_LIMIT_MM, ToothComparison, failures

    def row(depth_um: float) -> ToothComparison:
        return ToothComparison(tooth=0, phi_deg=0.0, force_ours_n=100.0, force_ccx_n=100.0, disp_diff_mm=0.0,
                               fillet_ours_mpa=500.0, fillet_ccx_mpa=500.0, penetration_ours_um=0.0,
                               penetration_ccx_um=depth_um, indentation_ours_um=0.0, indentation_ccx_um=0.0)

    limit_um = 1e3 * PENETRATION_LIMIT_MM
    assert failures([row(0.9 * limit_um)], 1.0) == []
    bad = failures([row(3.0 * limit_um)], 1.0)
    assert len(bad) == 1 and "ccx" in bad[0] and "--penalty-factor" in bad[0]


def test_deck_penalty_factor_refused(tmp_path):
    """A penalty factor <= 0 or nan is refused, naming the argument."""
    from gear.errors import InputError

    model, _ = _block_model()
    with pytest.raises(InputError, match="penalty_factor"):
        write_deck(model, tmp_path / "bad.inp", penalty_factor=float("nan"))
    with pytest.raises(InputError, match="penalty_factor"):
        write_deck(model, tmp_path / "bad.inp", penalty_factor=0.0)


def _pressed_block() -> tuple[FEModel, fe.ContactResult]:
    """A 1 x 1 x 0.5 mm P2 block on symmetry planes x = 0, y = 0, z = 0, its top y = 1 pressed
    10 um deep by a rigid cylinder of radius 3 mm whose axis (z) lies in the plane x = 0: a
    curved obstacle (contact on the node rows x = 0, 1/12 and 1/6 mm, normals up to 0.06 rad
    off the y axis), so that the gap elements' tangent planes matter; nodal contact rows, as
    the gap elements. Returns the model and our contact solution."""
    mesh = box((1.0, 1.0, 0.5), (6, 6, 2), order=2)
    material = fe.Material(206000.0, 0.3)
    constraints = fe.Constraints(mesh)
    for tag in ("xmin", "ymin", "zmin"):
        constraints.symmetry(tag)
    pair = fe.contact.ContactPair(fe.contact.Cylinder(3.0, center=(0.0, 4.0 - 1e-2, 0.0)), "ymax", name="press",
                                  rows=fe.contact.RowKind.NODAL)
    model = FEModel(mesh=mesh, material=material, constraints=constraints, extent=ExtentKind.QUARTER,
                    wg_angle_rad=0.0, stages=(Stage(name="press", pairs=(pair,), options=ContactOptions()),),
                    n_flexspline_nodes=mesh.n_nodes)
    system = fe.LinearSystem(fe.assemble_stiffness(mesh, material), constraints)
    return model, fe.contact.solve_contact(mesh, system, np.zeros(mesh.n_dofs), pair)


@needs_ccx
def test_gap_elements_against_our_contact(tmp_path):
    """The block pressed by a cylinder, ccx with gap elements on the slave nodes (the same
    discretisation of the contact as our nodal rows), started from zero displacement, not from
    ours: the passes relinearise the cylinder at ccx's own result until it moves less than
    0.1 um (two passes), and then ccx's contact force and displacement match ours to 1e-3
    (measured 1e-4: the gaps' finite stiffness, 1000 E h per node)."""
    from verify.ccx_gap_passes import run_gap_passes

    model, ours = _pressed_block()
    u_ours = ours.u.reshape(-1, 3)
    run = run_gap_passes(model, tmp_path / "press.inp", np.zeros((model.mesh.n_nodes, 3)), groups={},
                         print_elements=np.zeros(0, np.int64), print_nodes=np.zeros(0, np.int64))
    assert run.converged and len(run.passes) == 2
    assert run.passes[0].change_mm > 1e-3 > 1e-4 >= run.passes[1].change_mm
    (ground,) = run.layout.pairs_of_step["press"]
    f_ccx = run.dat.contact_force[1][(ground.slave.upper(), "")]
    f_ours = ours.surfaces["press"].nodal_forces.sum(axis=0)
    assert f_ours[1] < -100.0 and abs(f_ours[0]) > 1.0          # down, and out along x on the curved part
    np.testing.assert_allclose(f_ccx, f_ours, rtol=0, atol=1e-3 * np.linalg.norm(f_ours))
    assert np.max(np.abs(run.u_ccx_mm - u_ours)) <= 1e-3 * np.max(np.abs(u_ours))


def _ours_and_ccx(tmp_path: Path, mesh: fe.TetMesh, material: fe.Material, constraints: fe.Constraints,
                  pair) -> tuple[np.ndarray, object]:
    """One contact pair on a small model: our displacement (n, 3) mm and ccx's gap-element
    passes (`verify.ccx_gap_passes`) started from zero displacement."""
    from verify.ccx_gap_passes import run_gap_passes

    model = FEModel(mesh=mesh, material=material, constraints=constraints, extent=ExtentKind.QUARTER,
                    wg_angle_rad=0.0, stages=(Stage(name=pair.name, pairs=(pair,), options=ContactOptions()),),
                    n_flexspline_nodes=mesh.n_nodes)
    ours = fe.contact.solve_contact(mesh, fe.LinearSystem(fe.assemble_stiffness(mesh, material), constraints),
                                    np.zeros(mesh.n_dofs), pair).u.reshape(-1, 3)
    run = run_gap_passes(model, tmp_path / f"{pair.name}.inp", np.zeros((mesh.n_nodes, 3)), groups={},
                         print_elements=np.zeros(0, np.int64), print_nodes=np.zeros(0, np.int64))
    return ours, run


@needs_ccx
@pytest.mark.parametrize("upper_cells_x", [3, 2], ids=["matching", "non-matching"])
def test_two_body_gap_elements(tmp_path, upper_cells_x):
    """Two 1 x 1 x 0.5 mm P2 blocks stacked along y with a 1 um gap between them, on symmetry
    planes x = 0 and z = 0, the lower one on y = 0, the upper one's top pushed down 5 um: the
    interface closes and both blocks are in uniaxial compression, strain -2e-3 each (closed
    form: the 4 um left over shared by two equal blocks; the upper block's bottom moves -3 um,
    the lower block's top -2 um). ccx with node-to-face gap elements (slave the upper block's
    bottom, master the lower block's top), linearised at zero, and our two-body contact with
    nodal rows solve the same discrete problem: they agree to 1e-4 of the 5 um. On matching
    faces both are the closed form to 1e-4; on non-matching quadratic faces node-to-face
    contact does not pass the patch test, and both part from it by the same 2 % (measured)."""
    lower = box((1.0, 1.0, 0.5), (3, 3, 2), order=2)
    upper = box((1.0, 1.0, 0.5), (upper_cells_x, 3, 2), order=2)
    upper = fe.TetMesh(upper.points + [0.0, 1.001, 0.0], upper.cells, upper.face_tags)
    mesh = fe.merge_meshes({"lower": lower, "upper": upper})
    material = fe.Material(206000.0, 0.3)
    constraints = fe.Constraints(mesh)
    for tag in ("lower/xmin", "lower/zmin", "lower/ymin", "upper/xmin", "upper/zmin"):
        constraints.symmetry(tag)
    top = mesh.tag_nodes("upper/ymax")
    constraints.prescribe(top, np.tile([0.0, -5e-3, 0.0], (top.size, 1)), components=(1,))
    pair = fe.contact.SurfacePair("upper/ymin", "lower/ymax", name="stack", rows=fe.contact.RowKind.NODAL)
    ours, run = _ours_and_ccx(tmp_path, mesh, material, constraints, pair)
    deck = (tmp_path / "stack.inp").read_text()
    assert run.converged and "GAPUNI" in deck and "*CONTACT PAIR" not in deck
    assert np.max(np.abs(run.u_ccx_mm - ours)) <= 1e-4 * 5e-3
    exact = np.where(mesh.points[:, 1] < 1.0005, -2e-3 * mesh.points[:, 1], -5e-3 + 2e-3 * (2.001 - mesh.points[:, 1]))
    error = np.max(np.abs(run.u_ccx_mm[:, 1] - exact)) / 5e-3
    assert error <= 1e-4 if upper_cells_x == 3 else 0.01 < error < 0.03


@needs_ccx
def test_hertz_springs_against_our_contact(tmp_path):
    """A 1 x 1 x 0.5 mm P2 block on Hertz springs F = c delta^1.5 (one per bottom node, c
    spread as the node's share of the face) against a rigid plane 1 um below, clearance
    0.5 um, its top pushed down 10 um, on symmetry planes x = 0 and z = 0: the deck's spring
    elements (their force-deflection table, fixed ends SPRING_ARM_MM behind the plane) give
    ccx our displacement to 1e-3 (the table's piecewise-linear reading of the law: 8e-4)."""
    mesh = box((1.0, 1.0, 0.5), (3, 3, 2), order=2)
    material = fe.Material(206000.0, 0.3)
    constraints = fe.Constraints(mesh)
    for tag in ("xmin", "zmin"):
        constraints.symmetry(tag)
    top = mesh.tag_nodes("ymax")
    constraints.prescribe(top, np.tile([0.0, -1e-2, 0.0], (top.size, 1)), components=(1,))
    bottom = mesh.tag_nodes("ymin")
    springs = fe.contact.SpringPair(fe.contact.Plane(point=(0.0, -1e-3, 0.0), normal=(0.0, 1.0, 0.0)), bottom,
                                    fe.contact.PowerLaw(np.full(bottom.size, 2e5 / bottom.size)), name="balls",
                                    clearance_mm=5e-4)
    ours, run = _ours_and_ccx(tmp_path, mesh, material, constraints, springs)
    compression = -ours[bottom, 1] - 1.5e-3
    assert run.converged and 1e-3 < compression.min() and compression.max() < 8.5e-3      # springs loaded
    assert np.max(np.abs(run.u_ccx_mm - ours)) <= 1e-3 * np.max(np.abs(ours))


def test_dat_node_set_forces(tmp_path):
    """*NODE PRINT RF blocks of the .dat: the forces of a node set summed over its nodes, the
    last increment of each step kept (step = ceil(total time))."""
    block = " forces (fx,fy,fz) for set G_CS_3 and time  {t}\n\n{rows}\n\n"
    rows = "\n".join(f"{n:>10d} {fx: .6E} {fy: .6E} {fz: .6E}" for n, fx, fy, fz in
                     ((5001, 1.0, -2.0, 0.5), (5002, 0.25, 4.0, -0.5)))
    text = (block.format(t=" 0.5000000E+00", rows="      5001  9.0E+00  9.0E+00  9.0E+00")
            + block.format(t=" 0.1000000E+01", rows=rows) + block.format(t=" 0.2000000E+01", rows=rows))
    (tmp_path / "r.dat").write_text(text)
    dat = read_dat(tmp_path / "r.dat")
    for step in (1, 2):
        np.testing.assert_allclose(dat.contact_force[step][("G_CS_3", "")], [1.25, 2.0, 0.0])


def test_gap_deck_holds_every_near_node(tmp_path):
    """A gap-element deck: one GAPUNI element per slave node within reach (0.02 mm) of the
    obstacle, its
    clearance the node's signed distance at zero displacement, its direction the obstacle
    normal; no contact pair; the *PLASTIC card that makes ccx iterate; an unknown
    formulation is refused by name."""
    model, _ = _pressed_block()
    deck = tmp_path / "press.inp"
    layout = write_deck(model, deck, contact="nodes", gap_reach_mm=0.02)
    text = deck.read_text()
    top = model.mesh.tag_nodes("ymax")
    distance, _ = model.stages[0].pairs[0].obstacle.evaluate(model.mesh.points[top])
    gaps = re.findall(r"\*GAP, ELSET=\S+\n([^\n]+)", text)
    clearance = np.array([float(g.split(",")[0]) for g in gaps])
    direction = np.array([[float(v) for v in g.split(",")[1:4]] for g in gaps])
    assert len(gaps) == np.count_nonzero(distance < 0.02) > 0
    np.testing.assert_allclose(np.sort(clearance), np.sort(distance[distance < 0.02]), atol=1e-12)
    assert np.all(direction[:, 1] < -0.99)                      # the cylinder's outward normal, down into the block
    assert "*CONTACT PAIR" not in text and "*PLASTIC" in text
    assert layout.contact == "nodes" and layout.gap_stiffness_n_per_mm["press"] > 0
    with pytest.raises(InputError, match="contact"):
        write_deck(model, deck, contact="mortar")
