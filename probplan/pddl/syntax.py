"""The typed syntax tree of PDDL domains and problems, as the parser produces it.

Every node is a frozen dataclass, so a parsed domain can be shared, hashed and compared.
Source positions ride along in ``location`` fields that are excluded from comparison:
two trees that differ only in where they came from are equal, which is what the
print-and-parse-back property test needs.  All names are lower case (PDDL is case
insensitive); variables keep their leading ``?``.

Equality ``(= ?x ?y)`` is an :class:`Atom` whose predicate is ``"="``: it is evaluated
during grounding and needs no declaration.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Union

from probplan.errors import SourceLocation

EQUALITY = "="
OBJECT_TYPE = "object"
TOTAL_COST = "total-cost"


def _location() -> SourceLocation | None:
    return field(default=None, compare=False, repr=False)  # type: ignore[return-value]


def _locations() -> tuple[SourceLocation, ...]:
    """Positions of the parts of a node (its type names, its flags), for error messages."""
    return field(default=(), compare=False, repr=False)  # type: ignore[return-value]


# --- terms -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Variable:
    name: str  # with the leading "?"
    location: SourceLocation | None = _location()

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class Constant:
    """A reference to an object of the problem or a constant of the domain."""

    name: str
    location: SourceLocation | None = _location()

    def __str__(self) -> str:
        return self.name


Term = Union[Variable, Constant]  # noqa: UP007 (a runtime alias)


@dataclass(frozen=True)
class TypedName:
    """A parameter, constant or object with its type; ``(either t1 t2)`` has two types."""

    name: str
    types: tuple[str, ...] = (OBJECT_TYPE,)
    location: SourceLocation | None = _location()
    type_locations: tuple[SourceLocation, ...] = _locations()  # one per written type


# --- conditions ------------------------------------------------------------------------


@dataclass(frozen=True)
class Atom:
    predicate: str
    args: tuple[Term, ...] = ()
    location: SourceLocation | None = _location()

    def __str__(self) -> str:
        return "(" + " ".join([self.predicate, *map(str, self.args)]) + ")"


@dataclass(frozen=True)
class Not:
    arg: Condition
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class And:
    args: tuple[Condition, ...]
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class Or:
    args: tuple[Condition, ...]
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class Imply:
    antecedent: Condition
    consequent: Condition
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class Exists:
    params: tuple[TypedName, ...]
    body: Condition
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class Forall:
    params: tuple[TypedName, ...]
    body: Condition
    location: SourceLocation | None = _location()


Condition = Union[Atom, Not, And, Or, Imply, Exists, Forall]  # noqa: UP007 (a runtime alias)

TRUE = And(())
"""The empty conjunction: what ``()`` or a missing precondition means."""


# --- effects ---------------------------------------------------------------------------


@dataclass(frozen=True)
class FunctionTerm:
    """A numeric function application such as ``(road-length ?from ?to)``."""

    name: str
    args: tuple[Term, ...] = ()
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class AddEffect:
    atom: Atom
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class DeleteEffect:
    atom: Atom
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class IncreaseCost:
    """``(increase (total-cost) amount)``: the only numeric effect we support."""

    amount: int | FunctionTerm
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class AndEffect:
    effects: tuple[Effect, ...]
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class ForallEffect:
    params: tuple[TypedName, ...]
    effect: Effect
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class WhenEffect:
    condition: Condition
    effect: Effect
    location: SourceLocation | None = _location()


Effect = Union[AddEffect, DeleteEffect, IncreaseCost, AndEffect, ForallEffect, WhenEffect]  # noqa: UP007 (a runtime alias)


# --- definitions -----------------------------------------------------------------------


@dataclass(frozen=True)
class TypeDef:
    name: str
    parents: tuple[str, ...] = (OBJECT_TYPE,)  # several when declared "- (either a b)"
    location: SourceLocation | None = _location()
    parent_locations: tuple[SourceLocation, ...] = _locations()  # one per written parent


@dataclass(frozen=True)
class PredicateDef:
    name: str
    params: tuple[TypedName, ...] = ()
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class FunctionDef:
    name: str
    params: tuple[TypedName, ...] = ()
    type: str = "number"
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class ActionDef:
    name: str
    params: tuple[TypedName, ...]
    precondition: Condition = TRUE
    effect: Effect = AndEffect(())
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class DerivedDef:
    """``(:derived (p ?x ...) body)``: p holds exactly where body holds (least fixpoint)."""

    predicate: str
    params: tuple[TypedName, ...]
    body: Condition
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class Domain:
    name: str
    requirements: tuple[str, ...] = ()  # with the leading ":", e.g. ":typing"
    types: tuple[TypeDef, ...] = ()
    constants: tuple[TypedName, ...] = ()
    predicates: tuple[PredicateDef, ...] = ()
    functions: tuple[FunctionDef, ...] = ()
    actions: tuple[ActionDef, ...] = ()
    derived: tuple[DerivedDef, ...] = ()
    file: str = field(default="<domain>", compare=False)
    location: SourceLocation | None = _location()
    requirement_locations: tuple[SourceLocation, ...] = _locations()  # one per flag


@dataclass(frozen=True)
class NumericFact:
    """``(= (f o1 o2) 5)`` in the initial state: a value of a cost function."""

    function: FunctionTerm
    value: int
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class Metric:
    """``(:metric minimize (total-cost))``, the only metric we support."""

    direction: str = "minimize"
    expression: FunctionTerm = FunctionTerm(TOTAL_COST)
    location: SourceLocation | None = _location()


@dataclass(frozen=True)
class Problem:
    name: str
    domain_name: str
    requirements: tuple[str, ...] = ()
    objects: tuple[TypedName, ...] = ()
    init: tuple[Atom, ...] = ()  # ground atoms; their args are Constants
    numeric_init: tuple[NumericFact, ...] = ()
    goal: Condition = TRUE
    metric: Metric | None = None
    file: str = field(default="<problem>", compare=False)
    location: SourceLocation | None = _location()
    requirement_locations: tuple[SourceLocation, ...] = _locations()  # one per flag
    domain_location: SourceLocation | None = _location()  # of the name in (:domain NAME)
