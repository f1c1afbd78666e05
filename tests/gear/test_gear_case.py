"""Case files: validation messages, the article's rule, round trip; design checks."""
from __future__ import annotations

import tomllib

import pytest

from gear.case import case_to_toml, parse_case, read_case
from gear.checks import design_findings
from gear.errors import InputError

from pathlib import Path

SEED = Path(__file__).resolve().parents[2] / "cases" / "seed_m03_z170.toml"


def _raw():
    return tomllib.loads(SEED.read_text())


def _expect(raw, field):
    with pytest.raises(InputError) as info:
        parse_case(raw)
    assert info.value.field == field
    return str(info.value)


def test_unknown_keys_and_sections_are_named():
    raw = _raw()
    raw["gear"]["modul_mm"] = 0.3
    assert "unknown key" in _expect(raw, "gear.modul_mm")
    raw = _raw()
    raw["gear"]["flexspline"]["profile_shif"] = 1.0
    _expect(raw, "gear.flexspline.profile_shif")
    raw = _raw()
    raw["wavegen"] = {}
    _expect(raw, "wavegen")


def test_out_of_range_and_wrong_types_are_named():
    raw = _raw()
    raw["gear"]["module_mm"] = -0.3
    assert "> 0" in _expect(raw, "gear.module_mm")
    raw = _raw()
    raw["wave_generator"]["shape"] = "oval"
    assert "cosine" in _expect(raw, "wave_generator.shape")
    raw = _raw()
    raw["gear"]["teeth_flexspline"] = 170.5
    _expect(raw, "gear.teeth_flexspline")
    raw = _raw()
    del raw["flexspline"]["rim_thickness_mm"]
    assert "required" in _expect(raw, "flexspline.rim_thickness_mm")
    raw = _raw()
    raw["flexspline"]["rim_thickness_mm"] = 0.0
    _expect(raw, "flexspline.rim_thickness_mm")


def test_tooth_count_difference_must_be_a_multiple_of_the_wave_number():
    raw = _raw()
    raw["gear"]["teeth_circular"] = 173
    assert "multiple" in _expect(raw, "gear.teeth_circular")


def test_auto_profile_shift_is_the_article_table_value():
    raw = _raw()
    raw["gear"]["flexspline"]["profile_shift"] = "auto"
    case = parse_case(raw)
    assert case.design.flexspline.profile_shift == pytest.approx(3.2684, abs=5e-5)
    assert case.design.xi_f == pytest.approx(3.375, abs=5e-4)        # the table's final value


def test_case_round_trip(seed_case, tmp_path):
    text = case_to_toml(seed_case, "copy", 0.12)
    path = tmp_path / "copy.toml"
    path.write_text(text)
    back = read_case(path)
    assert back.name == "copy"
    assert back.design.shift_correction == 0.12
    assert back.design.flexspline == seed_case.design.flexspline
    assert back.sections == seed_case.sections


def test_seed_design_checks(seed_design):
    findings = design_findings(seed_design)
    assert [f.severity for f in findings] == ["warning"]
    assert findings[0].check == "tip_interference_fillet"


def test_radial_interference_at_the_minor_axis_is_an_error(seed_design):
    import dataclasses
    small_wave = dataclasses.replace(seed_design, radial_deformation_mm=0.1)
    checks = {f.check: f.severity for f in design_findings(small_wave)}
    assert checks["radial_interference_minor_axis"] == "error"
