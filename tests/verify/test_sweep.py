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
