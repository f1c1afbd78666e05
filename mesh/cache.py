"""On-disk cache of meshes (.npz), keyed by a hash of everything that shapes them.

The key is the SHA-256 of a canonical JSON text of the geometry (radii,
tooth count, the outline sampled at fixed parameters, so a change inside
gear/'s curves also changes it), the resolved mesh options and the versions
of the mesher and of pytetwild.  Files are written to a temporary name in the
cache directory and renamed, so a reader never sees half a file.
"""

from __future__ import annotations

import hashlib
import json
from importlib.metadata import version
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from fe.mesh import TetMesh

from .atomic import atomic_path
from .outline import HalfPitchOutline

MESHER_VERSION = "2"
"""Bump when a code change alters the meshes, to invalidate old cache entries."""

_FINGERPRINT_SAMPLES = np.linspace(0.0, 1.0, 17)


def geometry_fingerprint(outline: HalfPitchOutline, teeth: int) -> dict[str, Any]:
    """JSON-ready description of the exact section: radii, teeth, sampled curves (mm)."""
    return {
        "teeth": int(teeth),
        "r_bore_mm": outline.r_bore_mm, "r_root_mm": outline.r_root_mm,
        "r_tip_mm": outline.r_tip_mm,
        "curves": [[c.kind, np.round(c.evaluate(_FINGERPRINT_SAMPLES), 12).tolist()]
                   for c in outline.curves],
    }


def cache_key(payload: Mapping[str, Any]) -> str:
    """Hex SHA-256 of the canonical JSON of ``payload`` plus the code versions."""
    full = {"payload": payload, "mesher": MESHER_VERSION, "pytetwild": version("pytetwild")}
    text = json.dumps(full, sort_keys=True, separators=(",", ":"), default=float)
    return hashlib.sha256(text.encode()).hexdigest()


def load_arrays(path: Path) -> dict[str, np.ndarray] | None:
    """Arrays of a cached .npz, or None if it is absent or unreadable."""
    try:
        with np.load(path, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError):
        return None


def save_arrays(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    """Write arrays to ``path`` (.npz) atomically: temporary file, then rename."""
    with atomic_path(path) as tmp:
        np.savez(tmp, **arrays)


def mesh_to_arrays(mesh: TetMesh) -> dict[str, np.ndarray]:
    """Flatten a fe.TetMesh into named arrays: points, cells, face:*, point:*, cell:*."""
    arrays = {"points": mesh.points, "cells": mesh.cells}
    arrays.update({f"face:{k}": v for k, v in mesh.face_tags.items()})
    arrays.update({f"point:{k}": v for k, v in mesh.point_tags.items()})
    arrays.update({f"cell:{k}": v for k, v in mesh.cell_data.items()})
    return arrays


def mesh_from_arrays(arrays: Mapping[str, np.ndarray]) -> TetMesh:
    """Inverse of :func:`mesh_to_arrays`."""

    def group(prefix: str) -> dict[str, np.ndarray]:
        return {k[len(prefix):]: v for k, v in arrays.items() if k.startswith(prefix)}

    return TetMesh(arrays["points"], arrays["cells"], group("face:"), group("point:"),
                   group("cell:"))
