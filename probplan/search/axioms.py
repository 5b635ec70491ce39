"""Derived atoms of a bitset state: the stratified fixpoint of Task.derive, on ints.

Layers are evaluated in order, each to its fixpoint before a later layer reads it
negatively.  Within a layer, rules whose bodies read only atoms of lower layers and basic
atoms, or derived atoms of the layer in an acyclic way, are sorted so that a rule comes
after the rules deriving its body: one pass then reaches the fixpoint, at a few bit
operations per rule.  A layer with a positive cycle (say, reachability in a graph) instead
counts per rule the body atoms still missing and propagates each newly derived atom to the
rules that wait for it, as Fast Downward's axiom evaluator does: linear in the rules rather
than in rules times the length of the longest derivation.
"""

from __future__ import annotations

from dataclasses import dataclass

from probplan.task import Axiom, Task

Rule = tuple[int, int, int]  # (head mask, positive body mask, negative body mask)


@dataclass(frozen=True)
class _Layer:
    rules: tuple[Rule, ...]  # in an order that one pass needs, when ``waiting`` is None
    # cyclic layers: per rule, the rules of the layer that read its head positively
    waiting: tuple[tuple[int, ...], ...] | None


class AxiomEvaluator:
    def __init__(self, task: Task) -> None:
        self.basic = task.bits.basic
        by_layer: list[list[Axiom]] = [[] for _ in range(task.num_layers)]
        for axiom in task.axioms:
            by_layer[axiom.layer].append(axiom)
        self.layers = tuple(_compile_layer(axioms) for axioms in by_layer)

    def derive(self, state: int) -> int:
        """``state``'s basic atoms plus every derived atom they yield."""
        state &= self.basic
        for layer in self.layers:
            if layer.waiting is None:
                for head, pos, neg in layer.rules:
                    if state & pos == pos and not state & neg:
                        state |= head
            else:
                state = _propagate(layer, state)
        return state


def _propagate(layer: _Layer, state: int) -> int:
    rules, waiting = layer.rules, layer.waiting
    # missing positive body atoms per rule; a rule its negative body blocks never fires
    missing = [(pos & ~state).bit_count() if not state & neg else -1 for _, pos, neg in rules]
    ready = [r for r, count in enumerate(missing) if count == 0]
    for r in ready:  # grows while it is walked
        head = rules[r][0]
        if state & head:
            continue
        state |= head
        for other in waiting[r]:
            missing[other] -= 1
            if missing[other] == 0:
                ready.append(other)
    return state


def _mask(atoms) -> int:
    return sum(1 << atom for atom in set(atoms))


def _compile_layer(axioms: list[Axiom]) -> _Layer:
    heads = {axiom.head for axiom in axioms}
    # rule → the heads of this layer its body reads
    reads = [set(axiom.body_pos) & heads for axiom in axioms]
    order = _topological(axioms, reads)
    if order is not None:
        rules = tuple(
            (1 << axioms[i].head, _mask(axioms[i].body_pos), _mask(axioms[i].body_neg)) for i in order
        )
        return _Layer(rules, None)
    rules = tuple((1 << axiom.head, _mask(axiom.body_pos), _mask(axiom.body_neg)) for axiom in axioms)
    readers: dict[int, list[int]] = {}
    for r, read in enumerate(reads):
        for head in read:
            readers.setdefault(head, []).append(r)
    waiting = tuple(tuple(readers.get(axiom.head, ())) for axiom in axioms)
    return _Layer(rules, waiting)


def _topological(axioms: list[Axiom], reads: list[set[int]]) -> list[int] | None:
    """Rule indices with every head's rules before its readers, or None on a cycle."""
    rules_of: dict[int, list[int]] = {}
    for r, axiom in enumerate(axioms):
        rules_of.setdefault(axiom.head, []).append(r)
    order: list[int] = []
    state: dict[int, int] = {}  # head → 1 while being placed, 2 once placed
    for start in rules_of:
        if start in state:
            continue
        stack = [(start, iter(sorted({h for r in rules_of[start] for h in reads[r]})))]
        state[start] = 1
        while stack:
            head, pending = stack[-1]
            for needed in pending:
                if state.get(needed) == 1:
                    return None
                if needed not in state:
                    state[needed] = 1
                    stack.append((needed, iter(sorted({h for r in rules_of[needed] for h in reads[r]}))))
                    break
            else:
                stack.pop()
                state[head] = 2
                order.extend(rules_of[head])
    return order
