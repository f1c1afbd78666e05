"""`swg sweep`: grid of candidates, table and plots, key errors (gap-only: fast)."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from gear.errors import InputError
from verify.cli import main
from verify.sweep import parse_vary

SEED = Path(__file__).resolve().parents[2] / "cases" / "seed_m03_z170.toml"


def test_gap_only_grid(tmp_path, capsys):
    code = main(["sweep", str(SEED), "--vary", "gear.flexspline.shift_correction=0.09:0.13:3",
                 "--vary", "wave_generator.radial_deformation_mm=0.29:0.31:2", "--gap-only",
                 "--workers", "2", "--out", str(tmp_path)])
    assert code == 0
    folder = tmp_path / "seed_m03_z170"
    data = json.loads((folder / "sweep.json").read_text())
    rows = data["rows"]
    assert len(rows) == 6
    assert sorted({round(r["gear.flexspline.shift_correction"], 12) for r in rows}) == [0.09, 0.11, 0.13]
    # the correction lowers H_min at fixed w0 (the sweep reproduces the single-case model)
    at_030 = sorted((r["gear.flexspline.shift_correction"], r["h_min_mm"]) for r in rows
                    if r["wave_generator.radial_deformation_mm"] == 0.29)
    assert at_030[0][1] > at_030[1][1] > at_030[2][1]
    assert (folder / "sweep.png").stat().st_size > 1000
    assert (folder / "sweep.csv").read_text().count("\n") == 7


@pytest.mark.parametrize("text", ["gear.module_mm", "x=1:2", "x=a:b:3", "x=1:2:0"])
def test_bad_vary_spec(text):
    with pytest.raises(InputError):
        parse_vary(text)


def test_out_of_range_value_names_the_key(tmp_path, capsys):
    code = main(["sweep", str(SEED), "--vary", "gear.module_mm=-1:0.3:2", "--gap-only", "--out", str(tmp_path)])
    assert code == 2
    assert "gear.module_mm" in capsys.readouterr().err


@pytest.mark.slow
def test_bearing_sweep_rows_carry_the_governing_check_and_ball_loads(tmp_path, seed_cache):
    """Two ball counts of the small case (20 and 22) on one mesh level (the shipped mesh; with 16
    balls its circular-spline stage does not converge, README limitations): each row names
    its governing mechanism, says it has one level and no error bar, and the fewer balls carry
    the larger peak ball load."""
    small = Path(__file__).resolve().parents[2] / "cases" / "small_m03_z100.toml"
    case = tmp_path / "small_balls.toml"
    case.write_text(small.read_text().replace("[flexspline]", "[wave_generator.bearing]\nball_count = 22\n\n"
                                              "[flexspline]"))
    seed_cache(tmp_path)
    code = main(["sweep", str(case), "--vary", "wave_generator.bearing.ball_count=20:22:2", "--workers", "1",
                 "--out", str(tmp_path)])
    folder = tmp_path / "small_m03_z100"
    rows = json.loads((folder / "sweep.json").read_text())["rows"]
    assert code == 0 and all("error" not in r for r in rows), rows
    assert [r["levels"] for r in rows] == [1, 1] and all(r["governing_error_mpa"] is None for r in rows)
    assert all(r["governing"] and r["governing_von_mises_mpa"] > 0.0 for r in rows)
    few, many = sorted(rows, key=lambda r: r["wave_generator.bearing.ball_count"])
    assert few["max_ball_load_n"] > many["max_ball_load_n"] > 0.0
    assert "no error bar" in (folder / "sweep.md").read_text()
