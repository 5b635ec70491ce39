"""The PDDL side of a simulated scene: action strings, their preconditions, atom vocabularies.

A skill runs only when the action's precondition holds in the atoms the geometry reads off
the scene; the precondition is the domain file's, evaluated on the lifted semantics the plan
validator uses, so the simulator and the planner cannot disagree about what an action
requires.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from functools import cache
from itertools import product

from probplan.pddl import syntax as s
from probplan.validate import LiftedWorld


class ActionError(ValueError):
    """An action string that names no action of the domain or has wrong arguments."""


@cache
def load_domain(name: str) -> s.Domain:
    """The project's PDDL domain ``domains/<name>/domain.pddl``, parsed once per process."""
    from probplan.domains import domain_file
    from probplan.pddl.parser import load_domain as parse_file

    return parse_file(domain_file(name))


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


class SceneDomain:
    """A domain's actions and atoms over one scene's typed objects.

    The semantics are the lifted ones of :class:`probplan.validate.LiftedWorld` (the plan
    validator's, on the parsed domain), so any PDDL the validator reads works here.
    Atoms are strings as the geometry writes them, ``"(on cube_1 cube_0)"``.
    """

    def __init__(self, domain: s.Domain, objects: Mapping[str, str]) -> None:
        self.domain = domain
        self.objects = dict(objects)
        self.world = LiftedWorld(domain, problem("scene", domain.name, objects, (), ()))

    def parse(self, text: str) -> tuple[str, tuple[str, ...]]:
        """An action string's name and arguments, checked against the domain and the objects."""
        name, args = split_atom(text)
        action = self.world.actions.get(name)
        if action is None:
            known = ", ".join(sorted(self.world.actions))
            raise ActionError(f"domain {self.domain.name} has no action {name!r} (it has {known})")
        if len(args) != len(action.params):
            raise ActionError(f"{name} takes {len(action.params)} arguments, got {len(args)}")
        for param, arg in zip(action.params, args):
            if arg not in self.objects:
                raise ActionError(f"unknown object {arg!r} in {atom_text(name, args)}")
            if arg not in self.world.members(param.types):
                raise ActionError(
                    f"{arg} is a {self.objects[arg]}, but {name} wants a "
                    f"{' or '.join(param.types)} for {param.name}"
                )
        return name, args

    def unmet(self, text: str, atoms: frozenset[str]) -> list[str]:
        """The conjuncts of the action's precondition that ``atoms`` falsify, as ground PDDL."""
        name, args = self.parse(text)
        action = self.world.actions[name]
        env = dict(zip((p.name for p in action.params), args))
        state = self.world.with_derived({split_atom(a) for a in atoms})
        pre = action.precondition
        conjuncts = pre.args if isinstance(pre, s.And) else (pre,)
        return [self.world.unmet(c, env, state) for c in conjuncts if not self.world.holds(c, env, state)]

    def successor(self, text: str, atoms: frozenset[str]) -> frozenset[str] | None:
        """The atoms after the action as the domain predicts them; None if it is inapplicable."""
        name, args = self.parse(text)
        after = self.world.step(name, args, {split_atom(a) for a in atoms})
        return None if after is None else frozenset(atom_text(p, a) for p, a in after[0])

    def vocabulary(self) -> tuple[str, ...]:
        """Every ground atom of the domain's predicates over the objects, types respected, sorted.

        Atoms with repeated arguments such as ``(on a a)`` are included: the geometry never
        makes them true, and a fixed vocabulary is simpler for learners than a filtered one.
        """
        return tuple(
            sorted(
                atom_text(predicate.name, combo)
                for predicate in self.domain.predicates
                for combo in product(*(self.world.members(q.types) for q in predicate.params))
            )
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
