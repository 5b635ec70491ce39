"""How a planner run is reported: the plan text of the IPC convention, or one JSON object.

Shared by the discrete and the belief ``solve`` paths so both keep the same contract
(docs/cli.md): the plan on stdout, one ``(action arg ...)`` per line, then
``; cost = N (unit cost)`` or ``(general cost)``; statistics on stderr; with ``--json``,
one object with status, plan, cost, expanded, generated and per-stage times.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from probplan.outcome import SearchResult
from probplan.task import Task


class StageTimes:
    """Wall-clock seconds per pipeline stage, in the order the stages ran."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        start = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - start


def to_stderr(prefix: str = "") -> Callable[[str], None]:
    """A printer of progress lines (prefix ``; ``) or warnings (no prefix) on stderr.

    Flushed at once: a run cut off by its time limit still shows how far it got.
    """

    def print_line(line: str) -> None:
        print(f"{prefix}{line}", file=sys.stderr, flush=True)

    return print_line


def plan_text(task: Task, plan: tuple[int, ...], cost: int) -> str:
    kind = "general cost" if task.has_costs else "unit cost"
    lines = [task.actions[i].name for i in plan]
    lines.append(f"; cost = {cost} ({kind})")
    return "\n".join(lines) + "\n"


def emit(
    task: Task | None,
    result: SearchResult,
    times: StageTimes,
    *,
    as_json: bool,
    plan_file: str | None,
    quiet: bool,
    extra: dict[str, Any] | None = None,
) -> int:
    """Print the outcome per the contract and return the exit code."""
    solved = result.status.has_plan and result.plan is not None and task is not None
    text = plan_text(task, result.plan, result.cost or 0) if solved else None  # type: ignore[arg-type]
    if text is not None and plan_file:
        Path(plan_file).write_text(text)
    if as_json:
        out: dict[str, Any] = {
            "status": result.status.value,
            "plan": [task.actions[i].name for i in result.plan] if solved else None,  # type: ignore
            "cost": result.cost if solved else None,
            "expanded": result.expanded,
            "generated": result.generated,
            "time": {k: round(v, 6) for k, v in times.seconds.items()},
        }
        out.update(result.statistics)
        if extra:
            out.update(extra)
        print(json.dumps(out))
    else:
        if text is not None:
            sys.stdout.write(text)
        if not quiet:
            stats = ", ".join(f"{k} {v:.3f}s" for k, v in times.seconds.items())
            print(
                f"; {result.status.value}: expanded {result.expanded}, generated {result.generated}; {stats}",
                file=sys.stderr,
            )
    return result.status.exit_code
