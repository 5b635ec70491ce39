"""Semantic checks of a parsed domain and problem: every name defined, used as declared.

The parser only knows the grammar; these checks know the declarations.  Each failure is
an :class:`InputError` at the offending token (``file:line:column``) saying what was
expected there: an undefined predicate, type, object, constant, function or variable,
a wrong number of arguments, a duplicate definition, an object of the wrong type, an
unknown or cyclic parent type, a problem for another domain, a variable in :init.
The first error found is raised; a checked tree is one the normalizer and the grounder
can trust.

:func:`probplan.pddl.parser.load_domain` runs :func:`check_domain`; a problem can only be
checked against its domain, by :func:`check_problem` (``load_problem(path, domain)`` or
``probplan.api.load`` do it).  Both are single passes with dict lookups: checking the
:init of a large problem costs a few milliseconds.

What a file declares in ``:requirements`` against what it uses is not checked here: those
are warnings, never errors (:mod:`probplan.pddl.requirements`).  The closest-name
suggestions of every front end's messages (:func:`did_you_mean`) are here.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from probplan.errors import InputError, SourceLocation
from probplan.pddl.syntax import (
    EQUALITY,
    OBJECT_TYPE,
    TOTAL_COST,
    ActionDef,
    AddEffect,
    And,
    AndEffect,
    Atom,
    Condition,
    Constant,
    DeleteEffect,
    Domain,
    Effect,
    Exists,
    Forall,
    ForallEffect,
    FunctionTerm,
    Imply,
    IncreaseCost,
    Not,
    Or,
    Problem,
    TypedName,
    Variable,
    WhenEffect,
)

__all__ = ["check_domain", "check_problem", "closest_names", "closest_name", "did_you_mean"]


# --- public interface ------------------------------------------------------------------


def check_domain(domain: Domain) -> None:
    """Raise :class:`InputError` at the first inconsistency of the domain."""
    _DomainContext(domain).check()


def check_problem(domain: Domain, problem: Problem) -> None:
    """Raise :class:`InputError` at the first inconsistency of the problem with its domain.

    The domain itself is assumed checked (``load_domain`` did it).
    """
    _ProblemContext(_DomainContext(domain), problem).check()


# --- names and types -------------------------------------------------------------------


def closest_names(name: str, candidates: Iterable[str], n: int = 1) -> list[str]:
    """The (up to ``n``) candidates a misspelt name most likely meant, closest first."""
    import difflib  # only error messages need it; start-up time counts

    return difflib.get_close_matches(name, list(candidates), n=n, cutoff=0.6)


def closest_name(name: str, candidates: Iterable[str]) -> str | None:
    """The candidate a misspelt name most likely meant, if one is close enough."""
    matches = closest_names(name, candidates)
    return matches[0] if matches else None


def did_you_mean(name: str, candidates: Iterable[str], n: int = 1) -> str:
    """`` (did you mean 'x'?)`` (or ``'x' or 'y'``) for a message, or nothing if none is close."""
    matches = closest_names(name, candidates, n)
    if not matches:
        return ""
    quoted = [repr(m) for m in matches]
    listed = quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]
    return f" (did you mean {listed}?)"


def _listing(names: Iterable[str], limit: int = 8) -> str:
    ordered = sorted(set(names))
    if not ordered:
        return "none are declared"
    shown = ", ".join(ordered[:limit])
    return shown + (f", ... ({len(ordered)} in all)" if len(ordered) > limit else "")


def _where(location: SourceLocation | None) -> str:
    return f" at {location}" if location else ""


def _type_location(name: TypedName, index: int) -> SourceLocation | None:
    if index < len(name.type_locations):
        return name.type_locations[index]
    return name.location


class _TypeHierarchy:
    """Declared types, each with the set of its ancestors (itself and ``object`` included)."""

    def __init__(self, domain: Domain) -> None:
        parents: dict[str, set[str]] = {OBJECT_TYPE: set()}
        declared_at: dict[tuple[str, tuple[str, ...]], SourceLocation | None] = {}
        for typedef in domain.types:
            key = (typedef.name, tuple(sorted(typedef.parents)))
            if key in declared_at:
                raise InputError(
                    f"duplicate type {typedef.name!r}: already declared{_where(declared_at[key])}",
                    typedef.location,
                )
            declared_at[key] = typedef.location
            # Declared again with another parent: several parents, as FD reads it.
            if typedef.name != OBJECT_TYPE:
                parents.setdefault(typedef.name, set()).update(typedef.parents)
        for typedef in domain.types:
            for parent in typedef.parents:
                # Used as a parent but never declared: a type of its own below 'object', as
                # Fast Downward reads it (requirement_warnings says so).
                parents.setdefault(parent, {OBJECT_TYPE})
        self.parents = parents
        self.ancestors = {name: self._ancestors(name, domain) for name in parents}

    def _ancestors(self, name: str, domain: Domain) -> frozenset[str]:
        seen = {name}
        path = [name]
        stack = [iter(sorted(self.parents[name]))]
        while stack:
            parent = next(stack[-1], None)
            if parent is None:
                stack.pop()
                path.pop()
                continue
            if parent in path:
                cycle = path[path.index(parent) :] + [parent]
                location = next((t.location for t in domain.types if t.name == parent), None)
                raise InputError(
                    "type cycle: " + " - ".join(cycle) + "; expected a hierarchy below 'object'",
                    location,
                )
            if parent not in seen:
                seen.add(parent)
                path.append(parent)
                stack.append(iter(sorted(self.parents[parent])))
        seen.add(OBJECT_TYPE)
        return frozenset(seen)

    def require(self, name: TypedName) -> None:
        """The types written for a parameter, constant or object must be declared."""
        for index, type_name in enumerate(name.types):
            if type_name not in self.parents:
                raise InputError(
                    f"undefined type {type_name!r}{did_you_mean(type_name, self.parents)}: "
                    f"expected a type declared in (:types ...) ({_listing(self.parents)})",
                    _type_location(name, index),
                )

    def closure(self, types: tuple[str, ...]) -> frozenset[str]:
        """Every type an object declared with ``types`` belongs to."""
        if len(types) == 1:
            return self.ancestors[types[0]]
        return frozenset().union(*(self.ancestors[t] for t in types))


def _unique(definitions: Iterable, what: str, owner: str = "") -> dict:
    """Index definitions by name; a second definition of a name is an error."""
    index: dict = {}
    for item in definitions:
        if item.name in index:
            raise InputError(
                f"duplicate {what} {item.name!r}{owner}: already declared{_where(index[item.name].location)}",
                item.location,
            )
        index[item.name] = item
    return index


class _Names:
    """The objects a condition may name, with the types each belongs to.

    In a domain these are its constants; in a problem, its objects and the constants.
    """

    __slots__ = ("types", "in_problem")

    def __init__(self, types: Mapping[str, frozenset[str]], in_problem: bool) -> None:
        self.types = types
        self.in_problem = in_problem

    def undefined(self, term: Constant) -> InputError:
        if self.in_problem:
            what, expected = "object", "an object of (:objects ...) or a constant of the domain"
        else:
            what, expected = "constant", "a constant of (:constants ...) or a parameter (?name)"
        return InputError(
            f"undefined {what} {term.name!r}{did_you_mean(term.name, self.types)}: expected {expected}",
            term.location,
        )


class _Signature:
    """A predicate's or function's parameters as the checks need them."""

    __slots__ = ("name", "arity", "types", "params", "derived")

    def __init__(self, name: str, params: tuple[TypedName, ...]) -> None:
        self.name = name
        self.arity = len(params)
        self.params = params
        # None where anything fits (an 'object' parameter): skips the type test.
        self.types: tuple[frozenset[str] | None, ...] = tuple(
            None if OBJECT_TYPE in p.types else frozenset(p.types) for p in params
        )
        self.derived = False

    def describe(self) -> str:
        return "(" + " ".join([self.name, *(p.name for p in self.params)]) + ")"


# --- the domain ------------------------------------------------------------------------


class _DomainContext:
    """The declarations of a domain, indexed once, and the checks of its bodies."""

    def __init__(self, domain: Domain) -> None:
        self.domain = domain
        self.types = _TypeHierarchy(domain)
        self.constants: dict[str, TypedName] = _unique(domain.constants, "constant")
        for constant in domain.constants:
            self.types.require(constant)
        self.constant_types = {name: self.types.closure(c.types) for name, c in self.constants.items()}
        self.names = _Names(self.constant_types, in_problem=False)
        self.predicates: dict[str, _Signature] = {}
        for predicate in _unique(domain.predicates, "predicate").values():
            # Names of declared parameters mean nothing: logistics declares (in ?obj ?obj).
            for param in predicate.params:
                self.types.require(param)
            self.predicates[predicate.name] = _Signature(predicate.name, predicate.params)
        self.functions: dict[str, _Signature] = {}
        for function in _unique(domain.functions, "function").values():
            for param in function.params:
                self.types.require(param)
            self.functions[function.name] = _Signature(function.name, function.params)
        for rule in domain.derived:
            signature = self.predicates.get(rule.predicate)
            if signature is None:
                raise InputError(
                    f"derived predicate {rule.predicate!r} is not declared: expected it in "
                    "(:predicates ...) like any other predicate",
                    rule.location,
                )
            if len(rule.params) != signature.arity:
                raise InputError(
                    f"derived predicate {rule.predicate!r} has {len(rule.params)} parameters "
                    f"but is declared with {signature.arity}: {signature.describe()}",
                    rule.location,
                )
            signature.derived = True

    def _require_params(self, params: tuple[TypedName, ...], owner: str) -> None:
        _unique(params, "parameter", f" of {owner}")
        for param in params:
            self.types.require(param)

    def check(self) -> None:
        _unique(self.domain.actions, "action")
        for action in self.domain.actions:
            self._check_action(action)
        for rule in self.domain.derived:
            self._require_params(rule.params, f"derived predicate {rule.predicate!r}")
            scope = _Scope.of(rule.params, f"derived predicate {rule.predicate!r}")
            self.check_condition(rule.body, scope, self.names)

    def _check_action(self, action: ActionDef) -> None:
        self._require_params(action.params, f"action {action.name!r}")
        scope = _Scope.of(action.params, f"action {action.name!r}")
        self.check_condition(action.precondition, scope, self.names)
        self._check_effect(action.effect, scope)

    # -- conditions and effects

    def check_condition(self, condition: Condition, scope: _Scope, objects: _Names) -> None:
        kind = type(condition)
        if kind is Atom:
            self.check_atom(condition, scope, objects)  # type: ignore[arg-type]
        elif kind is And or kind is Or:
            for part in condition.args:  # type: ignore[union-attr]
                self.check_condition(part, scope, objects)
        elif kind is Not:
            self.check_condition(condition.arg, scope, objects)  # type: ignore[union-attr]
        elif kind is Imply:
            self.check_condition(condition.antecedent, scope, objects)  # type: ignore
            self.check_condition(condition.consequent, scope, objects)  # type: ignore
        elif kind is Exists or kind is Forall:
            params = condition.params  # type: ignore[union-attr]
            self._require_params(params, "a quantifier")
            inner = scope.extended(params, "the quantifier")
            self.check_condition(condition.body, inner, objects)  # type: ignore[union-attr]
        else:
            raise TypeError(f"not a condition: {condition!r}")

    def check_atom(self, atom: Atom, scope: _Scope, objects: _Names) -> _Signature | None:
        """Predicate declared, arity right, each argument bound or defined, of the right type."""
        if atom.predicate == EQUALITY:
            if len(atom.args) != 2:
                raise InputError(f"'=' compares two terms, got {len(atom.args)}", atom.location)
            for arg in atom.args:
                self._check_term(arg, scope, objects)
            return None
        signature = self.predicates.get(atom.predicate)
        if signature is None:
            raise self.undefined_predicate(atom)
        self._check_arguments(atom.args, signature, atom.location, scope, objects, "predicate")
        return signature

    def undefined_predicate(self, atom: Atom) -> InputError:
        return InputError(
            f"undefined predicate {atom.predicate!r}"
            f"{did_you_mean(atom.predicate, self.predicates)}: expected a predicate "
            f"declared in (:predicates ...) ({_listing(self.predicates)})",
            atom.location,
        )

    def _check_arguments(
        self,
        args: tuple,
        signature: _Signature,
        location: SourceLocation | None,
        scope: _Scope,
        objects: _Names,
        what: str,
    ) -> None:
        if len(args) != signature.arity:
            raise _wrong_arity(signature, len(args), location, what)
        for index, arg in enumerate(args):
            types = self._check_term(arg, scope, objects)
            allowed = signature.types[index]
            if types is not None and allowed is not None and types.isdisjoint(allowed):
                raise _type_mismatch(arg, types, signature, index, what)

    def _check_term(self, term: Variable | Constant, scope: _Scope, objects: _Names) -> frozenset[str] | None:
        """The types of a constant (None for a variable: its type is not checked)."""
        if type(term) is Variable:
            scope.require(term)
            return None
        types = objects.types.get(term.name)
        if types is None:
            raise objects.undefined(term)
        return types

    def _check_effect(self, effect: Effect, scope: _Scope) -> None:
        kind = type(effect)
        if kind is AndEffect:
            for part in effect.effects:  # type: ignore[union-attr]
                self._check_effect(part, scope)
        elif kind is AddEffect or kind is DeleteEffect:
            atom = effect.atom  # type: ignore[union-attr]
            if atom.predicate == EQUALITY:
                raise InputError("an effect cannot change '='", atom.location)
            signature = self.check_atom(atom, scope, self.names)
            if signature is not None and signature.derived:
                raise InputError(
                    f"{atom.predicate!r} is a derived predicate: expected an effect on a "
                    "basic predicate (derived ones follow from the state, actions cannot "
                    "change them)",
                    atom.location,
                )
        elif kind is ForallEffect:
            params = effect.params  # type: ignore[union-attr]
            self._require_params(params, "a forall effect")
            self._check_effect(effect.effect, scope.extended(params, "the forall effect"))  # type: ignore
        elif kind is WhenEffect:
            self.check_condition(effect.condition, scope, self.names)  # type: ignore
            self._check_effect(effect.effect, scope)  # type: ignore[union-attr]
        elif kind is IncreaseCost:
            self.require_total_cost(effect.location)
            amount = effect.amount  # type: ignore[union-attr]
            if isinstance(amount, FunctionTerm):
                self.check_function_term(amount, scope, self.names)
        else:
            raise TypeError(f"not an effect: {effect!r}")

    def require_total_cost(self, location: SourceLocation | None) -> None:
        if TOTAL_COST not in self.functions:
            raise InputError(
                "undefined function 'total-cost': expected '(:functions (total-cost) - number)' "
                "in the domain",
                location,
            )

    def check_function_term(self, term: FunctionTerm, scope: _Scope, objects: _Names) -> None:
        signature = self.functions.get(term.name)
        if signature is None:
            raise InputError(
                f"undefined function {term.name!r}{did_you_mean(term.name, self.functions)}: "
                f"expected a function declared in (:functions ...) ({_listing(self.functions)})",
                term.location,
            )
        self._check_arguments(term.args, signature, term.location, scope, objects, "function")


def _wrong_arity(signature: _Signature, count: int, location: SourceLocation | None, what: str) -> InputError:
    return InputError(
        f"wrong number of arguments for {what} {signature.name!r}: expected "
        f"{signature.arity} as declared, {signature.describe()}, got {count}",
        location,
    )


def _type_mismatch(
    arg: Constant, types: frozenset[str], signature: _Signature, index: int, what: str
) -> InputError:
    param = signature.params[index]
    wanted = " or ".join(repr(t) for t in param.types)
    declared = sorted(types - {OBJECT_TYPE}) or [OBJECT_TYPE]  # its type and supertypes
    kinds = f"type {declared[0]!r}" if len(declared) == 1 else "types " + ", ".join(map(repr, declared))
    return InputError(
        f"type mismatch: {arg.name!r} is of {kinds}, but argument "
        f"{index + 1} of {what} {signature.name!r} ({param.name}) expects {wanted}",
        arg.location,
    )


class _Scope:
    """The variables bound where a condition or effect is, by parameters and quantifiers."""

    __slots__ = ("variables", "owner")

    def __init__(self, variables: frozenset[str], owner: str) -> None:
        self.variables = variables
        self.owner = owner

    @classmethod
    def of(cls, params: tuple[TypedName, ...], owner: str) -> _Scope:
        return cls(frozenset(p.name for p in params), owner)

    def extended(self, params: tuple[TypedName, ...], by: str) -> _Scope:
        return _Scope(self.variables | {p.name for p in params}, self.owner)

    def require(self, variable: Variable) -> None:
        if variable.name not in self.variables:
            bound = ", ".join(sorted(self.variables)) or "none"
            raise InputError(
                f"undefined variable {variable.name!r}{did_you_mean(variable.name, self.variables)}"
                f": expected a parameter of {self.owner} or a variable of an enclosing "
                f"quantifier (bound here: {bound})",
                variable.location,
            )


# --- the problem -----------------------------------------------------------------------


class _ProblemContext:
    def __init__(self, domain: _DomainContext, problem: Problem) -> None:
        self.domain = domain
        self.problem = problem

    def check(self) -> None:
        domain, problem = self.domain, self.problem
        if problem.domain_name != domain.domain.name:
            raise InputError(
                f"problem {problem.name!r} is for domain {problem.domain_name!r}, but the domain "
                f"file defines {domain.domain.name!r}: expected (:domain {domain.domain.name})",
                problem.domain_location or problem.location,
            )
        objects = _Names(self._objects(), in_problem=True)
        self._check_init(objects)
        no_variables = _Scope(frozenset(), "the problem")
        for fact in problem.numeric_init:
            _require_ground(fact.function.args, "a numeric initial value")
            domain.check_function_term(fact.function, no_variables, objects)
        domain.check_condition(problem.goal, _Scope(frozenset(), "the goal"), objects)
        if problem.metric is not None:
            domain.require_total_cost(problem.metric.location)

    def _objects(self) -> dict[str, frozenset[str]]:
        """Every object and constant the problem may name, with the types it belongs to."""
        domain = self.domain
        objects = dict(domain.constant_types)
        _unique(self.problem.objects, "object")
        for obj in self.problem.objects:
            domain.types.require(obj)
            constant = domain.constants.get(obj.name)
            if constant is not None and set(constant.types) != set(obj.types):
                raise InputError(
                    f"object {obj.name!r} is a constant of the domain with type "
                    f"{' '.join(constant.types)!r}{_where(constant.location)}: expected the same "
                    "type or no redeclaration",
                    obj.location,
                )
            objects[obj.name] = domain.types.closure(obj.types)
        return objects

    def _check_init(self, objects: _Names) -> None:
        """The hot check of a large problem: one loop, dict and set lookups only."""
        predicates = self.domain.predicates
        types_of = objects.types
        for atom in self.problem.init:
            signature = predicates.get(atom.predicate)
            args = atom.args
            if signature is None or signature.derived or len(args) != signature.arity:
                raise self._init_atom_error(atom, signature)
            for index, arg in enumerate(args):
                types = types_of.get(arg.name)
                if types is None or type(arg) is not Constant:
                    _require_ground((arg,), "an initial atom")
                    raise objects.undefined(arg)
                allowed = signature.types[index]
                if allowed is not None and types.isdisjoint(allowed):
                    raise _type_mismatch(arg, types, signature, index, "predicate")

    def _init_atom_error(self, atom: Atom, signature: _Signature | None) -> InputError:
        if atom.predicate == EQUALITY:
            return InputError(
                "equality is not a fact of the initial state: expected an atom of a declared predicate",
                atom.location,
            )
        if signature is None:
            return self.domain.undefined_predicate(atom)
        if signature.derived:
            return InputError(
                f"{atom.predicate!r} is a derived predicate: expected only basic predicates in "
                ":init (derived ones follow from the rules)",
                atom.location,
            )
        return _wrong_arity(signature, len(atom.args), atom.location, "predicate")


def _require_ground(args: Iterable, where: str) -> None:
    for arg in args:
        if type(arg) is Variable:
            raise InputError(
                f"variable {arg.name!r} in {where}: expected an object name (the initial state is ground)",
                arg.location,
            )
