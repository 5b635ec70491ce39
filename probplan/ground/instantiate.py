"""Instantiation: the bound instances that reachability found, as ground actions and axioms.

Each instance's full condition is evaluated with its variables bound: equality and static
atoms are decided, atoms that are never reachable are false, universal quantifiers are
expanded over the objects, and what remains is put in disjunctive normal form.  A
disjunctive precondition gives one ground action per (non-subsumed) disjunct, a
disjunctive effect condition one conditional effect per disjunct.  A normal form that
would exceed ``DNF_LIMIT`` disjuncts gets an auxiliary derived atom per disjunction
instead (one axiom per disjunct), so nothing is ever compiled away exponentially.

Most schemas have a plain conjunction of literals as precondition and unconditional
effects; for those the instantiation is compiled into one generated function per schema
(like the joins of probplan/ground/reachability.py), because this is the grounder's hot loop.
Atoms are numbered as they are met (:class:`AtomTable`); the final numbering of the task
is made later, once pruning has decided which atoms remain.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from probplan.errors import InputError
from probplan.ground import normalize as nz
from probplan.pddl import syntax as ast

AtomKey = tuple[str, tuple[str, ...]]  # (predicate, arguments)
Clause = tuple[tuple[int, ...], tuple[int, ...]]  # (positive, negative) atom ids

DNF_LIMIT = 32


@dataclass
class Instances:
    """What relaxed reachability found: bindings of every schema that may apply."""

    actions: list[dict[tuple[str, ...], None]]  # per action schema
    # per action schema: action binding -> [(effect index, binding of action + effect vars)]
    effects: list[dict[tuple[str, ...], list[tuple[int, tuple[str, ...]]]]]
    axioms: list[dict[tuple[str, ...], None]]


@dataclass
class GroundAction:
    name: str
    pre_pos: tuple[int, ...]
    pre_neg: tuple[int, ...]
    add: tuple[int, ...]
    delete: tuple[int, ...]
    conditional: list[tuple[tuple[int, ...], tuple[int, ...], list[int], list[int]]]
    cost: int


@dataclass
class GroundAxiom:
    head: int
    body_pos: tuple[int, ...]
    body_neg: tuple[int, ...]


class AtomTable:
    """Ids for the ground atoms that can vary: reachable fluent, derived and uncertain atoms.

    Static atoms whose truth is certain get no id: they are decided during instantiation.
    """

    def __init__(
        self,
        facts: dict[str, dict[tuple[str, ...], None]],
        static: frozenset[str],
        uncertain: set[AtomKey],
    ) -> None:
        self.keys: list[AtomKey] = []
        self.ids: dict[str, dict[tuple[str, ...], int]] = {}
        for predicate, known in facts.items():
            if predicate.startswith("act@"):
                continue
            table = self.ids.setdefault(predicate, {})
            for args in known:
                if predicate not in static or (predicate, args) in uncertain:
                    table[args] = len(self.keys)
                    self.keys.append((predicate, args))

    def new(self, key: AtomKey) -> int:
        self.ids.setdefault(key[0], {})[key[1]] = len(self.keys)
        self.keys.append(key)
        return len(self.keys) - 1


@dataclass(frozen=True)
class _And:
    parts: tuple


@dataclass(frozen=True)
class _Or:
    parts: tuple


_TRUE = _And(())
_FALSE = _Or(())


class Instantiator:
    """Evaluates the conditions of bound instances against static and reachable facts."""

    def __init__(
        self,
        normal: nz.NormalTask,
        atoms: AtomTable,
        certain: dict[str, set[tuple[str, ...]]],
    ) -> None:
        self.normal = normal
        self.atoms = atoms
        self.certain = certain
        self.static = normal.static_predicates
        self.derived: set[int] = set()
        self.layer: dict[int, int] = {}
        self._auxiliary: dict[frozenset, int] = {}
        self._aux_axioms: list[GroundAxiom] = []

    @property
    def num_auxiliary(self) -> int:
        return len(self._auxiliary)

    # --- formulas ---------------------------------------------------------------------

    def literal(self, predicate: str, args: tuple[str, ...], negated: bool):
        """A ground literal's value: True, False, or ``(atom id, negated)`` when it varies."""
        if predicate == ast.EQUALITY:
            return (args[0] == args[1]) != negated
        if predicate in self.static and args in self.certain.get(predicate, ()):
            return not negated
        atom = self.atoms.ids.get(predicate, {}).get(args)
        if atom is None:
            return negated  # never (possibly) true
        return (atom, negated)

    def evaluate(self, f: nz.Formula, env: dict[str, str]):
        if isinstance(f, nz.Literal):
            args = tuple(env[a] if a[0] == "?" else a for a in f.args)
            value = self.literal(f.predicate, args, f.negated)
            if value is True:
                return _TRUE
            return _FALSE if value is False else value
        if isinstance(f, nz.Conj):
            return _combine((self.evaluate(p, env) for p in f.parts), conjunction=True)
        if isinstance(f, nz.Disj):
            return _combine((self.evaluate(p, env) for p in f.parts), conjunction=False)
        domains = [[fact[0] for fact in self.normal.type_facts.get(t, ())] for t in f.types]

        def instances():
            for values in itertools.product(*domains):
                inner = dict(env)
                inner.update(zip(f.variables, values))
                yield self.evaluate(f.body, inner)

        return _combine(instances(), conjunction=f.universal)

    def clauses(self, g) -> list[Clause]:
        """Disjunctive normal form of a ground formula, minimal clauses only."""
        result = [(pos, neg) for pos, neg in self._dnf(g) if not pos & neg]
        if len(result) > 1:  # drop clauses subsumed by a smaller one
            result.sort(key=lambda c: len(c[0]) + len(c[1]))
            kept: list[tuple[frozenset, frozenset]] = []
            for pos, neg in result:
                if not any(kp <= pos and kn <= neg for kp, kn in kept):
                    kept.append((pos, neg))
            result = kept
        return [(tuple(sorted(pos)), tuple(sorted(neg))) for pos, neg in result]

    def _dnf(self, g) -> list[tuple[frozenset, frozenset]]:
        if isinstance(g, tuple):  # a literal
            atom, negated = g
            return [(frozenset(), frozenset((atom,)))] if negated else [(frozenset((atom,)), frozenset())]
        if isinstance(g, _Or):
            result = [c for p in g.parts for c in self._dnf(p)]
            if len(result) > DNF_LIMIT:
                return [(frozenset((self._auxiliary_atom(result),)), frozenset())]
            return result
        product = [(frozenset(), frozenset())]
        for options in sorted((self._dnf(p) for p in g.parts), key=len):
            if len(product) * len(options) > DNF_LIMIT:
                options = [(frozenset((self._auxiliary_atom(options),)), frozenset())]
            product = [(p1 | p2, n1 | n2) for p1, n1 in product for p2, n2 in options]
        return product

    def _auxiliary_atom(self, clauses: list[tuple[frozenset, frozenset]]) -> int:
        """A derived atom true exactly when one of the clauses holds."""
        key = frozenset(clauses)
        atom = self._auxiliary.get(key)
        if atom is not None:
            return atom
        atom = self.atoms.new((f"aux@{len(self._auxiliary)}", ()))
        self._auxiliary[key] = atom
        self.derived.add(atom)
        layer = 0
        for pos, neg in clauses:
            if pos & neg:
                continue
            layer = max([layer, *(self.layer_of(a) for a in pos)])
            layer = max([layer, *(self.layer_of(a) + 1 for a in neg if self.is_derived(a))])
            self._aux_axioms.append(GroundAxiom(atom, tuple(sorted(pos)), tuple(sorted(neg))))
        self.layer[atom] = layer
        return atom

    def is_derived(self, atom: int) -> bool:
        return atom in self.derived or self.atoms.keys[atom][0] in self.normal.derived_predicates

    def layer_of(self, atom: int) -> int:
        if atom in self.layer:
            return self.layer[atom]
        return self.normal.strata.get(self.atoms.keys[atom][0], 0)

    # --- actions ------------------------------------------------------------------------

    def actions(self, instances: Instances) -> list[GroundAction]:
        result: list[GroundAction] = []
        for k, schema in enumerate(self.normal.actions):
            compiled_pre = self._compile_precondition(schema)
            compiled_eff = self._compile_effects(schema)
            has_conditional = any(not e.unconditional for e in schema.effects)
            prefix = f"({schema.name} "
            for binding in instances.actions[k]:
                if compiled_pre is not None:
                    clause = compiled_pre(binding)
                    if clause is None:
                        continue
                    clauses = [clause]
                else:
                    env = dict(zip(schema.variables, binding))
                    clauses = self.clauses(self.evaluate(schema.precondition, env))
                    if not clauses:
                        continue
                add, delete = compiled_eff(binding)
                conditional = (
                    self._conditional(schema, binding, instances.effects[k]) if has_conditional else ()
                )
                external = binding[: schema.num_external]
                name = prefix + " ".join(external) + ")" if external else f"({schema.name})"
                cost = self._cost(schema, binding)
                for pos, neg in clauses:
                    action = simplified_action(name, pos, neg, add, delete, conditional, cost)
                    if action is not None:
                        result.append(action)
        return result

    def _conditional(self, schema: nz.ActionSchema, binding, by_action) -> list:
        grouped: dict[Clause, tuple[dict, dict]] = {}
        for j, full in by_action.get(binding, ()):
            effect = schema.effects[j]
            env = dict(zip((*schema.variables, *effect.variables), full))
            literal = effect.literal
            args = tuple(env[a] if a[0] == "?" else a for a in literal.args)
            atom = self.atoms.ids.get(literal.predicate, {}).get(args)
            if atom is None:
                continue  # deleting an atom that is never true changes nothing
            for clause in self.clauses(self.evaluate(effect.condition, env)):
                adds, dels = grouped.setdefault(clause, ({}, {}))
                (dels if literal.negated else adds)[atom] = None
        return [(pos, neg, list(adds), list(dels)) for (pos, neg), (adds, dels) in grouped.items()]

    def _cost(self, schema: nz.ActionSchema, binding) -> int:
        if isinstance(schema.cost, int):
            return schema.cost
        name, args = schema.cost
        env = dict(zip(schema.variables, binding))
        ground_args = tuple(env[a] if a[0] == "?" else a for a in args)
        value = self.normal.function_values.get((name, ground_args))
        if value is None:
            text = "(" + " ".join((name, *ground_args)) + ")"
            action = "(" + " ".join((schema.name, *binding[: schema.num_external])) + ")"
            raise InputError(
                f"the cost {text} of action {action} has no value in the problem's :init "
                f"(expected a fact (= {text} N))",
                schema.location,
            )
        return value

    # --- compiled fast paths ------------------------------------------------------------

    def _compile_precondition(self, schema: nz.ActionSchema) -> Callable | None:
        """``binding -> (pos, neg) | None`` for a precondition that is a literal conjunction."""
        pre = schema.precondition
        literals = [pre] if isinstance(pre, nz.Literal) else list(getattr(pre, "parts", ()))
        if not isinstance(pre, (nz.Literal, nz.Conj)) or not all(isinstance(p, nz.Literal) for p in literals):
            return None
        code = _Code(schema.variables)
        lines = ["def instantiate(b):", "    pos = []", "    neg = []"]
        for lit in literals:
            args = code.args(lit.args)
            if lit.predicate == ast.EQUALITY:
                op = "==" if lit.negated else "!="
                first, second = code.terms(lit.args)
                lines.append(f"    if {first} {op} {second}: return None")
                continue
            ids = code.constant(self.atoms.ids.setdefault(lit.predicate, {}))
            lines.append(f"    a = {args}")
            if lit.predicate in self.static:
                certain = code.constant(self.certain.get(lit.predicate, set()))
                if lit.negated:
                    lines.append(f"    if a in {certain}: return None")
                else:
                    lines.append(f"    if a not in {certain}:")
                    lines.append(f"        x = {ids}.get(a)")
                    lines.append("        if x is None: return None")
                    lines.append("        pos.append(x)")
                    continue
            lines.append(f"    x = {ids}.get(a)")
            if lit.negated:
                lines.append("    if x is not None: neg.append(x)")
            else:
                lines.append("    if x is None: return None")
                lines.append("    pos.append(x)")
        # two literals may name one atom, e.g. (power_on ?i) written twice
        lines.append("    return tuple(sorted(set(pos))), tuple(sorted(set(neg)))")
        return code.build(lines, "instantiate")

    def _compile_effects(self, schema: nz.ActionSchema) -> Callable:
        """``binding -> (adds, deletes)`` for the schema's unconditional effects."""
        code = _Code(schema.variables)
        lines = ["def effects(b):", "    adds = []", "    dels = []"]
        for effect in schema.effects:
            if not effect.unconditional:
                continue
            lit = effect.literal
            ids = code.constant(self.atoms.ids.setdefault(lit.predicate, {}))
            lines.append(f"    x = {ids}.get({code.args(lit.args)})")
            lines.append(f"    if x is not None: {'dels' if lit.negated else 'adds'}.append(x)")
        lines.append("    return adds, dels")
        return code.build(lines, "effects")

    # --- axioms and goal ----------------------------------------------------------------

    def axioms(self, instances: Instances) -> list[GroundAxiom]:
        result: list[GroundAxiom] = []
        for m, schema in enumerate(self.normal.axioms):
            for binding in instances.axioms[m]:
                env = dict(zip(schema.variables, binding))
                head_args = tuple(env[a] if a[0] == "?" else a for a in schema.head.args)
                head = self.atoms.ids[schema.head.predicate][head_args]
                for pos, neg in self.clauses(self.evaluate(schema.body, env)):
                    result.append(GroundAxiom(head, pos, neg))
                    self.derived.add(head)
        result.extend(self._aux_axioms)
        self._aux_axioms = []
        for ax in result:
            self.layer.setdefault(ax.head, self.layer_of(ax.head))
        return result

    def goal(self) -> Clause | None:
        """The goal as one clause (an auxiliary atom if disjunctive), None if unreachable."""
        clauses = self.clauses(self.evaluate(self.normal.goal, {}))
        if not clauses:
            return None
        if len(clauses) == 1:
            return clauses[0]
        return ((self._auxiliary_atom([(frozenset(p), frozenset(n)) for p, n in clauses]),), ())


