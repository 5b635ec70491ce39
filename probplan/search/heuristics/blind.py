"""The blind heuristic: 0 at a goal, else the cheapest action's cost (Fast Downward's).

Admissible and free to compute; with it A* is uniform-cost search that knows a non-goal
state still needs one action.
"""

from __future__ import annotations

from probplan.task import Task


class Blind:
    name = "blind"
    admissible = True

    def __init__(self, task: Task, unit_cost: bool = False) -> None:
        bits = task.bits
        self.goal_pos, self.goal_neg = bits.goal_pos, bits.goal_neg
        costs = [1 if unit_cost else action.cost for action in task.actions]
        self.min_cost = min(costs, default=0)

    def __call__(self, state: int) -> int:
        if state & self.goal_pos == self.goal_pos and not state & self.goal_neg:
            return 0
        return self.min_cost
