"""Breadth-first search: a plan with the fewest actions, or a proof that there is none.

It minimises the number of actions, not their cost: on a task with action costs the plan is
a shortest one, and its cost is reported but may not be the cheapest (``ucs`` or ``astar``
minimise cost).  Layer by layer, with the goal tested when a state is generated, so the
search stops one layer earlier than a test at expansion would.

This is the throughput benchmark of the successor generator, so the loop is written out
flat: each state is one int in a dict that maps it to its parent state, and each layer is a
list (faster than a deque's popleft).
"""

from __future__ import annotations

from probplan.outcome import SearchResult, Status
from probplan.search.monitor import Monitor
from probplan.search.successors import SuccessorGenerator

_CHECK_EVERY = 512  # expansions between limit checks (about a millisecond)


def breadth_first_search(model: SuccessorGenerator, monitor: Monitor) -> SearchResult:
    initial = model.initial
    if model.is_goal(initial):
        return monitor.result(Status.SOLVED, (), 0)
    parents: dict[int, int | None] = {initial: None}
    goal_pos, goal_neg = model.goal_pos, model.goal_neg
    applicable, keep, add, apply, plain = (
        model.applicable,
        model.keep,
        model.add,
        model.apply,
        model.plain,
    )
    expanded = generated = 0
    countdown = 1
    layer = [initial]
    depth = 0
    while layer:
        if depth:
            stop = monitor.check(expanded, generated)
            if stop is not None:
                return monitor.result(stop)
            monitor.report(f"{len(layer)} states at depth {depth}")
        next_layer: list[int] = []
        push = next_layer.append
        for state in layer:
            countdown -= 1
            if not countdown:
                stop = monitor.check(expanded, generated)
                if stop is not None:
                    return monitor.result(stop)
                countdown = monitor.countdown(expanded, _CHECK_EVERY)
            expanded += 1
            actions = applicable(state)
            generated += len(actions)
            for action in actions:
                successor = state & keep[action] | add[action] if plain else apply(state, action)
                if successor not in parents:
                    parents[successor] = state
                    if successor & goal_pos == goal_pos and not successor & goal_neg:
                        monitor.check(expanded, generated)
                        plan = model.plan_to(parents, successor)
                        return monitor.result(Status.SOLVED, plan, model.plan_cost(plan))
                    push(successor)
        layer = next_layer
        depth += 1
    monitor.check(expanded, generated)
    return monitor.result(Status.UNSOLVABLE)
