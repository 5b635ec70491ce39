"""Requirement warnings: the ``:requirements`` a domain and problem declare, against the
features they use.

IPC files declare requirements sloppily, and probplan decides what is supported by use,
not by flag, so a missing or unknown flag is a warning for the caller to print
(:func:`probplan.api.warn_requirements`; ``probplan solve`` prints them on stderr), never
an error.  The checks that do fail a file are :mod:`probplan.pddl.check`'s.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from probplan.errors import SourceLocation
from probplan.pddl.check import did_you_mean
from probplan.pddl.syntax import (
    EQUALITY,
    OBJECT_TYPE,
    And,
    AndEffect,
    Atom,
    Condition,
    Domain,
    Effect,
    Exists,
    Forall,
    ForallEffect,
    Imply,
    IncreaseCost,
    Not,
    Or,
    Problem,
    WhenEffect,
)

__all__ = ["requirement_warnings", "required_flags", "RequirementWarning", "KNOWN_REQUIREMENTS"]

KNOWN_REQUIREMENTS = frozenset(
    {
        ":strips",
        ":typing",
        ":negative-preconditions",
        ":disjunctive-preconditions",
        ":equality",
        ":existential-preconditions",
        ":universal-preconditions",
        ":quantified-preconditions",
        ":conditional-effects",
        ":fluents",
        ":numeric-fluents",
        ":object-fluents",
        ":adl",
        ":durative-actions",
        ":duration-inequalities",
        ":continuous-effects",
        ":derived-predicates",
        ":timed-initial-literals",
        ":preferences",
        ":constraints",
        ":action-costs",
        ":goal-utilities",
        ":time",
        # PDDL 1.2, still seen in old IPC files
        ":domain-axioms",
        ":safety-constraints",
        ":expression-evaluation",
        ":open-world",
        ":true-negation",
        ":ucpop",
        ":subgoals-through-axioms",
        ":foreach-expansions",
        ":dag-expansions",
        ":action-expansions",
        # probabilistic and non-deterministic dialects
        ":non-deterministic",
        ":probabilistic-effects",
        ":rewards",
        ":mdp",
    }
)
"""Requirement flags of PDDL 1.2 to 3.1 and its common dialects."""

_IMPLIED = {
    ":adl": (
        ":strips",
        ":typing",
        ":negative-preconditions",
        ":disjunctive-preconditions",
        ":equality",
        ":quantified-preconditions",
        ":conditional-effects",
    ),
    ":quantified-preconditions": (":existential-preconditions", ":universal-preconditions"),
    ":fluents": (":numeric-fluents", ":object-fluents"),
    ":numeric-fluents": (":action-costs",),
    ":ucpop": (":adl", ":domain-axioms", ":safety-constraints"),
}


@dataclass(frozen=True)
class RequirementWarning:
    """A used-but-undeclared or unknown requirement; printed, never fatal."""

    message: str
    location: SourceLocation | None = None

    def __str__(self) -> str:
        where = f"{self.location}: " if self.location else ""
        return f"{where}warning: {self.message}"


def requirement_warnings(domain: Domain, problem: Problem | None = None) -> tuple[RequirementWarning, ...]:
    """Unknown flags, features used without their flag (first use of each), and types used
    as parents in ``(:types ...)`` without being declared themselves."""
    warnings: list[RequirementWarning] = []
    declared_types = {t.name for t in domain.types}
    for typedef in domain.types:
        for index, parent in enumerate(typedef.parents):
            if parent not in declared_types and parent != OBJECT_TYPE:
                declared_types.add(parent)
                where = (
                    typedef.parent_locations[index]
                    if index < len(typedef.parent_locations)
                    else typedef.location
                )
                warnings.append(
                    RequirementWarning(
                        f"type {parent!r} is only used as a parent; taken as a type below 'object'"
                        f"{did_you_mean(parent, declared_types - {parent})}",
                        where,
                    )
                )
    declared: set[str] = set()
    flags = list(_flags(domain.requirements, domain.requirement_locations))
    if problem is not None:
        flags += _flags(problem.requirements, problem.requirement_locations)
    for flag, location in flags:
        if flag not in KNOWN_REQUIREMENTS:
            warnings.append(
                RequirementWarning(
                    f"unknown requirement {flag!r}{did_you_mean(flag, KNOWN_REQUIREMENTS)}",
                    location,
                )
            )
        declared.add(flag)
    pending = list(declared)
    while pending:
        for implied in _IMPLIED.get(pending.pop(), ()):
            if implied not in declared:
                declared.add(implied)
                pending.append(implied)
    reported: set[str] = set()
    for flag, feature, location in _features(domain, problem):
        if flag not in declared and flag not in reported:
            reported.add(flag)
            warnings.append(RequirementWarning(f"uses {feature} without declaring {flag}", location))
    return tuple(warnings)


def required_flags(domain: Domain, problem: Problem | None = None) -> tuple[str, ...]:
    """The requirement flags the features used need, in order of first use."""
    flags: list[str] = []
    for flag, _, _ in _features(domain, problem):
        if flag not in flags:
            flags.append(flag)
    return tuple(flags)


def _flags(
    flags: tuple[str, ...], locations: tuple[SourceLocation, ...]
) -> list[tuple[str, SourceLocation | None]]:
    """Flags with their positions (a tree built by hand may have none)."""
    return [(flag, locations[i] if i < len(locations) else None) for i, flag in enumerate(flags)]


def _features(domain: Domain, problem: Problem | None) -> Iterator[tuple[str, str, SourceLocation | None]]:
    """(flag, feature, where) for each use of a feature that needs a requirement flag."""
    if domain.types:
        yield ":typing", "types", domain.types[0].location
    for action in domain.actions:
        yield from _condition_features(action.precondition)
        yield from _effect_features(action.effect)
    for rule in domain.derived:
        yield ":derived-predicates", "derived predicates", rule.location
        yield from _condition_features(rule.body)
    if domain.functions:
        yield ":action-costs", "functions (action costs)", domain.functions[0].location
    if problem is not None:
        yield from _condition_features(problem.goal)


def _condition_features(
    condition: Condition,
) -> Iterator[tuple[str, str, SourceLocation | None]]:
    kind = type(condition)
    if kind is Atom:
        if condition.predicate == EQUALITY:  # type: ignore[union-attr]
            yield ":equality", "equality ('=')", condition.location
        return
    if kind is Not:
        yield ":negative-preconditions", "negative conditions ('not')", condition.location
    elif kind is Or:
        yield ":disjunctive-preconditions", "disjunctions ('or')", condition.location
    elif kind is Imply:
        yield ":disjunctive-preconditions", "implications ('imply')", condition.location
    elif kind is Exists:
        yield ":existential-preconditions", "existential conditions", condition.location
    elif kind is Forall:
        yield ":universal-preconditions", "universal conditions", condition.location
    for part in _sub_conditions(condition):
        yield from _condition_features(part)


def _sub_conditions(condition: Condition) -> tuple[Condition, ...]:
    if isinstance(condition, (And, Or)):
        return condition.args
    if isinstance(condition, Not):
        return (condition.arg,)
    if isinstance(condition, Imply):
        return (condition.antecedent, condition.consequent)
    if isinstance(condition, (Exists, Forall)):
        return (condition.body,)
    return ()


def _effect_features(effect: Effect) -> Iterator[tuple[str, str, SourceLocation | None]]:
    if isinstance(effect, AndEffect):
        for part in effect.effects:
            yield from _effect_features(part)
    elif isinstance(effect, ForallEffect):
        yield ":conditional-effects", "universal effects ('forall')", effect.location
        yield from _effect_features(effect.effect)
    elif isinstance(effect, WhenEffect):
        yield ":conditional-effects", "conditional effects ('when')", effect.location
        yield from _condition_features(effect.condition)
        yield from _effect_features(effect.effect)
    elif isinstance(effect, IncreaseCost):
        yield ":action-costs", "action costs ('increase (total-cost)')", effect.location
