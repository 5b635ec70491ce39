"""The landmark-cut heuristic (Helmert and Domshlak, ICAPS 2009): admissible, for A*.

Each round has hmax under the current operator costs, links every operator to its
hmax-critical precondition (its most expensive one), and cuts the resulting justification
graph between the state and the goal: the operators leaving the part reachable from the
state without entering the goal zone (facts from which zero-cost operators lead to the
goal) form a disjunctive action landmark.  Its cheapest member's cost is added to h and
taken off every member, until the goal costs nothing.  As in Fast Downward, hmax is
computed once per state and then updated after each cut from the cheapened operators only.

Conditional effects and axioms: the relaxed task (relaxed_task.py) splits an action into
one operator per effect, and the cost a cut takes away is taken from the *action*, shared
by all its operators.  That is a cost partitioning over actions, so the sum stays a lower
bound on every plan's cost: a plan hits each landmark with some action, and pays that
action at least the landmarks' shares.  (Giving each operator its own copy of the cost
would count an action once per effect it is needed for, which overestimates.)  Axioms are
operators of cost 0 and never enter a cut.

The returned value is the larger of this sum and the first round's hmax.  With shared costs
one reduction can lower several operators on the same critical path, so the sum alone may
drop below hmax on tasks with conditional effects; both are admissible, and so is their max.
"""

from __future__ import annotations

from heapq import heappop, heappush

from probplan.search.heuristics.relaxed_task import BitPositions, RelaxedTask
from probplan.search.monitor import Monitor
from probplan.task import Task

INFINITY = float("inf")


class LMCut:
    name = "lmcut"
    admissible = True

    def __init__(self, task: Task, monitor: Monitor | None = None, unit_cost: bool = False) -> None:
        relaxed = RelaxedTask.of(task, unit_cost)
        self.monitor = monitor
        self.positions = BitPositions(relaxed.num_facts)
        self.mask_of = relaxed.facts_mask
        # Two artificial facts: ``start`` holds in every state and is the precondition of the
        # operators without one; ``goal`` is the effect of one more operator, which needs
        # the goal facts and costs nothing.
        start = relaxed.num_facts
        goal = start + 1
        self.start, self.goal = start, goal
        self.pre = [pre or (start,) for pre in relaxed.pre] + [relaxed.goal or (start,)]
        self.add = [*relaxed.add, (goal,)]
        self.action = [*relaxed.action, -1]
        self._op_costs = [*relaxed.cost, 0]
        self.operators_of: list[list[int]] = [[] for _ in task.actions]
        for op, a in enumerate(self.action):
            if a >= 0:
                self.operators_of[a].append(op)
        num_facts = goal + 1
        self.preconditions_of: list[list[int]] = [[] for _ in range(num_facts)]
        self.achievers: list[list[int]] = [[] for _ in range(num_facts)]
        for op, facts in enumerate(self.pre):
            for fact in facts:
                self.preconditions_of[fact].append(op)
            for fact in self.add[op]:
                self.achievers[fact].append(op)
        self._unreached = [INFINITY] * num_facts
        self._pre_counts = [len(pre) for pre in self.pre]
        self._no_operator = [-1] * len(self.pre)
        self._false = [False] * num_facts

    def __call__(self, state: int) -> int | None:
        facts = self.positions(self.mask_of(state))
        facts.append(self.start)
        op_cost = self._op_costs[:]
        hmax, critical = self._hmax(facts, op_cost)
        first_hmax = hmax[self.goal]
        if first_hmax == INFINITY:
            return None
        action, operators_of = self.action, self.operators_of
        total = 0
        while hmax[self.goal]:
            cut = self._cut(facts, op_cost, critical)
            share = min(op_cost[op] for op in cut)
            total += share
            lowered = []
            for a in {action[op] for op in cut}:
                for op in operators_of[a]:
                    op_cost[op] -= share
                    lowered.append(op)
            self._lower(hmax, critical, op_cost, lowered)
            if self.monitor is not None:
                self.monitor.check_deadline()
        return max(total, first_hmax)

    def _hmax(self, facts: list[int], op_cost: list[int]) -> tuple[list, list[int]]:
        """hmax of every fact, and per operator the precondition that fired it (-1: never)."""
        cost = self._unreached[:]
        critical = self._no_operator[:]
        unsatisfied = self._pre_counts[:]
        add, preconditions_of = self.add, self.preconditions_of
        heap = [(0, fact) for fact in facts]
        for fact in facts:
            cost[fact] = 0
        while heap:
            c, fact = heappop(heap)
            if c > cost[fact]:
                continue
            for op in preconditions_of[fact]:
                unsatisfied[op] -= 1
                if not unsatisfied[op]:
                    critical[op] = fact
                    reached = op_cost[op] + c
                    for effect in add[op]:
                        if reached < cost[effect]:
                            cost[effect] = reached
                            heappush(heap, (reached, effect))
        return cost, critical

    def _lower(self, cost: list, critical: list[int], op_cost: list[int], lowered: list[int]) -> None:
        """Update hmax and the critical preconditions after the ``lowered`` operators got
        cheaper: costs only fall, so a Dijkstra from their effects restores exact values,
        and only operators whose critical precondition fell need a new one."""
        add, pre, preconditions_of = self.add, self.pre, self.preconditions_of
        heap: list[tuple[int, int]] = []
        for op in lowered:
            supporter = critical[op]
            if supporter < 0:
                continue  # unreachable from this state
            reached = op_cost[op] + cost[supporter]
            for effect in add[op]:
                if reached < cost[effect]:
                    cost[effect] = reached
                    heappush(heap, (reached, effect))
        while heap:
            c, fact = heappop(heap)
            if c > cost[fact]:
                continue
            for op in preconditions_of[fact]:
                if critical[op] != fact:
                    continue  # its most expensive precondition is another one, unchanged
                supporter, highest = fact, c
                for other in pre[op]:
                    if cost[other] > highest:
                        supporter, highest = other, cost[other]
                critical[op] = supporter
                reached = op_cost[op] + highest
                for effect in add[op]:
                    if reached < cost[effect]:
                        cost[effect] = reached
                        heappush(heap, (reached, effect))

    def _cut(self, facts: list[int], op_cost: list[int], critical: list[int]) -> list[int]:
        # the goal zone: facts from which zero-cost justification edges lead to the goal
        in_zone = self._false[:]
        in_zone[self.goal] = True
        stack = [self.goal]
        while stack:
            fact = stack.pop()
            for op in self.achievers[fact]:
                supporter = critical[op]
                if supporter >= 0 and not op_cost[op] and not in_zone[supporter]:
                    in_zone[supporter] = True
                    stack.append(supporter)
        # the facts reachable from the state by justification edges outside the zone
        seen = self._false[:]
        for fact in facts:
            seen[fact] = True
        queue = list(facts)
        cut = []
        add, preconditions_of = self.add, self.preconditions_of
        for fact in queue:  # the list grows while it is walked: a FIFO without pops
            for op in preconditions_of[fact]:
                if critical[op] != fact:
                    continue
                effects = add[op]
                for effect in effects:
                    if in_zone[effect]:
                        cut.append(op)
                        break
                else:
                    for effect in effects:
                        if not seen[effect]:
                            seen[effect] = True
                            queue.append(effect)
        return cut
