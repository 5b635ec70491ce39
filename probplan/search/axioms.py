"""Derived atoms of a bitset state: the stratified fixpoint of Task.derive, on ints.

Each layer's rules run to a fixpoint before the next layer reads them negatively.  Within a
layer a rule is retried only while some rule fired in the previous sweep, and a rule whose
head already holds is skipped by one bit test, so a sweep costs a few bit operations per
rule.
"""

from __future__ import annotations

from probplan.task import Task


class AxiomEvaluator:
    def __init__(self, task: Task) -> None:
        self.basic = task.bits.basic
        layers: list[list[tuple[int, int, int]]] = [[] for _ in range(task.num_layers)]
        for axiom in task.axioms:
            pos = sum(1 << atom for atom in set(axiom.body_pos))
            neg = sum(1 << atom for atom in set(axiom.body_neg))
            layers[axiom.layer].append((1 << axiom.head, pos, neg))
        self.layers = tuple(tuple(rules) for rules in layers)

    def derive(self, state: int) -> int:
        """``state``'s basic atoms plus every derived atom they yield."""
        state &= self.basic
        for rules in self.layers:
            fired = True
            while fired:
                fired = False
                for head, pos, neg in rules:
                    if not state & head and state & pos == pos and not state & neg:
                        state |= head
                        fired = True
        return state
