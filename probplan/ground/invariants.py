"""Mutex invariants, found on the lifted schemas, to drop actions that can never apply.

An invariant is a set of *parts* — a predicate, which of its arguments are the
invariant's parameters, and at most one *counted* argument — that claims: for every value
of the parameters, at most one atom matching a part is true in any reachable state.  In
the blocks world ``{clear(y), on(*, y), holding(y)}`` is one (for each block y at most one
of: y is clear, something is on y, y is held), ``{handempty, holding(*)}`` another.

The synthesis follows Helmert's (2009) scheme, in a deliberately simpler, conservative
form: candidates start as single predicates; a candidate survives if every action schema
is *balanced* (an added atom of the invariant is matched, with the same parameters, by a
deleted precondition atom of the invariant) and never *too heavy* (adds two atoms of one
instance); an unbalanced action refines the candidate with one of its deleted
precondition atoms.  Reasoning about variables is syntactic with unification (so it is
sound but finds fewer invariants than it could); a survivor must also hold in the initial
state, counting every atom that is possibly true.

The grounder uses the invariants only to drop ground actions whose precondition needs two
atoms of one instance at once — for example ``(stack a a)``, which needs ``(holding a)``
and ``(clear a)``: exactly what Fast Downward's translator drops using its mutex groups.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

from probplan.ground import normalize as nz
from probplan.pddl.syntax import EQUALITY

MAX_CANDIDATES = 2000


@dataclass(frozen=True, order=True)
class Part:
    predicate: str
    order: tuple[int, ...]  # the argument position of each invariant parameter
    counted: int | None  # the argument that varies within one instance, if any

    def parameters(self, args: tuple[str, ...]) -> tuple[str, ...]:
        return tuple(args[i] for i in self.order)


Invariant = frozenset[Part]


@dataclass(frozen=True)
class _Schema:
    """What the balance check needs of an action schema, as literals over its variables."""

    pre: frozenset[nz.Literal]  # positive top-level precondition literals (known true)
    distinct: frozenset[frozenset[str]]  # variable pairs the precondition says differ
    adds: tuple[nz.Literal, ...]
    dels: tuple[nz.Literal, ...]  # unconditional deletes, as positive literals
    unsure_adds: tuple[nz.Literal, ...]  # conditional or universally quantified adds
    unsure_dels: tuple[nz.Literal, ...]  # conditional or universally quantified deletes


def find_invariants(normal: nz.NormalTask, init: Iterable[tuple[str, tuple[str, ...]]]) -> list[Invariant]:
    """Invariants of the task that also hold in the (possibly true) initial state."""
    fluent = _fluent_predicates(normal)
    if not fluent:
        return []
    schemas = [_schema(a) for a in normal.actions]
    arity = _arities(normal)
    queue: deque[Invariant] = deque()
    seen: set[Invariant] = set()
    for predicate in sorted(fluent):
        n = arity[predicate]
        for counted in [None, *range(n)]:
            order = tuple(i for i in range(n) if i != counted)
            candidate = frozenset({Part(predicate, order, counted)})
            seen.add(candidate)
            queue.append(candidate)
    found = []
    while queue and len(seen) < MAX_CANDIDATES:
        candidate = queue.popleft()
        refinements = _check(candidate, schemas, arity, fluent)
        if refinements is None:
            found.append(candidate)
            continue
        for refined in refinements:
            if refined not in seen:
                seen.add(refined)
                queue.append(refined)
    init_atoms = list(init)
    return [inv for inv in found if _holds_initially(inv, init_atoms) and not _trivial(inv)]


def count_preserving(invariant: Invariant, normal: nz.NormalTask) -> bool:
    """Whether no action changes the number of true atoms of any instance of ``invariant``.

    Every instance then holds the same number of atoms, 0 or 1, in every reachable state:
    an "exactly one" group stays one (Fast Downward's translator calls such a group
    exactly-one when the initial state has one of its atoms).  Checked syntactically and
    conservatively: each deleted atom of the invariant must be a precondition (so it was
    true) and be matched by an added atom of the same instance that was not (so one comes
    for the one that goes); a conditional delete, or a delete of an atom the precondition
    does not assert, makes the answer no.  The balance check that found the invariant
    already matches every add with a deleted precondition atom.
    """
    parts = {p.predicate: p for p in invariant}
    for schema in map(_schema, normal.actions):
        if any(d.predicate in parts for d in schema.unsure_dels):
            return False
        fresh = [a for a in schema.adds if a.predicate in parts and a not in schema.pre]
        keys = [parts[a.predicate].parameters(a.args) for a in fresh]
        for d in schema.dels:
            if d.predicate not in parts or d in schema.adds:
                continue  # added too: PDDL's add wins, the atom stays true
            key = parts[d.predicate].parameters(d.args)
            if d not in schema.pre or key not in keys:
                return False
            keys.remove(key)
    return True


def mutex_keys(invariants: list[Invariant]) -> dict[str, list[tuple[int, tuple[int, ...]]]]:
    """For each predicate, the (invariant, parameter positions) its atoms belong to."""
    by_predicate: dict[str, list[tuple[int, tuple[int, ...]]]] = {}
    for i, inv in enumerate(invariants):
        for part in sorted(inv):
            by_predicate.setdefault(part.predicate, []).append((i, part.order))
    return by_predicate


class MutexCheck:
    """Tells whether a set of ground atoms holds two atoms of one invariant instance."""

    def __init__(self, invariants: list[Invariant], keys: list[tuple[str, tuple[str, ...]]]) -> None:
        self._parts = mutex_keys(invariants)
        self._keys = keys  # atom id -> (predicate, arguments)
        self._instances: dict[int, tuple] = {}

    def _of(self, atom: int) -> tuple:
        instances = self._instances.get(atom)
        if instances is None:
            predicate, args = self._keys[atom]
            instances = tuple(
                (invariant, tuple(args[i] for i in order))
                for invariant, order in self._parts.get(predicate, ())
            )
            self._instances[atom] = instances
        return instances

    def instances(self, atoms: Iterable[int]) -> dict[tuple[int, tuple[str, ...]], list[int]]:
        """The atoms of ``atoms`` in each invariant instance, keyed (invariant, parameters)."""
        members: dict[tuple, list[int]] = {}
        for atom in atoms:
            for instance in self._of(atom):
                members.setdefault(instance, []).append(atom)
        return members

    def groups(self, atoms: Iterable[int]) -> list[list[int]]:
        """The atoms of each invariant instance, where it has two or more of ``atoms``."""
        return [group for group in self.instances(atoms).values() if len(group) > 1]

    def conflict(self, atoms: Iterable[int]) -> bool:
        seen: set[tuple] = set()
        for atom in set(atoms):
            for instance in self._of(atom):
                if instance in seen:
                    return True
                seen.add(instance)
        return False


# --- the balance check ---------------------------------------------------------------------------


def _check(
    candidate: Invariant, schemas: list[_Schema], arity: dict[str, int], fluent: set[str]
) -> list[Invariant] | None:
    """None if every schema keeps the candidate; else the refinements to try instead."""
    parts = {p.predicate: p for p in candidate}
    for schema in schemas:
        for lit in schema.unsure_adds:
            if lit.predicate in parts:
                return []
        relevant_adds = [lit for lit in schema.adds if lit.predicate in parts]
        for i, first in enumerate(relevant_adds):
            for second in relevant_adds[i + 1 :]:
                if _too_heavy(first, second, parts, schema):
                    return []
        for add in relevant_adds:
            if not _balanced(add, parts, schema):
                return _refinements(candidate, add, parts, schema, arity, fluent)
    return None


def _balanced(add: nz.Literal, parts: dict[str, Part], schema: _Schema) -> bool:
    if add in schema.pre:
        return True  # true already: the weight cannot grow
    params = parts[add.predicate].parameters(add.args)
    for d in schema.dels:
        if d.predicate in parts and d in schema.pre and d not in schema.adds:
            if parts[d.predicate].parameters(d.args) == params:
                return True
    return False


def _refinements(
    candidate: Invariant,
    add: nz.Literal,
    parts: dict[str, Part],
    schema: _Schema,
    arity: dict[str, int],
    fluent: set[str],
) -> list[Invariant]:
    """Extend the candidate by a deleted precondition atom that could balance ``add``."""
    params = parts[add.predicate].parameters(add.args)
    result = []
    for d in schema.dels:
        if d.predicate in parts or d.predicate not in fluent or d not in schema.pre:
            continue
        positions = []
        for term in params:
            matches = [i for i, a in enumerate(d.args) if a == term]
            if len(matches) != 1:
                break
            positions.append(matches[0])
        else:
            rest = [i for i in range(arity[d.predicate]) if i not in positions]
            if len(rest) <= 1:
                part = Part(d.predicate, tuple(positions), rest[0] if rest else None)
                result.append(candidate | {part})
    return result


def _too_heavy(first: nz.Literal, second: nz.Literal, parts: dict[str, Part], schema: _Schema) -> bool:
    """Can the two adds be distinct atoms of one instance, with a consistent precondition?"""
    unifier = _Unifier()
    p1 = parts[first.predicate].parameters(first.args)
    p2 = parts[second.predicate].parameters(second.args)
    if not all(unifier.union(a, b) for a, b in zip(p1, p2)):
        return False
    if any(unifier.same(*pair) for pair in map(tuple, schema.distinct)):
        return False
    if unifier.atom(first) == unifier.atom(second):
        return False  # the same atom added twice
    if unifier.atom(first) in {unifier.atom(p) for p in schema.pre} or unifier.atom(second) in {
        unifier.atom(p) for p in schema.pre
    }:
        return False  # one of them is true already; the balance check covers the other
    relevant_pre = [p for p in schema.pre if p.predicate in parts]
    for i, a in enumerate(relevant_pre):
        for b in relevant_pre[i + 1 :]:
            same_instance = [unifier.find(x) for x in parts[a.predicate].parameters(a.args)] == [
                unifier.find(x) for x in parts[b.predicate].parameters(b.args)
            ]
            if same_instance and _definitely_different(a, b, unifier, schema):
                return False  # the precondition itself would break the invariant
    return True


def _definitely_different(a: nz.Literal, b: nz.Literal, unifier: _Unifier, schema: _Schema) -> bool:
    """Different atoms in every assignment: other predicates, constants or declared unequal."""
    if a.predicate != b.predicate:
        return True
    unequal = {frozenset(unifier.find(v) for v in pair) for pair in schema.distinct}
    for x, y in zip(a.args, b.args):
        rx, ry = unifier.find(x), unifier.find(y)
        if rx != ry and ((rx[0] != "?" and ry[0] != "?") or frozenset((rx, ry)) in unequal):
            return True
    return False


class _Unifier:
    """Union-find over terms; two different constants never unify."""

    def __init__(self) -> None:
        self.parent: dict[str, str] = {}

    def find(self, term: str) -> str:
        while self.parent.get(term, term) != term:
            term = self.parent[term]
        return term

    def union(self, a: str, b: str) -> bool:
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return True
        if ra[0] != "?" and rb[0] != "?":
            return False
        if ra[0] != "?":
            ra, rb = rb, ra
        self.parent[ra] = rb  # a constant, if any, becomes the root
        return True

    def same(self, a: str, b: str) -> bool:
        return self.find(a) == self.find(b)

    def atom(self, lit: nz.Literal) -> tuple:
        return (lit.predicate, tuple(self.find(a) for a in lit.args))


# --- helpers -------------------------------------------------------------------------------------


def _schema(action: nz.ActionSchema) -> _Schema:
    pre = action.precondition
    conjuncts = pre.parts if isinstance(pre, nz.Conj) else (pre,)
    positive = frozenset(
        c for c in conjuncts if isinstance(c, nz.Literal) and not c.negated and c.predicate != EQUALITY
    )
    distinct = frozenset(
        frozenset(c.args)
        for c in conjuncts
        if isinstance(c, nz.Literal) and c.negated and c.predicate == EQUALITY and c.args[0] != c.args[1]
    )
    adds, dels, unsure, unsure_dels = [], [], [], []
    for effect in action.effects:
        if effect.unconditional:
            if effect.literal.negated:
                dels.append(effect.literal.negate())  # kept positive, to compare with pre
            else:
                adds.append(effect.literal)
        elif not effect.literal.negated:
            unsure.append(effect.literal)
        else:
            unsure_dels.append(effect.literal.negate())
    return _Schema(positive, distinct, tuple(adds), tuple(dels), tuple(unsure), tuple(unsure_dels))


def _fluent_predicates(normal: nz.NormalTask) -> set[str]:
    return {e.literal.predicate for a in normal.actions for e in a.effects} - set(normal.derived_predicates)


def _arities(normal: nz.NormalTask) -> dict[str, int]:
    arity: dict[str, int] = {}
    for a in normal.actions:
        for e in a.effects:
            arity[e.literal.predicate] = len(e.literal.args)
    return arity


def _holds_initially(invariant: Invariant, init: list[tuple[str, tuple[str, ...]]]) -> bool:
    parts = {p.predicate: p for p in invariant}
    seen: set[tuple[str, ...]] = set()
    for predicate, args in init:
        part = parts.get(predicate)
        if part is None:
            continue
        key = part.parameters(args)
        if key in seen:
            return False
        seen.add(key)
    return True


def _trivial(invariant: Invariant) -> bool:
    """A single part without a counted argument says nothing (each atom is its own instance)."""
    return len(invariant) == 1 and next(iter(invariant)).counted is None
