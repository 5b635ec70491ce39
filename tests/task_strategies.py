"""Hypothesis strategies for small random ground Tasks, and brute-force oracles for them.

The tasks exercise everything the compiled Task can express: negative preconditions and
goals, conditional effects (with negative conditions), stratified axioms (derived atoms
read positively within their layer and negatively only below it), preconditions on derived
atoms, and action costs including 0.  They are small enough (at most 6 basic atoms) that
the oracles enumerate the whole reachable state space through the reference semantics of
``Task.successor``, which shares no code with the bitset search.

Typical use::

    @given(tasks())
    def test_something(task): ...
"""

from __future__ import annotations

import heapq
from collections import deque

from hypothesis import strategies as st

from probplan.task import Action, Axiom, ConditionalEffect, Task

MAX_BASIC = 6
MAX_DERIVED = 3
MAX_ACTIONS = 8

State = frozenset[int]


def _subsets(atoms: list[int], max_size: int = 3) -> st.SearchStrategy[tuple[int, ...]]:
    if not atoms:
        return st.just(())
    return st.lists(st.sampled_from(atoms), max_size=max_size, unique=True).map(lambda xs: tuple(sorted(xs)))


@st.composite
def _literals(draw: st.DrawFn, positive: list[int], negative: list[int], max_size: int = 3):
    """Disjoint positive and negative condition atoms."""
    pos = draw(_subsets(positive, max_size))
    neg = tuple(a for a in draw(_subsets(negative, max_size)) if a not in pos)
    return pos, neg


@st.composite
def tasks(
    draw: st.DrawFn,
    *,
    conditional: bool = True,
    axioms: bool = True,
    negative: bool = True,
    costs: bool = True,
) -> Task:
    num_basic = draw(st.integers(1, MAX_BASIC))
    num_derived = draw(st.integers(0, MAX_DERIVED)) if axioms else 0
    basic = list(range(num_basic))
    derived = list(range(num_basic, num_basic + num_derived))
    every = basic + derived
    layer_of = {d: draw(st.integers(0, 1)) for d in derived}
    # derived atoms are numbered in layer order, as the grounder numbers them
    derived_by_layer = sorted(derived, key=lambda d: (layer_of[d], d))
    renumber = {old: num_basic + i for i, old in enumerate(derived_by_layer)}
    layer_of = {renumber[d]: layer for d, layer in layer_of.items()}
    maybe_negative = every if negative else []

    rules = []
    for head in sorted(layer_of):
        layer = layer_of[head]
        readable = basic + [d for d in layer_of if layer_of[d] <= layer]
        below = basic + [d for d in layer_of if layer_of[d] < layer] if negative else []
        for _ in range(draw(st.integers(1, 2))):
            pos, neg = draw(_literals(readable, below, 2))
            rules.append(Axiom(head, pos, tuple(a for a in neg if a != head), layer))
    rules.sort(key=lambda ax: ax.layer)

    actions = []
    for i in range(draw(st.integers(1, MAX_ACTIONS))):
        pre_pos, pre_neg = draw(_literals(every, maybe_negative))
        effects = []
        if conditional:
            for _ in range(draw(st.integers(0, 2))):
                cond_pos, cond_neg = draw(_literals(every, maybe_negative, 2))
                effects.append(
                    ConditionalEffect(cond_pos, cond_neg, draw(_subsets(basic, 2)), draw(_subsets(basic, 2)))
                )
        cost = draw(st.integers(0, 3)) if costs else 1
        actions.append(
            Action(
                f"(a{i})",
                pre_pos,
                pre_neg,
                draw(_subsets(basic)),
                draw(_subsets(basic)),
                tuple(effects),
                cost,
            )
        )
    goal_pos, goal_neg = draw(_literals(every, maybe_negative))
    return Task(
        name="random",
        domain_name="random",
        atoms=tuple(f"(p{i})" for i in range(num_basic + num_derived)),
        num_basic=num_basic,
        init=frozenset(draw(_subsets(basic, MAX_BASIC))),
        goal_pos=goal_pos,
        goal_neg=goal_neg,
        actions=tuple(actions),
        axioms=tuple(rules),
        has_costs=costs,
    )


# --- oracles: the explicit state space through the reference semantics ---------------------


def to_bits(state: State) -> int:
    return sum(1 << atom for atom in state)


def transitions(task: Task, limit: int | None = None) -> dict[State, list[tuple[int, State]]]:
    """Every reachable state (with derived atoms) and its (action, successor) pairs; with
    ``limit``, the first ``limit`` states met breadth-first (successors past it are named in
    the pairs but not explored)."""
    start = task.initial_state()
    graph: dict[State, list[tuple[int, State]]] = {}
    queue = deque([start])
    graph[start] = []
    while queue:
        state = queue.popleft()
        for index, action in enumerate(task.actions):
            if task.applicable(state, action):
                successor = task.successor(state, action)
                graph[state].append((index, successor))
                if successor not in graph and (limit is None or len(graph) < limit):
                    graph[successor] = []
                    queue.append(successor)
    return graph


def shortest_length(task: Task) -> int | None:
    """The fewest actions of any plan, None when there is no plan."""
    start = task.initial_state()
    graph = transitions(task)
    depth = {start: 0}
    queue = deque([start])
    while queue:
        state = queue.popleft()
        if task.is_goal(state):
            return depth[state]
        for _, successor in graph[state]:
            if successor not in depth:
                depth[successor] = depth[state] + 1
                queue.append(successor)
    return None


def goal_distances(task: Task) -> dict[State, int]:
    """h*: the cheapest cost from every reachable state that can reach the goal."""
    graph = transitions(task)
    backward: dict[State, list[tuple[int, State]]] = {s: [] for s in graph}
    for state, edges in graph.items():
        for action, successor in edges:
            backward[successor].append((task.actions[action].cost, state))
    distance = {s: 0 for s in graph if task.is_goal(s)}
    heap = [(0, sorted(s), s) for s in distance]
    heapq.heapify(heap)
    while heap:
        d, _, state = heapq.heappop(heap)
        if d > distance[state]:
            continue
        for cost, predecessor in backward[state]:
            if d + cost < distance.get(predecessor, d + cost + 1):
                distance[predecessor] = d + cost
                heapq.heappush(heap, (d + cost, sorted(predecessor), predecessor))
    return distance


def cheapest_cost(task: Task) -> int | None:
    return goal_distances(task).get(task.initial_state())


def execute(task: Task, plan: tuple[int, ...]) -> State:
    """The state a plan ends in; fails the test when a step is not applicable."""
    state = task.initial_state()
    for step, index in enumerate(plan):
        action = task.actions[index]
        assert task.applicable(state, action), f"step {step}: {action.name} is not applicable"
        state = task.successor(state, action)
    return state
