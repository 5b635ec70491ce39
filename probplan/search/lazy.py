"""Lazy greedy best-first search (``lazy-gbfs``), after Fast Downward's ``lazy_greedy``.

Eager greedy search evaluates every successor it generates; where a state has hundreds of
applicable actions and one hFF evaluation takes milliseconds (woodworking p10: 278
successors of the initial state, 3.8 ms each), an expansion costs a second.  Lazy search
queues successors unevaluated, ranked by their *parent's* value, and evaluates a state
only when it is taken from the queue — one evaluation per expansion, which also yields the
state's preferred actions.  The price is a coarser ordering: siblings tie, and a poor
successor is only found out when it is reached.

Successors reached by a preferred action of their parent also enter a second queue, and
the two queues take turns (as in the eager search; no boosting).  Duplicates are detected
when a state is generated, its first parent is kept, and the goal is tested at
generation.  A state the heuristic calls a dead end is dropped when evaluated; our
heuristics say so only where no plan exists, so an exhausted queue proves the task
unsolvable.
"""

from __future__ import annotations

from probplan.outcome import SearchResult, Status
from probplan.search.heuristics import Heuristic
from probplan.search.monitor import Monitor
from probplan.search.open_lists import AlternationQueue
from probplan.search.successors import SuccessorGenerator


def lazy_greedy_search(
    model: SuccessorGenerator,
    heuristic: Heuristic,
    monitor: Monitor,
    *,
    use_preferred: bool = False,
    check_every: int = 1,
) -> SearchResult:
    with_preferred = getattr(heuristic, "with_preferred", None) if use_preferred else None

    def evaluate(state: int) -> tuple[int | None, set[int] | tuple[()]]:
        return with_preferred(state) if with_preferred is not None else (heuristic(state), ())

    applicable, keep, add, apply, plain, is_goal = (
        model.applicable,
        model.keep,
        model.add,
        model.apply,
        model.plain,
        model.is_goal,
    )
    initial = model.initial
    parents: dict[int, int | None] = {initial: None}
    if is_goal(initial):
        monitor.check(0, 0, 0)
        return monitor.result(Status.SOLVED, (), model.plan_cost(()), initial_h=None)
    queue: AlternationQueue[int] = AlternationQueue()
    queue.push(0, initial, False)
    closed: set[int] = set()
    expanded = generated = evaluated = 0
    initial_h = best_h = None
    countdown = 1
    while queue:
        state = queue.pop()
        if state in closed:
            continue  # queued as a preferred and as a regular successor
        closed.add(state)
        countdown -= 1
        if not countdown:
            stop = monitor.check(expanded, generated, evaluated)
            if stop is not None:
                return monitor.result(stop, initial_h=initial_h)
            countdown = monitor.countdown(expanded, check_every)
        h, preferred = evaluate(state)
        evaluated += 1
        if state == initial:
            initial_h = best_h = h
            monitor.report(f"initial h {h}")
        if h is None:
            continue
        if h < best_h:
            best_h = h
            monitor.check(expanded, generated, evaluated)
            monitor.report(f"best h {h}")
        expanded += 1
        actions = applicable(state)
        generated += len(actions)
        for action in actions:
            successor = state & keep[action] | add[action] if plain else apply(state, action)
            if successor in parents:
                continue
            parents[successor] = state
            if is_goal(successor):
                monitor.check(expanded, generated, evaluated)
                plan = model.plan_to(parents, successor)
                return monitor.result(Status.SOLVED, plan, model.plan_cost(plan), initial_h=initial_h)
            queue.push(h, successor, action in preferred)
    monitor.check(expanded, generated, evaluated)
    return monitor.result(Status.UNSOLVABLE, initial_h=initial_h)
