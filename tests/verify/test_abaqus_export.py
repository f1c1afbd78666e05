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
    integration points to 1e-4 (the .dat prints 7 digits)."""
    model, u = _block_model()
    mesh = model.mesh
    deck = tmp_path / "block.inp"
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
    mesh of 0.045 mm (half the case's; shipped pieces): per-tooth force within 3 %, root-fillet
    von Mises away from the contact within 5 % (verify.crosscheck_command's tolerances), and our
    tooth-face nodes outside the circular spline to the 0.1 um limit.

    The contact at the rounding is narrower than the elements. On the case's 0.09 mm mesh the two
    codes discretise it differently and part by up to 3.5 % in force (tooth 0) and 34 % in the
    fillet next to the contact: our nodal rows hold every node and the rounding reaches 1.2 um
    into the faces between them (converging as h^2); ccx's surface-to-surface penalty contact
    holds its integration points and lets nodes sink 0.1-0.6 um at any penalty tried (50 to
    2000 E / h), its forces rising with the penalty by up to 9 %. At 0.045 mm both discretisations
    have converged to within the tolerances (README, cross-check). ccx's node penetration stays
    above the 0.1 um rule there too (0.6 um): the cross-check reports it as a failure of the
    penalty contact, which this test records rather than asserts."""
    from verify.case import read_case
    from verify.crosscheck_command import PENETRATION_LIMIT_MM, compare, failures, output_sets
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
    deck = tmp_path / "small.inp"
    layout = write_deck(model, deck, groups=tooth_groups(model), print_elements=elements, print_nodes=nodes)
    run_ccx(deck)
    frd = read_frd(deck.with_suffix(".frd"), layout.n_nodes)
    rows = compare(v, model, layout, read_dat(deck.with_suffix(".dat")), frd.disp[max(frd.disp)])
    assert max(r.force_ours_n for r in rows) > 1000.0
    assert max(r.penetration_ours_um for r in rows) <= 1e3 * PENETRATION_LIMIT_MM
    bad = failures(rows, float(np.abs(v.angles[0].contact.u).max()))
    assert [b for b in bad if not b.startswith("ccx: tooth-face nodes")] == []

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
