"""`swg verify` end to end on the small CI case: outputs, report contents, exit codes."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import meshio
import numpy as np
import pytest

from verify.cli import main

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "cases" / "small_m03_z100.toml"
SEED = ROOT / "cases" / "seed_m03_z170.toml"


DATA = Path(__file__).parent / "data"


def _seed_cache(out: Path) -> None:
    """Put the shipped half-pitch piece of the small case into the cache, so that CI runs
    on a known mesh (pytetwild is not reproducible). Used only while its cache key (geometry,
    mesh options, mesher and pytetwild versions) still matches; otherwise a new piece is made."""
    from mesh import plan_mesh

    key = plan_mesh(SMALL).piece_key[:32]
    shipped = DATA / f"small_m03_z100-piece-{key}.npz"
    if shipped.exists():
        (out / ".cache").mkdir(parents=True, exist_ok=True)
        shutil.copy(shipped, out / ".cache" / f"piece-{key}.npz")


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("verify")
    _seed_cache(out)
    proc = subprocess.run([sys.executable, "-m", "verify.cli", "verify", str(SMALL), "--out", str(out),
                           "--json", "--quiet"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode in (0, 1), proc.stderr[-3000:]
    return proc, out / "small_m03_z100"


def test_report_contents(small_run):
    proc, folder = small_run
    report = json.loads(proc.stdout)
    assert report == json.loads((folder / "report.json").read_text())
    for key in ("passed", "max_von_mises_mpa", "yield_strength_mpa", "yield_margin", "teeth_in_contact_fe",
                "teeth_negative_rigid", "per_tooth", "timings_s"):
        assert key in report
    assert report["yield_margin"] == pytest.approx(835.0 / report["max_von_mises_mpa"] - 1.0)
    assert report["max_von_mises_element_mpa"] >= report["max_von_mises_mpa"] * 0.9
    rows = {r["tooth"]: r for r in report["per_tooth"]}
    assert set(rows) == set(range(26))                    # quarter ring of Zf = 100: teeth 0..25
    for r in rows.values():
        assert set(r) >= {"tooth", "phi_deg", "rigid_clearance_mm", "fe_gap_mm", "contact_force_n"}
        assert r["phi_deg"] == pytest.approx(3.6 * r["tooth"])
    # contact only where the rigid model predicts interference or nearly so; a tooth in contact
    # closes its enforced (weighted) gap; single corner nodes may sit inside by a few um on this
    # coarse mesh (weak enforcement, shown as the nodal FE gap)
    assert report["teeth_in_contact_fe"]
    for k in report["teeth_in_contact_fe"]:
        assert rows[k]["rigid_clearance_mm"] is not None and rows[k]["rigid_clearance_mm"] < 0.002
        assert rows[k]["contact_force_n"] > 0.0
        assert abs(rows[k]["fe_row_gap_mm"]) < 1e-6
        assert rows[k]["fe_gap_mm"] > -0.005
    assert min(r["fe_row_gap_mm"] for r in rows.values()) > -1e-6
    # the teeth with the deepest rigid interference are in contact in the FE
    deepest = min((r for r in rows.values() if r["rigid_clearance_mm"] is not None),
                  key=lambda r: r["rigid_clearance_mm"])
    assert deepest["tooth"] in report["teeth_in_contact_fe"]
    far = [r for r in rows.values() if r["rigid_clearance_mm"] is not None and r["rigid_clearance_mm"] > 0.01]
    assert far and all(not r["in_contact_fe"] for r in far)
    assert report["contact"]["residuals"]["max_penetration"] < 1e-6
    # the interference adds stress on top of the wave-generator deformation
    assert report["max_von_mises_mpa"] > report["max_von_mises_without_circular_spline_mpa"]


def test_margin_failure_exits_1_and_outputs_are_complete(small_run):
    proc, folder = small_run
    report = json.loads(proc.stdout)
    assert report["passed"] is (report["yield_margin"] >= report["min_yield_margin"])
    assert proc.returncode == (0 if report["passed"] else 1)
    names = {p.name for p in folder.iterdir()}
    assert names >= {"mesh.vtu", "fe_0.vtu", "fe.pvd", "report.json", "report.md", "clearance_fe.png",
                     "contact_forces.png", "von_mises.png"}
    vtu = meshio.read(folder / "fe_0.vtu")
    assert "tetra10" in vtu.cells_dict
    assert np.nanmax(vtu.point_data["von_mises"]) == pytest.approx(report["max_von_mises_mpa"], rel=1e-6)
    assert "circular_spline:contact_pressure" in vtu.point_data
    assert "fe_0.vtu" in (folder / "fe.pvd").read_text()
    assert not [p for p in folder.parent.iterdir() if p.name.startswith(".")
                and "staging" in p.name]


def test_passing_case_exits_0(tmp_path):
    case = tmp_path / "lenient.toml"
    text = SMALL.read_text().replace("min_yield_margin = 0.5", "min_yield_margin = -0.999")
    case.write_text(text.replace("[mesh]", '[verify]\nwave_generator = "prescribed"\n\n[mesh]'))
    _seed_cache(tmp_path)
    code = main(["verify", str(case), "--out", str(tmp_path), "--quiet"])
    assert code == 0
    report = json.loads((tmp_path / "small_m03_z100" / "report.json").read_text())
    assert report["passed"] and report["model"]["wave_generator_loading"] == "prescribed"


def test_bad_material_exits_2_without_output(tmp_path):
    case = tmp_path / "bad.toml"
    case.write_text(SMALL.read_text().replace("yield_strength_mpa = 835.0", "yield_strength_mpa = -5.0"))
    proc = subprocess.run([sys.executable, "-m", "verify.cli", "verify", str(case), "--out", str(tmp_path / "r")],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2
    assert "material.yield_strength_mpa" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "r" / "small_m03_z100").exists()


@pytest.mark.slow
def test_seed_case_end_to_end(tmp_path):
    code = main(["verify", str(SEED), "--out", str(tmp_path), "--quiet"])
    report = json.loads((tmp_path / "seed_m03_z170" / "report.json").read_text())
    assert code == (0 if report["passed"] else 1)
    assert report["contact"]["residuals"]["max_penetration"] < 1e-6
    assert 0 in report["teeth_in_contact_fe"]


@pytest.mark.slow
def test_refine_reports_the_change(tmp_path):
    code = main(["verify", str(SMALL), "--refine", "--out", str(tmp_path), "--quiet"])
    report = json.loads((tmp_path / "small_m03_z100" / "report.json").read_text())
    ref = report["refinement"]
    assert code in (0, 1) and ref["fine_dof"] > report["model"]["dof"]
    assert ref["max_von_mises_fine_mpa"] == pytest.approx(report["max_von_mises_mpa"] * (1 + ref["max_von_mises_change_rel"]))
    assert "Discretization uncertainty" in (tmp_path / "small_m03_z100" / "report.md").read_text()
