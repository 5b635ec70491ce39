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


# hadd packs an operator's count of unsettled preconditions and its cost so far into one
# int, count * _PACK + cost: settling a precondition of cost c is one subtraction, and the
# operator fires when the packed value drops below _PACK.  (Costs stay far below 2**62.)
_PACK = 1 << 62


class RelaxedExploration:
    def __init__(self, task: Task, unit_cost: bool = False) -> None:
        relaxed = RelaxedTask.of(task, unit_cost)
        self.relaxed = relaxed
        self.positions = BitPositions(relaxed.num_facts)
        relevant = sum(1 << fact for fact in relaxed.goal)
        for fact, ops in enumerate(relaxed.preconditions_of):
            if ops:
                relevant |= 1 << fact
        self._relevant = relevant  # facts that matter: goal facts and preconditions
        self._unreached = [INFINITY] * relaxed.num_facts
        self._no_supporter = [-1] * relaxed.num_facts
        self._counts = [len(pre) for pre in relaxed.pre]
        self._packed = [len(pre) * _PACK + c for pre, c in zip(relaxed.pre, relaxed.cost, strict=True)]
        self._free_operators = [op for op, pre in enumerate(relaxed.pre) if not pre]
        self._is_goal = [False] * relaxed.num_facts
        for fact in relaxed.goal:
            self._is_goal[fact] = True

    def explore(self, state: int, additive: bool) -> tuple[list, list[int]] | None:
        """Fact costs and best supporters (-1 for the state's facts), or None if the goal is
        relaxed-unreachable.  Only facts settled before the last goal fact are final.

        The queue is a dict from cost to the facts reached at that cost, with a heap of the
        distinct costs: far fewer heap operations than facts.
        """
        relaxed = self.relaxed
        cost = self._unreached[:]
        supporter = self._no_supporter[:]
        counter = self._packed[:] if additive else self._counts[:]
        op_cost, op_add, consumers, is_goal = (
            relaxed.cost,
            relaxed.add,
            relaxed.preconditions_of,
            self._is_goal,
        )
        start = self.positions(relaxed.facts_mask(state) & self._relevant)
        for fact in start:
            cost[fact] = 0
        buckets = {0: start}
        keys = [0]
        for op in self._free_operators:
            reached = op_cost[op]
            for effect in op_add[op]:
                if reached < cost[effect]:
                    cost[effect] = reached
                    supporter[effect] = op
                    bucket = buckets.get(reached)
                    if bucket is None:
                        buckets[reached] = [effect]
                        heappush(keys, reached)
                    else:
                        bucket.append(effect)
        goals_left = len(relaxed.goal)
        if not goals_left:
            return cost, supporter
        while keys:
            c = heappop(keys)
            for fact in buckets.pop(c):
                if cost[fact] < c:
                    continue  # reached more cheaply since
                if is_goal[fact]:
                    goals_left -= 1
                    if not goals_left:
                        return cost, supporter
                for op in consumers[fact]:
                    if additive:
                        reached = counter[op] - _PACK + c
                        counter[op] = reached
                        if reached >= _PACK:
                            continue
                    else:
                        left = counter[op] - 1
                        counter[op] = left
                        if left:
                            continue
                        reached = op_cost[op] + c  # facts settle by cost: c is the max
                    for effect in op_add[op]:
                        if reached < cost[effect]:
                            cost[effect] = reached
                            supporter[effect] = op
                            bucket = buckets.get(reached)
                            if bucket is None:
                                buckets[reached] = [effect]
                                heappush(keys, reached)
                            else:
                                bucket.append(effect)
        return None


class HMax:
    name = "hmax"
    admissible = True

    def __init__(self, task: Task, unit_cost: bool = False) -> None:
        self.exploration = RelaxedExploration(task, unit_cost)

    def __call__(self, state: int) -> int | None:
        explored = self.exploration.explore(state, additive=False)
        if explored is None:
            return None
        cost = explored[0]
        return max((cost[fact] for fact in self.exploration.relaxed.goal), default=0)


class HAdd:
    name = "hadd"
    admissible = False

    def __init__(self, task: Task, unit_cost: bool = False) -> None:
        self.exploration = RelaxedExploration(task, unit_cost)

    def __call__(self, state: int) -> int | None:
        explored = self.exploration.explore(state, additive=True)
        if explored is None:
            return None
        cost = explored[0]
        return sum(cost[fact] for fact in self.exploration.relaxed.goal)


class HFF:
    name = "hff"
    admissible = False

    def __init__(self, task: Task, unit_cost: bool = False) -> None:
        self.exploration = RelaxedExploration(task, unit_cost)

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
