"""Lifted normalisation: from the syntax tree to schemas the grounder can instantiate.

The rewrite steps, in order (each a function below):

1. Types become static unary predicates (``block@type(a)``), with the facts for every
   object and constant and every supertype; ``(either a b)`` becomes a union predicate.
   Every variable gets its type literal, so every rule is range-restricted.
2. Conditions go to negation normal form with ``imply`` removed (:func:`nnf`).
3. Existential quantifiers at the top of a condition become extra variables of the
   schema (:func:`lift_existentials`): extra action parameters that do not appear in the
   plan's action names, extra variables of an axiom or a conditional effect.
4. Effects are flattened into one :class:`EffectSchema` per literal, collecting the
   variables of the enclosing ``forall`` and the conditions of the enclosing ``when``:
   conditional effects stay conditional effects, never compiled away.
5. Derived predicates become :class:`AxiomSchema` rules; a goal that is not a conjunction
   of literals becomes the derived nullary atom ``(goal@)``.  Stratification is checked.
6. For relaxed reachability each condition also gets its *relaxation*
   (:func:`relaxed_clauses`): the disjunctive normal form of its positive atoms, with
   negative literals and universal quantifiers dropped (true).  Disjunctions are thereby
   split into one rule per disjunct.

What stays lifted for the grounder: universal quantifiers (expanded over the objects
once the schema's variables are bound and static facts are known, which keeps
``forall (?p) (imply (boarded ?p) (destin ?p ?f))`` linear rather than exponential) and
disjunctions (split into ground actions or conditional effects after static
simplification, see probplan/ground/pipeline.py).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Union

from probplan.errors import InputError, UnsupportedFeature
from probplan.pddl import syntax as ast

# --- the normalised formula language ----------------------------------------------------


@dataclass(frozen=True)
class Literal:
    predicate: str
    args: tuple[str, ...]  # variables start with "?"; everything else is an object name
    negated: bool = False

    def negate(self) -> Literal:
        return Literal(self.predicate, self.args, not self.negated)


@dataclass(frozen=True)
class Conj:
    parts: tuple[Formula, ...]


@dataclass(frozen=True)
class Disj:
    parts: tuple[Formula, ...]


@dataclass(frozen=True)
class Quantified:
    universal: bool
    variables: tuple[str, ...]
    types: tuple[str, ...]  # the type predicate of each variable
    body: Formula


Formula = Union[Literal, Conj, Disj, Quantified]  # noqa: UP007 (a runtime alias)
TRUE = Conj(())
FALSE = Disj(())


# --- schemas ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Rule:
    """One disjunct of a relaxed condition: positive atoms plus static filters.

    ``atoms`` are joined over the reachable facts; ``filters`` are literals that can be
    decided from static knowledge alone (equality and negated static atoms).
    ``variables`` are the rule's own variables beyond the schema's (from existentials
    nested under a disjunction): they are projected away.
    """

    atoms: tuple[Literal, ...]
    filters: tuple[Literal, ...]
    variables: tuple[str, ...]


@dataclass(frozen=True)
class ActionSchema:
    name: str
    variables: tuple[str, ...]  # the declared parameters, then lifted existentials
    num_external: int  # how many variables the action's name shows
    precondition: Formula  # NNF, top-level existentials lifted into ``variables``
    relaxed: tuple[Rule, ...]
    effects: tuple[EffectSchema, ...]
    cost: int | tuple[str, tuple[str, ...]]  # a constant or a function term (name, args)
    location: object = field(default=None, compare=False)


@dataclass(frozen=True)
class EffectSchema:
    variables: tuple[str, ...]  # forall variables, then lifted existentials of the condition
    condition: Formula
    relaxed: tuple[Rule, ...]
    literal: Literal  # negated = delete effect

    @property
    def unconditional(self) -> bool:
        return not self.variables and self.condition == TRUE


@dataclass(frozen=True)
class AxiomSchema:
    head: Literal
    variables: tuple[str, ...]  # head variables, then the body's lifted existentials
    body: Formula
    relaxed: tuple[Rule, ...]
    location: object = field(default=None, compare=False)


@dataclass(frozen=True)
class NormalTask:
    name: str
    domain_name: str
    objects: tuple[str, ...]
    type_facts: dict[str, list[tuple[str, ...]]]  # type predicate -> facts
    actions: tuple[ActionSchema, ...]
    axioms: tuple[AxiomSchema, ...]
    goal: Formula  # a conjunction of literals (complex goals went into an axiom)
    static_predicates: frozenset[str]  # never in an effect and not derived
    derived_predicates: frozenset[str]
    strata: dict[str, int]  # derived predicate -> stratum
    function_values: dict[tuple[str, tuple[str, ...]], int]
    has_costs: bool


GOAL_PREDICATE = "goal@"
RELAXED_DNF_LIMIT = 64


def type_predicate(type_name: str) -> str:
    return f"{type_name}@type"


# --- step 1: types -------------------------------------------------------------------------


class _Types:
    """The type hierarchy and which objects belong to which (type) predicate."""

    def __init__(self, domain: ast.Domain, objects: Iterable[ast.TypedName]) -> None:
        self.parents: dict[str, tuple[str, ...]] = {ast.OBJECT_TYPE: ()}
        for t in domain.types:
            self.parents[t.name] = tuple(p for p in t.parents if p != t.name)
        self.facts: dict[str, dict[tuple[str, ...], None]] = {}
        self.objects: dict[str, None] = {}
        for obj in objects:
            self.objects[obj.name] = None
            for declared in obj.types:
                for t in self.ancestors(declared):
                    self.facts.setdefault(type_predicate(t), {})[(obj.name,)] = None
        self.facts.setdefault(type_predicate(ast.OBJECT_TYPE), {})

    def ancestors(self, type_name: str) -> list[str]:
        seen: dict[str, None] = {}
        todo = [type_name]
        while todo:
            t = todo.pop()
            if t not in seen:
                seen[t] = None
                todo.extend(self.parents.get(t, (ast.OBJECT_TYPE,)))
        seen[ast.OBJECT_TYPE] = None
        return list(seen)

    def predicate_for(self, types: tuple[str, ...]) -> str:
        """The type predicate of a variable declared with these types (either = union)."""
        if len(types) == 1:
            pred = type_predicate(types[0])
            self.facts.setdefault(pred, {})
            return pred
        pred = "either@" + "@".join(sorted(types))
        if pred not in self.facts:
            union: dict[tuple[str, ...], None] = {}
            for t in sorted(types):
                union.update(self.facts.get(type_predicate(t), {}))
            self.facts[pred] = union
        return pred


# --- step 2: negation normal form -----------------------------------------------------------


class _Renamer:
    """Fresh variable names, so that quantified variables never capture each other."""

    def __init__(self) -> None:
        self.counter = itertools.count()

    def fresh(self, name: str) -> str:
        return f"{name}@{next(self.counter)}"


def _term(term: ast.Term, renaming: dict[str, str]) -> str:
    if isinstance(term, ast.Variable):
        return renaming.get(term.name, term.name)
    return term.name


def nnf(
    cond: ast.Condition,
    types: _Types,
    renamer: _Renamer,
    renaming: dict[str, str] | None = None,
    negated: bool = False,
) -> Formula:
    """Negation normal form of a condition; quantified variables are renamed apart."""
    renaming = renaming or {}
    if isinstance(cond, ast.Atom):
        return Literal(cond.predicate, tuple(_term(t, renaming) for t in cond.args), negated)
    if isinstance(cond, ast.Not):
        return nnf(cond.arg, types, renamer, renaming, not negated)
    if isinstance(cond, (ast.And, ast.Or)):
        parts = tuple(nnf(c, types, renamer, renaming, negated) for c in cond.args)
        conjunctive = isinstance(cond, ast.And) != negated
        return _conj(parts) if conjunctive else _disj(parts)
    if isinstance(cond, ast.Imply):
        return nnf(ast.Or((ast.Not(cond.antecedent), cond.consequent)), types, renamer, renaming, negated)
    if isinstance(cond, (ast.Exists, ast.Forall)):
        inner = dict(renaming)
        variables = []
        for param in cond.params:
            inner[param.name] = renamer.fresh(param.name)
            variables.append(inner[param.name])
        body = nnf(cond.body, types, renamer, inner, negated)
        universal = isinstance(cond, ast.Forall) != negated
        return Quantified(
            universal,
            tuple(variables),
            tuple(types.predicate_for(p.types) for p in cond.params),
            body,
        )
    raise TypeError(f"not a condition: {cond!r}")


def _conj(parts: Iterable[Formula]) -> Formula:
    flat: list[Formula] = []
    for p in parts:
        if isinstance(p, Conj):
            flat.extend(p.parts)
        elif p == FALSE:
            return FALSE
        else:
            flat.append(p)
    return flat[0] if len(flat) == 1 else Conj(tuple(flat))


def _disj(parts: Iterable[Formula]) -> Formula:
    flat: list[Formula] = []
    for p in parts:
        if isinstance(p, Disj):
            flat.extend(p.parts)
        elif p == TRUE:
            return TRUE
        else:
            flat.append(p)
    return flat[0] if len(flat) == 1 else Disj(tuple(flat))


# --- step 3: existentials to variables ----------------------------------------------------


def lift_existentials(formula: Formula) -> tuple[list[str], list[Literal], Formula]:
    """Pull existentials out of the top-level conjunction.

    Returns the new variables, their type literals and the remaining formula.  Variables
    were renamed apart by :func:`nnf`, so pulling them up cannot capture anything.
    """
    variables: list[str] = []
    type_literals: list[Literal] = []

    def pull(f: Formula) -> Formula:
        if isinstance(f, Quantified) and not f.universal:
            variables.extend(f.variables)
            type_literals.extend(Literal(t, (v,)) for v, t in zip(f.variables, f.types))
            return pull(f.body)
        if isinstance(f, Conj):
            return _conj(pull(p) for p in f.parts)
        return f

    rest = pull(formula)
    return variables, type_literals, rest


# --- step 6: relaxation ------------------------------------------------------------------------


def relaxed_clauses(formula: Formula, static: frozenset[str], limit: int = RELAXED_DNF_LIMIT) -> list[Rule]:
    """The disjunctive normal form of the positive part of a condition.

    Negated fluent atoms and universal quantifiers are dropped (relaxed to true), which
    over-approximates reachability: every really reachable instance is found.  Equality
    and negated static atoms are kept as filters because they are decided exactly.  When
    the normal form would exceed ``limit`` disjuncts, the offending disjunction is dropped
    too (still an over-approximation, only a weaker one).
    """
    Clause = tuple[tuple[Literal, ...], tuple[Literal, ...], tuple[str, ...]]

    def dnf(f: Formula) -> list[Clause]:
        if isinstance(f, Literal):
            if f.predicate == ast.EQUALITY or (f.negated and f.predicate in static):
                return [((), (f,), ())]
            if f.negated:
                return [((), (), ())]
            return [((f,), (), ())]
        if isinstance(f, Quantified):
            if f.universal:
                return [((), (), ())]
            typed = tuple(Literal(t, (v,)) for v, t in zip(f.variables, f.types))
            return [(typed + a, fl, f.variables + v) for a, fl, v in dnf(f.body)]
        if isinstance(f, Disj):
            result: list[Clause] = []
            for part in f.parts:
                result.extend(dnf(part))
                if len(result) > limit:
                    return [((), (), ())]
            return result
        product: list[Clause] = [((), (), ())]
        for part in f.parts:
            options = dnf(part)
            if len(product) * len(options) > limit:
                continue  # drop this conjunct from the relaxation
            product = [(a1 + a2, f1 + f2, v1 + v2) for a1, f1, v1 in product for a2, f2, v2 in options]
        return product

    rules = []
    seen: set[Clause] = set()
    for atoms, filters, variables in dnf(formula):
        key = (atoms, filters, variables)
        if key not in seen:
            seen.add(key)
            rules.append(Rule(atoms, filters, variables))
    return rules


# --- the whole normalisation ---------------------------------------------------------------


def normalize(domain: ast.Domain, problem: ast.Problem) -> NormalTask:
    objects = _objects(domain, problem)
    types = _Types(domain, objects)
    renamer = _Renamer()
    derived = frozenset(d.predicate for d in domain.derived)
    changed = _changed_predicates(domain)
    static = (
        frozenset(p.name for p in domain.predicates if p.name not in changed and p.name not in derived)
        | frozenset(types.facts)
        | {ast.EQUALITY}
    )
    has_costs = problem.metric is not None

    actions = tuple(_action(a, types, renamer, static, has_costs) for a in domain.actions)
    axioms = [_axiom(d, types, renamer, static) for d in domain.derived]
    goal = nnf(problem.goal, types, renamer)
    goal_variables, goal_types, goal_rest = lift_existentials(goal)
    if goal_variables or not _is_literal_conjunction(goal_rest):
        head = Literal(GOAL_PREDICATE, ())
        body = _conj([*goal_types, goal_rest])
        axioms.append(AxiomSchema(head, tuple(goal_variables), body, tuple(relaxed_clauses(body, static))))
        goal = head
        derived |= {GOAL_PREDICATE}
    strata = _stratify(axioms, derived)
    # type facts may have grown while predicates for "either" types were created
    type_facts = {pred: list(facts) for pred, facts in types.facts.items()}
    return NormalTask(
        name=problem.name,
        domain_name=domain.name,
        objects=tuple(types.objects),
        type_facts=type_facts,
        actions=actions,
        axioms=tuple(axioms),
        goal=goal,
        static_predicates=static | frozenset(type_facts),
        derived_predicates=derived,
        strata=strata,
        function_values={
            (f.function.name, tuple(a.name for a in f.function.args)): f.value for f in problem.numeric_init
        },
        has_costs=has_costs,
    )


def _objects(domain: ast.Domain, problem: ast.Problem) -> list[ast.TypedName]:
    seen: dict[str, ast.TypedName] = {}
    for obj in (*domain.constants, *problem.objects):
        if obj.name in seen:
            # the same name as constant and object: PDDL allows it when the types agree
            seen[obj.name] = ast.TypedName(obj.name, tuple(dict.fromkeys(seen[obj.name].types + obj.types)))
        else:
            seen[obj.name] = obj
    return list(seen.values())


def _changed_predicates(domain: ast.Domain) -> set[str]:
    changed: set[str] = set()

    def visit(effect: ast.Effect) -> None:
        if isinstance(effect, (ast.AddEffect, ast.DeleteEffect)):
            changed.add(effect.atom.predicate)
        elif isinstance(effect, ast.AndEffect):
            for e in effect.effects:
                visit(e)
        elif isinstance(effect, (ast.ForallEffect, ast.WhenEffect)):
            visit(effect.effect)

    for action in domain.actions:
        visit(action.effect)
    return changed


def _is_literal_conjunction(f: Formula) -> bool:
    if isinstance(f, Literal):
        return True
    return isinstance(f, Conj) and all(isinstance(p, Literal) for p in f.parts)


def _parameters(
    params: tuple[ast.TypedName, ...], types: _Types
) -> tuple[dict[str, str], list[str], list[Literal]]:
    renaming = {p.name: p.name for p in params}
    names = [p.name for p in params]
    typed = [Literal(types.predicate_for(p.types), (p.name,)) for p in params]
    return renaming, names, typed


def _action(
    action: ast.ActionDef,
    types: _Types,
    renamer: _Renamer,
    static: frozenset[str],
    has_costs: bool,
) -> ActionSchema:
    renaming, names, typed = _parameters(action.params, types)
    pre = nnf(action.precondition, types, renamer, renaming)
    extra, extra_types, pre = lift_existentials(pre)
    precondition = _conj([*typed, *extra_types, pre])
    effects: list[EffectSchema] = []
    costs: list[int | tuple[str, tuple[str, ...]]] = []
    _flatten_effect(action.effect, types, renamer, renaming, static, (), TRUE, effects, costs)
    if len(costs) > 1:
        raise UnsupportedFeature(
            f"action '{action.name}' increases total-cost more than once", action.location
        )
    # without a metric every action costs 1; with one, an action that increases nothing costs 0
    cost: int | tuple[str, tuple[str, ...]] = (costs[0] if costs else 0) if has_costs else 1
    return ActionSchema(
        name=action.name,
        variables=(*names, *extra),
        num_external=len(names),
        precondition=precondition,
        relaxed=tuple(relaxed_clauses(precondition, static)),
        effects=tuple(effects),
        cost=cost,
        location=action.location,
    )


def _flatten_effect(
    effect: ast.Effect,
    types: _Types,
    renamer: _Renamer,
    renaming: dict[str, str],
    static: frozenset[str],
    variables: tuple[tuple[str, str], ...],
    condition: Formula,
    out: list[EffectSchema],
    costs: list[int | tuple[str, tuple[str, ...]]],
) -> None:
    if isinstance(effect, ast.AndEffect):
        for e in effect.effects:
            _flatten_effect(e, types, renamer, renaming, static, variables, condition, out, costs)
    elif isinstance(effect, ast.ForallEffect):
        inner = dict(renaming)
        new_vars = list(variables)
        for p in effect.params:
            inner[p.name] = renamer.fresh(p.name)
            new_vars.append((inner[p.name], types.predicate_for(p.types)))
        _flatten_effect(effect.effect, types, renamer, inner, static, tuple(new_vars), condition, out, costs)
    elif isinstance(effect, ast.WhenEffect):
        cond = _conj([condition, nnf(effect.condition, types, renamer, renaming)])
        _flatten_effect(effect.effect, types, renamer, renaming, static, variables, cond, out, costs)
    elif isinstance(effect, ast.IncreaseCost):
        if variables or condition != TRUE:
            raise UnsupportedFeature(
                "a cost increase inside 'forall' or 'when' (conditional costs)", effect.location
            )
        amount = effect.amount
        if isinstance(amount, ast.FunctionTerm):
            costs.append((amount.name, tuple(_term(t, renaming) for t in amount.args)))
        else:
            costs.append(amount)
    else:
        atom = effect.atom
        literal = Literal(
            atom.predicate,
            tuple(_term(t, renaming) for t in atom.args),
            isinstance(effect, ast.DeleteEffect),
        )
        extra, extra_types, cond = lift_existentials(condition)
        typed = [Literal(t, (v,)) for v, t in variables]
        full = _conj([*typed, *extra_types, cond])
        out.append(
            EffectSchema(
                variables=(*(v for v, _ in variables), *extra),
                condition=full,
                relaxed=tuple(relaxed_clauses(full, static)),
                literal=literal,
            )
        )


def _axiom(derived: ast.DerivedDef, types: _Types, renamer: _Renamer, static: frozenset[str]) -> AxiomSchema:
    renaming, names, typed = _parameters(derived.params, types)
    body = nnf(derived.body, types, renamer, renaming)
    extra, extra_types, body = lift_existentials(body)
    full = _conj([*typed, *extra_types, body])
    return AxiomSchema(
        head=Literal(derived.predicate, tuple(names)),
        variables=(*names, *extra),
        body=full,
        relaxed=tuple(relaxed_clauses(full, static)),
        location=derived.location,
    )


def _literals(f: Formula) -> Iterable[Literal]:
    if isinstance(f, Literal):
        yield f
    elif isinstance(f, (Conj, Disj)):
        for p in f.parts:
            yield from _literals(p)
    else:
        yield from _literals(f.body)


def _stratify(axioms: list[AxiomSchema], derived: frozenset[str]) -> dict[str, int]:
    """Strata of the derived predicates: a predicate read negatively sits strictly lower.

    Fails with an input error when derived predicates depend negatively on themselves
    through a cycle, which PDDL forbids.
    """
    stratum = dict.fromkeys(derived, 0)
    depends: list[tuple[str, str, bool]] = []  # (head, body predicate, negatively)
    for ax in axioms:
        for lit in _literals(ax.body):
            if lit.predicate in derived:
                depends.append((ax.head.predicate, lit.predicate, lit.negated))
    for _ in range(len(derived) + 1):
        changed = False
        for head, body, negative in depends:
            need = stratum[body] + (1 if negative else 0)
            if stratum[head] < need:
                stratum[head] = need
                changed = True
        if not changed:
            return stratum
    cyclic = sorted({h for h, _, _ in depends if stratum[h] > len(derived)})
    where = next((ax.location for ax in axioms if ax.head.predicate in cyclic), None)
    raise InputError(
        f"the derived predicates {', '.join(cyclic)} are not stratifiable: they depend on "
        "their own negation through a cycle of definitions (expected negation only of "
        "predicates that do not depend on the negating one)",
        where,  # type: ignore[arg-type]
    )
