"""Input errors shared by every stage that reads a case file.

`InputError` carries the offending field, its value and what is allowed, so the
command line can print one clear line and exit with code 2.
"""
from __future__ import annotations


class InputError(ValueError):
    """Bad user input: ``field`` (dotted key path), ``value`` and ``allowed`` (text)."""

    def __init__(self, field: str, value: object, allowed: str) -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r}: {allowed}")


class DesignError(ValueError):
    """A geometrically impossible design (pointed teeth, undercut, interference...)."""
