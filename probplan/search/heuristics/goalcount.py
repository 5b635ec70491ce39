"""The goal-count heuristic: how many goal literals the state violates.

Not admissible (one action can achieve several goals, and costs are ignored), but it costs
two bit operations and two popcounts.
"""

from __future__ import annotations

from probplan.task import Task


class GoalCount:
    name = "goalcount"
    admissible = False

    def __init__(self, task: Task) -> None:
        bits = task.bits
        self.goal_pos, self.goal_neg = bits.goal_pos, bits.goal_neg

    def __call__(self, state: int) -> int:
        return (self.goal_pos & ~state).bit_count() + (self.goal_neg & state).bit_count()
