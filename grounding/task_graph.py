"""NTG's conjugate task graph: the demonstrated actions as nodes, the transitions as edges.

Neural Task Graphs (Huang et al., CVPR 2019) turn a demonstration into a *conjugate* task
graph — nodes are actions, an edge i → j says that j may follow i — because a graph of
states would need a node per state, exponentially many.  The graph read off one
demonstration is its path only; the graph of the *task* has the edges of every other valid
order as well, which NTG's graph completion network learns to add (grounding/ntg.py).
This module is the part without learning:

- :func:`node_of`: the node an action belongs to.  A pick node names the object, not
  where it is picked from — "(pick item_3)" stands for ``pick-from-table item_3`` and
  ``pick-from-container item_3 c`` alike — because NTG's nodes are the demonstrated steps
  of the task (take item 3, put it into container 1), and our domains spell the source of
  a pick into the action's name, which a test scene that starts differently changes;
- :class:`TaskGraph`: nodes (START, the demonstrated nodes in order of appearance, END),
  the demonstrated path and the edges;
- :func:`complete_edges`: the training target of graph completion — every edge i → j for
  which some ordering of the demonstrated nodes that reaches the task's goal from the
  demonstration's first state has j right after i, found by search in the labelling task
  of Algorithm 1 (grounding/labels.py): NTG's training tasks give that graph from their
  annotations, ours from the same annotations the SGN trains on (the first symbolic state
  and the demonstrated actions) and the domain's definition.
"""

from __future__ import annotations

import random
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cache

from probplan.task import Task
from probplan_sim.symbolic import split_atom

START, END = "start", "end"
# schemas whose first argument is what they pick; the rest says where from
PICKS = ("pick-up", "unstack", "pick-from-table", "pick-from-container")


def node_of(action: str) -> str:
    """The node of a grounded action: a pick without its source, any other action itself."""
    schema, args = split_atom(action)
    return f"(pick {args[0]})" if schema in PICKS else action


def groundings(node: str, actions: Iterable[str]) -> tuple[str, ...]:
    """The grounded ``actions`` of ``node``, in their order."""
    return tuple(a for a in actions if node_of(a) == node)


@dataclass(frozen=True)
class TaskGraph:
    nodes: tuple[str, ...]  # START, the demonstrated nodes in order of first appearance, END
    path: tuple[int, ...]  # the demonstration: START, a node per action, END
    edges: frozenset[tuple[int, int]]
    steps: tuple[int, ...]  # per node, the demonstration state it leaves: 0 for START, T for END

    @classmethod
    def of_demonstration(cls, actions: Sequence[str]) -> TaskGraph:
        """The graph one demonstration shows: its path and nothing else."""
        index: dict[str, int] = {START: 0}
        steps = [0]
        path = [0]
        for t, action in enumerate(actions):
            node = node_of(action)
            if node not in index:
                index[node] = len(index)
                steps.append(t + 1)
            path.append(index[node])
        index[END] = len(index)
        steps.append(len(actions))
        path.append(index[END])
        return cls(tuple(index), tuple(path), frozenset(zip(path, path[1:], strict=False)), tuple(steps))

    @property
    def end(self) -> int:
        return len(self.nodes) - 1

    def allowed(self, i: int, j: int) -> bool:
        """Whether i → j can be an edge: no loop, nothing into START, nothing out of END."""
        return i != j and j != 0 and i != self.end and 0 <= i < len(self.nodes) and 0 < j < len(self.nodes)

    def with_edges(self, edges: Iterable[tuple[int, int]]) -> TaskGraph:
        """This graph with ``edges`` added; they must join two of its nodes."""
        extra = frozenset(edges)
        bad = [e for e in extra if not self.allowed(*e)]
        if bad:
            raise ValueError(f"edges {sorted(bad)[:3]} do not join two nodes of the graph")
        return TaskGraph(self.nodes, self.path, self.edges | extra, self.steps)

    def successors(self, i: int) -> tuple[int, ...]:
        return tuple(sorted(j for k, j in self.edges if k == i))


