"""The goal agenda: reach the goal atoms in layers, bottom of the towers first.

Greedy search with hFF has no notion that a goal atom reached too early must be undone:
on random 64-block towers it wanders for minutes (Fast Downward's lama-first too) and
its plans run to 900 steps.  Koehler and Hoffmann's goal agenda (JAIR 12, 2000; FF's
default) orders the goal atoms first: ``g`` goes before ``g'`` when reaching ``g`` in a
state where ``g'`` holds would make ``g'`` false — *reasonable orderings*, with Hoffmann,
Porteous and Sebastia's interference tests (JAIR 22, 2004):

- every action that adds ``g`` deletes ``g'``; or
- a fact every such action needs is mutex with ``g'`` (one of the grounder's invariant
  groups, ``Task.mutex_groups``, holds both).

In the blocks world ``(on a b)`` goes before ``(on c a)``: stacking ``a`` needs
``(holding a)``, which no state holds together with ``(on c a)``.  Goal atoms in a cycle
of orderings share a layer; a layer is the longest chain of orderings below it.  The
search then runs once per layer, from where the last one ended, for every goal atom of
that layer and the layers before (negative goals and derived ones with the last), and
the plans are joined.  That is incomplete — a layer's search can end where the rest of
the goal is unreachable — so a layer that fails hands over to one search for the whole
goal from the initial state, with what is left of the limits.  A layer can also be far
harder than the whole goal: in IPC blocks probBLOCKS-17-0 the goal tower's bottom block
stands on one the tower needs near its top, no goal atom says to move it first, and the
eleventh layer's search ran 26 000 expansions without a plan where one search of the
whole goal needs 4 500.  So a layer gets at most ``LAYER_MIN_EXPANSIONS`` or
``LAYER_GROWTH`` times the expansions of the layers before it, whichever is more, and
hands over when it needs more.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

from probplan.graph import strongly_connected_components
from probplan.outcome import Limits, SearchResult, Status
from probplan.task import Action, Task

Search = Callable[[Task, Limits], SearchResult]
# A layer's expansion budget: at least this many, or this many times the layers' before
# (the 8-block and 64-block towers' layers take 2-133 expansions each)
LAYER_MIN_EXPANSIONS = 1000
LAYER_GROWTH = 4


def goal_agenda(task: Task) -> tuple[tuple[int, ...], ...]:
    """The task's positive goal atoms in layers, first layer first (one layer when no
    ordering holds).  Derived goal atoms, which no action adds, go into the last layer."""
    goals = [g for g in task.goal_pos if g < task.num_basic]
    derived = tuple(g for g in task.goal_pos if g >= task.num_basic)
    before = _orderings(task, goals)
    layers = _layers(goals, before)
    if derived:
        layers = (*layers[:-1], tuple(sorted((*layers[-1], *derived)))) if layers else (derived,)
    return layers


def agenda_search(task: Task, search: Search, limits: Limits) -> SearchResult:
    """``search`` layer by layer along :func:`goal_agenda` (plain ``search`` when there is
    one layer), falling back to ``search`` on the whole task when a layer finds no plan
    within its budget."""
    layers = goal_agenda(task)
    if len(layers) <= 1:
        return search(task, limits)
    state = task.initial_state()
    steps: list[int] = []
    expanded = generated = evaluated = 0
    for depth in range(1, len(layers) + 1):
        last = depth == len(layers)
        goal = tuple(sorted(g for layer in layers[:depth] for g in layer))
        sub = _replace(task, state, goal, task.goal_neg if last else ())
        result = search(sub, _layer_limits(limits, expanded))
        expanded += result.expanded
        generated += result.generated
        evaluated += result.statistics.get("evaluated", 0)
        if result.plan is None:
            if result.status in (Status.TIMEOUT, Status.OUT_OF_MEMORY) or (
                depth == 1 and result.status is Status.UNSOLVABLE  # unreachable from the start
            ):
                return _joined(task, result.status, None, expanded, generated, evaluated, len(layers))
            whole = search(task, _rest(limits, expanded))
            statistics = {**whole.statistics, "agenda_layers": len(layers), "agenda_fallback": True}
            return SearchResult(
                whole.status,
                whole.plan,
                whole.cost,
                expanded + whole.expanded,
                generated + whole.generated,
                statistics,
            )
        for index in result.plan:
            state = task.successor(state, task.actions[index])
        steps += result.plan
    return _joined(task, Status.SOLVED, tuple(steps), expanded, generated, evaluated, len(layers))


def _orderings(task: Task, goals: Sequence[int]) -> dict[int, set[int]]:
    """goal → the goal atoms reasonably ordered before it."""
    mutex: dict[int, set[int]] = {}
    for group in task.mutex_groups:
        for atom in group:
            mutex.setdefault(atom, set()).update(group)
    goal_set = set(goals)
    needs: dict[int, set[int] | None] = {}  # goal → facts every achiever needs
    kills: dict[int, set[int] | None] = {}  # goal → facts every achiever deletes
    for action in task.actions:
        for adds, needed, deleted in _achievements(action):
            for goal in goal_set.intersection(adds):
                needs[goal] = needed if needs.get(goal) is None else needs[goal] & needed
                kills[goal] = deleted if kills.get(goal) is None else kills[goal] & deleted
    before: dict[int, set[int]] = {g: set() for g in goals}
    for first in goals:
        if first not in needs:
            continue  # no action adds it: true from the start or never
        destroyed = set(kills[first] or ())
        for fact in needs[first] or ():
            destroyed |= mutex.get(fact, set()) - {fact}
        for second in goal_set.intersection(destroyed) - {first}:
            before[second].add(first)
    return before


def _achievements(action: Action) -> list[tuple[tuple[int, ...], set[int], set[int]]]:
    """(atoms added, facts needed, atoms deleted) for the action's plain effect and each
    conditional effect (whose condition is needed too)."""
    plain = (action.add, set(action.pre_pos), set(action.delete))
    conditional = [
        (effect.add, set(action.pre_pos) | set(effect.condition_pos), set(action.delete) | set(effect.delete))
        for effect in action.conditional
    ]
    return [plain, *conditional]


def _layers(goals: Sequence[int], before: dict[int, set[int]]) -> tuple[tuple[int, ...], ...]:
    """Goals grouped by the longest chain of orderings below their strongly connected
    component."""
    number = {goal: i for i, goal in enumerate(goals)}
    after: dict[int, set[int]] = {i: set() for i in range(len(goals))}
    for goal in goals:
        for first in before[goal]:
            after[number[first]].add(number[goal])
    depth: dict[int, int] = {}
    for component in strongly_connected_components(len(goals), after):  # sources first
        below = {g for i in component for g in before[goals[i]]} - {goals[i] for i in component}
        level = 1 + max((depth[g] for g in below), default=-1)
        depth.update((goals[i], level) for i in component)
    layers: list[list[int]] = [[] for _ in range(1 + max(depth.values(), default=-1))]
    for goal in goals:
        layers[depth[goal]].append(goal)
    return tuple(tuple(sorted(layer)) for layer in layers)


def _replace(task: Task, state: frozenset[int], goal_pos: tuple[int, ...], goal_neg: tuple[int, ...]) -> Task:
    basic = frozenset(a for a in state if a < task.num_basic)
    return replace(task, init=basic, goal_pos=goal_pos, goal_neg=goal_neg)


def _layer_limits(limits: Limits, expanded: int) -> Limits:
    own = max(LAYER_MIN_EXPANSIONS, LAYER_GROWTH * expanded)
    rest = _rest(limits, expanded).max_expansions
    return Limits(limits.deadline, own if rest is None else min(own, rest))


def _rest(limits: Limits, expanded: int) -> Limits:
    if limits.max_expansions is None:
        return limits
    return Limits(limits.deadline, max(0, limits.max_expansions - expanded))


def _joined(
    task: Task,
    status: Status,
    steps: tuple[int, ...] | None,
    expanded: int,
    generated: int,
    evaluated: int,
    layers: int,
) -> SearchResult:
    cost = None if steps is None else sum(task.actions[i].cost for i in steps)
    statistics = {"evaluated": evaluated, "agenda_layers": layers, "agenda_fallback": False}
    return SearchResult(status, steps, cost, expanded, generated, statistics)
