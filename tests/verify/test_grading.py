"""The graded verification mesh: its fine zone from the gap model, and the same answer as the
ring meshed fine all round."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from common.errors import InputError
from gear.gap import MeshingPair, gap_analysis
from verify.case import read_case
from verify.grading import FINE_CLEARANCE_MM, coarse_contact_findings, engaged_sector_deg, graded_mesh_options

from .conftest import ROOT, SMALL


@pytest.fixture(scope="module")
def seed():
    case = read_case(ROOT / "cases" / "seed_m03_z170.toml")
    return case, gap_analysis(case.design, case.gap.positions, MeshingPair.from_design(case.design))


def test_fine_zone_covers_the_negative_clearance_and_two_pitches(seed):
    case, gap = seed
    sector = engaged_sector_deg(gap, 170)
    reach = np.degrees(gap.phi_rad[gap.clearance_mm < FINE_CLEARANCE_MM].max())
    negative = np.degrees(gap.phi_rad[gap.clearance_mm < 0.0].max())
    assert sector == pytest.approx(2.0 * (reach + 2 * 360.0 / 170))
    assert 0.5 * sector > negative + 2 * 360.0 / 170 and 45.0 < sector < 60.0   # seed: 51 deg


def test_case_setting_and_fatigue_decide_the_grading(seed):
    case, gap = seed
    auto = graded_mesh_options(case.mesh, gap, 170, fatigue=False)
    assert auto.fine_sector_deg == pytest.approx(engaged_sector_deg(gap, 170))
    own = dataclasses.replace(case.mesh, fine_sector_deg=30.0)
    assert graded_mesh_options(own, gap, 170, fatigue=False).fine_sector_deg == 30.0
    assert graded_mesh_options(case.mesh, gap, 170, fatigue=True).fine_sector_deg is None
    with pytest.raises(InputError, match="mesh.fine_sector_deg.*periodic by tooth pitches"):
        graded_mesh_options(own, gap, 170, fatigue=True)


def test_contact_on_a_coarse_tooth_is_reported():
    forces = {0: 100.0, 1: 80.0, 9: 3.0, 10: 1e-9}
    (finding,) = coarse_contact_findings(forces, coarse_teeth={9, 10, 11})
    assert finding.check == "contact_on_coarse_teeth" and "[9]" in finding.message
    assert coarse_contact_findings(forces, coarse_teeth={10, 11}) == []


@pytest.mark.slow
def test_graded_ring_gives_the_answer_of_the_ring_meshed_fine_all_round(tmp_path, seed_cache):
    """The small case on its bearing, one level: the graded ring and the uniform ring share the
    fine piece (the same cache), so the engaged teeth have the same mesh; tooth forces, the
    maximum stress and the bulk mechanisms agree within 1 %."""
    from verify.run import run_verification, verification_mesh_options
    from verify.mechanisms import BULK_MECHANISMS
    from verify.verdict import level_mechanisms

    seed_cache(tmp_path)
    case = read_case(SMALL)
    graded = verification_mesh_options(case, 1, None)
    runs = [run_verification(case, mesh_options=options, cache_dir=tmp_path / ".cache")
            for options in (graded, dataclasses.replace(graded, fine_sector_deg=360.0))]
    assert runs[0].mesh.n_cells < 0.9 * runs[1].mesh.n_cells
    forces = [{r.tooth: r.contact_force_n for r in run.critical.teeth} for run in runs]
    largest = max(forces[1].values())
    for tooth, f in forces[1].items():
        if f > 0.01 * largest:
            assert forces[0][tooth] == pytest.approx(f, rel=1e-2), tooth
    assert runs[0].summary.max_nodal_mpa == pytest.approx(runs[1].summary.max_nodal_mpa, rel=1e-2)
    bulk = [{m.mechanism: m.von_mises_mpa for m in level_mechanisms(run) if m.mechanism in BULK_MECHANISMS}
            for run in runs]
    for name in BULK_MECHANISMS:
        assert bulk[0][name] == pytest.approx(bulk[1][name], rel=1e-2), name
