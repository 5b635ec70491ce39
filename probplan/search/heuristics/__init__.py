"""Heuristics: callables from a bitset state to an int estimate, or None for a dead end.

None means the delete relaxation has no plan from the state, so neither has the task:
searches prune such states and stay complete.  A heuristic that can name preferred
operators (hFF) also has ``with_preferred(state) -> (value, set of actions)``.
"""

from __future__ import annotations

from typing import Protocol

from probplan.search.heuristics.blind import Blind
from probplan.search.heuristics.goalcount import GoalCount
from probplan.search.heuristics.lmcut import LMCut
from probplan.search.heuristics.relaxation import HFF, HAdd, HMax
from probplan.search.monitor import Monitor
from probplan.task import Task


class Heuristic(Protocol):
    name: str
    admissible: bool

    def __call__(self, state: int) -> int | None: ...


HEURISTICS = ("blind", "goalcount", "hmax", "hadd", "hff", "lmcut")


def make_heuristic(
    name: str, task: Task, monitor: Monitor | None = None, unit_cost: bool = False
) -> Heuristic:
    """``unit_cost``: estimate the number of actions to the goal instead of their cost."""
    if name == "lmcut":
        return LMCut(task, monitor, unit_cost)
    if name == "goalcount":
        return GoalCount(task)  # counts goals, costs play no part
    return {"blind": Blind, "hmax": HMax, "hadd": HAdd, "hff": HFF}[name](task, unit_cost)
