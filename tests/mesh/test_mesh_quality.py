"""Quality measures on known tetrahedra and the quality gate's errors."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from fe.elements import TET_EDGES
from mesh import MeshQualityError
from mesh.piece import check_quality
from mesh.quality import dihedral_angles_deg, p2_jacobian_ratio, p2_volume, scaled_jacobian

REGULAR = np.array([[1, 1, 1], [-1, 1, -1], [1, -1, -1], [-1, -1, 1]], dtype=float)  # positive


def _p2(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mid = 0.5 * (corners[TET_EDGES[:, 0]] + corners[TET_EDGES[:, 1]])
    return np.vstack([corners, mid]), np.arange(10)[None, :]


def test_regular_tetrahedron():
    cells = np.array([[0, 1, 2, 3]])
    assert scaled_jacobian(REGULAR, cells)[0] == pytest.approx(1.0)
    assert np.allclose(dihedral_angles_deg(REGULAR, cells), np.degrees(np.arccos(1 / 3)))
    points, cells10 = _p2(REGULAR)
    assert p2_volume(points, cells10) == pytest.approx(8.0 / 3.0)  # cube 8 minus 4 corners
    assert p2_jacobian_ratio(points, cells10)[0] == pytest.approx(1.0)


def test_curved_volume_is_exact():
    # unit right tetrahedron with the midside node of edge 12 pushed out by d along (1, 1, 0)
    corners = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    points, cells = _p2(corners)
    d = 0.05
    points[5] += d * np.array([1, 1, 0]) / np.sqrt(2)
    # bulge volume: int 4 L1 L2 (d n) . dA over the face 123 = (d/sqrt2)(1,1,0).(1,1,1)/2 * 1/3
    expected = 1 / 6 + (d / np.sqrt(2)) * 2 / 2 / 3
    assert p2_volume(points, cells) == pytest.approx(expected, rel=1e-12)


def test_gate_rejects_flat_and_inverted_elements():
    flat = REGULAR.copy()
    centre = REGULAR[:3].mean(axis=0)
    flat[3] = centre + 0.01 * (REGULAR[3] - centre)  # positive but nearly flat
    assert 0.0 < scaled_jacobian(flat, np.array([[0, 1, 2, 3]]))[0] < 0.1
    with pytest.raises(MeshQualityError, match="scaled Jacobian"):
        check_quality(flat, np.array([[0, 1, 2, 3]]), 0.1, "test")
    with pytest.raises(MeshQualityError, match="scaled Jacobian"):
        check_quality(REGULAR, np.array([[0, 2, 1, 3]]), 0.1, "test")
    points, cells = _p2(REGULAR)
    points[4] = points[2]  # midside node of edge 01 thrown onto corner 2: folded map
    with pytest.raises(MeshQualityError, match="det J"):
        check_quality(points, cells, 0.1, "test")


def test_piece_is_retried_with_more_optimisation(monkeypatch, caplog):
    """A piece below the quality gate is made again with more optimisation passes and a tighter
    envelope each time (pytetwild gave the same mesh again with the same envelope)."""
    import mesh.piece as piece_module
    from mesh import MeshOptions

    calls, envelopes = [], []

    def fake_attempt(outline, opts, num_opt_iter, envelope_um, t_start):
        calls.append(num_opt_iter)
        envelopes.append(envelope_um)
        if len(calls) == 1:
            raise MeshQualityError("half-pitch piece: 1 element with scaled Jacobian below 0.1")
        return "piece"

    monkeypatch.setattr(piece_module, "_attempt", fake_attempt)
    opts = MeshOptions(num_opt_iter=20).resolved(0.3, 5.0)
    monkeypatch.setattr(logging.getLogger("swg"), "propagate", True)   # even after progress.configure
    with caplog.at_level(logging.INFO, logger="swg.mesh"):
        assert piece_module.build_piece(None, opts) == "piece"
    assert calls == [20, 20 * piece_module.RETRY_OPT_FACTOR]
    assert envelopes == pytest.approx([opts.envelope_um, opts.envelope_um * piece_module.RETRY_ENVELOPE_FACTOR])
    assert {r.name for r in caplog.records} == {"swg.mesh"}
    assert any("retry 1/" in r.getMessage() for r in caplog.records)

    calls.clear()

    def always_bad(outline, opts, num_opt_iter, envelope_um, t_start):
        calls.append(envelope_um)
        raise MeshQualityError("bad")

    monkeypatch.setattr(piece_module, "_attempt", always_bad)
    with pytest.raises(MeshQualityError):
        piece_module.build_piece(None, opts)
    assert len(calls) == 1 + piece_module.RETRIES and len(set(calls)) == len(calls)      # each a new envelope
