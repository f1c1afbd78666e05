"""[material], [checks], [verify] validation and the strain recovery of the VTU output."""
from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

import fe
from fe.contact import RowKind
from fe.solvers import Solver
from gear.errors import InputError
from gear.profile import flexspline_section
from verify.case import parse_case, read_case
from verify.settings import LevelStart, VerifyOptions, WaveGeneratorModel
from verify.verify_command import strain_from_stress

SEED = Path(__file__).resolve().parents[2] / "cases" / "seed_m03_z170.toml"


def _settings(**sections):
    raw = tomllib.loads(SEED.read_text())
    for name, table in sections.items():
        raw.setdefault(name, {}).update(table)
    return parse_case(raw).settings


def test_seed_settings():
    s = _settings()
    assert s.material.yield_strength_mpa == 835.0 and s.material.youngs_modulus_mpa == 206000.0
    # the seed runs on its flexible bearing, which is also the default of a case without the key
    assert s.wave_generator is WaveGeneratorModel.BEARING and s.min_yield_margin == 0.5
    assert VerifyOptions.from_table({}).wave_generator is WaveGeneratorModel.BEARING and s.solver is Solver.AUTO
    assert s.contact_constraint is RowKind.NODAL and s.level_start is LevelStart.COLD
    assert s.rounding_rows is True and _settings(verify={"rounding_rows": False}).rounding_rows is False
    with pytest.raises(InputError, match="verify.rounding_rows"):
        _settings(verify={"rounding_rows": "yes"})


def test_enums_from_their_strings():
    s = _settings(verify={"wave_generator": "prescribed", "solver": "amg-cg", "contact_constraint": "weighted",
                          "level_start": "previous_level"})
    assert (s.wave_generator, s.solver, s.contact_constraint, s.level_start) == (
        WaveGeneratorModel.PRESCRIBED, Solver.AMG_CG, RowKind.WEIGHTED, LevelStart.PREVIOUS_LEVEL)
    with pytest.raises(InputError, match="verify.solver"):
        _settings(verify={"solver": "umfpack"})
    with pytest.raises(InputError, match="verify.level_start"):
        _settings(verify={"level_start": "warm"})


def test_fe_check_needs_a_material():
    raw = tomllib.loads(SEED.read_text())
    del raw["material"]
    case = parse_case(raw)                                # fine for gap, correct and mesh
    assert case.material is None
    with pytest.raises(InputError, match="material"):
        _ = case.settings
    raw["material"] = {"youngs_modulus_mpa": 206000.0}    # a [material] present must be complete
    with pytest.raises(InputError, match="material.poisson_ratio"):
        parse_case(raw)


@pytest.mark.parametrize("sections, field", [
    ({"material": {"yield_mpa": 1.0}}, "material.yield_mpa"),
    ({"material": {"poisson_ratio": 0.5}}, "material.poisson_ratio"),
    ({"material": {"ultimate_strength_mpa": 500.0}}, "material.ultimate_strength_mpa"),
    ({"verify": {"wave_generator": "magic"}}, "verify.wave_generator"),
    ({"checks": {"min_margin": 0.1}}, "checks.min_margin"),
    ({"verify": {"wave_generator": "winkler", "bearing_modulus_mpa_per_mm": -5.0}},
     "verify.bearing_modulus_mpa_per_mm"),
    ({"verify": {"wave_generator": "prescribed", "bearing_modulus_mpa_per_mm": 1000.0}},
     "verify.bearing_modulus_mpa_per_mm"),
    ({"verify": {"wave_generator": "bearing", "bearing_modulus_mpa_per_mm": 1000.0}},
     "verify.bearing_modulus_mpa_per_mm"),
    ({"verify": {"wave_generator": "winkler"}}, "verify.bearing_modulus_mpa_per_mm"),
    ({"verify": {"wave_generator": "cam"}}, "verify.wave_generator"),      # the old name: rigid_cam or winkler
])
def test_bad_settings_name_the_key(sections, field):
    with pytest.raises(InputError) as info:
        _settings(**sections)
    assert info.value.field == field


def test_strain_from_stress_inverts_hooke():
    rng = np.random.default_rng(0)
    eps = rng.normal(size=(20, 3, 3)) * 1e-3
    eps = 0.5 * (eps + eps.transpose(0, 2, 1))
    sigma = fe.Material(206000.0, 0.3).stress(eps)
    assert np.allclose(strain_from_stress(sigma, 206000.0, 0.3), eps, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("path", sorted((SEED.parent).glob("*.toml")), ids=lambda p: p.stem)
def test_every_shipped_case_is_valid(path):
    from mesh import plan_mesh

    case = read_case(path)
    settings = case.settings
    plan_mesh(flexspline_section(case.design), case.mesh)   # geometry and [mesh] options resolve
    assert settings.material.yield_strength_mpa > 0 and case.name == path.stem


def test_winkler_variant_of_the_seed():
    case = read_case(SEED.parent / "seed_m03_z170_winkler.toml")
    s = case.settings
    assert s.wave_generator is WaveGeneratorModel.WINKLER
    assert s.bearing_modulus_mpa_per_mm == 1000.0 and s.material.fatigue_limit_mpa == 480.0
    assert case.design.circular_spline.tip_rounding_coef == 0.3
