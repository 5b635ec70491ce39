"""The discrete state space of a task on Python-int bitsets: which actions apply, what they yield.

A state is an int whose bit i is atom i (derived atoms included, so preconditions and goals
on derived atoms are plain bit tests).  Finding the applicable actions is the inner loop of
every search, so it never tests every action: the actions are arranged in a decision tree
over their precondition literals, as Fast Downward's successor generator does, and a state
only descends into the branches whose literal it satisfies.

The tree is compiled into one Python function of nested ``if`` tests on constant masks
(closure locals).  Measured on gripper, blocks and logistics, that function finds the
applicable actions 2-3 times faster than walking the same tree as data, which is what takes
blind breadth-first search past 300,000 expansions per second.  A tree too deep for
Python's block nesting, or too big to compile quickly, is walked as data instead.
"""

from __future__ import annotations

import sys
from collections import Counter
from collections.abc import Callable, Sequence
from itertools import groupby

from probplan.search.axioms import AxiomEvaluator
from probplan.task import Task

Literal = tuple[int, bool]  # (atom, required truth value)

_MAX_COMPILED_DEPTH = 80  # CPython refuses more than 100 levels of indentation
# CPython's compile() grows faster than linearly with the generated source and cannot be
# interrupted by the time limit's signal: 0.04 s for depot p10's 937 nodes, 0.8-1.1 s for
# the 6200-6400 of depot p20 and zenotravel p20, 6 s for recharging-robots p01's 18892,
# 68 s for transport-sat08 p10's 33341.  Larger trees are walked as data (about half the
# speed of the compiled walk, built in milliseconds).
_MAX_COMPILED_NODES = 4_000
_SWITCH_MIN = 8  # positive children from which a node becomes a switch


class SuccessorGenerator:
    """Applicable actions and successor states of a task, on int bitsets."""

    def __init__(self, task: Task) -> None:
        bits = task.bits
        self.task = task
        self.goal_pos = bits.goal_pos
        self.goal_neg = bits.goal_neg
        self.add = bits.add
        self.delete = bits.delete
        self.keep = tuple(~mask for mask in bits.delete)
        self.conditional = bits.conditional
        self.costs = bits.costs
        self.axioms = AxiomEvaluator(task) if task.axioms else None
        self.initial = self._derive(bits.init)
        # True when every successor is ``state & keep[a] | add[a]``: the searches inline it
        self.plain = self.axioms is None and not any(bits.conditional)
        self.applicable: Callable[[int], list[int]] = compile_applicable(
            [_preconditions(action.pre_pos, action.pre_neg) for action in task.actions]
        )

    def is_goal(self, state: int) -> bool:
        return state & self.goal_pos == self.goal_pos and not state & self.goal_neg

    def apply(self, state: int, action: int) -> int:
        """The state after ``action`` (applicable in ``state``), derived atoms recomputed."""
        add = self.add[action]
        delete = self.delete[action]
        for cond_pos, cond_neg, cond_add, cond_delete in self.conditional[action]:
            if state & cond_pos == cond_pos and not state & cond_neg:
                add |= cond_add
                delete |= cond_delete
        return self._derive(state & ~delete | add)

    def _derive(self, state: int) -> int:
        return state if self.axioms is None else self.axioms.derive(state)

    def transition(self, state: int, successor: int) -> int:
        """The cheapest action (lowest index among equals) leading from ``state`` to ``successor``.

        The searches store only each state's parent state, not the action: that keeps a
        generated state to one dict entry, and the actions of a plan are recovered here.
        """
        best = -1
        for action in self.applicable(state):
            if self.apply(state, action) == successor and (
                best < 0 or (self.costs[action], action) < (self.costs[best], best)
            ):
                best = action
        if best < 0:
            raise ValueError("no action leads from the state to its recorded successor")
        return best

    def plan_to(self, parents: dict[int, int | None], state: int) -> tuple[int, ...]:
        """The actions along the parent chain from the initial state to ``state``."""
        chain = [state]
        while (parent := parents[chain[-1]]) is not None:
            chain.append(parent)
        chain.reverse()
        return tuple(self.transition(s, t) for s, t in zip(chain, chain[1:], strict=False))

    def plan_cost(self, plan: Sequence[int]) -> int:
        return sum(self.costs[action] for action in plan)


def _preconditions(pre_pos: Sequence[int], pre_neg: Sequence[int]) -> list[Literal]:
    return [(atom, True) for atom in pre_pos] + [(atom, False) for atom in pre_neg]


# --- the decision tree -------------------------------------------------------------------

# A node: the operators whose every literal was tested on the way here, and one child per
# literal tested next.  An operator sits below the path of its literals in a fixed order.
Node = tuple[tuple[int, ...], list[tuple[Literal, "Node"]]]


