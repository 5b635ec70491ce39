"""Eager best-first search: greedy (gbfs), A* (astar), weighted A* (wastar), uniform cost (ucs).

One skeleton, four orderings of the open list (smaller first, ties first-in first-out):

=======  ===================  ========================================================
search   key                  plan
=======  ===================  ========================================================
ucs      g                    cheapest (h is not computed)
astar    (g + h, h)           cheapest when h is admissible (closed states reopened)
wastar   (g + w·h, h)         cost at most w times the cheapest, for admissible h
gbfs     h                    any; the search aims at speed
=======  ===================  ========================================================

States are evaluated when first generated (eager); a state the heuristic calls a dead end
is remembered and never queued.  The goal is tested at expansion, which the cost bounds of
A*, weighted A* and ucs need; greedy search tests it at generation.  States map to their
parent state and best g in two dicts; a queued item is ``(g, state)``, and an item whose g
is above the state's best g is stale and skipped.  A search without reopening (gbfs) still
moves a state's parent to a cheaper path it finds, which costs nothing and shortens the
plan.

With preferred operators (hFF), successors reached by a preferred action of the expanded
state also go into a second queue; the two are popped in alternation, as in Fast
Downward's eager greedy search.
The heuristic is evaluated once more for each expanded state to get its preferred actions:
storing them for every queued state would cost far more memory than the time saved.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from probplan.outcome import SearchResult, Status
from probplan.search.heuristics import Heuristic
from probplan.search.monitor import Monitor
from probplan.search.open_lists import AlternationQueue
from probplan.search.successors import SuccessorGenerator


@dataclass(frozen=True)
class Ordering:
    """How a best-first search ranks a state with cost so far g and estimate h."""

    name: str
    key: Callable[[int, int], object]
    reopen: bool  # whether a cheaper path to an expanded state expands it again
    reports_f: bool  # progress reports the f bound (optimal searches) besides best h
    # test the goal when a state is generated: sound for a search that promises no bound,
    # and it ends greedy search as soon as a goal appears, not when the queues reach it
    goal_at_generation: bool = False


def ordering(search: str, weight: float) -> Ordering:
    if search == "ucs":
        return Ordering("ucs", lambda g, h: g, reopen=True, reports_f=True)
    if search == "astar":
        return Ordering("astar", lambda g, h: (g + h, h), reopen=True, reports_f=True)
    if search == "wastar":
        return Ordering("wastar", lambda g, h: (g + weight * h, h), reopen=True, reports_f=False)
    if search == "gbfs":
        return Ordering("gbfs", lambda g, h: h, reopen=False, reports_f=False, goal_at_generation=True)
    raise ValueError(f"not a best-first search: {search!r}")


def best_first_search(
    model: SuccessorGenerator,
    heuristic: Heuristic | None,
    order: Ordering,
    monitor: Monitor,
    *,
    use_preferred: bool = False,
    check_every: int = 1,
) -> SearchResult:
    """Search with ``order``; ``heuristic`` None means h = 0 everywhere (uniform cost)."""
    evaluate = heuristic if heuristic is not None else _zero
    with_preferred = getattr(heuristic, "with_preferred", None) if use_preferred else None
    key, reopen, goal_at_generation = order.key, order.reopen, order.goal_at_generation
    applicable, keep, add, apply, plain, costs, is_goal = (
        model.applicable,
        model.keep,
        model.add,
        model.apply,
        model.plain,
        model.costs,
        model.is_goal,
    )
    initial = model.initial
    expanded = generated = 0
    evaluated = 1
    h = evaluate(initial)
    if h is None:
        monitor.check(expanded, generated, evaluated)
        return monitor.result(Status.UNSOLVABLE, initial_h=None)
    parents: dict[int, int | None] = {initial: None}
    best_g: dict[int, int] = {initial: 0}
    h_of: dict[int, int] = {initial: h}  # for reopening only, so no second evaluation
    closed: set[int] = set()  # expanded states (stale items are caught by g, repeats here)
    queue: AlternationQueue[tuple[int, int]] = AlternationQueue()
    queue.push(key(0, h), (0, initial), False)
    best_h = h
    f_bound = None
    monitor.report(f"initial h {h}")
    countdown = 1
    while queue:
        queued_g, state = queue.pop()
        g = best_g[state]
        if state in closed or (reopen and queued_g > g):
            continue  # queued twice, or stale: a cheaper path was queued since
        countdown -= 1
        if not countdown:
            stop = monitor.check(expanded, generated, evaluated)
            if stop is not None:
                return monitor.result(stop, initial_h=h_of[initial])
            countdown = monitor.countdown(expanded, check_every)
        closed.add(state)
        expanded += 1
        if order.reports_f:
            f = g + h_of[state]
            if f_bound is None or f > f_bound:
                f_bound = f
                monitor.check(expanded, generated, evaluated)
                monitor.report(f"f = {f}")
        if is_goal(state):
            monitor.check(expanded, generated, evaluated)
            plan = model.plan_to(parents, state)
            return monitor.result(Status.SOLVED, plan, model.plan_cost(plan), initial_h=h_of[initial])
        preferred: set[int] = set()
        if with_preferred is not None:
            preferred = with_preferred(state)[1]
            evaluated += 1
        actions = applicable(state)
        generated += len(actions)
        for action in actions:
            successor = state & keep[action] | add[action] if plain else apply(state, action)
            new_g = g + costs[action]
            old_g = best_g.get(successor)
            if old_g is None:
                best_g[successor] = new_g
                parents[successor] = state
                if goal_at_generation and is_goal(successor):
                    monitor.check(expanded, generated, evaluated)
                    plan = model.plan_to(parents, successor)
                    return monitor.result(Status.SOLVED, plan, model.plan_cost(plan), initial_h=h_of[initial])
                h = evaluate(successor)
                evaluated += 1
                if h is None:
                    continue
                if reopen:
                    h_of[successor] = h
                queue.push(key(new_g, h), (new_g, successor), action in preferred)
                if h < best_h:
                    best_h = h
                    monitor.check(expanded, generated, evaluated)
                    monitor.report(f"best h {h} at g {new_g}")
            elif new_g < old_g:
                best_g[successor] = new_g
                parents[successor] = state
                if reopen and successor in h_of:  # (a dead end is not in h_of)
                    closed.discard(successor)
                    queue.push(key(new_g, h_of[successor]), (new_g, successor), action in preferred)
    monitor.check(expanded, generated, evaluated)
    return monitor.result(Status.UNSOLVABLE, initial_h=h_of[initial])


def _zero(state: int) -> int:
    return 0
