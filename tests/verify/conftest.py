"""Shared fixtures of the verify tests."""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "cases" / "small_m03_z100.toml"
DATA = Path(__file__).parent / "data"


def _seed_cache(out: Path, variant: str = "", case_file: Path = SMALL) -> bool:
    """Put the shipped half-pitch pieces of the small case (the fine one and the coarse one of
    its graded ring) into the cache, so that CI runs on a known mesh (pytetwild is not
    reproducible). Used only while their cache keys (geometry, mesh options, mesher and
    pytetwild versions) still match; otherwise new pieces are made. `variant` picks another
    shipped fine piece of the same key (a suffix of its file name); `case_file` a variant of
    the small case with other mesh options (its pieces are shipped under their own keys);
    returns whether a shipped fine piece was used."""
    from gear.profile import flexspline_section
    from mesh import plan_mesh
    from verify.case import read_case
    from verify.run import verification_mesh_options

    case = read_case(case_file)
    plan = plan_mesh(flexspline_section(case.design), verification_mesh_options(case, 1, None))
    (out / ".cache").mkdir(parents=True, exist_ok=True)
    coarse = DATA / f"small_m03_z100-piece-{plan.coarse_piece_key[:32]}-coarse.npz"
    if coarse.exists():
        shutil.copy(coarse, out / ".cache" / f"piece-{plan.coarse_piece_key[:32]}.npz")
    shipped = DATA / f"small_m03_z100-piece-{plan.piece_key[:32]}{variant}.npz"
    if not shipped.exists():
        return False
    shutil.copy(shipped, out / ".cache" / f"piece-{plan.piece_key[:32]}.npz")
    return True


@pytest.fixture(scope="session")
def seed_cache():
    """The function that seeds an output folder's cache with the shipped piece."""
    return _seed_cache
