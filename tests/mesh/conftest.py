"""Shared fixtures of the mesh tests: the seed case and a small cached sector mesh.

The half-pitch piece is tetrahedralised once per session (pytetwild runs are
not reproducible, so every test sees the same piece through the cache).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from gear.profile import flexspline_section
from verify.case import read_case

SEED = Path(__file__).resolve().parents[2] / "cases" / "seed_m03_z170.toml"
SECTOR = {"extent": "sector", "sector_deg": 6.0, "fine_sector_deg": 2.2}
"""Six half pitches (-3h .. 3h): teeth -1, 0, 1, both flank sides, both cut planes; graded:
the two half pitches of tooth 0 fine, the others coarse (both sides of two zone interfaces)."""


@pytest.fixture(scope="session")
def sector_options() -> dict:
    return dict(SECTOR)


@pytest.fixture(scope="session")
def seed_case():
    """The seed case (`verify.case.Case`: design, [mesh] options...)."""
    return read_case(SEED)


@pytest.fixture(scope="session")
def seed_section(seed_case):
    """The seed design's flexspline section, the input of the mesh stage."""
    return flexspline_section(seed_case.design)


@pytest.fixture(scope="session")
def mesh_cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("mesh_cache")


@pytest.fixture(scope="session")
def sector(seed_section, mesh_cache):
    """(TetMesh, MeshReport, MeshPlan) of the seed case's 6-degree sector."""
    from mesh import MeshOptions, build_flexspline_mesh, plan_mesh

    options = MeshOptions.from_table(SECTOR)
    mesh, report = build_flexspline_mesh(seed_section, options, name="seed", cache_dir=mesh_cache)
    return mesh, report, plan_mesh(seed_section, options, name="seed")
