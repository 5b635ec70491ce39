"""hmax, hadd and hFF: costs of reaching the goal when deletes are ignored.

One exploration serves all three: a generalised Dijkstra over facts in which an operator
fires once its last precondition is settled (a counter per operator, as in Fast Downward).
Its cost is its own cost plus the max (hmax) or the sum (hadd) of its preconditions'
costs; facts settle in order of cost, and the exploration stops once every goal fact has
settled.  Everything is a list indexed by fact or operator number, copied from a template
at the start of an evaluation.

hFF follows each goal fact's best (hadd) supporter back to the state and adds the costs of
the operators it marks.  A conditional effect is its own operator, so an action whose
relaxed plan needs two of its effects at two different times is paid twice: the marked
operators, ordered by cost, are then always a plan of the relaxed task, and so
hmax ≤ hFF holds (counting each action once, as Fast Downward does, can break it).  The
preferred operators are the marked operators' actions whose preconditions hold in the state.

A heuristic returns None for a state from which the relaxed task has no plan: no plan
exists from it either, so searches prune it without losing completeness.
"""

from __future__ import annotations

from heapq import heappop, heappush

from probplan.search.heuristics.relaxed_task import BitPositions, RelaxedTask
from probplan.task import Task

INFINITY = float("inf")


class RelaxedExploration:
    def __init__(self, task: Task) -> None:
        relaxed = RelaxedTask.of(task)
        self.relaxed = relaxed
        self.positions = BitPositions(relaxed.num_facts)
        relevant = sum(1 << fact for fact in relaxed.goal)
        for fact, ops in enumerate(relaxed.preconditions_of):
            if ops:
                relevant |= 1 << fact
        self._relevant = relevant  # facts that matter: goal facts and preconditions
        self._unreached = [INFINITY] * relaxed.num_facts
        self._no_supporter = [-1] * relaxed.num_facts
        self._pre_counts = [len(pre) for pre in relaxed.pre]
        self._free_operators = [op for op, pre in enumerate(relaxed.pre) if not pre]
        self._is_goal = [False] * relaxed.num_facts
        for fact in relaxed.goal:
            self._is_goal[fact] = True

    def explore(self, state: int, additive: bool) -> tuple[list, list[int]] | None:
        """Fact costs and best supporters (-1 for the state's facts), or None if the goal is
        relaxed-unreachable.  Only facts settled before the last goal fact are final."""
        relaxed = self.relaxed
        cost = self._unreached[:]
        supporter = self._no_supporter[:]
        unsatisfied = self._pre_counts[:]
        accumulated = list(relaxed.cost)
        op_cost, op_add, preconditions_of, is_goal = (
            relaxed.cost, relaxed.add, relaxed.preconditions_of, self._is_goal,
        )
        settled_now = self.positions(relaxed.facts_mask(state) & self._relevant)
        for fact in settled_now:
            cost[fact] = 0
        goals_left = len(relaxed.goal)
        heap: list[tuple[int, int]] = []
        for op in self._free_operators:
            c = op_cost[op]
            for fact in op_add[op]:
                if c < cost[fact]:
                    cost[fact] = c
                    supporter[fact] = op
                    if c:
                        heappush(heap, (c, fact))
                    else:
                        settled_now.append(fact)
        if not goals_left:
            return cost, supporter
        next_zero = 0
        while True:
            if next_zero < len(settled_now):  # cost-0 facts first: a list, not the heap
                fact = settled_now[next_zero]
                next_zero += 1
                c = 0
            elif heap:
                c, fact = heappop(heap)
                if c > cost[fact]:
                    continue  # superseded by a cheaper entry
            else:
                return None
            if is_goal[fact]:
                goals_left -= 1
                if not goals_left:
                    return cost, supporter
            for op in preconditions_of[fact]:
                left = unsatisfied[op] - 1
                unsatisfied[op] = left
                if additive:
                    reached = accumulated[op] + c
                    accumulated[op] = reached
                else:
                    reached = op_cost[op] + c  # facts settle by cost: c is the max so far
                if not left:
                    for effect in op_add[op]:
                        if reached < cost[effect]:
                            cost[effect] = reached
                            supporter[effect] = op
                            if reached:
                                heappush(heap, (reached, effect))
                            else:
                                settled_now.append(effect)


class HMax:
    name = "hmax"
    admissible = True

    def __init__(self, task: Task) -> None:
        self.exploration = RelaxedExploration(task)

    def __call__(self, state: int) -> int | None:
        explored = self.exploration.explore(state, additive=False)
        if explored is None:
            return None
        cost = explored[0]
        return max((cost[fact] for fact in self.exploration.relaxed.goal), default=0)


class HAdd:
    name = "hadd"
    admissible = False

    def __init__(self, task: Task) -> None:
        self.exploration = RelaxedExploration(task)

    def __call__(self, state: int) -> int | None:
        explored = self.exploration.explore(state, additive=True)
        if explored is None:
            return None
        cost = explored[0]
        return sum(cost[fact] for fact in self.exploration.relaxed.goal)


class HFF:
    name = "hff"
    admissible = False

    def __init__(self, task: Task) -> None:
        self.exploration = RelaxedExploration(task)

    def __call__(self, state: int) -> int | None:
        explored = self.exploration.explore(state, additive=True)
        if explored is None:
            return None
        return sum(map(self.exploration.relaxed.cost.__getitem__, self._relaxed_plan(explored[1])))

    def with_preferred(self, state: int) -> tuple[int | None, set[int]]:
        """The value and the preferred actions: relaxed-plan actions applicable in ``state``
        (ignoring negative preconditions, which the search checks)."""
        explored = self.exploration.explore(state, additive=True)
        if explored is None:
            return None, set()
        supporter = explored[1]
        relaxed = self.exploration.relaxed
        marked = self._relaxed_plan(supporter)
        preferred = {
            relaxed.action[op]
            for op in marked
            if relaxed.action[op] >= 0 and all(supporter[p] < 0 for p in relaxed.pre[op])
        }
        return sum(map(relaxed.cost.__getitem__, marked)), preferred

    def _relaxed_plan(self, supporter: list[int]) -> set[int]:
        relaxed = self.exploration.relaxed
        pre = relaxed.pre
        marked: set[int] = set()
        stack = [supporter[fact] for fact in relaxed.goal if supporter[fact] >= 0]
        while stack:
            op = stack.pop()
            if op in marked:
                continue
            marked.add(op)
            for fact in pre[op]:
                achiever = supporter[fact]
                if achiever >= 0 and achiever not in marked:
                    stack.append(achiever)
        return marked
