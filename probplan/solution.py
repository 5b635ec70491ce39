"""A planner's answer as an object: the steps, the status, the counters, the plan file.

:func:`probplan.api.solve` returns a :class:`Plan`; ``probplan solve`` prints the same
text (:meth:`Plan.text`, Fast Downward's plan format, docs/cli.md), so a plan written from
Python and one written by the command line are the same file, and :meth:`Plan.read` reads
either back.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from probplan.outcome import SearchResult, Status
from probplan.pddl.plan import PlanStep, format_plan, parse_plan, plan_cost
from probplan.task import Task

__all__ = ["Plan"]


@dataclass(frozen=True)
class Plan:
    """The outcome of a search: its status and, when it found one, the plan.

    ``steps`` is None when there is no plan (unsolvable, time out) and ``()`` when the
    goal holds at the start.  A step has the action's schema name, its arguments and its
    cost (:class:`probplan.pddl.plan.PlanStep`).  ``expanded``, ``generated`` and
    ``statistics`` are the search's counters (what ``--json`` reports), ``times`` the
    seconds per stage (parse, ground, search).

    >>> plan = Plan.parse("(pick-up a)\\n(stack a b)\\n; cost = 2 (unit cost)\\n")
    >>> [str(step) for step in plan], plan.cost
    (['(pick-up a)', '(stack a b)'], 2)
    """

    status: Status
    steps: tuple[PlanStep, ...] | None
    cost: int | None = None
    general_cost: bool = False  # the problem has action costs: the cost is not the length
    expanded: int = 0
    generated: int = 0
    statistics: Mapping[str, Any] = field(default_factory=dict)
    times: Mapping[str, float] = field(default_factory=dict)

    @classmethod
    def from_search(cls, task: Task, result: SearchResult, times: Mapping[str, float] | None = None) -> Plan:
        """The plan of a search result on ``task``, its action indices turned into steps."""
        steps = None
        if result.status.has_plan and result.plan is not None:
            actions = [task.actions[i] for i in result.plan]
            steps = tuple(PlanStep(a.schema, a.args, cost=a.cost) for a in actions)
        return cls(
            status=result.status,
            steps=steps,
            cost=result.cost if steps is not None else None,
            general_cost=task.has_costs,
            expanded=result.expanded,
            generated=result.generated,
            statistics=dict(result.statistics),
            times=dict(times or {}),
        )

    @property
    def found(self) -> bool:
        """Whether there is a plan (the empty plan counts)."""
        return self.steps is not None

    def __iter__(self) -> Iterator[PlanStep]:
        return iter(self.steps or ())

    def __len__(self) -> int:
        return len(self.steps or ())

    def text(self) -> str:
        """The plan file's text: a step a line, then ``; cost = N (unit cost)``."""
        if self.steps is None:
            raise ValueError(f"no plan to write: the search ended {self.status.value}")
        cost = self.cost if self.cost is not None else sum(step.cost or 1 for step in self.steps)
        return format_plan(self.steps, cost, general_cost=self.general_cost)

    def write(self, path: str | Path) -> None:
        """Write :meth:`text` to ``path`` (``probplan validate`` and Fast Downward's VAL read it)."""
        Path(path).write_text(self.text())

    @classmethod
    def parse(cls, text: str, file: str = "<plan>") -> Plan:
        """A plan from plan text, its steps located at their lines of ``file``; the cost is
        the cost line's, or None without one.  Malformed lines raise
        :class:`probplan.errors.InputError` at their line and column."""
        steps = parse_plan(text, file)
        cost = plan_cost(text)
        return cls(
            Status.SOLVED,
            steps,
            cost=cost[0] if cost else None,
            general_cost=bool(cost and cost[1]),
        )

    @classmethod
    def read(cls, path: str | Path) -> Plan:
        """A plan file (UTF-8, UTF-16 with its byte-order mark, or Latin-1), as :meth:`parse`."""
        from probplan.pddl.parser import read_source

        return cls.parse(read_source(path, "plan"), str(path))
