"""Plan files: one ``(action arg ...)`` per line, as planners write them.

Read forms: the IPC plan ``(pick-up a)``, optionally timestamped and with a duration as
temporal planners print it, ``0.000: (pick-up a) [1]``; ``;`` starts a comment (the
``; cost = 7 (unit cost)`` line), blank lines are skipped.  Names are lower-cased like
PDDL.  A line that is none of these is an :class:`InputError` at its line and column.

Whether the steps are applicable is :mod:`probplan.validate`'s business; this module
only reads them.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from probplan.errors import InputError, SourceLocation, source_context

__all__ = ["PlanStep", "parse_plan", "format_plan"]


@dataclass(frozen=True)
class PlanStep:
    """One step of a plan: an action name and the object names it is applied to."""

    name: str
    args: tuple[str, ...] = ()
    location: SourceLocation | None = field(default=None, compare=False, repr=False)

    def __str__(self) -> str:
        return "(" + " ".join([self.name, *self.args]) + ")"


_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_\-]*")
_TIMESTAMP = re.compile(r"\d+(\.\d+)?\s*:\s*")
_DURATION = re.compile(r"\[[^\]\n]*\]")
_SPACE = re.compile(r"\s*")


def parse_plan(text: str, file: str = "<plan>") -> tuple[PlanStep, ...]:
    """The steps of a plan text, in order."""
    steps = []
    for number, line in enumerate(text.removeprefix("\ufeff").splitlines(), start=1):
        step = _parse_line(line, number, file)
        if step is not None:
            steps.append(step)
    return tuple(steps)


def format_plan(steps: tuple[PlanStep, ...] | list[PlanStep]) -> str:
    """Plan text that :func:`parse_plan` reads back to the same steps (no cost line)."""
    return "".join(f"{step}\n" for step in steps)


def _parse_line(line: str, number: int, file: str) -> PlanStep | None:
    def error(column: int, message: str) -> InputError:
        where = SourceLocation(file, number, column + 1)
        return InputError(message, where, source_context(line, 1, column + 1))

    def found(position: int) -> str:
        rest = line[position:].split()
        return f"'{rest[0]}'" if rest else "the end of the line"

    position = _SPACE.match(line).end()  # type: ignore[union-attr]
    if position == len(line) or line[position] == ";":
        return None
    timestamp = _TIMESTAMP.match(line, position)
    if timestamp:
        position = timestamp.end()
    if line[position : position + 1] != "(":
        raise error(position, f"expected '(' to start a plan step, found {found(position)}")
    start = position
    position = _SPACE.match(line, position + 1).end()  # type: ignore[union-attr]
    name = _NAME.match(line, position)
    if name is None:
        raise error(position, f"expected an action name after '(', found {found(position)}")
    args = []
    position = _SPACE.match(line, name.end()).end()  # type: ignore[union-attr]
    while position < len(line) and line[position] != ")":
        arg = _NAME.match(line, position)
        if arg is None:
            raise error(position, f"expected an object name or ')', found {found(position)}")
        args.append(arg[0].lower())
        position = _SPACE.match(line, arg.end()).end()  # type: ignore[union-attr]
    if position == len(line):
        raise error(position, "expected ')' to close the plan step, found the end of the line")
    position = _SPACE.match(line, position + 1).end()  # type: ignore[union-attr]
    duration = _DURATION.match(line, position)
    if duration:
        position = _SPACE.match(line, duration.end()).end()  # type: ignore[union-attr]
    if position < len(line) and line[position] != ";":
        raise error(position, f"expected the end of the line after the step, found {found(position)}")
    return PlanStep(name[0].lower(), tuple(args), SourceLocation(file, number, start + 1))
