"""Exceptions raised by :mod:`fe`.

Every input check raises :class:`FEInputError` naming the offending field, the value
received and what is allowed, so that callers never see a deep numpy traceback.
"""
from __future__ import annotations

from typing import Any


class FEError(Exception):
    """Base class of all errors raised by :mod:`fe`."""


class FEInputError(FEError, ValueError):
    """Bad input: names the field, the value received and what is allowed."""

    def __init__(self, field: str, value: Any, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        text = repr(value)
        if len(text) > 200:
            text = text[:200] + "..."
        super().__init__(f"{field}: got {text}; allowed: {allowed}")


class FEMemoryError(FEError, MemoryError):
    """A solve would not fit in the available memory."""

    def __init__(self, estimate_bytes: float, available_bytes: float, advice: str):
        self.estimate_bytes = float(estimate_bytes)
        self.available_bytes = float(available_bytes)
        super().__init__(
            f"estimated memory {estimate_bytes / 2**30:.2f} GiB exceeds the available "
            f"{available_bytes / 2**30:.2f} GiB; {advice}"
        )


class FESolverError(FEError, RuntimeError):
    """A linear solver failed (singular matrix, no convergence, backend error)."""