class _Code:
    """A small code generator: argument tuples over a binding ``b``, constants by name."""

    def __init__(self, variables: tuple[str, ...]) -> None:
        self.position = {v: i for i, v in enumerate(variables)}
        self.namespace: dict[str, object] = {}

    def terms(self, args: tuple[str, ...]) -> list[str]:
        return [f"b[{self.position[a]}]" if a[0] == "?" else repr(a) for a in args]

    def args(self, args: tuple[str, ...]) -> str:
        return "(" + "".join(f"{t}, " for t in self.terms(args)) + ")"

    def constant(self, value: object) -> str:
        name = f"k{len(self.namespace)}"
        self.namespace[name] = value
        return name

    def build(self, lines: list[str], name: str) -> Callable:
        exec(compile("\n".join(lines), f"<{name}>", "exec"), self.namespace)
        return self.namespace[name]  # type: ignore[return-value]


def _combine(values: Iterable, conjunction: bool):
    """And/or of simplified ground formulas, short-circuiting on the absorbing constant."""
    absorbing, neutral, kind = (_FALSE, _TRUE, _And) if conjunction else (_TRUE, _FALSE, _Or)
    parts: list = []
    for v in values:
        if v == absorbing:
            return absorbing
        if v != neutral:
            parts.extend(v.parts if isinstance(v, kind) else (v,))
    if len(parts) == 1:
        return parts[0]
    return kind(tuple(parts)) if parts else neutral


