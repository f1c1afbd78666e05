"""Shared fixtures of the gear tests: the seed case and its meshing pair."""
from __future__ import annotations

from pathlib import Path

import pytest

from gear.case import read_case
from gear.gap import MeshingPair

ROOT = Path(__file__).resolve().parents[2]
SEED = ROOT / "cases" / "seed_m03_z170.toml"


@pytest.fixture(scope="session")
def seed_case():
    return read_case(SEED)


@pytest.fixture(scope="session")
def seed_design(seed_case):
    return seed_case.design


@pytest.fixture(scope="session")
def seed_pair(seed_design):
    return MeshingPair.from_design(seed_design)
