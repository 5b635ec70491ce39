"""Wall-clock seconds per pipeline stage, for every front end that reports them.

A library module, not a command's: :func:`probplan.api.load_task` times parse and ground
with it, and the commands print what it measured (docs/cli.md, the ``time`` object).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["StageTimes"]


class StageTimes:
    """Wall-clock seconds per pipeline stage, in the order the stages ran.

    >>> times = StageTimes()
    >>> with times.stage("parse"):
    ...     pass
    >>> list(times.seconds)
    ['parse']
    """

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """Time the block; a stage run twice adds up (a re-plan grounds again)."""
        start = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - start