def simplified_action(
    name: str,
    pos: Iterable[int],
    neg: Iterable[int],
    add: Iterable[int],
    delete: Iterable[int],
    conditional: Iterable[tuple[tuple, tuple, list, list]],
    cost: int,
    known_true: frozenset[int] | set[int] = frozenset(),
) -> GroundAction | None:
    """The ground action without no-op effects, or None when it can never change anything.

    ``known_true`` atoms (constants) are removed from conditions; a condition that needs
    one of them false can never hold.  Effects follow PDDL: all fired effects are collected,
    deletes are applied first and adds second, so "add wins".
    """
    pos_set = set(pos)
    neg_set = set(neg)
    if not conditional and not known_true:  # the common case, kept fast
        add_set = set(add)
        final_adds = tuple(sorted(add_set - pos_set))
        final_dels = tuple(sorted(k for k in set(delete) if k not in add_set and k not in neg_set))
        if not final_adds and not final_dels:
            return None
        # pos and neg come sorted from instantiation (compiled or from clauses())
        return GroundAction(name, tuple(pos), tuple(neg), final_adds, final_dels, [], cost)
    if known_true:
        pos_set -= known_true
    if known_true and not neg_set.isdisjoint(known_true):
        return None
    adds = dict.fromkeys(add)
    dels = dict.fromkeys(delete)
    conds: dict[tuple, tuple[dict, dict]] = {}
    for cpos, cneg, cadd, cdel in conditional:
        if not neg_set.isdisjoint(cpos) or not pos_set.isdisjoint(cneg):
            continue  # can never fire together with this precondition
        if known_true and not known_true.isdisjoint(cneg):
            continue
        cpos = tuple(k for k in cpos if k not in pos_set and k not in known_true)
        cneg = tuple(k for k in cneg if k not in neg_set)
        if not cpos and not cneg:
            adds.update(dict.fromkeys(cadd))
            dels.update(dict.fromkeys(cdel))
            continue
        target_add, target_del = conds.setdefault((cpos, cneg), ({}, {}))
        target_add.update(dict.fromkeys(cadd))
        target_del.update(dict.fromkeys(cdel))
    final_adds = tuple(sorted(k for k in adds if k not in pos_set and k not in known_true))
    final_dels = tuple(sorted(k for k in dels if k not in adds and k not in neg_set))
    final_conds = []
    if conds:
        deleted_somewhere = set(dels)
        for _, cdel in conds.values():
            deleted_somewhere.update(cdel)
        for (cpos, cneg), (cadd, cdel) in conds.items():
            kept_add = [
                k
                for k in cadd
                if k not in adds and k not in known_true and (k not in pos_set or k in deleted_somewhere)
            ]
            kept_del = [k for k in cdel if k not in adds and k not in neg_set]
            if kept_add or kept_del:
                final_conds.append((cpos, cneg, sorted(kept_add), sorted(kept_del)))
    if not final_adds and not final_dels and not final_conds:
        return None
    return GroundAction(
        name,
        tuple(sorted(pos_set)),
        tuple(sorted(neg_set)),
        final_adds,
        final_dels,
        final_conds,
        cost,
    )
