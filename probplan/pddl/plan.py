"""Plan files: one ``(action arg ...)`` per line, as planners write them.

Read forms: the IPC plan ``(pick-up a)``, optionally timestamped and with a duration as
temporal planners print it, ``0.000: (pick-up a) [1]``; ``;`` starts a comment (the
``; cost = 7 (unit cost)`` line), blank lines are skipped.  Names are lower-cased like
PDDL.  A line that is none of these is an :class:`InputError` at its line and column.

Written form: Fast Downward's, one step a line and the cost last, ``; cost = 7 (unit
cost)`` or ``(general cost)`` when the problem has action costs (docs/cli.md).
:func:`format_plan` writes it and :func:`plan_cost` reads the cost line back.

Whether the steps are applicable is :mod:`probplan.validate`'s business; this module
only reads and writes them.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field

from probplan.errors import InputError, SourceLocation, source_context

__all__ = ["PlanStep", "parse_plan", "format_plan", "plan_cost"]


@dataclass(frozen=True)
class PlanStep:
    """One step of a plan: an action name and the object names it is applied to.

    ``location`` is where a step read from a plan text stands (validation errors point
    there); ``cost`` is the ground action's cost when a planner made the step, None for a
    step read from a file (plan files give only the total).

    >>> step = PlanStep("stack", ("a", "b"), cost=1)
    >>> str(step), step == PlanStep("stack", ("a", "b"))
    ('(stack a b)', True)
    """

    name: str
    args: tuple[str, ...] = ()
    location: SourceLocation | None = field(default=None, compare=False, repr=False)
    cost: int | None = field(default=None, compare=False)

    def __str__(self) -> str:
        return "(" + " ".join([self.name, *self.args]) + ")"


_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_\-]*")
_TIMESTAMP = re.compile(r"\d+(\.\d+)?\s*:\s*")
_DURATION = re.compile(r"\[[^\]\n]*\]")
_SPACE = re.compile(r"\s*")
# blanks within a line only: a \s* at a line start would run over every blank line after it
_BLANK = r"[^\S\n]*"
_COST_LINE = re.compile(
    rf"^{_BLANK};{_BLANK}cost{_BLANK}={_BLANK}(\d+){_BLANK}\((unit|general) cost\){_BLANK}$", re.M
)


def parse_plan(text: str, file: str = "<plan>", first_line: int = 1) -> tuple[PlanStep, ...]:
    """The steps of a plan text, in order, each located at its line of ``file``.

    ``first_line`` numbers the text's first line: a plan given line by line (as a list of
    strings) is located by its steps' numbers, not every step at line 1.
    """
    steps = []
    for number, line in enumerate(text.removeprefix("\ufeff").splitlines(), start=first_line):
        step = _parse_line(line, number, file)
        if step is not None:
            steps.append(step)
    return tuple(steps)


def format_plan(
    steps: Iterable[PlanStep | str], cost: int | None = None, *, general_cost: bool = False
) -> str:
    """Plan text that :func:`parse_plan` reads back to the same steps; with ``cost``, the
    cost line Fast Downward ends its plans with (``general_cost``: the problem has action
    costs, so the cost is not the number of steps).

    >>> print(format_plan([PlanStep("pick-up", ("a",)), "(stack a b)"], 2), end="")
    (pick-up a)
    (stack a b)
    ; cost = 2 (unit cost)
    """
    lines = [f"{step}\n" for step in steps]
    if cost is not None:
        lines.append(f"; cost = {cost} ({'general' if general_cost else 'unit'} cost)\n")
    return "".join(lines)


def plan_cost(text: str) -> tuple[int, bool] | None:
    """The cost a plan text's cost line gives and whether it is a general cost; None
    without one (a plan written by hand).

    >>> plan_cost("(pick-up a)\\n; cost = 1 (unit cost)\\n")
    (1, False)
    """
    found = _COST_LINE.search(text)
    return (int(found[1]), found[2] == "general") if found else None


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
