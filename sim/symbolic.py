"""The PDDL side of a simulated scene: action strings, their preconditions, atom vocabularies.

A skill runs only when the action's precondition holds in the atoms the geometry reads off
the scene; the precondition comes from the lifted action of the domain file, instantiated
with the action string's arguments, so the simulator and the planner cannot disagree
about what an action requires.  The domains of the simulator are STRIPS with typing
(conjunctions of literals); anything richer is reported as unsupported.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cache
from itertools import product
from pathlib import Path

from probplan.errors import UnsupportedFeature
from probplan.pddl import syntax as s

DOMAINS = Path(__file__).resolve().parent.parent / "domains"


class ActionError(ValueError):
    """An action string that names no action of the domain or has wrong arguments."""


def domain_path(name: str) -> Path:
    return DOMAINS / name / "domain.pddl"


@cache
def load_domain(name: str) -> s.Domain:
    """The project's PDDL domain ``domains/<name>/domain.pddl``, parsed once per process."""
    from probplan.pddl.parser import load_domain as parse_file

    return parse_file(domain_path(name))


def atom_text(predicate: str, args: Iterable[str]) -> str:
    return "(" + " ".join([predicate, *args]) + ")"


def split_atom(text: str) -> tuple[str, tuple[str, ...]]:
    """``"(stack a b)"`` → ``("stack", ("a", "b"))``; lower case, as plans and atoms are written."""
    body = text.strip()
    if not (body.startswith("(") and body.endswith(")")):
        raise ActionError(f"expected an action like '(stack a b)', got {text!r}")
    words = body[1:-1].lower().split()
    if not words:
        raise ActionError(f"expected an action like '(stack a b)', got {text!r}")
    return words[0], tuple(words[1:])


@dataclass(frozen=True)
class GroundAction:
    text: str
    pre_pos: frozenset[str]
    pre_neg: frozenset[str]
    add: frozenset[str]
    delete: frozenset[str]

    def unmet(self, atoms: frozenset[str]) -> list[str]:
        """The precondition literals ``atoms`` falsify, as text (``(not (p x))`` if negated)."""
        missing = sorted(self.pre_pos - atoms)
        missing += [f"(not {a})" for a in sorted(self.pre_neg & atoms)]
        return missing

    def successor(self, atoms: frozenset[str]) -> frozenset[str]:
        """STRIPS progression: delete first, then add."""
        return (atoms - self.delete) | self.add


class ActionSchemas:
    """The lifted actions of a domain, instantiated on demand for one set of typed objects."""

    def __init__(self, domain: s.Domain, objects: Mapping[str, str]) -> None:
        self.domain = domain
        self.objects = dict(objects)
        self._actions = {a.name: a for a in domain.actions}
        self._parents = {t.name: t.parents for t in domain.types}
        self._cache: dict[str, GroundAction] = {}

    def instantiate(self, text: str) -> GroundAction:
        name, args = split_atom(text)
        key = atom_text(name, args)
        if key not in self._cache:
            self._cache[key] = self._instantiate(name, args)
        return self._cache[key]

    def _instantiate(self, name: str, args: tuple[str, ...]) -> GroundAction:
        action = self._actions.get(name)
        if action is None:
            known = ", ".join(sorted(self._actions))
            raise ActionError(f"domain {self.domain.name} has no action {name!r} (it has {known})")
        if len(args) != len(action.params):
            raise ActionError(f"{name} takes {len(action.params)} arguments, got {len(args)}")
        for param, arg in zip(action.params, args, strict=True):
            if arg not in self.objects:
                raise ActionError(f"unknown object {arg!r} in ({name} {' '.join(args)})")
            if not any(is_subtype(self.objects[arg], t, self._parents) for t in param.types):
                raise ActionError(
                    f"{arg} is a {self.objects[arg]}, but {name} wants a "
                    f"{' or '.join(param.types)} "
                    f"for {param.name}"
                )
        binding = {param.name: arg for param, arg in zip(action.params, args, strict=True)}
        pre_pos: set[str] = set()
        pre_neg: set[str] = set()
        _collect_condition(action.precondition, binding, True, pre_pos, pre_neg)
        add: set[str] = set()
        delete: set[str] = set()
        _collect_effect(action.effect, binding, add, delete)
        return GroundAction(
            atom_text(name, args),
            frozenset(pre_pos),
            frozenset(pre_neg),
            frozenset(add),
            frozenset(delete),
        )

    def vocabulary(self) -> tuple[str, ...]:
        """Every ground atom of the domain's predicates over the objects, types respected, sorted.

        Atoms with repeated arguments such as ``(on a a)`` are included: the geometry never
        makes them true, and a fixed vocabulary is simpler for learners than a filtered one.
        """
        by_type = {
            t: [o for o, ot in self.objects.items() if is_subtype(ot, t, self._parents)]
            for t in {t for p in self.domain.predicates for q in p.params for t in q.types}
        }
        atoms = []
        for predicate in self.domain.predicates:
            choices = [
                sorted({o for t in param.types for o in by_type.get(t, [])}) for param in predicate.params
            ]
            atoms += [atom_text(predicate.name, combo) for combo in product(*choices)]
        return tuple(sorted(atoms))


