"""Errors of the meshing stage."""

from __future__ import annotations


class MeshQualityError(RuntimeError):
    """A mesh that would be invalid for FE: inverted, degenerate or folded elements."""