class ValidOrders:
    """The valid orders of a graph's demonstrated nodes — each used as often as the
    demonstration uses it — from the state ``start`` to one satisfying ``goal``: the
    training targets of graph completion (:meth:`edges`) and of the engine
    (:meth:`next_actions`).  ``start`` and ``goal`` are atom numbers of ``task``, whose
    actions are the groundings of each node.  When no order is valid (an execution the
    symbols cannot follow, such as a stack that fell) the demonstration is the only one."""

    def __init__(self, graph: TaskGraph, task: Task, start: frozenset[int], goal: frozenset[int]) -> None:
        self.graph, self.task, self.start, self.goal = graph, task, start, goal
        by_node: dict[str, list] = {}
        for action in task.actions:
            by_node.setdefault(node_of(action.name), []).append(action)
        self.options = {k: by_node.get(graph.nodes[k], []) for k in range(1, graph.end)}
        counts = Counter(graph.path[1:-1])
        self.initial = tuple(counts.get(k, 0) for k in range(len(graph.nodes)))
        self.solvable = cache(self._solvable)
        self.valid = self.solvable(start, self.initial)

    def moves(
        self, state: frozenset[int], left: tuple[int, ...]
    ) -> Iterable[tuple[int, str, frozenset[int], tuple]]:
        """(node, action, state after, nodes left after) of every applicable grounding of a node left."""
        for k, actions in self.options.items():
            if left[k]:
                for action in actions:
                    if self.task.applicable(state, action):
                        rest = left[:k] + (left[k] - 1,) + left[k + 1 :]
                        yield k, action.name, self.task.successor(state, action), rest

    def _solvable(self, state: frozenset[int], left: tuple[int, ...]) -> bool:
        if not any(left):
            return self.goal <= state
        return any(self.solvable(after, rest) for _, _, after, rest in self.moves(state, left))

    def edges(self) -> frozenset[tuple[int, int]]:
        """Every edge i → j some valid order has (j right after i)."""
        if not self.valid:
            return self.graph.edges
        edges: set[tuple[int, int]] = set()
        seen = set()
        frontier = [(self.start, self.initial, 0)]
        while frontier:
            state, left, last = frontier.pop()
            if not any(left):
                edges.add((last, self.graph.end))
                continue
            for k, _, after, rest in self.moves(state, left):
                if self.solvable(after, rest):
                    edges.add((last, k))
                    if (after, rest, k) not in seen:
                        seen.add((after, rest, k))
                        frontier.append((after, rest, k))
        return frozenset(edges)

    def next_actions(self, actions: Sequence[str]) -> list[frozenset[str]]:
        """After each prefix of ``actions`` (a valid order: the demonstrated one or one of
        :meth:`sample`'s; the empty prefix first, the whole last), the actions that continue
        some valid order: the next one of ``actions`` and its alternatives (empty after the
        last: only STOP is valid)."""
        if not self.valid:
            return [frozenset({a}) for a in actions] + [frozenset()]
        named = {a.name: a for a in self.task.actions}
        node = {name: k for k, name in enumerate(self.graph.nodes)}
        state, left = self.start, self.initial
        valid = []
        for action in (*actions, None):
            valid.append(
                frozenset(n for _, n, after, rest in self.moves(state, left) if self.solvable(after, rest))
            )
            if action is not None:
                k = node[node_of(action)]
                state = self.task.successor(state, named[action])
                left = left[:k] + (left[k] - 1,) + left[k + 1 :]
        return valid

    def sample(self, rng: random.Random) -> tuple[str, ...] | None:
        """A valid order drawn step by step, each valid next action equally likely (None
        when no order is valid): the other orders the complete graph allows, which the
        engine is trained along too (grounding/reordering.py builds their observations)."""
        if not self.valid:
            return None
        state, left, order = self.start, self.initial, []
        while any(left):
            _, name, state, left = rng.choice(
                [move for move in self.moves(state, left) if self.solvable(move[2], move[3])]
            )
            order.append(name)
        return tuple(order)


def complete_edges(
    graph: TaskGraph, task: Task, start: frozenset[int], goal: frozenset[int]
) -> frozenset[tuple[int, int]]:
    """The edges of every valid order of the demonstrated nodes (:class:`ValidOrders`)."""
    return ValidOrders(graph, task, start, goal).edges()
