"""What a planner run ends with, shared by the discrete and the belief planners.

The status names and their exit codes are the CLI contract (docs/cli.md): Fast Downward's
exit codes, so scripts written for it read ours.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from probplan import errors


class Status(str, Enum):
    """How a planner run ended; the value is the name ``--json`` and the API report."""

    SOLVED = "solved"
    CLOSEST = "closest"  # belief planning: a plan to the closest belief, the goal test unmet
    UNSOLVABLE = "unsolvable"  # a complete search exhausted the reachable space
    UNSOLVED = "unsolved"  # an incomplete search gave up without a proof
    TIMEOUT = "timeout"
    OUT_OF_MEMORY = "out-of-memory"
    INPUT_ERROR = "input-error"
    UNSUPPORTED = "unsupported"

    @property
    def exit_code(self) -> int:
        """The command line's exit code for this status (Fast Downward's)."""
        return _EXIT_CODES[self]

    @property
    def has_plan(self) -> bool:
        """Whether a run that ended so returns a plan (solved, or closest for beliefs)."""
        return self in (Status.SOLVED, Status.CLOSEST)


_EXIT_CODES = {
    Status.SOLVED: errors.EXIT_SOLVED,
    Status.CLOSEST: errors.EXIT_SOLVED,  # a plan, as the paper's planner returns it
    Status.UNSOLVABLE: errors.EXIT_UNSOLVABLE,
    Status.UNSOLVED: errors.EXIT_UNSOLVED_INCOMPLETE,
    Status.TIMEOUT: errors.EXIT_OUT_OF_TIME,
    Status.OUT_OF_MEMORY: errors.EXIT_OUT_OF_MEMORY,
    Status.INPUT_ERROR: errors.EXIT_INPUT_ERROR,
    Status.UNSUPPORTED: errors.EXIT_UNSUPPORTED,
}


@dataclass(frozen=True)
class Limits:
    """Resource bounds a search must respect; it polls :meth:`expired` as it goes."""

    deadline: float | None = None  # absolute, on the time.monotonic() clock
    max_expansions: int | None = None

    @classmethod
    def from_seconds(cls, seconds: float | None, max_expansions: int | None = None) -> Limits:
        """Limits with a deadline ``seconds`` from now (None: no time limit)."""
        deadline = None if seconds is None else time.monotonic() + seconds
        return cls(deadline, max_expansions)

    def expired(self) -> bool:
        """Whether the deadline has passed."""
        return self.deadline is not None and time.monotonic() >= self.deadline


@dataclass(frozen=True)
class SearchResult:
    """A search's raw outcome; :class:`probplan.solution.Plan` is its user-facing form."""

    status: Status
    plan: tuple[int, ...] | None = None  # indices into Task.actions
    cost: int | None = None
    expanded: int = 0
    generated: int = 0
    statistics: dict[str, Any] = field(default_factory=dict)  # extra counters for --json
