"""Progress lines on stderr for the long meshing steps."""

from __future__ import annotations

import sys
import time
from contextlib import contextmanager
from typing import Iterator


class Progress:
    """Prints ``[mesh] step ...`` and ``[mesh] step done in 1.2 s`` to stderr when enabled."""

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled

    def say(self, message: str) -> None:
        if self.enabled:
            print(f"[mesh] {message}", file=sys.stderr, flush=True)

    @contextmanager
    def step(self, message: str) -> Iterator[None]:
        """Announce a step, time it, and report its duration when it ends."""
        self.say(f"{message} ...")
        t0 = time.perf_counter()
        yield
        self.say(f"{message} done in {time.perf_counter() - t0:.2f} s")