def build_tree(preconditions: Sequence[Sequence[Literal]]) -> Node:
    """The decision tree of operators ``0 .. n-1`` with the given precondition literals.

    Literals are tested most frequent first, so that the shared tests sit near the root and
    the tree stays shallow; ties go to the lower atom, which makes the tree deterministic.
    """
    frequency = Counter(lit for pres in preconditions for lit in set(pres))
    order = sorted(frequency, key=lambda lit: (-frequency[lit], lit))
    rank = {lit: r for r, lit in enumerate(order)}
    items = [(tuple(sorted({rank[lit] for lit in pres})), op) for op, pres in enumerate(preconditions)]

    def build(items: list[tuple[tuple[int, ...], int]], depth: int) -> Node:
        here = tuple(op for ranks, op in items if len(ranks) == depth)
        deeper = sorted((item for item in items if len(item[0]) > depth), key=lambda i: i[0][depth])
        children = [
            (order[r], build(list(group), depth + 1))
            for r, group in groupby(deeper, key=lambda item: item[0][depth])
        ]
        return here, children

    return build(items, 0)


def _tree_shape(root: Node) -> tuple[int, int]:
    """(depth, number of nodes) of a tree, without recursion."""
    depth = nodes = 0
    stack = [(root, 0)]
    while stack:
        (_, children), d = stack.pop()
        nodes += 1
        depth = max(depth, d)
        stack.extend((child, d + 1) for _, child in children)
    return depth, nodes


def compile_applicable(preconditions: Sequence[Sequence[Literal]]) -> Callable[[int], list[int]]:
    """A function from a state to the operators whose literals all hold, in tree order."""
    longest = max((len(pres) for pres in preconditions), default=0)
    if sys.getrecursionlimit() < longest + 100:  # the tree is built and converted recursively
        sys.setrecursionlimit(longest + 100)
    root = build_tree(preconditions)
    depth, nodes = _tree_shape(root)
    if depth <= _MAX_COMPILED_DEPTH and nodes <= _MAX_COMPILED_NODES:
        return _compiled_walk(root)
    return _data_walk(root)


def _compiled_walk(root: Node) -> Callable[[int], list[int]]:
    """The tree as nested ``if`` tests; a node with many positive children as a switch.

    A switch ANDs the state with the mask of its children's atoms and visits only the
    children whose atom is set (each compiled into a function of its own, reached through
    a dict from bit to function): gripper's ``at-robby`` and ``free`` nodes have dozens of
    children of which one or two hold.  Measured on blind BFS: +30% expansions per second
    on gripper prob10, +10-20% on logistics, -3% on blocks (whose wide nodes hold several
    true children each).
    """
    atoms: set[int] = set()
    functions: list[tuple[str, list[str]]] = []
    switches: list[tuple[str, dict[int, str]]] = []

    def emit(node: Node, indent: str, lines: list[str]) -> None:
        here, children = node
        if here:
            lines.append(f"{indent}found += {here!r}")
        positive = [(atom, child) for (atom, value), child in children if value]
        sequential = children
        if len(positive) >= _SWITCH_MIN:
            sequential = [(lit, child) for lit, child in children if not lit[1]]
            table = {}
            for atom, child in positive:
                name = f"f{len(functions)}"
                body: list[str] = []
                functions.append((name, body))
                emit(child, "  ", body)
                table[atom] = name
                atoms.add(atom)
            switch = f"s{len(switches)}"
            switches.append((switch, table))
            lines += [
                f"{indent}m = state & m{switch}",
                f"{indent}while m:",
                f"{indent} low = m & -m",
                f"{indent} m ^= low",
                f"{indent} {switch}[low](state, found)",
            ]
        for (atom, value), child in sequential:
            atoms.add(atom)
            lines.append(f"{indent}if {'' if value else 'not '}state & b{atom}:")
            emit(child, indent + " ", lines)

    root_lines: list[str] = []
    emit(root, "  ", root_lines)
    source = ["def make(masks, switch_masks):"]
    source += [f" b{atom} = masks[{atom}]" for atom in sorted(atoms)]
    source += [f" m{name} = switch_masks[{i}]" for i, (name, _) in enumerate(switches)]
    for name, body in functions:
        source += [f" def {name}(state, found):", *(body or ["  pass"])]
    source += [
        f" {name} = {{" + ", ".join(f"b{a}: {f}" for a, f in table.items()) + "}" for name, table in switches
    ]
    source += [" def applicable(state):", "  found = []", *root_lines]
    source += ["  return found", " return applicable"]
    namespace: dict = {}
    exec(compile("\n".join(source), "<successor generator>", "exec"), namespace)  # noqa: S102
    switch_masks = [sum(1 << atom for atom in table) for _, table in switches]
    return namespace["make"]({atom: 1 << atom for atom in atoms}, switch_masks)


def _data_walk(root: Node) -> Callable[[int], list[int]]:
    # A data node: (operators, [(mask, required truth, child), ...])
    def convert(node: Node) -> tuple:
        here, children = node
        return here, [(1 << atom, value, convert(child)) for (atom, value), child in children]

    stack_root = [convert(root)]

    def applicable(state: int) -> list[int]:
        found: list[int] = []
        stack = stack_root[:]
        while stack:
            here, children = stack.pop()
            found += here
            for mask, value, child in children:
                if bool(state & mask) is value:
                    stack.append(child)
        return found

    return applicable
