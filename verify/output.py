"""Atomic result folders: results/<name>/ is replaced only once everything is written.

`ResultFolder` stages files in a sibling folder `.<name>.staging-<pid>`, pre-filled with
hard links to the files already in results/<name>/ (outputs of other commands survive),
and on success swaps it in with two renames. On an exception the staging folder is
removed and results/<name>/ is left as it was.
"""
from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any


class ResultFolder:
    """Context manager; `path(name)` gives a staging file path safe to write."""

    def __init__(self, root: str | Path, name: str) -> None:
        self.final = Path(root) / name
        self.staging = Path(root) / f".{name}.staging-{os.getpid()}"
        self.written: list[str] = []

    def __enter__(self) -> "ResultFolder":
        if self.staging.exists():
            shutil.rmtree(self.staging)
        self.staging.mkdir(parents=True)
        if self.final.is_dir():
            for item in self.final.iterdir():
                if item.is_file():
                    os.link(item, self.staging / item.name)
        return self

    def path(self, filename: str) -> Path:
        """Staging path for `filename`; an inherited hard link is removed first."""
        target = self.staging / filename
        if target.exists():
            target.unlink()
        self.written.append(filename)
        return target

    def write_text(self, filename: str, text: str) -> Path:
        target = self.path(filename)
        target.write_text(text, encoding="utf-8")
        return target

    def write_json(self, filename: str, data: Any) -> Path:
        return self.write_text(filename, json.dumps(data, indent=2) + "\n")

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            return
        old = self.final.with_name(f".{self.final.name}.old-{os.getpid()}")
        if self.final.exists():
            self.final.rename(old)
        self.staging.rename(self.final)
        if old.exists():
            shutil.rmtree(old)
