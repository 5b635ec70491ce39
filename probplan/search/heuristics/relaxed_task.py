"""The delete relaxation of a task, on integer-indexed lists: what hmax, hadd, hFF and LM-cut read.

Facts are the task's atoms plus, for every basic atom some precondition, effect condition,
axiom body or goal needs *false*, a complement fact "not p" (fact ``num_atoms + p``): true
in a state without p, added by every effect that deletes p.  Without complements a relaxed
heuristic could only drop negative conditions and would be blind to them; with them it sees
that a door must be closed before it can be opened again.  Negative conditions on derived
atoms are dropped (an axiom cannot be made to derive a complement).

Operators: one per action for its unconditional effects, one per conditional effect (the
action's preconditions plus the effect's condition), and one per axiom at cost 0.  Every
relaxed plan of the real task is a relaxed plan of this one, so the admissible heuristics
stay admissible.  Each operator keeps the index of its action (-1 for an axiom), because
the operators of one action share its cost where that matters (LM-cut) and name it when
it is preferred (hFF).
"""

from __future__ import annotations

from dataclasses import dataclass

from probplan.task import Task


@dataclass(frozen=True)
class RelaxedTask:
    num_facts: int
    pre: tuple[tuple[int, ...], ...]  # per operator, its precondition facts (no repeats)
    add: tuple[tuple[int, ...], ...]  # per operator, its effect facts
    cost: tuple[int, ...]  # per operator
    action: tuple[int, ...]  # per operator: its action, or -1 for an axiom
    goal: tuple[int, ...]
    preconditions_of: tuple[tuple[int, ...], ...]  # per fact, the operators it is a precondition of
    complemented: int  # mask of the atoms with a complement fact
    num_atoms: int

    @classmethod
    def of(cls, task: Task, unit_cost: bool = False) -> RelaxedTask:
        """The relaxation; ``unit_cost`` prices every action at 1 (axioms stay at 0)."""
        n = task.num_atoms
        basic = task.num_basic
        negated = {atom for action in task.actions for atom in action.pre_neg}
        negated.update(
            atom for action in task.actions for e in action.conditional for atom in e.condition_neg
        )
        negated.update(atom for axiom in task.axioms for atom in axiom.body_neg)
        negated.update(task.goal_neg)
        negated = {atom for atom in negated if atom < basic}

        def condition(pos, neg) -> set[int]:
            return set(pos) | {n + atom for atom in neg if atom in negated}

        def effect(add, delete) -> set[int]:
            return set(add) | {n + atom for atom in delete if atom in negated}

        pre, eff, cost, owner = [], [], [], []

        def operator(conditions: set[int], effects: set[int], op_cost: int, action: int) -> None:
            effects -= conditions  # an effect it needs cannot be new
            if effects:
                pre.append(tuple(sorted(conditions)))
                eff.append(tuple(sorted(effects)))
                cost.append(op_cost)
                owner.append(action)

        for index, action in enumerate(task.actions):
            requires = condition(action.pre_pos, action.pre_neg)
            action_cost = 1 if unit_cost else action.cost
            operator(requires, effect(action.add, action.delete), action_cost, index)
            for e in action.conditional:
                operator(
                    requires | condition(e.condition_pos, e.condition_neg),
                    effect(e.add, e.delete),
                    action_cost,
                    index,
                )
        for axiom in task.axioms:
            operator(condition(axiom.body_pos, axiom.body_neg), {axiom.head}, 0, -1)

        num_facts = n + (max(negated) + 1 if negated else 0)
        preconditions_of: list[list[int]] = [[] for _ in range(num_facts)]
        for op, facts in enumerate(pre):
            for fact in facts:
                preconditions_of[fact].append(op)
        return cls(
            num_facts=num_facts,
            pre=tuple(pre),
            add=tuple(eff),
            cost=tuple(cost),
            action=tuple(owner),
            goal=tuple(sorted(condition(task.goal_pos, task.goal_neg))),
            preconditions_of=tuple(map(tuple, preconditions_of)),
            complemented=sum(1 << atom for atom in negated),
            num_atoms=n,
        )

    @property
    def num_operators(self) -> int:
        return len(self.pre)

    def facts_mask(self, state: int) -> int:
        """The facts true in a bitset state, as a mask over facts (complements included)."""
        return state | (~state & self.complemented) << self.num_atoms


class BitPositions:
    """The indices of the set bits of an int, by table lookup per byte.

    A relaxed exploration starts from the facts of a state, so this runs once per
    evaluation; per-byte tables of precomputed index tuples beat bit-by-bit extraction by
    about 4x.  A byte position's table is built the first time a state has bits there.
    """

    def __init__(self, num_bits: int) -> None:
        self.num_bytes = (num_bits + 7) // 8 or 1
        self._tables: list[list[tuple[int, ...]] | None] = [None] * self.num_bytes

    def __call__(self, value: int) -> list[int]:
        found: list[int] = []
        tables = self._tables
        for position, byte in enumerate(value.to_bytes(self.num_bytes, "little")):
            if byte:
                table = tables[position]
                if table is None:
                    table = tables[position] = self._table(position)
                found += table[byte]
        return found

    @staticmethod
    def _table(position: int) -> list[tuple[int, ...]]:
        base = 8 * position
        return [tuple(base + bit for bit in range(8) if byte >> bit & 1) for byte in range(256)]
