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
from functools import reduce
from itertools import groupby
from operator import or_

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
_SWITCH_MIN = 8  # positive children with subtrees from which a node switches over them
_LEAF_TABLE_MIN = 3  # positive leaf children from which a node looks them up in tables
_LEAF_CHUNK = 8  # leaves per table of all their subsets: 256 entries


class SuccessorGenerator:
    """Applicable actions and successor states of a task, on int bitsets."""

    def __init__(self, task: Task, applicable: Callable[[int], list[int]] | None = None) -> None:
        """``applicable``: the applicability function of a task with the same actions and
        mutex groups (another initial state or goal), instead of compiling it again."""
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
        self.applicable: Callable[[int], list[int]] = applicable or compile_applicable(
            action_literals(task),
            task.mutex_groups,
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


def action_literals(task: Task) -> list[list[Literal]]:
    """Each action's precondition as literals: what the decision tree is built from."""
    return [
        [(atom, True) for atom in action.pre_pos] + [(atom, False) for atom in action.pre_neg]
        for action in task.actions
    ]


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


def compile_applicable(
    preconditions: Sequence[Sequence[Literal]], mutex_groups: Sequence[Sequence[int]] = ()
) -> Callable[[int], list[int]]:
    """A function from a state to the operators whose literals all hold, in ``listing_order``.

    ``mutex_groups``: sets of atoms no state reachable from the initial state holds two of:
    a hint for the layout; the function is right on every state.
    """
    longest = max((len(pres) for pres in preconditions), default=0)
    if sys.getrecursionlimit() < longest + 100:  # the tree is built and converted recursively
        sys.setrecursionlimit(longest + 100)
    root = build_tree(preconditions)
    depth, nodes = _tree_shape(root)
    if depth <= _MAX_COMPILED_DEPTH and nodes <= _MAX_COMPILED_NODES:
        return _compiled_walk(root, mutex_groups)
    return _data_walk(root)


def _compiled_walk(root: Node, mutex_groups: Sequence[Sequence[int]] = ()) -> Callable[[int], list[int]]:
    """The tree as nested ``if`` tests, with two kinds of lookup for positive children.

    Children that are leaves (operators, nothing below) are looked up in tables, up to
    ``_LEAF_CHUNK`` of them at a time: the state ANDed with their atoms indexes the
    operators of exactly the children that hold, one lookup instead of a test per child
    whatever number of them holds (blocks' ``clear ?y`` nodes have seven or eight ``holding
    ?x`` leaves, rovers' ``at ?r ?w`` nodes five of which most hold).  More leaves than that
    in one mutex group share one table of single atoms.  Children with subtrees, from
    ``_SWITCH_MIN`` of them, are a switch: the state ANDed with their atoms, and only the
    children whose bit is set are visited, each compiled into a function of its own
    (gripper's ``at-robby`` and ``free`` nodes have dozens of children of which one or two
    hold).  Measured on the applicable actions of 5000 random-walk states, against the
    switch alone (benchmarks/generators_ab.py): blocks 1.3-1.7x, gripper 2x, logistics
    1.8x, satellite 1.5x, rovers 1.3x faster, none slower beyond noise (docs/search.md).
    """
    groups_of: dict[int, set[int]] = {}
    for group, members in enumerate(mutex_groups):
        for atom in members:
            groups_of.setdefault(atom, set()).add(group)

    def exclusive(literals: list[int]) -> bool:
        """At most one of the atoms holds: one mutex group holds them all."""
        return bool(set.intersection(*(groups_of.get(atom, set()) for atom in literals)))

    atoms: set[int] = set()
    functions: list[tuple[str, list[str]]] = []
    switches: list[dict[int, str]] = []  # bit -> the function of the child with that atom
    tables: list[dict[int, tuple[int, ...]]] = []  # state & mask -> operators of the leaves
    # (the mask of a table is the union of its keys)
    single_atom_table = False  # one is keyed by the one atom of a group a state holds

    def emit(node: Node, indent: str, lines: list[str]) -> None:
        nonlocal single_atom_table
        here, children = node
        if here:
            lines.append(f"{indent}found += {here!r}")
        leaves, switched, rest = _arrange(children)
        if leaves:
            if len(leaves) > _LEAF_CHUNK and exclusive([atom for atom, _ in leaves]):
                # keyed by the one atom of the group a state holds, or none; a state with two
                # has no entry, and the walk as data answers it (see below)
                here_tables = [{0: (), **{1 << atom: child[0] for atom, child in leaves}}]
                single_atom_table = True
            else:
                here_tables = [_subset_table(chunk) for chunk in _chunks(leaves, _LEAF_CHUNK)]
            for table in here_tables:
                lines.append(f"{indent}found += t{len(tables)}[state & mt{len(tables)}]")
                tables.append(table)
        if switched:
            table = {}
            for atom, child in switched:
                table[atom] = name = f"f{len(functions)}"
                body: list[str] = []
                functions.append((name, body))
                emit(child, "  ", body)
            atoms.update(table)
            lines += [
                f"{indent}m = state & ms{len(switches)}",
                f"{indent}while m:",
                f"{indent} low = m & -m",
                f"{indent} m ^= low",
                f"{indent} s{len(switches)}[low](state, found)",
            ]
            switches.append(table)
        for (atom, value), child in rest:
            atoms.add(atom)
            lines.append(f"{indent}if {'' if value else 'not '}state & b{atom}:")
            emit(child, indent + " ", lines)

    root_lines: list[str] = []
    emit(root, "  ", root_lines)
    source = ["def make(masks, tables, walk):"]
    source += [f" b{atom} = masks[{atom}]" for atom in sorted(atoms)]
    source += [f" ms{i} = {' | '.join(f'b{atom}' for atom in table)}" for i, table in enumerate(switches)]
    for i in range(len(tables)):
        source += [f" t{i}, mt{i} = tables[{i}]"]
    for name, body in functions:
        source += [f" def {name}(state, found):", *(body or ["  pass"])]
    source += [
        f" s{i} = {{" + ", ".join(f"b{atom}: {name}" for atom, name in table.items()) + "}"
        for i, table in enumerate(switches)
    ]
    source += [" def applicable(state):", "  found = []"]
    if single_atom_table:
        # The groups hold on every state reachable from the task's initial state; a search
        # from elsewhere (the SP baseline plans from a thresholded belief) may meet a state
        # with two atoms of one, which a single-atom table has no key for.  try costs
        # nothing until it catches.
        source += [
            "  try:",
            *(" " + line for line in root_lines),
            "  except KeyError:",
            "   return walk(state)",
        ]
    else:
        source += root_lines
    source += ["  return found", " return applicable"]
    namespace: dict = {}
    exec(compile("\n".join(source), "<successor generator>", "exec"), namespace)  # noqa: S102
    with_masks = [(table, reduce(or_, table)) for table in tables]
    walk = _data_walk(root) if single_atom_table else None
    return namespace["make"]({atom: 1 << atom for atom in atoms}, with_masks, walk)


def _chunks(items: list, size: int) -> list[list]:
    """``items`` in consecutive chunks of at most ``size``, as equal in length as can be."""
    count = -(-len(items) // size)
    return [items[i * len(items) // count : (i + 1) * len(items) // count] for i in range(count)]


def _subset_table(leaves: list[tuple[int, Node]]) -> dict[int, tuple[int, ...]]:
    """For every subset of the leaves' atoms, as a mask, the operators of those leaves in order."""
    table: dict[int, tuple[int, ...]] = {0: ()}
    for atom, (operators, _) in leaves:
        bit = 1 << atom
        table.update({key | bit: ops + operators for key, ops in table.items()})
    return table


def _arrange(children: list[tuple[Literal, Node]]) -> tuple[list, list, list]:
    """A node's children as the walks visit them: the positive leaves, looked up in tables
    (from ``_LEAF_TABLE_MIN`` of them, in tree order); the other positive children, from
    ``_SWITCH_MIN`` of them, by atom (the switch takes the state's bits lowest first), both
    as (atom, child); the rest in tree order, as (literal, child)."""
    positive = [(atom, child) for (atom, value), child in children if value]
    leaves = [(atom, child) for atom, child in positive if not child[1]]
    if len(leaves) < _LEAF_TABLE_MIN:
        leaves = []
    tabled = {atom for atom, _ in leaves}
    switched = sorted(((a, c) for a, c in positive if a not in tabled), key=lambda item: item[0])
    if len(switched) < _SWITCH_MIN:
        switched = []
    done = tabled | {atom for atom, _ in switched}
    rest = [(lit, child) for lit, child in children if not (lit[1] and lit[0] in done)]
    return leaves, switched, rest


def _visiting_order(children: list[tuple[Literal, Node]]) -> list[tuple[Literal, Node]]:
    leaves, switched, rest = _arrange(children)
    return [((atom, True), child) for atom, child in leaves + switched] + rest


def listing_order(preconditions: Sequence[Sequence[Literal]]) -> list[int]:
    """The operators in the order ``compile_applicable``'s function lists the applicable ones
    (the same for every state): the belief search breaks ties by it on 0/1 beliefs, so that
    it expands what the discrete search does."""
    order: list[int] = []
    stack = [build_tree(preconditions)]
    while stack:
        here, children = stack.pop()
        order += here
        stack += [child for _, child in reversed(_visiting_order(children))]
    return order


def _data_walk(root: Node) -> Callable[[int], list[int]]:
    # A data node: (operators, [(mask, required truth, child), ...]), the children in reverse
    # visiting order: the walk pushes the true ones on a stack and so lists them in order.
    def convert(node: Node) -> tuple:
        here, children = node
        ordered = reversed(_visiting_order(children))
        return here, [(1 << atom, value, convert(child)) for (atom, value), child in ordered]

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
