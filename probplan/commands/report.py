"""How a planner run is reported: the plan text of the IPC convention, or one JSON object.

Shared by the discrete and the belief ``solve`` paths so both keep the same contract
(docs/cli.md): the plan on stdout, one ``(action arg ...)`` per line, then
``; cost = N (unit cost)`` or ``(general cost)``; statistics on stderr; with ``--json``,
one object with status, plan, cost, expanded, generated and per-stage times.

``--plan-file`` is checked before any work (:func:`check_plan_file`): a plan found after
an hour's search must not be lost to a typo in a path.  Should writing still fail (the disk
full, the directory gone), the plan is printed all the same and the run exits 31.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from probplan.errors import EXIT_INPUT_ERROR, InputError, ProbplanError, SourceLocation
from probplan.outcome import SearchResult, Status
from probplan.pddl.plan import format_plan
from probplan.task import Task
from probplan.timing import StageTimes


def to_stderr(prefix: str = "") -> Callable[[str], None]:
    """A printer of progress lines (prefix ``; ``) or warnings (no prefix) on stderr.

    Flushed at once: a run cut off by its time limit still shows how far it got.
    """

    def print_line(line: str) -> None:
        print(f"{prefix}{line}", file=sys.stderr, flush=True)

    return print_line


def location_json(location: SourceLocation | None) -> dict[str, Any] | None:
    """A location as the JSON outputs give it."""
    if location is None:
        return None
    return {"file": location.file, "line": location.line, "column": location.column}


def error_json(error: ProbplanError) -> dict[str, Any]:
    """What the JSON outputs say about an error: its message and where, if anywhere."""
    return {"error": error.message, "location": location_json(error.location)}


def check_plan_file(path: str, what: str = "plan file") -> None:
    """An input error now if the plan (or another output, ``what``) could not be written to
    ``path`` later."""
    target = Path(path)
    directory = target.parent
    if target.is_dir():
        reason = "it is a directory"
    elif not directory.exists():
        reason = f"there is no directory '{directory}'"
    elif not directory.is_dir():
        reason = f"'{directory}' is not a directory"
    elif not os.access(target if target.exists() else directory, os.W_OK):
        reason = "permission denied"
    else:
        return
    raise InputError(f"cannot write the {what} '{path}': {reason}")


def _write_plan_file(path: str, text: str) -> InputError | None:
    """Write the plan; the error, if writing failed after all (checked before the search)."""
    try:
        Path(path).write_text(text)
    except OSError as error:
        return InputError(
            f"cannot write the plan file '{path}': {error.strerror or error}; the plan is on stdout"
        )
    return None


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
    text = None
    if solved:
        names = [task.actions[i].name for i in result.plan]  # type: ignore[union-attr]
        text = format_plan(names, result.cost or 0, general_cost=task.has_costs)  # type: ignore[union-attr]
    failure = _write_plan_file(plan_file, text) if text is not None and plan_file else None
    if as_json:
        out: dict[str, Any] = {
            "status": Status.INPUT_ERROR.value if failure else result.status.value,
            "plan": [task.actions[i].name for i in result.plan] if solved else None,  # type: ignore
            "cost": result.cost if solved else None,
            "expanded": result.expanded,
            "generated": result.generated,
            "time": {k: round(v, 6) for k, v in times.seconds.items()},
        }
        out.update(result.statistics)
        if extra:
            out.update(extra)
        if failure:
            out.update(error_json(failure))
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
    if failure:
        sys.stdout.flush()
        print(failure, file=sys.stderr)
        return EXIT_INPUT_ERROR
    return result.status.exit_code
