"""[mesh] options and impossible geometry give clear InputErrors naming the key."""

from __future__ import annotations

import dataclasses
import json
from types import SimpleNamespace

import numpy as np
import pytest

from gear.errors import InputError
from gear.profile import flexspline_section
from mesh import ExtentKind, MeshOptions, WidthKind, plan_mesh
from mesh.assemble import Extent
from mesh.outline import build_outline
from verify.case import read_case


@pytest.mark.parametrize("table, field", [
    ({"sise_tooth_mm": 0.05}, "mesh.sise_tooth_mm"),
    ({"extent": "octant"}, "mesh.extent"),
    ({"width": "half"}, "mesh.width"),
    ({"size_tooth_mm": -0.01}, "mesh.size_tooth_mm"),
    ({"size_rim_mm": "fine"}, "mesh.size_rim_mm"),
    ({"sector_deg": 400.0}, "mesh.sector_deg"),
    ({"envelope_um": 0.0}, "mesh.envelope_um"),
    ({"num_opt_iter": 2.5}, "mesh.num_opt_iter"),
    ({"min_scaled_jacobian": 1.5}, "mesh.min_scaled_jacobian"),
])
def test_bad_keys_and_values(table, field):
    with pytest.raises(InputError) as err:
        MeshOptions.from_table(table)
    assert err.value.field == field
    assert field in str(err.value) and "\n" not in str(err.value)


def test_unknown_key_lists_the_allowed_keys():
    with pytest.raises(InputError, match="allowed: extent, sector_deg, width"):
        MeshOptions.from_table({"extnet": "full"})


def test_options_are_typed_and_checked_on_construction():
    opts = MeshOptions.from_table({"extent": "half", "width": "full", "sector_deg": 12})
    assert opts.extent is ExtentKind.HALF and opts.extent == "half" and opts.width is WidthKind.FULL
    assert isinstance(opts.sector_deg, float)
    assert dataclasses.replace(opts, extent=ExtentKind.QUARTER).extent == "quarter"
    with pytest.raises(InputError, match="mesh.extent"):
        dataclasses.replace(opts, extent="octant")
    assert MeshOptions.from_table(MeshOptions(width="full").to_table()) == MeshOptions(width="full")


def test_defaults_scale_with_the_module():
    r = MeshOptions().resolved(0.3, 5.0)
    assert (r.extent, r.width_mm, r.size_tooth_mm, r.size_rim_mm) == ("quarter", 0.15, 0.06, 0.15)
    assert r.envelope_um == pytest.approx(2.0)
    r = MeshOptions(width="full").resolved(1.0, 10.0)
    assert (r.width, r.width_mm, r.size_tooth_mm, r.size_rim_mm) == ("full", 10.0, 0.2, 0.5)


def test_sizes_checked_against_the_geometry(seed_section):
    with pytest.raises(InputError, match="mesh.size_rim_mm"):
        plan_mesh(seed_section, MeshOptions(size_rim_mm=0.4))  # rim 0.6 mm: fewer than 2 elements
    with pytest.raises(InputError, match="mesh.size_rim_mm"):
        plan_mesh(seed_section, MeshOptions(size_tooth_mm=0.1, size_rim_mm=0.08))
    with pytest.raises(InputError, match="mesh.slice_mm"):
        plan_mesh(seed_section, MeshOptions(slice_mm=6.0))


def test_case_file_mesh_table(tmp_path, seed_case):
    text = seed_case.path.read_text() if seed_case.path else None
    assert text is not None
    text = text.split("\n[mesh]")[0]               # the seed's own [mesh] table is replaced
    good = tmp_path / "good.toml"
    good.write_text(text + '\n[mesh]\nextent = "sector"\nsector_deg = 10.0\n')
    case = read_case(good)
    plan = plan_mesh(flexspline_section(case.design), case.mesh, name=case.name)
    assert plan.extent.j1 - plan.extent.j0 == 10 and plan.options.extent == "sector"
    assert plan.extent.kind is ExtentKind.SECTOR and plan.name == "seed_m03_z170"
    bad = tmp_path / "bad.toml"
    bad.write_text(text + '\n[mesh]\nextnet = "full"\n')
    with pytest.raises(InputError, match="mesh.extnet"):
        read_case(bad)


def test_extents():
    assert Extent.from_options("quarter", 0, 170) == Extent(0, 85, 170, False, ExtentKind.QUARTER)
    assert Extent.from_options("half", 0, 170) == Extent(0, 170, 170, False, ExtentKind.HALF)
    assert Extent.from_options("full", 0, 170) == Extent(0, 340, 170, True, ExtentKind.FULL)
    sector = Extent.from_options(ExtentKind.SECTOR, 30.0, 170)
    assert sector == Extent(-14, 14, 170, False, ExtentKind.SECTOR)
    assert Extent.from_dict(sector.to_dict()) == sector and sector.to_dict()["kind"] == "sector"
    with pytest.raises(InputError, match="mesh.extent"):
        Extent.from_options("quarter", 0, 171)
    with pytest.raises(InputError, match="mesh.sector_deg"):
        Extent.from_options("sector", 359.9, 170)


@pytest.mark.parametrize("rim", [0.0, -0.1])
def test_rim_thickness_not_positive(seed_case, rim):
    design = dataclasses.replace(seed_case.design, rim_thickness_mm=rim)
    with pytest.raises(InputError, match="rim thickness"):
        plan_mesh(flexspline_section(design), MeshOptions())


def test_teeth_overlapping_the_bore(seed_case):
    sec = flexspline_section(seed_case.design)
    # bore between the real root and a (wrongly) higher nominal root radius
    fake = SimpleNamespace(pitch_angle_rad=sec.pitch_angle_rad, r_tip_mm=sec.r_tip_mm,
                           r_root_mm=sec.r_root_mm + 0.2, r_bore_mm=sec.r_root_mm + 0.05,
                           half_pitch_curves=sec.half_pitch_curves)
    with pytest.raises(InputError, match="overlap the bore"):
        build_outline(fake)


def test_report_carries_the_typed_extent_and_width(sector, sector_options, seed_section, mesh_cache):
    from mesh import build_flexspline_mesh

    _, report, plan = sector
    assert report.extent == plan.extent and report.extent.kind is ExtentKind.SECTOR
    assert report.width is WidthKind.SLICE and report.plane_strain
    d = report.to_dict()
    assert (d["extent"], d["width"], d["plane_strain"]) == ("sector", "slice", True)
    assert d["extent_range"] == plan.extent.to_dict()
    assert type(report).from_dict(d).to_dict() == d
    # a mesh cached before the kinds were recorded: the same mesh, the kinds from the plan
    path = next(mesh_cache.glob(f"mesh-{plan.mesh_key[:32]}.npz"))
    arrays = dict(np.load(path))
    old = {k: v for k, v in d.items() if k not in ("extent_range", "width", "plane_strain")}
    arrays["report"] = np.array(json.dumps(old))
    np.savez(path, **arrays)
    again, loaded = build_flexspline_mesh(seed_section, MeshOptions.from_table(sector_options),
                                          name="seed", cache_dir=mesh_cache)
    assert loaded.cached and loaded.extent == plan.extent and loaded.width is WidthKind.SLICE
    assert np.array_equal(again.points, sector[0].points)
