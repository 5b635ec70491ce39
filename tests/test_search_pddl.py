"""Search on random PDDL domains and problems, end to end, against the lifted semantics.

The oracle explores the state space of the *lifted* domain (probplan.validate.LiftedWorld:
no grounding, no compiled Task), and every plan is checked by the lifted validator.  So a
bug anywhere from grounding to plan extraction shows up as a wrong length, a wrong cost, a
plan the validator rejects, or a wrong verdict on solvability.
"""

from __future__ import annotations

import heapq

from hypothesis import HealthCheck, assume, given, settings
from pddl_strategies import tasks

from probplan import api
from probplan.ground import ground
from probplan.outcome import Status
from probplan.search import plan
from probplan.validate import LiftedWorld

MAX_STATES = 2000


def lifted_optimum(domain, problem) -> tuple[int, int] | None | str:
    """(fewest actions, cheapest cost) of any plan; None: no plan; "cut": too many states."""
    world = LiftedWorld(domain, problem)
    instances = world.action_instances()
    uses_metric = problem.metric is not None

    def explore(step_cost) -> int | None | str:
        start = frozenset(world.initial(problem))
        best = {start: 0}
        heap = [(0, 0, start)]
        order = 1
        while heap:
            cost, _, state = heapq.heappop(heap)
            if cost > best[state]:
                continue
            if world.holds(problem.goal, {}, world.with_derived(set(state))):
                return cost
            for name, args in instances:
                outcome = world.step(name, args, set(state))
                if outcome is None:
                    continue
                successor = frozenset(outcome[0])
                new_cost = cost + step_cost(outcome[1])
                if new_cost < best.get(successor, new_cost + 1):
                    if len(best) >= MAX_STATES:
                        return "cut"
                    best[successor] = new_cost
                    heapq.heappush(heap, (new_cost, order, successor))
                    order += 1
        return None

    length = explore(lambda increase: 1)
    if length is None or length == "cut":
        return length
    cost = explore(lambda increase: increase if uses_metric else 1)
    return "cut" if cost == "cut" else (length, cost)


def assert_valid(domain, problem, task, result) -> int:
    lines = [task.actions[i].name for i in result.plan]
    validation = api.validate(domain, problem, lines)
    assert validation.valid, validation.reason
    assert validation.cost == result.cost
    return validation.cost


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tasks())
def test_plans_are_valid_and_optimal_where_promised(pddl_task):
    domain, problem = pddl_task
    optimum = lifted_optimum(domain, problem)
    assume(optimum != "cut")
    task = ground(domain, problem)
    configs = [("bfs", None), ("astar", "lmcut"), ("gbfs", "hff"), ("lazy-gbfs", "hff"), ("astar", "hmax")]
    for search, heuristic in configs:
        result = plan(task, search, heuristic)
        if optimum is None:
            assert result.status is Status.UNSOLVABLE, (search, heuristic)
            continue
        assert result.status is Status.SOLVED, (search, heuristic)
        cost = assert_valid(domain, problem, task, result)
        length, cheapest = optimum
        if search == "bfs":
            assert len(result.plan) == length
        if search == "astar":
            assert cost == cheapest, heuristic