def is_subtype(child: str, ancestor: str, parents: Mapping[str, tuple[str, ...]]) -> bool:
    if ancestor == s.OBJECT_TYPE or child == ancestor:
        return True
    return any(is_subtype(parent, ancestor, parents) for parent in parents.get(child, ()))


def _ground(atom: s.Atom, binding: Mapping[str, str]) -> tuple[str, tuple[str, ...]]:
    args = tuple(binding.get(t.name, t.name) for t in atom.args)  # "?x" never names an object
    return atom.predicate, args


def _collect_condition(
    condition: s.Condition, binding: Mapping[str, str], positive: bool, pos: set[str], neg: set[str]
) -> None:
    if isinstance(condition, s.And) and positive:
        for part in condition.args:
            _collect_condition(part, binding, True, pos, neg)
    elif isinstance(condition, s.Not):
        _collect_condition(condition.arg, binding, not positive, pos, neg)
    elif isinstance(condition, s.Atom):
        predicate, args = _ground(condition, binding)
        if predicate == s.EQUALITY:
            holds = args[0] == args[1]
            if holds != positive:  # a precondition that can never hold in any scene
                pos.add(atom_text(predicate, args))
        else:
            (pos if positive else neg).add(atom_text(predicate, args))
    else:
        raise UnsupportedFeature(
            "the simulator executes STRIPS actions only; this precondition uses " + type(condition).__name__,
            condition.location,
        )


def _collect_effect(effect: s.Effect, binding: Mapping[str, str], add: set[str], delete: set[str]) -> None:
    if isinstance(effect, s.AndEffect):
        for part in effect.effects:
            _collect_effect(part, binding, add, delete)
    elif isinstance(effect, s.AddEffect):
        add.add(atom_text(*_ground(effect.atom, binding)))
    elif isinstance(effect, s.DeleteEffect):
        delete.add(atom_text(*_ground(effect.atom, binding)))
    elif not isinstance(effect, s.IncreaseCost):
        raise UnsupportedFeature(
            f"the simulator executes STRIPS actions only; this effect uses {type(effect).__name__}",
            effect.location,
        )


def problem(
    name: str,
    domain_name: str,
    objects: Mapping[str, str],
    init: Iterable[str],
    goal: Iterable[str],
) -> s.Problem:
    """A problem syntax tree for the planner: the scene's objects and atoms, a goal conjunction."""

    def atom(text: str) -> s.Atom:
        predicate, args = split_atom(text)
        return s.Atom(predicate, tuple(s.Constant(a) for a in args))

    return s.Problem(
        name=name,
        domain_name=domain_name,
        objects=tuple(s.TypedName(o, (t,)) for o, t in objects.items()),
        init=tuple(atom(a) for a in sorted(init)),
        goal=s.And(tuple(atom(a) for a in sorted(goal))),
    )
